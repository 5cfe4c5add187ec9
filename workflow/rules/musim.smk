# P2 µSim (Almani et al.): a SAC-trained controller of a MuJoCo arm tracking the recorded cycling
# kinematics (§2.1-2.2, §3.2-3.13); it is simulated on every recorded speed, scored, and its RNN
# compared with the recorded neurons (§3.14-3.17).
MUSIM_CODE = ("steps/musim.py", "tasks/cycling.py", "envs/musim.py", "envs/musim_model.py",
              "envs/musim_obs.py", "envs/musim_targets.py", "models/musim_controller.py",
              "train/sac.py", "train/musim_rollout.py")
MUSIM_TARGETS = [
    "results/p2_musim/models/musim_curves.nc",
    "results/p2_musim/activity/musim.nc",
    *expand("results/p2_musim/tables/{table}.{ext}",
            table=("kinematics", "neural_fit", "jpca_musim"), ext=("csv", "nc")),
    "results/p2_musim/dynamics/ellipses_musim.nc",
    "results/p2_musim/figures/fig2.png",
]
# compare_musim reads the simulation and the recordings only: the analyses, not the training code
MUSIM_ANALYSIS_CODE = ("steps/musim.py", "tasks/cycling.py", "analysis/_validation.py",
                       "analysis/pca.py", "analysis/cca.py", "analysis/lra.py",
                       "analysis/procrustes.py")
# jpca_musim and ellipses_musim read any controller's simulation and the recordings
MUSIM_DYNAMICS_CODE = ("steps/musim_dynamics.py", "steps/musim.py", "tasks/cycling.py",
                       "tasks/cycling_dynamics.py", "analysis/_validation.py", "analysis/pca.py",
                       "analysis/jpca.py", "analysis/ellipses.py", "preprocess/spikes.py")


wildcard_constraints:
    controller="[A-Za-z0-9]+",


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


rule compare_musim:
    input:
        activity="results/p2_musim/activity/musim.nc",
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


# Population dynamics of any simulated controller (activity/{controller}.nc in the schema of
# simulate_musim) next to the recorded neurons: jPCA and the stacked ellipses of P2 Fig. 2k-m.
rule jpca_musim:
    input:
        activity="results/p2_musim/activity/{controller}.nc",
        recordings=musim_recordings(),
    output:
        csv=report("results/p2_musim/tables/jpca_{controller}.csv",
                   caption="../report/p2_jpca.rst", category=P2_CATEGORY, subcategory="Tables",
                   labels={"table": "jpca", "controller": "{controller}"}),
        nc="results/p2_musim/tables/jpca_{controller}.nc",
        plot="results/p2_musim/dynamics/jpca_{controller}.nc",
    log:
        "results/logs/jpca_musim/{controller}.log",
    benchmark:
        "results/benchmarks/jpca_musim/{controller}.tsv",
    params:
        controller="{controller}",
        onset_ms=MUSIM["onset_ms"],
        jpca=MUSIM["jpca"],
        code=code_version(*MUSIM_DYNAMICS_CODE),
    conda:
        ENV
    script:
        RUN_STEP


rule ellipses_musim:
    input:
        activity="results/p2_musim/activity/{controller}.nc",
        recordings=musim_recordings(),
    output:
        "results/p2_musim/dynamics/ellipses_{controller}.nc",
    log:
        "results/logs/ellipses_musim/{controller}.log",
    benchmark:
        "results/benchmarks/ellipses_musim/{controller}.tsv",
    params:
        controller="{controller}",
        onset_ms=MUSIM["onset_ms"],
        ellipses=MUSIM["ellipses"],
        code=code_version(*MUSIM_DYNAMICS_CODE),
    conda:
        ENV
    script:
        RUN_STEP


rule plot_p2_fig2:
    input:
        activity="results/p2_musim/activity/musim.nc",
        recordings=musim_recordings(),
        kinematics="results/p2_musim/tables/kinematics.nc",
        neural_fit="results/p2_musim/tables/neural_fit.nc",
        jpca="results/p2_musim/tables/jpca_musim.nc",
        jpca_plot="results/p2_musim/dynamics/jpca_musim.nc",
        ellipses="results/p2_musim/dynamics/ellipses_musim.nc",
    output:
        png=report("results/p2_musim/figures/fig2.png", caption="../report/p2_fig2.rst",
                   category=P2_CATEGORY, subcategory="Figures", labels={"figure": "fig2"}),
        data="results/p2_musim/figures/fig2.nc",
    log:
        "results/logs/plot_p2_fig2/fig2.log",
    benchmark:
        "results/benchmarks/plot_p2_fig2/fig2.tsv",
    params:
        code=code_version("steps/musim_dynamics.py", "steps/musim.py", "figures/p2.py",
                          "figures/style.py", "tasks/cycling.py"),
    conda:
        ENV
    script:
        RUN_STEP
