# Trains the committed P1 checkpoints (workflow/checkpoints/p1/): the default run's SR models at
# a larger scale, on CPU. See workflow/checkpoints/p1/README.md for how they were made.
p1:
  use_pretrained: false
  training:
    checkpoint_every: 25
    tasks:
      grid: {n_batches: 500, batch_size: 64}
