# Third stage of the committed SR Dense checkpoint: continue it at a third of the step size,
# on 64 grid trials per batch, with its Adam moments. Use after workflow/checkpoints/pretrain/recipes/stage1.yaml:
#   snakemake --cores 1 --configfile workflow/checkpoints/pretrain/recipes/stage1.yaml workflow/checkpoints/pretrain/recipes/stage3.yaml \
#       -- results/p1_pretrain/models/sr_dense.pt
# See workflow/checkpoints/pretrain/README.md.
pretrain:
  use_pretrained: true
  pretrained: {sr_dense: workflow/checkpoints/pretrain/sr_dense.pt}
  pretrained_batches: 300
  training:
    lr: 3.0e-4
