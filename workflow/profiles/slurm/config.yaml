# Snakemake 9 profile: the same workflow on a Slurm cluster, one Slurm job per rule instance,
# through snakemake-executor-plugin-slurm 2.8.0 (pinned in requirements.txt). From the repository
# root:
#   snakemake --profile workflow/profiles/slurm                               # default scale
#   MOTORLOOP_SLURM_GPUS=1 snakemake --profile workflow/profiles/slurm --configfile profiles/paper.yaml
# (--workflow-profile workflow/profiles/slurm works too, and then wins over a site --profile.)
#
# Site names are read from the environment so that this file runs unedited on any cluster:
#   MOTORLOOP_SLURM_PARTITION      partition of every job; unset: the cluster's default partition
#                                  (the one `sinfo` marks with '*'), which the plugin looks up
#   MOTORLOOP_SLURM_ACCOUNT        account charged; unset: none is passed (the plugin's own guess
#                                  runs `sacct ... | tail -1` without a shell, which fails, so it
#                                  submits without an account; set this where the site requires one)
#   MOTORLOOP_SLURM_GPUS           GPUs per job of the P1 rules that run a model on the config's
#                                  `device` (train_group, evaluate_behaviour, simulate_activity,
#                                  simulate_untrained_ei_rnn);
#                                  default 0, so the tiny and default scales queue on CPU nodes.
#                                  Set it to 1 with profiles/paper.yaml (`device: cuda`): a job
#                                  with device cuda on a node without a GPU stops with an error
#   MOTORLOOP_SLURM_GPU_PARTITION  partition of those jobs when they ask for GPUs;
#                                  default: MOTORLOOP_SLURM_PARTITION
#
# How GPUs are requested (plugin 2.8): the resource `gpu: N` becomes `sbatch --gpus=N`;
# `gpu: N` with `gpu_model: a100` becomes `--gpus=a100:N`; `gres: "gpu:a100:1"` becomes
# `--gres=gpu:a100:1` instead. `slurm_extra` is for other site flags only (e.g. "--exclusive"):
# the plugin refuses --gres/--gpus/--mem/--time/--partition/--account/--cpus-per-task in it.
# A GPU job gets `--cpus-per-task` = the rule's threads, like any other job.
#
# Memory (mem_mb, MB) and wall time (runtime, minutes) below are upper bounds for the papers'
# scale (profiles/paper.yaml); the default and tiny scales need far less. Override one value
# for one run with e.g. `--set-resources compare_session_pairs:runtime=600` (note: a
# --set-resources on the command line replaces this file's whole set-resources block).
# The rule's own `resources:` (train_group: 1000 MB + 500 MB per stacked model, sized for the
# default scale) give way to the values here. A rule named here that the workflow does not have is ignored by Snakemake
# without a message (checked with Snakemake 9.27.1): keep the names in step with the rules.
#
# Job status: the plugin asks `sacct` by default, which needs Slurm accounting (slurmdbd). On a
# cluster without accounting `sacct` fails and Snakemake never sees a job finish (it waits
# forever); there, add `slurm-status-command: squeue` here, with MinJobAge >= 120 s in
# slurm.conf (squeue forgets finished jobs after MinJobAge). bench/slurm_proof.sh checks all of
# this on a one-node Slurm.
__use_yte__: true
__definitions__:
  - import os
  - partition = os.environ.get("MOTORLOOP_SLURM_PARTITION", "")
  - account = os.environ.get("MOTORLOOP_SLURM_ACCOUNT", "")
  - gpus = int(os.environ.get("MOTORLOOP_SLURM_GPUS", "0"))
  - gpu_partition = os.environ.get("MOTORLOOP_SLURM_GPU_PARTITION", partition)
  # P1 training: one rule trains every group of models, stacked (pretraining, fine-tuning,
  # scratch baselines); train_model only unpacks each model from its group's file.
  - p1_training = ["train_group"]
  # The P1 rules that run a model on the config's `device` (the rules with a `device` param).
  - p1_device = ["train_group", "evaluate_behaviour", "simulate_activity",
                 "simulate_untrained_ei_rnn"]

executor: slurm
# Jobs in the queue at once; the cluster's scheduler decides how many run.
jobs: 100
# Seconds to wait for an output file to appear on the shared file system after its job ended.
latency-wait: 60
# Print the failing job's log instead of only its path.
show-failed-logs: true

default-resources:
  mem_mb: 4000
  runtime: 60
  ?if partition:
    slurm_partition: ?repr(partition)
  ?if account:
    slurm_account: ?repr(account)

set-resources:
  # Built-in NWB sessions at the papers' sizes (thousands of trials, hundreds of units).
  synthesize_nwb:
    mem_mb: 8000
    runtime: 60
  preprocess_session:
    mem_mb: 8000
    runtime: 60
  # CCA/DSA over all session pairs with bootstrap CIs.
  compare_session_pairs:
    mem_mb: 8000
    runtime: 360
  jpca_sessions:
    mem_mb: 8000
    runtime: 120
  # P3 Anderson-Darling permutation tests (9999 resamples x 10000 repeats) and Weibull GOF.
  compare_state_distributions:
    mem_mb: 8000
    runtime: 720
  compare_beta_distributions:
    mem_mb: 8000
    runtime: 720
  fit_error_distributions:
    mem_mb: 8000
    runtime: 360
  # P3 robot: prior policies and MPC adaptation in MuJoCo. These rules do not read `device`
  # (they run on CPU), so they ask for no GPU.
  train_prior_policies:
    mem_mb: 8000
    runtime: 480
  run_robot_adaptation:
    mem_mb: 8000
    runtime: 720
  # P1: each model's activity compared with the monkeys' sessions (CCA, DSA with bootstrap).
  compare_model_monkey:
    mem_mb: 8000
    runtime: 360
  # P1 training; the rules that run a model get GPUs only when MOTORLOOP_SLURM_GPUS > 0 (see
  # the top of this file), evaluation and simulation the default memory and wall time.
  ?for rule in p1_device:
    ?rule:
      ?if rule in p1_training:
        mem_mb: 16000
        runtime: 1440
      ?if gpus:
        gpu: ?gpus
        ?if gpu_partition:
          slurm_partition: ?repr(gpu_partition)
