# P2 µSim (Almani et al.): a SAC-trained controller of a MuJoCo arm tracking the recorded cycling
# kinematics (§2.1-2.2, §3.2-3.13); it is simulated on every recorded speed, scored, and its RNN
# compared with the recorded neurons (§3.14-3.17).
MUSIM_CODE = ("steps/musim.py", "tasks/cycling.py", "envs/musim.py", "envs/musim_model.py",
              "envs/musim_obs.py", "envs/musim_targets.py", "models/musim_controller.py",
              "train/sac.py", "train/musim_rollout.py")
MUSIM_TARGETS = [
    "results/p2_musim/models/musim_curves.nc",
    "results/p2_musim/activity/musim.nc",
    *expand("results/p2_musim/tables/{table}.{ext}", table=("kinematics", "neural_fit"),
            ext=("csv", "nc")),
]
# the open-loop RNN baseline (speed -> EMG); steps/musim.py holds the input checks it shares
OPENLOOP_CODE = ("steps/musim_openloop.py", "steps/musim.py", "tasks/cycling.py",
                 "models/openloop_rnn.py", "train/openloop.py")
# compare_musim reads the simulations and the recordings only: the analyses, not the training code
MUSIM_ANALYSIS_CODE = ("steps/musim.py", "tasks/cycling.py", "analysis/_validation.py",
                       "analysis/pca.py", "analysis/cca.py", "analysis/lra.py",
                       "analysis/procrustes.py")


rule train_musim:
    input:
        recordings=musim_recordings(),
    output:
        model="results/p2_musim/models/musim.pt",
        curves="results/p2_musim/models/musim_curves.nc",
    log:
        "results/logs/train_musim/musim.log",
    # Cached between runs (--cache; README); Snakemake forbids a benchmark here, so the
    # run summary times it from its log.
    cache:
        "omit-software"
    # The stage's one long job (minutes on one core) needs only the cycling session: started
    # first, it runs beside the P1 and P3 jobs instead of after them.
    priority: 50
    params:
        session=MUSIM["session"],
        env=MUSIM["env"],
        task=MUSIM_TASK,
        sac=MUSIM["sac"],
        code=code_version(*MUSIM_CODE),
    resources:
        mem_mb=2000,
    conda:
        ENV
    script:
        RUN_STEP


rule simulate_musim:
    input:
        model="results/p2_musim/models/musim.pt",
        recordings=musim_recordings(),
    output:
        "results/p2_musim/activity/musim.nc",
    log:
        "results/logs/simulate_musim/musim.log",
    benchmark:
        "results/benchmarks/simulate_musim/musim.tsv",
    params:
        session=MUSIM["session"],
        env=MUSIM["env"],
        task=MUSIM_TASK,
        seed=MUSIM["sac"]["seed"],
        code=code_version(*MUSIM_CODE),
    conda:
        ENV
    script:
        RUN_STEP


rule evaluate_musim:
    input:
        activity="results/p2_musim/activity/musim.nc",
        recordings=musim_recordings(),
    output:
        csv=report("results/p2_musim/tables/kinematics.csv", caption="../report/p2_kinematics.rst",
                   category=P2_CATEGORY, subcategory="Tables", labels={"table": "kinematics"}),
        nc="results/p2_musim/tables/kinematics.nc",
    log:
        "results/logs/evaluate_musim/kinematics.log",
    benchmark:
        "results/benchmarks/evaluate_musim/kinematics.tsv",
    params:
        env=MUSIM["env"],
        task=MUSIM_TASK,
        sac=MUSIM["sac"],
        seed=MUSIM["sac"]["seed"],
        code=code_version(*MUSIM_CODE),
    conda:
        ENV
    script:
        RUN_STEP


# P2 §2.2 baseline 1: the goal-driven open-loop RNN, trained to turn the speed scalar into the
# recorded EMG of the training speeds (about 3 min on the shared 2-core machine, so no resume:
# a killed job costs at most that), run on every speed for the LRA comparison.
rule train_openloop:
    input:
        recordings=musim_recordings(),
    output:
        model="results/p2_musim/models/openloop.pt",
        activity="results/p2_musim/activity/openloop.nc",
    log:
        "results/logs/train_openloop/openloop.log",
    benchmark:
        "results/benchmarks/train_openloop/openloop.tsv",
    params:
        session=MUSIM["session"],
        task=MUSIM_TASK,
        openloop=MUSIM["openloop"],
        code=code_version(*OPENLOOP_CODE),
    conda:
        ENV
    script:
        RUN_STEP


rule compare_musim:
    input:
        activity="results/p2_musim/activity/musim.nc",
        openloop="results/p2_musim/activity/openloop.nc",
        recordings=musim_recordings(),
    output:
        csv=report("results/p2_musim/tables/neural_fit.csv", caption="../report/p2_neural_fit.rst",
                   category=P2_CATEGORY, subcategory="Tables", labels={"table": "neural fit"}),
        nc="results/p2_musim/tables/neural_fit.nc",
    log:
        "results/logs/compare_musim/neural_fit.log",
    benchmark:
        "results/benchmarks/compare_musim/neural_fit.tsv",
    params:
        analysis=MUSIM["analysis"],
        code=code_version(*MUSIM_ANALYSIS_CODE),
    conda:
        ENV
    script:
        RUN_STEP
