# SR Sparse's committed checkpoint, continued from its batch-125 file to the 500 batches of
# stage 1 (the other SR models' count). Use after workflow/checkpoints/pretrain/recipes/stage1.yaml:
#   snakemake --cores 1 --configfile workflow/checkpoints/pretrain/recipes/stage1.yaml workflow/checkpoints/pretrain/recipes/sparse.yaml \
#       -- results/p1_pretrain/models/sr_sparse.pt
# Resuming is exact, so the result equals one 500-batch stage-1 run. See
# workflow/checkpoints/pretrain/README.md.
pretrain:
  use_pretrained: true
  pretrained: {sr_sparse: workflow/checkpoints/pretrain/sr_sparse.pt}
  pretrained_batches: 375
