# Across paradigms: every model of P1 and P2 scored on the same recordings with the same metrics
# (CC-AUC, DSA, Procrustes disparity, LRA R²), beside each recording's split-half ceiling and the
# untrained networks of each architecture. Centre-out recordings: every P1 model of the CO task,
# the reaching µSim; the cycling recording: µSim, ηµSim and the open-loop RNN. The models and
# input functions: common.smk (CROSS_*).
CROSS_TARGETS = [
    *expand("results/cross_paradigm/{name}.csv", name=("table", "families", "family_pairs")),
    *expand("results/cross_paradigm/figure.{ext}", ext=("png", "nc")),
]
CROSS_CATEGORY = "Across paradigms"
if MUSIM_DATA:  # its cycling rows need the open-loop RNN, trained on EMG µSim's format lacks
    sys.stderr.write("data.musim: the cross-paradigm table is not made (no EMG)\n")
    CROSS_TARGETS = []

from motorloop.cross_paradigm.scores import METRICS, metric_options


rule simulate_untrained_ei_rnn:
    output:
        activity=f"{CROSS_ACTIVITY}/ei_rnn_untrained.nc",
        behaviour="results/cross_paradigm/behaviour/ei_rnn_untrained.nc",
    log:
        "results/logs/simulate_untrained_ei_rnn/ei_rnn_untrained.log",
    benchmark:
        "results/benchmarks/simulate_untrained_ei_rnn/ei_rnn_untrained.tsv"
    params:
        name="ei_rnn_untrained",
        spec=vars(P1_MODELS[CROSS["untrained_of"]]).copy(),
        model=P1["model"],
        tasks=evaluation_settings(P1_MODELS[CROSS["untrained_of"]], P1["tasks"]),
        evaluation=P1["evaluation"],
        seed=P1["seed"],
        device=config["device"],
        code=code_version("simulate_untrained_ei_rnn"),
    conda:
        ENV
    script:
        RUN_STEP


rule simulate_untrained_musim:
    input:
        recordings=musim_recordings(),
    output:
        f"{CROSS_ACTIVITY}/musim_untrained.nc",
    log:
        "results/logs/simulate_untrained_musim/musim_untrained.log",
    benchmark:
        "results/benchmarks/simulate_untrained_musim/musim_untrained.tsv"
    params:
        session=MUSIM["session"],
        controller="musim_untrained",
        env=MUSIM["env"],
        sac=MUSIM["sac"],
        task=MUSIM_TASK,
        seed=MUSIM["sac"]["seed"],
        code=code_version("simulate_untrained_musim"),
    conda:
        ENV
    script:
        RUN_STEP


rule simulate_untrained_openloop:
    input:
        recordings=musim_recordings(),
    output:
        f"{CROSS_ACTIVITY}/openloop_untrained.nc",
    log:
        "results/logs/simulate_untrained_openloop/openloop_untrained.log",
    benchmark:
        "results/benchmarks/simulate_untrained_openloop/openloop_untrained.tsv"
    params:
        session=MUSIM["session"],
        task=MUSIM_TASK,
        openloop=MUSIM["openloop"],
        code=code_version("simulate_untrained_openloop"),
    conda:
        ENV
    script:
        RUN_STEP


rule score_cross_paradigm:
    wildcard_constraints:
        session="|".join(CROSS_TASK_OF) if CROSS_TASK_OF else "^$",
    input:
        unpack(cross_paradigm_inputs),
    output:
        "results/cross_paradigm/scores/{session}.nc",
    log:
        "results/logs/score_cross_paradigm/{session}.log",
    benchmark:
        "results/benchmarks/score_cross_paradigm/{session}.tsv"
    params:
        task=lambda wc: CROSS_TASK_OF[wc.session],
        models=cross_paradigm_models,
        window_s=lambda wc: CROSS["windows_s"][CROSS_TASK_OF[wc.session]],
        preprocess=lambda wc: config["preprocess"][CROSS_TASK_OF[wc.session]],
        options=metric_options(config),
        code=code_version("score_cross_paradigm"),
    conda:
        ENV
    script:
        RUN_STEP


rule make_cross_paradigm_table:
    input:
        scores=expand("results/cross_paradigm/scores/{session}.nc", session=CROSS_TASK_OF),
    output:
        csv=report("results/cross_paradigm/table.csv", caption="../report/cross_paradigm.rst",
                   category=CROSS_CATEGORY, labels={"table": "cross-paradigm scores"}),
        nc="results/cross_paradigm/table.nc",
        families=report("results/cross_paradigm/families.csv",
                        caption="../report/cross_paradigm_families.rst",
                        category=CROSS_CATEGORY, labels={"table": "families"}),
        pairs=report("results/cross_paradigm/family_pairs.csv",
                     caption="../report/cross_paradigm_pairs.rst",
                     category=CROSS_CATEGORY, labels={"table": "family pairs"}),
    log:
        "results/logs/make_cross_paradigm_table/table.log",
    benchmark:
        "results/benchmarks/make_cross_paradigm_table/table.tsv"
    params:
        bootstrap=config["analysis"]["bootstrap"],
        alpha=CROSS["alpha"],
        code=code_version("make_cross_paradigm_table"),
    conda:
        ENV
    script:
        RUN_STEP


rule plot_cross_paradigm:
    input:
        table="results/cross_paradigm/table.nc",
    output:
        png=report("results/cross_paradigm/figure.png",
                   caption="../report/cross_paradigm_figure.rst", category=CROSS_CATEGORY,
                   labels={"figure": "cross-paradigm scores"}),
        data="results/cross_paradigm/figure.nc",
    log:
        "results/logs/plot_cross_paradigm/figure.log",
    benchmark:
        "results/benchmarks/plot_cross_paradigm/figure.tsv"
    params:
        code=code_version("plot_cross_paradigm"),
    conda:
        ENV
    script:
        RUN_STEP
