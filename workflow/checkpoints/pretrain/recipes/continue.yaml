# Second stage of the committed P1 checkpoints: continue SR Dense from its first-stage
# checkpoint (placed at workflow/checkpoints/pretrain/sr_dense.pt) for more batches, with the same
# optimiser state and batch stream. See workflow/checkpoints/pretrain/README.md.
pretrain:
  use_pretrained: true
  pretrained: {sr_dense: workflow/checkpoints/pretrain/sr_dense.pt}
  pretrained_batches: 700
