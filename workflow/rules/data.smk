# Built-in data in the formats real users have, and their ingestion into validated artifacts.


rule synthesize_nwb:
    output:
        "results/data/nwb/{session}.nwb",
    log:
        "results/logs/synthesize_nwb/{session}.log",
    benchmark:
        "results/benchmarks/synthesize_nwb/{session}.tsv",
    priority: musim_first
    params:
        session="{session}",
        spec=lambda wc: dict(
            SESSIONS[wc.session]["counts"],
            task=SESSIONS[wc.session]["task"],
            subject=SESSIONS[wc.session]["subject"],
            layout=config["synth"]["layouts"][SESSIONS[wc.session]["task"]],
        ),
        latent=config["synth"]["latent"],
        population=config["synth"]["population"],
        seed=config["seed"],
        code=code_version("synthesize_nwb"),
    conda:
        ENV
    script:
        RUN_STEP


rule synthesize_betas:
    input:
        # the recovery design (synth.betas.deviation_model) sizes each subject's rotation
        # deviation from its behavioural errors, fitted here from the P3 lift states (not read
        # from error_weibulls.nc, whose tests and intervals would hold the betas back)
        **({"states": "results/p3_dtdm/behaviour/lift_states.nc",
            "counts": "results/p3_dtdm/tables/lift_exclusions.nc"}
           if config["synth"]["betas"].get("deviation_model") else {}),
    output:
        "results/data/betas.tsv",
    log:
        "results/logs/synthesize_betas/betas.log",
    benchmark:
        "results/benchmarks/synthesize_betas/betas.tsv",
    params:
        subjects=config["synth"]["subjects"],
        betas=config["synth"]["betas"],
        cvar_alpha=(config["dtdm"]["cvar_alpha"]
                    if config["synth"]["betas"].get("deviation_model") else None),
        seed=config["seed"],
        code=code_version("synthesize_betas"),
    conda:
        ENV
    script:
        RUN_STEP


rule synthesize_lift_kinematics:
    output:
        "results/data/lift.tsv",
    log:
        "results/logs/synthesize_lift_kinematics/lift.log",
    benchmark:
        "results/benchmarks/synthesize_lift_kinematics/lift.tsv",
    params:
        subjects=config["synth"]["subjects"],
        lift=config["synth"]["lift"],
        seed=config["seed"],
        code=code_version("synthesize_lift_kinematics"),
    conda:
        ENV
    script:
        RUN_STEP


rule ingest_betas:
    input:
        get_table("betas"),
    output:
        "results/p3_dtdm/ingested/betas.nc",
    log:
        "results/logs/ingest_betas/betas.log",
    benchmark:
        "results/benchmarks/ingest_betas/betas.tsv",
    params:
        code=code_version("ingest_betas"),
    conda:
        ENV
    script:
        RUN_STEP


rule ingest_lift_kinematics:
    input:
        get_table("lift"),
    output:
        "results/p3_dtdm/ingested/lift_kinematics.nc",
    log:
        "results/logs/ingest_lift_kinematics/lift.log",
    benchmark:
        "results/benchmarks/ingest_lift_kinematics/lift.tsv",
    params:
        filter=config["dtdm"]["lift_filter"],
        code=code_version("ingest_lift_kinematics"),
    conda:
        ENV
    script:
        RUN_STEP
