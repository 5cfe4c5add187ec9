# P3 robot (§2.6, §3.4): prior policies, MPC with a learned dynamics model, DTDM model update.

ROBOT = config["dtdm"]["robot"]
# one adaptation run per seed (parallel jobs); Figure 8 and the tables take them all
ROBOT_RUNS = expand("results/p3_dtdm/robot/adaptation_seed-{seed}.nc",
                    seed=ROBOT["adaptation_seeds"])


rule train_prior_policies:
    output:
        priors="results/p3_dtdm/robot/priors.pt",
        report="results/p3_dtdm/robot/priors.nc",
    log:
        "results/logs/train_prior_policies/priors.log",
    # Cached between runs (--cache; README); Snakemake forbids a benchmark here, so the
    # run summary times it from its log.
    cache:
        "omit-software"
    params:
        env=ROBOT["env"],
        priors=ROBOT["priors"],
        seed=ROBOT["seed"],
        code=code_version("train_prior_policies"),
    conda:
        ENV
    script:
        RUN_STEP


rule run_robot_adaptation:
    input:
        "results/p3_dtdm/robot/priors.pt",
    output:
        "results/p3_dtdm/robot/adaptation_seed-{seed}.nc",
    log:
        "results/logs/run_robot_adaptation/seed-{seed}.log",
    wildcard_constraints:
        seed=r"\d+",
    # Cached between runs (--cache; README); Snakemake forbids a benchmark here, so the
    # run summary times it from its log.
    cache:
        "omit-software"
    params:
        env=ROBOT["env"],
        model=ROBOT["model"],
        mpc=ROBOT["mpc"],
        adaptation=ROBOT["adaptation"],
        seed=lambda wc: int(wc.seed),
        code=code_version("run_robot_adaptation"),
    conda:
        ENV
    script:
        RUN_STEP


rule plot_dtdm_fig8:
    input:
        ROBOT_RUNS,
    output:
        png=report("results/p3_dtdm/figures/fig8.png", caption="../report/dtdm_fig8.rst",
                   category=P3_CATEGORY, subcategory="Figures", labels={"figure": "fig8"}),
        data="results/p3_dtdm/figures/fig8.nc",
    log:
        "results/logs/plot_dtdm_fig8/fig8.log",
    benchmark:
        "results/benchmarks/plot_dtdm_fig8/fig8.tsv",
    params:
        confidence_level=ROBOT["confidence_level"],
        code=code_version("plot_dtdm_fig8"),
    conda:
        ENV
    script:
        RUN_STEP


rule tabulate_dtdm_robot:
    input:
        adaptation=ROBOT_RUNS,
        priors="results/p3_dtdm/robot/priors.nc",
    output:
        csv=report("results/p3_dtdm/tables/robot.csv", caption="../report/dtdm_robot.rst",
                   category=P3_CATEGORY, subcategory="Tables", labels={"table": "robot"}),
        nc="results/p3_dtdm/tables/robot.nc",
        summary_csv=report("results/p3_dtdm/tables/robot_summary.csv",
                           caption="../report/dtdm_robot_summary.rst", category=P3_CATEGORY,
                           subcategory="Tables", labels={"table": "robot_summary"}),
        summary_nc="results/p3_dtdm/tables/robot_summary.nc",
    log:
        "results/logs/tabulate_dtdm_robot/robot.log",
    benchmark:
        "results/benchmarks/tabulate_dtdm_robot/robot.tsv",
    params:
        confidence_level=ROBOT["confidence_level"],
        code=code_version("tabulate_dtdm_robot"),
    conda:
        ENV
    script:
        RUN_STEP
