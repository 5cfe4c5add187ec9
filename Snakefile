# motorloop: goal-driven models of motor control, from raw recordings to the papers' figures.
# Run `snakemake --cores 2`; see README.md for stages, profiles and real data.
import os

from snakemake.utils import min_version

min_version("9.0")


configfile: os.path.join(workflow.basedir, "config.yaml")


# front page of `snakemake --report results/report.html`; each result has its own caption
report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/data.smk"
include: "workflow/rules/neural.smk"
include: "workflow/rules/analysis.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/dtdm.smk"
include: "workflow/rules/dtdm_robot.smk"
include: "workflow/rules/pretrain.smk"
include: "workflow/rules/musim.smk"
include: "workflow/rules/musim_reaching.smk"
include: "workflow/rules/cross_paradigm.smk"
include: "workflow/rules/report.smk"


rule all:
    default_target: True
    input:
        neural_artifacts(),
        "results/p3_dtdm/ingested/betas.nc",
        "results/p3_dtdm/ingested/lift_kinematics.nc",
        "results/neural/analysis/jpca.csv",
        "results/neural/tables/monkey_alignment.csv",
        "results/neural/figures/pca_trajectories.png",
        P3_TARGETS,
        "results/p3_dtdm/figures/fig8.png",
        "results/p3_dtdm/tables/robot.csv",
        P1_TARGETS,
        MUSIM_TARGETS,
        MUSIM_REACHING_TARGETS,
        CROSS_TARGETS,
        list(RUN_SUMMARY.values()),
