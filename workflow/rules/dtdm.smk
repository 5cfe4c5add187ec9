# P3 (Mitchell et al. 2021): lift states, distributional (DTDM) errors, FIR-beta deviations and
# their relation; Figures 1, 2, 4-7 and the statistics table. Every number is config["dtdm"].

P3 = "results/p3_dtdm"
DTDM = config["dtdm"]
DESIGN = dict(conditions=DTDM["conditions"], block_trials=DTDM["block_trials"])

P3_ARTIFACTS = dict(
    state_tests=f"{P3}/behaviour/state_tests.nc",
    error_weibulls=f"{P3}/behaviour/error_weibulls.nc",
    features=f"{P3}/betas/features.nc",
    beta_weibulls=f"{P3}/betas/beta_weibulls.nc",
    relations=f"{P3}/relations.nc",
)
# figure -> the artifacts its data function (motorloop.dtdm.figures.FIGURES) takes, in order
P3_FIGURE_INPUTS = dict(
    fig1=("beta_weibulls", "relations"),
    fig2=("features",),
    fig4=("state_tests",),
    fig5=("error_weibulls",),
    fig6=("beta_weibulls",),
    fig7=("error_weibulls", "relations"),
)
P3_TARGETS = [
    *expand(f"{P3}/figures/{{fig}}.{{ext}}", fig=P3_FIGURE_INPUTS, ext=("png", "nc")),
    *expand(f"{P3}/tables/{{table}}.{{ext}}", table=("stats", "subjects", "lift_exclusions"),
            ext=("csv", "nc")),
]

# The betas the P3 stage reads: the ingested tidy table, or the ingested beta images, which are
# the user's (dtdm.nifti) or the built-in ones (written from the built-in table).
P3_BETAS = f"{P3}/ingested/{'betas' if DTDM['betas_source'] == 'table' else 'beta_images'}.nc"
BETA_IMAGES = "results/data/beta_images"
BUILTIN_BETA_IMAGES = expand(
    f"{BETA_IMAGES}/sub-{{subject:02d}}_run-{{run}}_betas.nii.gz",
    subject=range(1, config["synth"]["subjects"]["n_subjects"] + 1),
    run=range(1, config["synth"]["subjects"]["n_runs"] + 1))
BETA_IMAGE_INPUTS = (
    dict(manifest=DTDM["nifti"]["manifest"], atlas=DTDM["nifti"]["atlas"],
         labels=DTDM["nifti"]["labels"])
    if DTDM["nifti"]["manifest"] else
    dict(manifest=f"{BETA_IMAGES}/manifest.tsv", atlas=f"{BETA_IMAGES}/atlas.nii.gz",
         labels=f"{BETA_IMAGES}/labels.tsv", images=BUILTIN_BETA_IMAGES)
)


rule synthesize_beta_images:
    input:
        "results/data/betas.tsv",
    output:
        manifest=f"{BETA_IMAGES}/manifest.tsv",
        atlas=f"{BETA_IMAGES}/atlas.nii.gz",
        labels=f"{BETA_IMAGES}/labels.tsv",
        images=BUILTIN_BETA_IMAGES,
    log:
        "results/logs/synthesize_beta_images/beta_images.log",
    benchmark:
        "results/benchmarks/synthesize_beta_images/beta_images.tsv",
    params:
        seed=config["seed"],
        code=code_version("synthesize_beta_images"),
    conda:
        ENV
    script:
        RUN_STEP


rule ingest_beta_images:
    input:
        **BETA_IMAGE_INPUTS,
    output:
        f"{P3}/ingested/beta_images.nc",
    log:
        "results/logs/ingest_beta_images/beta_images.log",
    benchmark:
        "results/benchmarks/ingest_beta_images/beta_images.tsv",
    params:
        code=code_version("ingest_beta_images"),
    conda:
        ENV
    script:
        RUN_STEP


rule compute_lift_states:
    input:
        f"{P3}/ingested/lift_kinematics.nc",
    output:
        states=f"{P3}/behaviour/lift_states.nc",
        csv=report(f"{P3}/tables/lift_exclusions.csv", caption="../report/lift_exclusions.rst",
                   category=P3_CATEGORY, subcategory="Tables",
                   labels={"table": "lift_exclusions"}),
        nc=f"{P3}/tables/lift_exclusions.nc",
    log:
        "results/logs/compute_lift_states/lift_states.log",
    benchmark:
        "results/benchmarks/compute_lift_states/lift_states.tsv",
    params:
        filter=config["dtdm"]["lift_filter"],
        lift=DTDM["lift"],
        grasp=DTDM["grasp"],
        min_trials=DTDM["min_trials"],
        **DESIGN,
        code=code_version("compute_lift_states"),
    conda:
        ENV
    script:
        RUN_STEP


rule compare_state_distributions:
    input:
        f"{P3}/behaviour/lift_states.nc",
    output:
        f"{P3}/behaviour/state_tests.nc",
    log:
        "results/logs/compare_state_distributions/state_tests.log",
    benchmark:
        "results/benchmarks/compare_state_distributions/state_tests.tsv",
    params:
        histogram_bins=DTDM["state_histogram_bins"],
        anderson_darling=DTDM["anderson_darling"],
        bootstrap=DTDM["bootstrap"],
        seed=DTDM["seed"],
        **DESIGN,
        code=code_version("compare_state_distributions"),
    conda:
        ENV
    script:
        RUN_STEP


rule fit_error_distributions:
    input:
        f"{P3}/behaviour/lift_states.nc",
        f"{P3}/tables/lift_exclusions.nc",
    output:
        f"{P3}/behaviour/error_weibulls.nc",
    log:
        "results/logs/fit_error_distributions/error_weibulls.log",
    benchmark:
        "results/benchmarks/fit_error_distributions/error_weibulls.tsv",
    params:
        cvar_alpha=DTDM["cvar_alpha"],
        histogram_bins=DTDM["distance_histogram_bins"],
        weibull_gof=DTDM["weibull_gof"],
        anderson_darling=DTDM["anderson_darling"],
        max_test_samples=DTDM["max_test_samples"],
        bootstrap=DTDM["bootstrap"],
        seed=DTDM["seed"],
        code=code_version("fit_error_distributions"),
    conda:
        ENV
    script:
        RUN_STEP


rule transform_betas:
    input:
        P3_BETAS,
    output:
        f"{P3}/betas/features.nc",
    log:
        "results/logs/transform_betas/features.log",
    benchmark:
        "results/benchmarks/transform_betas/features.tsv",
    params:
        betas=DTDM["betas"],
        **DESIGN,
        code=code_version("transform_betas"),
    conda:
        ENV
    script:
        RUN_STEP


rule compare_beta_distributions:
    input:
        f"{P3}/betas/features.nc",
    output:
        f"{P3}/betas/beta_weibulls.nc",
    log:
        "results/logs/compare_beta_distributions/beta_weibulls.log",
    benchmark:
        "results/benchmarks/compare_beta_distributions/beta_weibulls.tsv",
    params:
        betas=DTDM["betas"],
        **DESIGN,
        code=code_version("compare_beta_distributions"),
    conda:
        ENV
    script:
        RUN_STEP


rule relate_errors_to_betas:
    input:
        f"{P3}/behaviour/error_weibulls.nc",
        f"{P3}/betas/beta_weibulls.nc",
    output:
        f"{P3}/relations.nc",
    log:
        "results/logs/relate_errors_to_betas/relations.log",
    benchmark:
        "results/benchmarks/relate_errors_to_betas/relations.tsv",
    params:
        relations=DTDM["relations"],
        code=code_version("relate_errors_to_betas"),
    conda:
        ENV
    script:
        RUN_STEP


rule tabulate_dtdm_stats:
    input:
        **P3_ARTIFACTS,
        # data read by the step, so an edit of a paper value rewrites the table (a code
        # version covers the Python source only)
        paper_values=str(SRC / "dtdm" / "paper_values.yaml"),
    output:
        csv=report(f"{P3}/tables/stats.csv", caption="../report/dtdm_stats.rst",
                   category=P3_CATEGORY, subcategory="Tables", labels={"table": "stats"}),
        nc=f"{P3}/tables/stats.nc",
        subjects_csv=report(f"{P3}/tables/subjects.csv", caption="../report/dtdm_subjects.rst",
                            category=P3_CATEGORY, subcategory="Tables",
                            labels={"table": "subjects"}),
        subjects_nc=f"{P3}/tables/subjects.nc",
    log:
        "results/logs/tabulate_dtdm_stats/stats.log",
    benchmark:
        "results/benchmarks/tabulate_dtdm_stats/stats.tsv",
    params:
        bootstrap=DTDM["bootstrap"],
        seed=DTDM["seed"],
        code=code_version("tabulate_dtdm_stats"),
    conda:
        ENV
    script:
        RUN_STEP


rule plot_dtdm_figure:
    input:
        lambda wc: [P3_ARTIFACTS[name] for name in P3_FIGURE_INPUTS[wc.fig]],
    output:
        png=report(f"{P3}/figures/{{fig}}.png", caption="../report/dtdm_figure.rst",
                   category=P3_CATEGORY, subcategory="Figures", labels={"figure": "{fig}"}),
        data=f"{P3}/figures/{{fig}}.nc",
    log:
        "results/logs/plot_dtdm_figure/{fig}.log",
    benchmark:
        "results/benchmarks/plot_dtdm_figure/{fig}.tsv",
    wildcard_constraints:
        fig="|".join(P3_FIGURE_INPUTS),
    params:
        figure="{fig}",
        options=lambda wc: DTDM["figures"].get(wc.fig, {}),
        code=code_version("plot_dtdm_figure"),
    conda:
        ENV
    script:
        RUN_STEP
