# Figures: pure functions from artifacts to a matplotlib Figure (motorloop.figures).


rule plot_pca_trajectories:
    input:
        expand("results/neural/sessions/{session}.nc", session=sessions_of("co")),
    output:
        png="results/neural/figures/pca_trajectories.png",
        data="results/neural/figures/pca_trajectories.nc",
    log:
        "results/logs/plot_pca_trajectories/pca_trajectories.log",
    params:
        n_components=config["figures"]["pca_trajectories"]["n_components"],
        code=code_version("steps/neural.py", "figures/neural.py", "figures/style.py",
                          "analysis/pca.py", "analysis/_validation.py"),
    script:
        RUN_STEP
