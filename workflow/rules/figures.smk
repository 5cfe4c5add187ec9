# Figures: pure functions from artifacts to a matplotlib Figure (motorloop.figures).


rule plot_pca_trajectories:
    input:
        expand("results/neural/sessions/{session}.nc", session=sessions_of("co")),
    output:
        png=report("results/neural/figures/pca_trajectories.png",
                   caption="../report/pca_trajectories.rst", category=NEURAL_CATEGORY,
                   subcategory="Figures", labels={"figure": "pca_trajectories"}),
        data="results/neural/figures/pca_trajectories.nc",
    log:
        "results/logs/plot_pca_trajectories/pca_trajectories.log",
    benchmark:
        "results/benchmarks/plot_pca_trajectories/pca_trajectories.tsv",
    params:
        n_components=config["figures"]["pca_trajectories"]["n_components"],
        code=code_version("plot_pca_trajectories"),
    conda:
        ENV
    script:
        RUN_STEP
