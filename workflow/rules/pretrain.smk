# P1 (Bu et al. 2026): train every E/I RNN controller, evaluate it, compare it with the monkeys.
# The models and what each starts from: motorloop.train.p1_variants (docstring).
from motorloop.train.p1_variants import model_specs, task_settings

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
