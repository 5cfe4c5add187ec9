# P1 (Bu et al. 2026): train every E/I RNN controller, evaluate it, compare it with the monkeys.
# The models and what each starts from: motorloop.pretrain.registry (docstring); P1, P1_MODELS
# and the input functions of these rules live in common.smk.


wildcard_constraints:
    model="|".join(P1_MODELS),


rule train_group:
    input:
        unpack(pretrain_group_inputs),
    output:
        group="results/p1_pretrain/models/groups/{group}.pt",
    log:
        "results/logs/train_group/{group}.log",
    # Cached between runs (--cache; README); Snakemake forbids a benchmark here, so the
    # run summary times it from its log.
    cache:
        "omit-software"
    wildcard_constraints:
        group="|".join(P1_GROUPS),
    params:
        members=pretrain_group_members,
        model=P1["model"],
        training=pretrain_group_training,
        n_batches=pretrain_group_batches,
        pretrained_batches=P1["pretrained_batches"],
        # the torch device of the rules that run a model (checked by the step, on the machine
        # that runs it: a cluster's submit node needs no GPU)
        device=config["device"],
        code=code_version("train_group"),
    resources:
        mem_mb=lambda wc: 1000 + 500 * len(P1_GROUPS[wc.group]),
    conda:
        ENV
    script:
        RUN_STEP


rule train_model:
    input:
        group=pretrain_group_file,
    output:
        model="results/p1_pretrain/models/{model}.pt",
        curves="results/p1_pretrain/models/{model}_curves.nc",
    log:
        "results/logs/train_model/{model}.log",
    benchmark:
        "results/benchmarks/train_model/{model}.tsv",
    params:
        spec=pretrain_spec,
        code=code_version("train_model"),
    conda:
        ENV
    script:
        RUN_STEP


rule evaluate_behaviour:
    input:
        model=pretrain_model_file,
    output:
        "results/p1_pretrain/behaviour/{model}.nc",
    log:
        "results/logs/evaluate_behaviour/{model}.log",
    benchmark:
        "results/benchmarks/evaluate_behaviour/{model}.tsv",
    params:
        spec=pretrain_spec,
        model=P1["model"],
        tasks=lambda wc: evaluation_settings(P1_MODELS[wc.model], P1["tasks"]),
        evaluation=P1["evaluation"],
        seed=P1["seed"],
        device=config["device"],
        code=code_version("evaluate_behaviour"),
    conda:
        ENV
    script:
        RUN_STEP


rule simulate_activity:
    input:
        model=pretrain_model_file,
    output:
        "results/p1_pretrain/activity/{model}.nc",
    log:
        "results/logs/simulate_activity/{model}.log",
    # Cached between runs (--cache; README); Snakemake forbids a benchmark here, so the
    # run summary times it from its log.
    cache:
        "omit-software"
    params:
        spec=pretrain_spec,
        model=P1["model"],
        tasks=lambda wc: evaluation_settings(P1_MODELS[wc.model], P1["tasks"]),
        evaluation=P1["evaluation"],
        seed=P1["seed"],
        device=config["device"],
        code=code_version("simulate_activity"),
    conda:
        ENV
    script:
        RUN_STEP


rule compare_model_monkey:
    input:
        activity="results/p1_pretrain/activity/{model}.nc",
        sessions=pretrain_comparison_sessions,
    output:
        "results/p1_pretrain/comparisons/{model}_{method}.nc",
    log:
        "results/logs/compare_model_monkey/{model}_{method}.log",
    benchmark:
        "results/benchmarks/compare_model_monkey/{model}_{method}.tsv",
    wildcard_constraints:
        method="cca|dsa",
    params:
        method="{method}",
        options=lambda wc: config["analysis"][wc.method],
        code=code_version("compare_model_monkey"),
    conda:
        ENV
    script:
        RUN_STEP


rule make_table3:
    input:
        monkey_pairs="results/neural/analysis/cca_pairs.nc",
        models=pretrain_comparison(table3_models(P1), "cca"),
        curves=pretrain_curves(table3_models(P1)),
        behaviour=pretrain_behaviour(table3_models(P1)),
    output:
        csv=report("results/p1_pretrain/tables/table3.csv", caption="../report/pretrain_table3.rst",
                   category=P1_CATEGORY, subcategory="Tables", labels={"table": "table3"}),
        nc="results/p1_pretrain/tables/table3.nc",
    log:
        "results/logs/make_table3/table3.log",
    benchmark:
        "results/benchmarks/make_table3/table3.tsv",
    params:
        rows=table3_models(P1),
        bootstrap=config["analysis"]["bootstrap"],
        statistics=P1["statistics"],
        code=code_version("make_table3"),
    conda:
        ENV
    script:
        RUN_STEP


rule make_table4:
    input:
        models=[p for names in rtt_models(P1).values() for p in pretrain_comparison(names, "dsa")],
        curves=pretrain_curves(sum(rtt_models(P1).values(), [])),
        behaviour=pretrain_behaviour(sum(rtt_models(P1).values(), [])),
    output:
        csv=report("results/p1_pretrain/tables/table4.csv", caption="../report/pretrain_table4.rst",
                   category=P1_CATEGORY, subcategory="Tables", labels={"table": "table4"}),
        nc="results/p1_pretrain/tables/table4.nc",
    log:
        "results/logs/make_table4/table4.log",
    benchmark:
        "results/benchmarks/make_table4/table4.tsv",
    params:
        rows=rtt_models(P1),
        bootstrap=config["analysis"]["bootstrap"],
        statistics=P1["statistics"],
        code=code_version("make_table4"),
    conda:
        ENV
    script:
        RUN_STEP


rule make_dsa_co_table:
    input:
        pretrain_comparison(dsa_co_models(P1), "dsa"),
    output:
        csv=report("results/p1_pretrain/tables/dsa_co.csv", caption="../report/pretrain_dsa_co.rst",
                   category=P1_CATEGORY, subcategory="Tables", labels={"table": "dsa_co"}),
        nc="results/p1_pretrain/tables/dsa_co.nc",
        pairs_csv=report("results/p1_pretrain/tables/dsa_co_pairs.csv",
                         caption="../report/pretrain_dsa_co_pairs.rst", category=P1_CATEGORY,
                         subcategory="Tables", labels={"table": "dsa_co_pairs"}),
        pairs_nc="results/p1_pretrain/tables/dsa_co_pairs.nc",
    log:
        "results/logs/make_dsa_co_table/dsa_co.log",
    benchmark:
        "results/benchmarks/make_dsa_co_table/dsa_co.tsv",
    params:
        models=dsa_co_models(P1),
        bootstrap=config["analysis"]["bootstrap"],
        statistics=P1["statistics"],
        code=code_version("make_dsa_co_table"),
    conda:
        ENV
    script:
        RUN_STEP


rule make_family_table:
    input:
        dsa=pretrain_comparison(family_models(P1), "dsa"),
        cca=pretrain_comparison(family_models(P1), "cca"),
    output:
        csv=report("results/p1_pretrain/tables/families.csv", caption="../report/pretrain_families.rst",
                   category=P1_CATEGORY, subcategory="Tables", labels={"table": "families"}),
        nc="results/p1_pretrain/tables/families.nc",
        pairs_csv=report("results/p1_pretrain/tables/families_pairs.csv",
                         caption="../report/pretrain_families_pairs.rst", category=P1_CATEGORY,
                         subcategory="Tables", labels={"table": "families_pairs"}),
        pairs_nc="results/p1_pretrain/tables/families_pairs.nc",
    log:
        "results/logs/make_family_table/families.log",
    benchmark:
        "results/benchmarks/make_family_table/families.tsv",
    params:
        alpha=P1["statistics"]["alpha"],
        code=code_version("make_family_table"),
    conda:
        ENV
    script:
        RUN_STEP


rule make_dr_table:
    input:
        dsa=pretrain_comparison(dr_models(P1), "dsa"),
        cca=pretrain_comparison(dr_models(P1), "cca"),
    output:
        csv=report("results/p1_pretrain/tables/dr_dsa.csv", caption="../report/pretrain_dr_dsa.rst",
                   category=P1_CATEGORY, subcategory="Tables", labels={"table": "dr_dsa"}),
        nc="results/p1_pretrain/tables/dr_dsa.nc",
    log:
        "results/logs/make_dr_table/dr_dsa.log",
    benchmark:
        "results/benchmarks/make_dr_table/dr_dsa.tsv",
    params:
        code=code_version("make_dr_table"),
    conda:
        ENV
    script:
        RUN_STEP


rule make_activity_stats:
    input:
        models=expand("results/p1_pretrain/activity/{model}.nc", model=P1_MODELS),
        sessions=pretrain_recorded_sessions,
    output:
        csv=report("results/p1_pretrain/tables/activity_stats.csv",
                   caption="../report/pretrain_activity_stats.rst", category=P1_CATEGORY,
                   subcategory="Tables", labels={"table": "activity_stats"}),
        nc="results/p1_pretrain/tables/activity_stats.nc",
    log:
        "results/logs/make_activity_stats/activity_stats.log",
    benchmark:
        "results/benchmarks/make_activity_stats/activity_stats.tsv",
    params:
        options=P1["activity_stats"],
        n_pcs=config["analysis"]["cca"]["n_components"],
        code=code_version("make_activity_stats"),
    conda:
        ENV
    script:
        RUN_STEP


rule make_reverse_table:
    input:
        dsa=pretrain_comparison(sum(reverse_transfer_models().values(), []), "dsa"),
        cca=pretrain_comparison(sum(reverse_transfer_models().values(), []), "cca"),
    output:
        csv=report("results/p1_pretrain/tables/reverse_transfer.csv",
                   caption="../report/pretrain_reverse_transfer.rst", category=P1_CATEGORY,
                   subcategory="Tables", labels={"table": "reverse_transfer"}),
        nc="results/p1_pretrain/tables/reverse_transfer.nc",
    log:
        "results/logs/make_reverse_table/reverse_transfer.log",
    benchmark:
        "results/benchmarks/make_reverse_table/reverse_transfer.tsv",
    params:
        models=reverse_transfer_models(),
        code=code_version("make_reverse_table"),
    conda:
        ENV
    script:
        RUN_STEP


rule plot_pretrain_fig3:
    input:
        behaviour=expand("results/p1_pretrain/behaviour/sr_{density}.nc",
                         density=P1["tasks"]["densities"]),
        activity="results/p1_pretrain/activity/sr_dense.nc",
    output:
        **pretrain_figure("fig3"),
    log:
        "results/logs/plot_pretrain_fig3/fig3.log",
    benchmark:
        "results/benchmarks/plot_pretrain_fig3/fig3.tsv",
    params:
        code=code_version("plot_pretrain_fig3"),
    conda:
        ENV
    script:
        RUN_STEP


rule plot_pretrain_fig4:
    input:
        behaviour="results/p1_pretrain/behaviour/sr_dense.nc",
        activity="results/p1_pretrain/activity/sr_dense.nc",
        comparisons=pretrain_comparison(table3_models(P1), "cca"),
        monkey_pairs="results/neural/analysis/cca_pairs.nc",
        table3="results/p1_pretrain/tables/table3.nc",
        activity_stats="results/p1_pretrain/tables/activity_stats.nc",
    output:
        **pretrain_figure("fig4"),
    log:
        "results/logs/plot_pretrain_fig4/fig4.log",
    benchmark:
        "results/benchmarks/plot_pretrain_fig4/fig4.tsv",
    params:
        jpca=config["analysis"]["jpca"],
        code=code_version("plot_pretrain_fig4"),
    conda:
        ENV
    script:
        RUN_STEP


rule plot_pretrain_fig5:
    input:
        pretrain_comparison(size_models(P1), "cca"),
    output:
        **pretrain_figure("fig5"),
    log:
        "results/logs/plot_pretrain_fig5/fig5.log",
    benchmark:
        "results/benchmarks/plot_pretrain_fig5/fig5.tsv",
    params:
        sizes=sorted({*P1["sizes"], P1["model"]["n_units"]}),
        code=code_version("plot_pretrain_fig5"),
    conda:
        ENV
    script:
        RUN_STEP


rule plot_pretrain_fig6:
    input:
        "results/p1_pretrain/behaviour/rtt_sr_dense_s0.nc",
    output:
        **pretrain_figure("fig6"),
    log:
        "results/logs/plot_pretrain_fig6/fig6.log",
    benchmark:
        "results/benchmarks/plot_pretrain_fig6/fig6.tsv",
    params:
        code=code_version("plot_pretrain_fig6"),
    conda:
        ENV
    script:
        RUN_STEP


rule plot_pretrain_fig7:
    input:
        behaviour="results/p1_pretrain/behaviour/dr_multi_sr_dense.nc",
        comparisons=pretrain_comparison(dr_models(P1), "cca"),
    output:
        **pretrain_figure("fig7"),
    log:
        "results/logs/plot_pretrain_fig7/fig7.log",
    benchmark:
        "results/benchmarks/plot_pretrain_fig7/fig7.tsv",
    params:
        test_set=own_test_set("dr_multi"),
        code=code_version("plot_pretrain_fig7"),
    conda:
        ENV
    script:
        RUN_STEP


P1_TARGETS = [
    *expand("results/p1_pretrain/figures/fig{n}.png", n=range(3, 8)),
    *expand("results/p1_pretrain/tables/{table}.csv",
            table=["table3", "table4", "dsa_co", "dsa_co_pairs", "dr_dsa", "families",
                   "families_pairs", "reverse_transfer", "activity_stats"]),
    *expand("results/p1_pretrain/behaviour/{model}.nc", model=P1_MODELS),
]
