# Spike preprocessing (P1 §2.3.1): one NWB session -> (condition, time, unit) rates.


rule preprocess_session:
    input:
        get_nwb,
    output:
        "results/neural/sessions/{session}.nc",
    log:
        "results/logs/preprocess_session/{session}.log",
    benchmark:
        "results/benchmarks/preprocess_session/{session}.tsv",
    priority: musim_first
    params:
        session="{session}",
        task=lambda wc: SESSIONS[wc.session]["task"],
        subject=lambda wc: SESSIONS[wc.session]["subject"],
        options=lambda wc: config["preprocess"][SESSIONS[wc.session]["task"]],
        code=code_version("preprocess_session"),
    conda:
        ENV
    script:
        RUN_STEP
