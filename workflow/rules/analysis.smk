# Population analyses of the recorded (or built-in) sessions: jPCA, and CCA/DSA between sessions.


rule jpca_sessions:
    input:
        expand("results/neural/sessions/{session}.nc", session=sessions_of("co")),
    output:
        csv=report("results/neural/analysis/jpca.csv", caption="../report/jpca.rst",
                   category=NEURAL_CATEGORY, subcategory="Tables", labels={"table": "jpca"}),
        nc="results/neural/analysis/jpca.nc",
    log:
        "results/logs/jpca_sessions/jpca.log",
    benchmark:
        "results/benchmarks/jpca_sessions/jpca.tsv",
    params:
        options=config["analysis"]["jpca"],
        code=code_version("jpca_sessions"),
    conda:
        ENV
    script:
        RUN_STEP


rule compare_session_pairs:
    input:
        expand("results/neural/sessions/{session}.nc", session=sessions_of("co")),
    output:
        csv=report("results/neural/analysis/{method}_pairs.csv",
                   caption="../report/session_pairs.rst", category=NEURAL_CATEGORY,
                   subcategory="Tables", labels={"table": "{method}_pairs"}),
        nc="results/neural/analysis/{method}_pairs.nc",
    log:
        "results/logs/compare_session_pairs/{method}.log",
    benchmark:
        "results/benchmarks/compare_session_pairs/{method}.tsv",
    wildcard_constraints:
        method="cca|dsa",
    params:
        method="{method}",
        options=lambda wc: config["analysis"][wc.method],
        code=code_version("compare_session_pairs"),
    conda:
        ENV
    script:
        RUN_STEP


rule tabulate_monkey_alignment:
    input:
        expand("results/neural/analysis/{method}_pairs.nc", method=["cca", "dsa"]),
    output:
        csv=report("results/neural/tables/monkey_alignment.csv",
                   caption="../report/monkey_alignment.rst", category=NEURAL_CATEGORY,
                   subcategory="Tables", labels={"table": "monkey_alignment"}),
        nc="results/neural/tables/monkey_alignment.nc",
    log:
        "results/logs/tabulate_monkey_alignment/monkey_alignment.log",
    benchmark:
        "results/benchmarks/tabulate_monkey_alignment/monkey_alignment.tsv",
    params:
        bootstrap=config["analysis"]["bootstrap"],
        code=code_version("tabulate_monkey_alignment"),
    conda:
        ENV
    script:
        RUN_STEP
