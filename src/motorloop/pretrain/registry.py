"""Every P1 model of the workflow, by name: its task, what it starts from and what it trains.

The rules expand their wildcards from :func:`model_specs`, so the list of models lives in one
place and follows the config (the densities, the model sizes of Fig. 5, the number of seeds of
Table 4). This module imports no torch: the Snakefile reads it at start-up.

Names and roles (P1 §2.2.4, Table 2):

- ``sr_<density>``: pretraining ("growing up") on the joint-space grid, all parameters;
- ``sr_dense_n<N>``: the same at another model size (Fig. 5);
- ``co_single``, ``co_multi``: centre-out from scratch (baselines of Table 3);
- ``co_tuned``: SR Dense with its task net fine-tuned on centre-out (RNN frozen);
- ``rtt_sr_<density>_s<k>``, ``rtt_scratch_s<k>``: random target touch, fine-tuned from an SR
  model or from scratch, seed ``k`` (Table 4);
- ``dr_<single|multi>_sr_<density>``, ``dr_<single|multi>_scratch``: double reach, fine-tuned
  from each SR model (a new 6-input task net) or from scratch (Fig. 7);
- ``co_from_dr_<single|multi>``: reverse transfer (P1 §3.4), the DR Single or Multi scratch RNN
  with a new 4-input task net tuned on centre-out.
"""

from __future__ import annotations

from dataclasses import dataclass

# the Table 2 column (loss weights) of each training task
TASK_FAMILY = {"grid": "sr", "co_single": "co", "co_multi": "co", "rtt": "rtt",
               "dr_single": "dr", "dr_multi": "dr"}
# the task whose activity is compared with the monkeys (the recorded task of that name)
COMPARISON_TASK = {"sr": "co", "co": "co", "rtt": "rtt", "dr": "dr"}


@dataclass(frozen=True)
class ModelSpec:
    """One trained model.

    Attributes
    ----------
    name : str
    task : str
        ``grid`` or a key of :data:`TASK_FAMILY`.
    density : str or None
        The grid density of ``grid`` tasks.
    parent : str or None
        The model whose RNN (and task net, where its shape fits) this one starts from.
    trainable : str
        ``all`` or ``task_net``.
    n_units : int
    seed : int
        Seed of the initial weights and of the batch stream.
    family : str
        The model family of the family-level statistics (``SR``, ``CO``, ``RTT``, ``DR``).
    """

    name: str
    task: str
    density: str | None
    parent: str | None
    trainable: str
    n_units: int
    seed: int
    family: str

    @property
    def loss_key(self) -> str:
        """The Table 2 column of this model's task (``sr``, ``co``, ``rtt`` or ``dr``)."""
        return TASK_FAMILY[self.task]

    @property
    def comparison_task(self) -> str:
        """The recorded task this model's activity is compared with (co, rtt or dr)."""
        return COMPARISON_TASK[self.loss_key]

    @property
    def n_task_inputs(self) -> int:
        return 6 if self.task.startswith("dr") else 4


def model_specs(p1: dict) -> dict[str, ModelSpec]:
    """All models of a ``p1`` config block, parents before children.

    Parameters
    ----------
    p1 : dict
        The validated ``config["pretrain"]``: uses ``seed``, ``model.n_units``, ``tasks.densities``,
        ``sizes`` and ``n_seeds``.
    """
    base_seed, n_units = int(p1["seed"]), int(p1["model"]["n_units"])
    densities = list(p1["tasks"]["densities"])
    specs: dict[str, ModelSpec] = {}

    def add(name, task, parent=None, trainable="all", units=n_units, seed=base_seed,
            family="SR", density=None):
        if parent is not None and parent not in specs:
            raise ValueError(f"model {name}: parent {parent} is not defined")
        specs[name] = ModelSpec(name, task, density, parent, trainable, units, seed, family)

    for density in densities:
        add(f"sr_{density}", "grid", density=density)
    if "dense" not in densities:
        raise ValueError("pretrain.tasks.densities must include 'dense' (the reference SR model)")
    for size in p1["sizes"]:
        if int(size) != n_units:
            add(f"sr_dense_n{int(size)}", "grid", units=int(size), density="dense")
    add("co_single", "co_single", family="CO")
    add("co_multi", "co_multi", family="CO")
    add("co_tuned", "co_single", parent="sr_dense", trainable="task_net", family="SR")
    for k in range(int(p1["n_seeds"])):
        for density in densities:
            add(f"rtt_sr_{density}_s{k}", "rtt", parent=f"sr_{density}", trainable="task_net",
                seed=base_seed + k, family="SR")
        add(f"rtt_scratch_s{k}", "rtt", seed=base_seed + k, family="RTT")
    for variant in ("single", "multi"):
        for density in densities:
            add(f"dr_{variant}_sr_{density}", f"dr_{variant}", parent=f"sr_{density}",
                trainable="task_net", family="SR")
        add(f"dr_{variant}_scratch", f"dr_{variant}", family="DR")
    for variant in ("single", "multi"):
        add(f"co_from_dr_{variant}", "co_single", parent=f"dr_{variant}_scratch",
            trainable="task_net", family="DR")
    return specs


def table3_models(p1: dict) -> list[str]:
    """Rows of Table 3 after the Monkey row: SR models by density, then CO Multi and Single."""
    return [f"sr_{d}" for d in p1["tasks"]["densities"]] + ["co_multi", "co_single"]


def size_models(p1: dict) -> list[str]:
    """The SR Dense models of Fig. 5, by size."""
    n_units = int(p1["model"]["n_units"])
    return [("sr_dense" if int(n) == n_units else f"sr_dense_n{int(n)}")
            for n in sorted({*map(int, p1["sizes"]), n_units})]


def rtt_models(p1: dict) -> dict[str, list[str]]:
    """The RTT models of Table 4 by row: each SR density and scratch, one model per seed."""
    seeds = range(int(p1["n_seeds"]))
    rows = {f"sr_{d}": [f"rtt_sr_{d}_s{k}" for k in seeds] for d in p1["tasks"]["densities"]}
    rows["scratch"] = [f"rtt_scratch_s{k}" for k in seeds]
    return rows


def dr_models(p1: dict) -> list[str]:
    """The double-reach models: fine-tuned from each SR model, and from scratch (P1 §3.4)."""
    return [f"dr_{variant}_{start}" for variant in ("single", "multi")
            for start in [f"sr_{d}" for d in p1["tasks"]["densities"]] + ["scratch"]]


def reverse_transfer_models() -> dict[str, list[str]]:
    """The reverse-transfer comparison on the CO recordings: the DR RNNs tuned on centre-out
    and, for reference, SR Dense tuned the same way (``co_tuned``) and zero-shot."""
    return {"reverse": ["co_from_dr_single", "co_from_dr_multi"],
            "reference": ["co_tuned", "sr_dense"]}


def family_models(p1: dict) -> list[str]:
    """The models of the family comparison on the CO recordings: the SR and CO models of
    Table 3 and the DR family's RNNs run on centre-out (the reverse-transfer models)."""
    return table3_models(p1) + reverse_transfer_models()["reverse"]


def dsa_co_models(p1: dict) -> list[str]:
    """The seven model types of P1's DSA comparison on centre-out (§3.2): SR by density, CO
    Single and Multi, and DR Single and Multi run on centre-out (the reverse-transfer models)."""
    return ([f"sr_{d}" for d in p1["tasks"]["densities"]] + ["co_single", "co_multi"]
            + reverse_transfer_models()["reverse"])


def task_settings(spec: ModelSpec, tasks: dict) -> dict:
    """The part of ``pretrain.tasks`` that a model's training reads (a rule parameter, so that editing
    one task's settings retrains exactly the models of that task)."""
    if spec.task == "grid":
        keys = ("speeds_m_s", "distance_range_m", "shoulder_range_deg", "elbow_range_deg",
                "catch_fraction", "timing")
        return {**{k: tasks[k] for k in keys},
                "densities": {spec.density: tasks["densities"][spec.density]}}
    if spec.task.startswith("co"):
        return {k: tasks[k] for k in (spec.task, "catch_fraction", "timing")}
    return {k: tasks[k] for k in (spec.task, "timing")}


def own_test_set(task: str) -> str:
    """The test set of a training task (:data:`TASK_FAMILY`): the dense joint grid for the SR
    grid, the centre-out ring, fresh RTT sequences, or a DR model's own training layout (every
    one of its double reaches, not the recorded turns)."""
    if task == "grid":
        return "grid"
    family = TASK_FAMILY[task]
    return task if family == "dr" else COMPARISON_TASK[family]


def behaviour_test_sets(spec: ModelSpec) -> list[str]:
    """The test sets a model's behaviour is scored on (P1 §3.1): SR models on the dense joint
    grid, a Cartesian grid, random pairs and zero-shot centre-out; the others on their own task
    (:func:`own_test_set`)."""
    if spec.task == "grid":
        return ["grid", "cartesian", "random", "co"]
    return [own_test_set(spec.task)]


def evaluation_settings(spec: ModelSpec, tasks: dict) -> dict:
    """The part of ``pretrain.tasks`` that a model's test sets read (:func:`behaviour_test_sets` and
    its comparison task), so that editing one task re-evaluates only the models that use it."""
    sets = {*behaviour_test_sets(spec), spec.comparison_task}
    keys = ["timing"]
    if sets & {"grid", "cartesian", "random"}:
        keys += ["speeds_m_s", "distance_range_m", "shoulder_range_deg", "elbow_range_deg"]
    keys += [key for test, key in (("co", "co_single"), ("rtt", "rtt"), ("dr_single", "dr_single"),
                                   ("dr_multi", "dr_multi")) if test in sets]
    settings = {key: tasks[key] for key in keys}
    if "grid" in sets:
        settings["densities"] = {"dense": tasks["densities"]["dense"]}
    return settings


def _depth(specs: dict[str, ModelSpec], name: str) -> int:
    parent = specs[name].parent
    return 0 if parent is None else 1 + _depth(specs, parent)


def training_groups(p1: dict) -> dict[str, list[str]]:
    """The models trained together (stacked, one job per group), by group name.

    A group's models share what stacked training needs: the RNN size and task-net inputs, the
    trainable parameters, the number of batches and of trials per batch, whether they start
    from a committed checkpoint, and their depth below a pretrained parent (a parent trains in
    an earlier group than its children). They also share their task's column of Table 2
    (``sr``, ``co``, ``rtt``, ``dr``), so that editing one task's settings retrains the groups
    of that task only. Groups hold at most ``pretrain.training.max_group_size`` models; their
    names say what they train, e.g. ``scratch_sr_n100_4in_2000x64`` or
    ``tuned_dr_n100_6in_1000x64``.

    Parameters
    ----------
    p1 : dict
        The validated ``config["pretrain"]`` (:func:`model_specs`; ``training.tasks``,
        ``training.max_group_size``, ``use_pretrained``, ``pretrained``).
    """
    specs = model_specs(p1)
    committed = set(p1["pretrained"]) if p1["use_pretrained"] else set()
    keyed: dict[tuple, list[str]] = {}
    for name, spec in specs.items():
        block = p1["training"]["tasks"][spec.task]
        # "every condition once per batch" (batch_size null): trial counts differ per layout
        layout = None if block["batch_size"] is not None else (spec.task, spec.density)
        key = (_depth(specs, name), spec.loss_key, spec.n_units, spec.n_task_inputs,
               spec.trainable, int(block["n_batches"]), block["batch_size"], layout,
               name in committed)
        keyed.setdefault(key, []).append(name)
    size = int(p1["training"]["max_group_size"])
    groups: dict[str, list[str]] = {}
    # parents first (a stable sort keeps the registry's order within a depth)
    for key, names in sorted(keyed.items(), key=lambda item: item[0][0]):
        depth, loss_key, n_units, n_in, trainable, n_batches, batch_size, layout, from_file = key
        trials = batch_size if layout is None else "all-" + "-".join(filter(None, layout))
        base = (f"{'scratch' if trainable == 'all' else 'tuned'}_{loss_key}_n{n_units}_{n_in}in_"
                f"{n_batches}x{trials}" + ("_committed" if from_file else "")
                + (f"_d{depth}" if depth > 1 else ""))
        chunks = [names[i:i + size] for i in range(0, len(names), size)]
        for i, chunk in enumerate(chunks):
            groups[base + (f"_{i + 1}" if len(chunks) > 1 else "")] = chunk
    return groups


def group_of(groups: dict[str, list[str]]) -> dict[str, str]:
    """The group name of every model of :func:`training_groups`."""
    return {model: group for group, models in groups.items() for model in models}
