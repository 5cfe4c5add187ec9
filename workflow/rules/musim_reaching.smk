# P2 µSim on centre-out reaching (Almani et al. Fig. 5): µSim trained by SAC on the 8 recorded
# reaches of one CO session, then it, its training snapshots, the cycling µSim (train_musim) and a
# random µSim simulated on the reaches and scored: kinematic MSE (cross-task generalisation), CCA
# and per-condition LRA against the recorded neurons (vs the kinematics model), Procrustes
# disparity against kinematic MSE across controllers.
# The stage's config, controllers and input functions: common.smk.
MUSIM_REACHING_TARGETS = [
    "results/p2_musim/models/musim_reaching_curves.nc",
    *expand("results/p2_musim/tables/reaching.{ext}", ext=("csv", "nc")),
    *expand("results/p2_musim/figures/fig5.{ext}", ext=("png", "nc")),
]


rule train_musim_reaching:
    input:
        recordings=musim_reaching_recordings(),
    output:
        model=REACHING_MODEL,
        snapshots=REACHING_SNAPSHOTS,
        curves="results/p2_musim/models/musim_reaching_curves.nc",
    log:
        "results/logs/train_musim_reaching/musim_reaching.log",
    # cached between runs like train_musim (no benchmark: the run summary reads its log)
    cache:
        "omit-software"
    # the stage's second long job: started early, it runs beside the other stages
    priority: 40
    params:
        session=REACHING["session"],
        env=MUSIM["env"],
        reaching=REACHING_TASK,
        sac=REACHING_SAC,
        code=code_version("train_musim_reaching"),
    resources:
        mem_mb=2000,
    conda:
        ENV
    script:
        RUN_STEP


rule simulate_musim_reaching:
    wildcard_constraints:
        controller="|".join(REACHING_CONTROLLERS),
    input:
        unpack(musim_reaching_controller),
        recordings=musim_reaching_recordings(),
    output:
        "results/p2_musim/activity/reaching_{controller}.nc",
    log:
        "results/logs/simulate_musim_reaching/{controller}.log",
    benchmark:
        "results/benchmarks/simulate_musim_reaching/{controller}.tsv",
    params:
        controller="{controller}",
        session=REACHING["session"],
        env=MUSIM["env"],
        reaching=REACHING_TASK,
        sac=REACHING_SAC,
        seed=REACHING_SAC["seed"],
        code=code_version("simulate_musim_reaching"),
    conda:
        ENV
    script:
        RUN_STEP


rule evaluate_musim_reaching:
    input:
        **{c: f"results/p2_musim/activity/reaching_{c}.nc" for c in REACHING_CONTROLLERS},
        recordings=musim_reaching_recordings(),
    output:
        csv=report("results/p2_musim/tables/reaching.csv", caption="../report/musim_reaching.rst",
                   category=P2_CATEGORY, subcategory="Tables", labels={"table": "reaching"}),
        nc="results/p2_musim/tables/reaching.nc",
    log:
        "results/logs/evaluate_musim_reaching/reaching.log",
    benchmark:
        "results/benchmarks/evaluate_musim_reaching/reaching.tsv",
    params:
        reaching={k: REACHING[k] for k in ("movement_window_s", "baselines")},
        analysis={k: v for k, v in MUSIM["analysis"].items() if k != "baselines"},
        code=code_version("evaluate_musim_reaching"),
    conda:
        ENV
    script:
        RUN_STEP


rule plot_musim_fig5:
    input:
        table="results/p2_musim/tables/reaching.nc",
        activity="results/p2_musim/activity/reaching_reaching.nc",
        recordings=musim_reaching_recordings(),
    output:
        png=report("results/p2_musim/figures/fig5.png", caption="../report/musim_fig5.rst",
                   category=P2_CATEGORY, subcategory="Figures", labels={"figure": "fig5"}),
        data="results/p2_musim/figures/fig5.nc",
    log:
        "results/logs/plot_musim_fig5/fig5.log",
    benchmark:
        "results/benchmarks/plot_musim_fig5/fig5.tsv",
    params:
        code=code_version("plot_musim_fig5"),
    conda:
        ENV
    script:
        RUN_STEP
