# Second stage of the committed P1 checkpoints: continue SR Dense from its first-stage
# checkpoint (placed at workflow/checkpoints/p1/sr_dense.pt) for more batches, with the same
# optimiser state and batch stream. See workflow/checkpoints/p1/README.md.
p1:
  use_pretrained: true
  pretrained: {sr_dense: workflow/checkpoints/p1/sr_dense.pt}
  pretrained_batches: 700
