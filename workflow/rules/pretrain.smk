# P1 (Bu et al. 2026): train every E/I RNN controller, evaluate it, compare it with the monkeys.
# The models and what each starts from: motorloop.train.p1_variants (docstring).
from motorloop.train.p1_variants import (dr_models, evaluation_settings, model_specs,
                                         rtt_models, size_models, table3_models, task_settings)

P1 = config["p1"]
P1_MODELS = model_specs(P1)
P1_CODE = ("steps/p1.py", "train/p1_variants.py", "train/supervised.py", "models/ei_rnn.py",
           "models/task_net.py", "models/controller.py", "envs/arm.py", "tasks/reaching.py",
           "tasks/minjerk.py")


wildcard_constraints:
    model="|".join(P1_MODELS),


def p1_spec(wildcards):
    return vars(P1_MODELS[wildcards.model]).copy()


def p1_training_inputs(wildcards):
    """The parent model a fine-tuned model starts from, or its committed checkpoint."""
    spec = P1_MODELS[wildcards.model]
    inputs = {}
    if P1["use_pretrained"] and spec.name in P1["pretrained"]:
        inputs["pretrained"] = P1["pretrained"][spec.name]
    elif spec.parent:
        inputs["parent"] = f"results/p1_pretrain/models/{spec.parent}.pt"
    return inputs


rule train_model:
    input:
        unpack(p1_training_inputs),
    output:
        model="results/p1_pretrain/models/{model}.pt",
        curves="results/p1_pretrain/models/{model}_curves.nc",
    log:
        "results/logs/train_model/{model}.log",
    params:
        spec=p1_spec,
        model=P1["model"],
        training=lambda wc: {**P1["training"],
                             "weights": {P1_MODELS[wc.model].loss_key:
                                         P1["training"]["weights"][P1_MODELS[wc.model].loss_key]},
                             "tasks": {P1_MODELS[wc.model].task:
                                       P1["training"]["tasks"][P1_MODELS[wc.model].task]}},
        tasks=lambda wc: task_settings(P1_MODELS[wc.model], P1["tasks"]),
        pretrained_batches=P1["pretrained_batches"],
        code=code_version(*P1_CODE),
    resources:
        mem_mb=2000,
    script:
        RUN_STEP


def p1_model_file(wildcards):
    return f"results/p1_pretrain/models/{wildcards.model}.pt"


rule evaluate_behaviour:
    input:
        model=p1_model_file,
    output:
        "results/p1_pretrain/behaviour/{model}.nc",
    log:
        "results/logs/evaluate_behaviour/{model}.log",
    params:
        spec=p1_spec,
        model=P1["model"],
        tasks=lambda wc: evaluation_settings(P1_MODELS[wc.model], P1["tasks"]),
        evaluation=P1["evaluation"],
        seed=P1["seed"],
        code=code_version(*P1_CODE, "train/evaluate.py"),
    script:
        RUN_STEP


rule simulate_activity:
    input:
        model=p1_model_file,
    output:
        "results/p1_pretrain/activity/{model}.nc",
    log:
        "results/logs/simulate_activity/{model}.log",
    params:
        spec=p1_spec,
        model=P1["model"],
        tasks=lambda wc: evaluation_settings(P1_MODELS[wc.model], P1["tasks"]),
        evaluation=P1["evaluation"],
        seed=P1["seed"],
        code=code_version(*P1_CODE, "train/evaluate.py"),
    script:
        RUN_STEP


def p1_comparison_sessions(wildcards):
    task = P1_MODELS[wildcards.model].comparison_task
    return expand("results/neural/sessions/{session}.nc", session=sessions_of(task))


rule compare_model_monkey:
    input:
        activity="results/p1_pretrain/activity/{model}.nc",
        sessions=p1_comparison_sessions,
    output:
        "results/p1_pretrain/comparisons/{model}_{method}.nc",
    log:
        "results/logs/compare_model_monkey/{model}_{method}.log",
    wildcard_constraints:
        method="cca|dsa",
    params:
        method="{method}",
        options=lambda wc: config["analysis"][wc.method],
        code=lambda wc: code_version("steps/p1.py", "compare.py", f"analysis/{wc.method}.py",
                                     "analysis/pca.py", "analysis/_validation.py",
                                     "train/evaluate.py"),
    script:
        RUN_STEP


def p1_comparison(models, method):
    return expand("results/p1_pretrain/comparisons/{model}_{method}.nc", model=models,
                  method=method)


P1_TABLE_CODE = ("steps/p1.py", "stats/bootstrap.py", "stats/rank_tests.py")


rule make_table3:
    input:
        monkey_pairs="results/neural/analysis/cca_pairs.nc",
        models=p1_comparison(table3_models(P1), "cca"),
    output:
        csv="results/p1_pretrain/tables/table3.csv",
        nc="results/p1_pretrain/tables/table3.nc",
    log:
        "results/logs/make_table3/table3.log",
    params:
        rows=table3_models(P1),
        bootstrap=config["analysis"]["bootstrap"],
        code=code_version(*P1_TABLE_CODE),
    script:
        RUN_STEP


rule make_table4:
    input:
        [p for names in rtt_models(P1).values() for p in p1_comparison(names, "dsa")],
    output:
        csv="results/p1_pretrain/tables/table4.csv",
        nc="results/p1_pretrain/tables/table4.nc",
    log:
        "results/logs/make_table4/table4.log",
    params:
        rows=rtt_models(P1),
        bootstrap=config["analysis"]["bootstrap"],
        code=code_version(*P1_TABLE_CODE),
    script:
        RUN_STEP


rule make_family_table:
    input:
        dsa=p1_comparison(table3_models(P1), "dsa"),
        cca=p1_comparison(table3_models(P1), "cca"),
    output:
        csv="results/p1_pretrain/tables/families.csv",
        nc="results/p1_pretrain/tables/families.nc",
    log:
        "results/logs/make_family_table/families.log",
    params:
        code=code_version(*P1_TABLE_CODE),
    script:
        RUN_STEP


rule make_dr_table:
    input:
        dsa=p1_comparison(dr_models(), "dsa"),
        cca=p1_comparison(dr_models(), "cca"),
    output:
        csv="results/p1_pretrain/tables/dr_dsa.csv",
        nc="results/p1_pretrain/tables/dr_dsa.nc",
    log:
        "results/logs/make_dr_table/dr_dsa.log",
    params:
        code=code_version(*P1_TABLE_CODE),
    script:
        RUN_STEP


P1_FIGURE_CODE = ("steps/p1.py", "figures/p1.py", "figures/style.py", "analysis/pca.py")


def p1_figure(name):
    return {"png": f"results/p1_pretrain/figures/{name}.png",
            "data": f"results/p1_pretrain/figures/{name}.nc"}


rule plot_p1_fig3:
    input:
        behaviour=expand("results/p1_pretrain/behaviour/sr_{density}.nc",
                         density=P1["tasks"]["densities"]),
        activity="results/p1_pretrain/activity/sr_dense.nc",
    output:
        **p1_figure("fig3"),
    log:
        "results/logs/plot_p1_fig3/fig3.log",
    params:
        code=code_version(*P1_FIGURE_CODE),
    script:
        RUN_STEP


rule plot_p1_fig4:
    input:
        behaviour="results/p1_pretrain/behaviour/sr_dense.nc",
        activity="results/p1_pretrain/activity/sr_dense.nc",
        comparisons=p1_comparison(table3_models(P1), "cca"),
        monkey_pairs="results/neural/analysis/cca_pairs.nc",
    output:
        **p1_figure("fig4"),
    log:
        "results/logs/plot_p1_fig4/fig4.log",
    params:
        jpca=config["analysis"]["jpca"],
        code=code_version(*P1_FIGURE_CODE, "analysis/jpca.py", "compare.py"),
    script:
        RUN_STEP


rule plot_p1_fig5:
    input:
        p1_comparison(size_models(P1), "cca"),
    output:
        **p1_figure("fig5"),
    log:
        "results/logs/plot_p1_fig5/fig5.log",
    params:
        sizes=sorted({*P1["sizes"], P1["model"]["n_units"]}),
        code=code_version(*P1_FIGURE_CODE),
    script:
        RUN_STEP


rule plot_p1_fig6:
    input:
        "results/p1_pretrain/behaviour/rtt_sr_dense_s0.nc",
    output:
        **p1_figure("fig6"),
    log:
        "results/logs/plot_p1_fig6/fig6.log",
    params:
        code=code_version(*P1_FIGURE_CODE),
    script:
        RUN_STEP


rule plot_p1_fig7:
    input:
        behaviour="results/p1_pretrain/behaviour/dr_multi_sr.nc",
        comparisons=p1_comparison(dr_models(), "cca"),
    output:
        **p1_figure("fig7"),
    log:
        "results/logs/plot_p1_fig7/fig7.log",
    params:
        code=code_version(*P1_FIGURE_CODE),
    script:
        RUN_STEP


P1_TARGETS = [
    *expand("results/p1_pretrain/figures/fig{n}.png", n=range(3, 8)),
    *expand("results/p1_pretrain/tables/{table}.csv",
            table=["table3", "table4", "dr_dsa", "families"]),
    *expand("results/p1_pretrain/behaviour/{model}.nc", model=P1_MODELS),
    "results/p1_pretrain/comparisons/co_tuned_cca.nc",
    "results/p1_pretrain/comparisons/co_from_dr_cca.nc",
]
