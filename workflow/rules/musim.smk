# P2 µSim (Almani et al.): a SAC-trained controller of a MuJoCo arm tracking the recorded cycling
# kinematics (§2.1-2.2, §3.2-3.13); it is simulated on every recorded speed, scored, and its RNN
# compared with the recorded neurons (§3.14-3.17).
MUSIM_TARGETS = [
    *expand("results/p2_musim/models/{controller}_curves.nc", controller=MUSIM_CONTROLLERS),
    *expand("results/p2_musim/activity/{controller}.nc", controller=MUSIM_CONTROLLERS),
    *expand("results/p2_musim/tables/{table}.{ext}",
            table=("kinematics", "neural_fit", "jpca_musim"), ext=("csv", "nc")),
    "results/p2_musim/dynamics/ellipses_musim.nc",
    "results/p2_musim/figures/fig2.png",
    "results/p2_musim/activity/ablations.nc",
    "results/p2_musim/tables/ablations.csv",
    "results/p2_musim/figures/fig4.png",
]
if "nusim" in MUSIM_CONTROLLERS:
    MUSIM_TARGETS += [*expand("results/p2_musim/tables/nusim_fit.{ext}", ext=("csv", "nc")),
                      "results/p2_musim/figures/fig3.png"]
if "musim_delay" in MUSIM_CONTROLLERS:
    MUSIM_TARGETS += expand("results/p2_musim/tables/delay.{ext}", ext=("csv", "nc"))
# µSim's own data format (data.musim) has no EMG, no hand velocity and no cycling speeds: the
# results that need them are left out of the run, and the run says which.
MUSIM_NEEDS = {
    "EMG or hand velocity": ("neural_fit", "nusim_fit", "fig2", "fig3"),
    "cycling speeds (musim.ablations.figure_speeds, stacked ellipses)": ("fig4",
                                                                          "ellipses_musim"),
}
if MUSIM_DATA:
    import sys

    for reason, names in MUSIM_NEEDS.items():
        left_out = [t for t in MUSIM_TARGETS if any(name in t for name in names)]
        MUSIM_TARGETS = [t for t in MUSIM_TARGETS if t not in left_out]
        sys.stderr.write(f"data.musim: µSim's format has no {reason}: not made: "
                         f"{', '.join(left_out)}\n")
# the controllers that train_musim and simulate_musim make (other rules name other files)
MUSIM_CONTROLLER_NAMES = "|".join(MUSIM_CONTROLLERS)


# data.musim: µSim's kinematics and neural pickles as the stage's recordings (the schema of a
# preprocessed session, with each condition's split and task scalar)
rule ingest_musim_data:
    input:
        kinematics=lambda wildcards: MUSIM_DATA["kinematics"],
        neural=lambda wildcards: MUSIM_DATA["neural"],
    output:
        MUSIM_DATA_RECORDINGS,
    log:
        "results/logs/ingest_musim_data/recordings.log",
    benchmark:
        "results/benchmarks/ingest_musim_data/recordings.tsv"
    params:
        musim_data=lambda wildcards: {k: v for k, v in MUSIM_DATA.items()
                                      if k not in ("kinematics", "neural")},
        code=code_version("ingest_musim_data"),
    conda:
        ENV
    script:
        RUN_STEP


# The cycling session in µSim's format: the files the workflow tests read through data.musim
# (the data.musim workflow test); no target of the run.
rule export_musim_data:
    input:
        recordings=musim_session_recordings(),
    output:
        kinematics="results/data/musim_format/kinematics.pkl",
        neural="results/data/musim_format/neural.pkl",
    log:
        "results/logs/export_musim_data/musim_format.log",
    params:
        task=MUSIM_TASK,
        axes=[0, 1],                # the built-in paths' two channels: x and y, z unused (NaN)
        code=code_version("export_musim_data"),
    conda:
        ENV
    script:
        RUN_STEP


rule train_musim:
    wildcard_constraints:
        controller=MUSIM_CONTROLLER_NAMES,
    input:
        unpack(musim_train_inputs),
    output:
        model="results/p2_musim/models/{controller}.pt",
        curves="results/p2_musim/models/{controller}_curves.nc",
    log:
        "results/logs/train_musim/{controller}.log",
    # Cached between runs (--cache; README); Snakemake forbids a benchmark here, so the
    # run summary times it from its log.
    cache:
        "omit-software"
    # The stage's long jobs (minutes each on one core) need only the cycling session: started
    # first, they run beside the P1 and P3 jobs instead of after them.
    priority: 50
    params:
        session=MUSIM_SESSION,
        controller="{controller}",
        env=lambda wc: musim_controller(wc.controller)["env"],
        sac=lambda wc: musim_controller(wc.controller)["sac"],
        nusim=lambda wc: musim_controller(wc.controller)["nusim"],
        task=MUSIM_TASK,
        code=code_version("train_musim"),
    resources:
        mem_mb=2000,
    conda:
        ENV
    script:
        RUN_STEP


rule simulate_musim:
    wildcard_constraints:
        controller=MUSIM_CONTROLLER_NAMES,
    input:
        model="results/p2_musim/models/{controller}.pt",
        recordings=musim_recordings(),
    output:
        "results/p2_musim/activity/{controller}.nc",
    log:
        "results/logs/simulate_musim/{controller}.log",
    benchmark:
        "results/benchmarks/simulate_musim/{controller}.tsv"
    params:
        session=MUSIM_SESSION,
        controller="{controller}",
        env=lambda wc: musim_controller(wc.controller)["env"],
        task=MUSIM_TASK,
        seed=lambda wc: musim_controller(wc.controller)["sac"]["seed"],
        code=code_version("simulate_musim"),
    conda:
        ENV
    script:
        RUN_STEP


rule evaluate_musim:
    input:
        activity=expand("results/p2_musim/activity/{controller}.nc",
                        controller=MUSIM_CONTROLLERS),
        # the training evaluations, summarised beside the kept controller
        curves=expand("results/p2_musim/models/{controller}_curves.nc",
                      controller=MUSIM_CONTROLLERS),
        recordings=musim_recordings(),
    output:
        csv=report("results/p2_musim/tables/kinematics.csv", caption="../report/musim_kinematics.rst",
                   category=P2_CATEGORY, subcategory="Tables", labels={"table": "kinematics"}),
        nc="results/p2_musim/tables/kinematics.nc",
    log:
        "results/logs/evaluate_musim/kinematics.log",
    benchmark:
        "results/benchmarks/evaluate_musim/kinematics.tsv"
    params:
        controllers={name: musim_controller(name) for name in MUSIM_CONTROLLERS},
        task=MUSIM_TASK,
        last_k=MUSIM["evaluations"]["last_k"],
        code=code_version("evaluate_musim"),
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
        session=MUSIM_SESSION,
        task=MUSIM_TASK,
        openloop=MUSIM["openloop"],
        code=code_version("train_openloop"),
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
        csv=report("results/p2_musim/tables/neural_fit.csv", caption="../report/musim_neural_fit.rst",
                   category=P2_CATEGORY, subcategory="Tables", labels={"table": "neural fit"}),
        nc="results/p2_musim/tables/neural_fit.nc",
    log:
        "results/logs/compare_musim/neural_fit.log",
    benchmark:
        "results/benchmarks/compare_musim/neural_fit.tsv",
    params:
        analysis=MUSIM["analysis"],
        code=code_version("compare_musim"),
    conda:
        ENV
    script:
        RUN_STEP


rule compare_nusim:
    input:
        nusim="results/p2_musim/activity/nusim.nc",
        musim="results/p2_musim/activity/musim.nc",
        recordings=musim_recordings(),
    output:
        csv=report("results/p2_musim/tables/nusim_fit.csv", caption="../report/musim_nusim_fit.rst",
                   category=P2_CATEGORY, subcategory="Tables", labels={"table": "ηµSim fit"}),
        nc="results/p2_musim/tables/nusim_fit.nc",
    log:
        "results/logs/compare_nusim/nusim_fit.log",
    benchmark:
        "results/benchmarks/compare_nusim/nusim_fit.tsv"
    params:
        nusim=MUSIM["nusim"],
        task=MUSIM_TASK,
        analysis=MUSIM["analysis"],
        code=code_version("compare_nusim"),
    conda:
        ENV
    script:
        RUN_STEP


rule analyse_delay:
    input:
        delayed="results/p2_musim/activity/musim_delay.nc",
        undelayed="results/p2_musim/activity/musim.nc",
        delayed_curves="results/p2_musim/models/musim_delay_curves.nc",
        undelayed_curves="results/p2_musim/models/musim_curves.nc",
    output:
        csv=report("results/p2_musim/tables/delay.csv", caption="../report/musim_delay.rst",
                   category=P2_CATEGORY, subcategory="Tables", labels={"table": "delay"}),
        nc="results/p2_musim/tables/delay.nc",
        # whether each controller solved the task, as sentences the caption includes
        summary="results/p2_musim/tables/delay_solved.rst",
    log:
        "results/logs/analyse_delay/delay.log",
    benchmark:
        "results/benchmarks/analyse_delay/delay.tsv"
    params:
        ridge_alpha=MUSIM["analysis"]["ridge_alpha"],
        last_k=MUSIM["evaluations"]["last_k"],
        code=code_version("analyse_delay"),
    conda:
        ENV
    script:
        RUN_STEP


rule plot_musim_fig3:
    input:
        nusim="results/p2_musim/activity/nusim.nc",
        recordings=musim_recordings(),
        fit="results/p2_musim/tables/nusim_fit.csv",
    output:
        png=report("results/p2_musim/figures/fig3.png", caption="../report/musim_fig3.rst",
                   category=P2_CATEGORY, subcategory="Figures", labels={"figure": "fig3"}),
        data="results/p2_musim/figures/fig3.nc",
    log:
        "results/logs/plot_musim_fig3/fig3.log",
    benchmark:
        "results/benchmarks/plot_musim_fig3/fig3.tsv"
    params:
        nusim=MUSIM["nusim"],
        code=code_version("plot_musim_fig3"),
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
                   caption="../report/musim_jpca.rst", category=P2_CATEGORY, subcategory="Tables",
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
        code=code_version("jpca_musim"),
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
        code=code_version("ellipses_musim"),
    conda:
        ENV
    script:
        RUN_STEP


rule plot_musim_fig2:
    input:
        activity="results/p2_musim/activity/musim.nc",
        recordings=musim_recordings(),
        kinematics="results/p2_musim/tables/kinematics.nc",
        neural_fit="results/p2_musim/tables/neural_fit.nc",
        jpca="results/p2_musim/tables/jpca_musim.nc",
        jpca_plot="results/p2_musim/dynamics/jpca_musim.nc",
        ellipses="results/p2_musim/dynamics/ellipses_musim.nc",
    output:
        png=report("results/p2_musim/figures/fig2.png", caption="../report/musim_fig2.rst",
                   category=P2_CATEGORY, subcategory="Figures", labels={"figure": "fig2"}),
        data="results/p2_musim/figures/fig2.nc",
    log:
        "results/logs/plot_musim_fig2/fig2.log",
    benchmark:
        "results/benchmarks/plot_musim_fig2/fig2.tsv",
    params:
        code=code_version("plot_musim_fig2"),
    conda:
        ENV
    script:
        RUN_STEP


# Fig. 4 (§2.6): the configured controller (musim.ablations.controller) intact and with parts
# removed at test time; the ablation and jPCA code, not the training code, besides the rollout
# The ablations' jPCA: musim.jpca's PCs, windows and mean subtraction, from musim.onset_ms.
MUSIM_ABLATION = {**MUSIM["ablations"], "jpca": {
    "n_pcs": MUSIM["jpca"]["n_pcs"], "windows_ms": MUSIM["jpca"]["windows_ms"],
    "onset_ms": MUSIM["onset_ms"],
    "subtract_cross_condition_mean": MUSIM["jpca"]["subtract_cross_condition_mean"],
    "soft_norm_offset": MUSIM["jpca"]["soft_norm_offset"]}}
if MUSIM_ABLATION["controller"] not in MUSIM_CONTROLLERS:
    raise ValueError(f"config musim.ablations.controller: {MUSIM_ABLATION['controller']!r} is not "
                     f"one of musim.controllers ({', '.join(MUSIM_CONTROLLERS)})")
MUSIM_ABLATED = musim_controller(MUSIM_ABLATION["controller"])


rule ablate_musim:
    input:
        model=f"results/p2_musim/models/{MUSIM_ABLATION['controller']}.pt",
        recordings=musim_recordings(),
    output:
        activity="results/p2_musim/activity/ablations.nc",
        csv=report("results/p2_musim/tables/ablations.csv", caption="../report/musim_ablations.rst",
                   category=P2_CATEGORY, subcategory="Tables", labels={"table": "ablations"}),
        nc="results/p2_musim/tables/ablations.nc",
    log:
        "results/logs/ablate_musim/ablations.log",
    benchmark:
        "results/benchmarks/ablate_musim/ablations.tsv",
    params:
        session=MUSIM_SESSION,
        env=MUSIM_ABLATED["env"],
        task=MUSIM_TASK,
        seed=MUSIM_ABLATED["sac"]["seed"],
        ablations=MUSIM_ABLATION,
        code=code_version("ablate_musim"),
    conda:
        ENV
    script:
        RUN_STEP


rule plot_musim_fig4:
    input:
        activity="results/p2_musim/activity/ablations.nc",
        table="results/p2_musim/tables/ablations.nc",
    output:
        png=report("results/p2_musim/figures/fig4.png", caption="../report/musim_fig4.rst",
                   category=P2_CATEGORY, subcategory="Figures", labels={"figure": "fig4"}),
        data="results/p2_musim/figures/fig4.nc",
    log:
        "results/logs/plot_musim_fig4/fig4.log",
    benchmark:
        "results/benchmarks/plot_musim_fig4/fig4.tsv",
    params:
        jpca=MUSIM_ABLATION["jpca"],
        figure_speeds=MUSIM_ABLATION["figure_speeds"],
        code=code_version("plot_musim_fig4"),
    conda:
        ENV
    script:
        RUN_STEP
