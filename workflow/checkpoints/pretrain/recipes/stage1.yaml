# Trains the committed P1 checkpoints (workflow/checkpoints/pretrain/): the default run's SR models at
# a larger scale, on CPU. See workflow/checkpoints/pretrain/README.md for how they were made.
pretrain:
  use_pretrained: false
  training:
    checkpoint_every: 25
    tasks:
      grid: {n_batches: 500, batch_size: 64}
