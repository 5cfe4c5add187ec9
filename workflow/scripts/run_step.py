"""Every rule's script: run the motorloop step named like the rule (see motorloop.steps)."""

from motorloop.steps import run_step

run_step(snakemake)  # noqa: F821  (Snakemake injects ``snakemake``)
