# The run summary of `snakemake --report`: time, CPU time and peak memory per stage and per job.
# Included last, so that STAGE_OF_RULE sees every rule of the stage files.

# stage of each rule file, in the order of the data flow (the order of the summary's rows)
STAGE_NAMES = {
    "data": "data and ingestion",
    "neural": "spike preprocessing",
    "analysis": "session analyses",
    "figures": "session figures",
    "dtdm": "P3 behaviour and fMRI",
    "dtdm_robot": "P3 robot",
    "pretrain": "P1 pretraining",
    "musim": "P2 µSim",
    "musim_reaching": "P2 µSim",
    "cross_paradigm": "across paradigms",
}
STAGE_OF_RULE = {
    r.name: STAGE_NAMES[Path(r.snakefile).stem]
    for stem in STAGE_NAMES
    for r in workflow.rules
    if Path(r.snakefile).stem == stem
}
RUN_SUMMARY = dict(stages="results/report/stage_times.csv", jobs="results/report/job_times.csv",
                   front="results/report/stage_times_front.csv")


rule summarise_benchmarks:
    input:
        # every other target of `all`: the summary runs last, when every job of the run has
        # written its benchmark (or, if cached between runs, its log)
        lambda wildcards: [f for f in rules.all.input if f not in RUN_SUMMARY.values()],
    output:
        stages=report(RUN_SUMMARY["stages"], caption="../report/stage_times.rst",
                      category=RUN_CATEGORY, labels={"table": "stage_times"}),
        jobs=report(RUN_SUMMARY["jobs"], caption="../report/job_times.rst",
                    category=RUN_CATEGORY, labels={"table": "job_times"}),
        # the columns of stage_times.csv that the front page (workflow.rst) shows; no result
        # of its own
        front=RUN_SUMMARY["front"],
    log:
        "results/logs/summarise_benchmarks/summary.log",
    # no benchmark of its own: it is not part of any stage, and it reads the others'
    params:
        benchmarks="results/benchmarks",
        logs="results/logs",
        stages=STAGE_OF_RULE,
        # rules without a benchmark (cached between runs) are timed from their logs
        timed_by_log=[r.name for r in workflow.rules
                      if r.name in STAGE_OF_RULE and not r.benchmark],
        code=code_version("summarise_benchmarks"),
    conda:
        ENV
    script:
        RUN_STEP
