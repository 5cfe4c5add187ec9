# Config validation, derived constants and input functions shared by every rule file.
from pathlib import Path

import yaml

from motorloop.config import check_config, load_schema
from motorloop.musim.reaching import snapshot_rounds
from motorloop.pretrain.registry import (dr_models, dsa_co_models, evaluation_settings,
                                         family_models, group_of, model_specs, own_test_set,
                                         reverse_transfer_models, rtt_models, size_models,
                                         table3_models, task_settings, training_groups)


def _typed(value):
    """Snakemake reads nested ``--config`` values with YAML's BaseLoader, as strings
    (``--config 'preprocess={co: {bin_ms: 20}}'`` gives ``"20"``); read them as YAML does."""
    if isinstance(value, dict):
        return {key: _typed(item) for key, item in value.items()}
    if isinstance(value, list):
        return [_typed(item) for item in value]
    if isinstance(value, str):
        parsed = yaml.safe_load(value) if value.strip() else value
        return parsed if isinstance(parsed, (int, float, bool, type(None), list, dict)) else value
    return value


config.update(_typed(dict(config)))
# our check, not snakemake.utils.validate: the same defaults, but an error is one line naming the
# key path instead of the whole schema and config
SCHEMA = load_schema(Path(workflow.basedir) / "workflow/schemas/config.schema.yaml")
check_config(config, SCHEMA, set_default=True)

SRC = Path(workflow.basedir) / "src" / "motorloop"
RUN_STEP = "../scripts/run_step.py"
TASKS = ("co", "rtt", "dr", "cycling")
# The software of every rule (`snakemake --sdm conda` builds it; a plain run uses the active
# environment, from requirements.txt). One environment: the rules share the package and its pins.
ENV = "../envs/motorloop.yaml"
# Categories of `snakemake --report`: one per paper, the recorded sessions, the run itself.
# Captions (workflow/report/*.rst) are paths relative to the rule files.
P1_CATEGORY = "P1 pretraining (Bu et al. 2026)"
P2_CATEGORY = "P2 µSim (Almani et al.)"
P3_CATEGORY = "P3 adaptation (Mitchell et al. 2021)"
NEURAL_CATEGORY = "Recorded sessions"
RUN_CATEGORY = "Run summary"


def code_version(name):
    """Code version of the step ``name`` (each rule's param ``code``), a hash of the normalised
    source of what the step reaches in the package (:mod:`motorloop.code_version`): a code edit
    reruns exactly the rules whose steps run the edited code, and a comment edit reruns none."""
    if name not in CODE_VERSIONS:
        raise ValueError(f"code_version({name!r}): no step of that name in motorloop.steps")
    return CODE_VERSIONS[name]


from motorloop.code_version import CodeIndex

# the module summaries are kept beside the package's bytecode, so that a run parses only the
# modules edited since the last one
_code_index = CodeIndex(SRC.parent, cache=SRC / "__pycache__" / "code_versions.marshal")
CODE_VERSIONS = {step: _code_index.version(step) for step in _code_index.steps()}
_code_index.save()


def _builtin_sessions():
    sessions = {}
    for task, subjects in config["synth"]["sessions"].items():
        for subject, counts in subjects.items():
            for index in range(1, counts["n_sessions"] + 1):
                name = f"{subject}_{task}" if counts["n_sessions"] == 1 else f"{subject}_{task}_{index}"
                sessions[name] = dict(task=task, subject=subject, counts=counts, path=None)
    return sessions


def _sessions():
    sessions = _builtin_sessions()
    for name, path in config["data"]["nwb"].items():
        if name not in sessions:
            raise ValueError(
                f"config data.nwb: unknown session {name!r} (built-in sessions: "
                f"{', '.join(sessions)}); add new sessions under data.extra_sessions"
            )
        sessions[name]["path"] = path
    for name, spec in config["data"]["extra_sessions"].items():
        sessions[name] = dict(task=spec["task"], subject=spec["subject"], counts=None,
                              path=spec["path"])
    return sessions


SESSIONS = _sessions()


wildcard_constraints:
    session="|".join(SESSIONS) if SESSIONS else "^$",


def sessions_of(task, subject=None):
    return [name for name, s in SESSIONS.items()
            if s["task"] == task and (subject is None or s["subject"] == subject)]


def get_nwb(wildcards):
    """The session's NWB file: the user's recording, or the built-in one."""
    path = SESSIONS[wildcards.session]["path"]
    return path if path else f"results/data/nwb/{wildcards.session}.nwb"


def get_table(kind):
    """A user table from config.data, or the built-in one."""
    return config["data"][kind] or f"results/data/{kind}.tsv"


def neural_artifacts():
    return expand("results/neural/sessions/{session}.nc", session=SESSIONS)


# P1 (pretrain.smk): the models of the stage and the input functions of its rules.
P1 = config["pretrain"]
P1_MODELS = model_specs(P1)
# the models trained together (stacked), by group name; and each model's group
P1_GROUPS = training_groups(P1)
P1_GROUP_OF = group_of(P1_GROUPS)


def pretrain_spec(wildcards):
    return vars(P1_MODELS[wildcards.model]).copy()


def pretrain_group_file(wildcards):
    return f"results/p1_pretrain/models/groups/{P1_GROUP_OF[wildcards.model]}.pt"


def pretrain_group_inputs(wildcards):
    """Per model of the group: its committed checkpoint, or the parent it starts from."""
    inputs = {}
    for name in P1_GROUPS[wildcards.group]:
        spec = P1_MODELS[name]
        if P1["use_pretrained"] and name in P1["pretrained"]:
            inputs[f"pretrained_{name}"] = P1["pretrained"][name]
        elif spec.parent:
            inputs[f"parent_{name}"] = f"results/p1_pretrain/models/{spec.parent}.pt"
    return inputs


def pretrain_group_members(wildcards):
    """Each model's spec and the task settings its training reads (a rule parameter, so that
    editing one task's settings retrains exactly the groups of that task)."""
    return {name: {"spec": vars(P1_MODELS[name]).copy(),
                   "tasks": task_settings(P1_MODELS[name], P1["tasks"])}
            for name in P1_GROUPS[wildcards.group]}


def pretrain_group_training(wildcards):
    """``pretrain.training`` with the loss weights and batch blocks of the group's tasks only."""
    specs = [P1_MODELS[name] for name in P1_GROUPS[wildcards.group]]
    training = P1["training"]
    return {**{k: v for k, v in training.items() if k not in ("weights", "tasks")},
            "weights": {s.loss_key: training["weights"][s.loss_key] for s in specs},
            "tasks": {s.task: training["tasks"][s.task] for s in specs}}


def pretrain_group_batches(wildcards):
    """The group's number of batches (its models share it: registry.training_groups)."""
    return P1["training"]["tasks"][P1_MODELS[P1_GROUPS[wildcards.group][0]].task]["n_batches"]


def pretrain_model_file(wildcards):
    return f"results/p1_pretrain/models/{wildcards.model}.pt"


def pretrain_comparison_sessions(wildcards):
    task = P1_MODELS[wildcards.model].comparison_task
    return expand("results/neural/sessions/{session}.nc", session=sessions_of(task))


def pretrain_recorded_sessions(wildcards):
    """Every recorded session of the tasks the P1 models are compared on."""
    tasks = sorted({spec.comparison_task for spec in P1_MODELS.values()})
    return expand("results/neural/sessions/{session}.nc",
                  session=[s for task in tasks for s in sessions_of(task)])


def pretrain_comparison(models, method):
    return expand("results/p1_pretrain/comparisons/{model}_{method}.nc", model=models,
                  method=method)


def pretrain_curves(models):
    return expand("results/p1_pretrain/models/{model}_curves.nc", model=models)


def pretrain_behaviour(models):
    return expand("results/p1_pretrain/behaviour/{model}.nc", model=models)


def pretrain_figure(name):
    """The outputs of one P1 figure rule: the PNG (in the report, captioned) and its plot data."""
    return {"png": report(f"results/p1_pretrain/figures/{name}.png",
                          caption=f"../report/pretrain_{name}.rst", category=P1_CATEGORY,
                          subcategory="Figures", labels={"figure": name}),
            "data": f"results/p1_pretrain/figures/{name}.nc"}


# P2 (musim.smk): the recordings the µSim controller tracks, and the speed of each condition.
MUSIM = config["musim"]
MUSIM_TASK = {**MUSIM["task"], "speeds_hz": MUSIM["task"]["speeds_hz"]
              or config["synth"]["layouts"]["cycling"]["speeds_hz"]}


MUSIM_CONTROLLERS = list(MUSIM["controllers"])

# µSim's own data format (data.musim: kinematics and neural pickles), read by ingest_musim_data
# into the P2 stage's recordings instead of the built-in cycling session; None: that session
def _musim_data():
    block = config["data"]["musim"]
    given = [key for key in ("kinematics", "neural") if block[key]]
    if len(given) == 1:
        other = "neural" if given == ["kinematics"] else "kinematics"
        raise ValueError(f"config data.musim.{other}: missing; µSim's format needs both files "
                         f"(data.musim.{given[0]} is {block[given[0]]})")
    return block if given else None


MUSIM_DATA = _musim_data()
MUSIM_DATA_RECORDINGS = "results/p2_musim/data/recordings.nc"
# the recordings' name in the P2 artifacts and checkpoints' metadata
MUSIM_SESSION = "data.musim" if MUSIM_DATA else MUSIM["session"]


def _changed(block, changes):
    """``block`` with a controller's ``changes`` (one level down too: env.channels)."""
    return {**block, **{k: ({**block[k], **v} if isinstance(v, dict) else v)
                        for k, v in changes.items()}}


def musim_controller(name):
    """One controller's settings (musim.controllers): env, sac and the ηµSim block or None.

    A controller the run loads from its committed file keeps the policy that file was kept
    with (musim.pretrained_keep), whatever musim.sac.keep says: the file holds no other."""
    spec = MUSIM["controllers"][name]
    sac = _changed(MUSIM["sac"], spec.get("sac", {}))
    if musim_loads_committed(name) and name in MUSIM["pretrained_keep"]:
        sac = {**sac, "keep": MUSIM["pretrained_keep"][name]}
    return {"env": _changed(MUSIM["env"], spec.get("env", {})), "sac": sac,
            "nusim": MUSIM["nusim"] if spec.get("nusim") else None}


def musim_loads_committed(name):
    """Whether the run takes controller ``name`` from its committed file (use_pretrained;
    never on µSim's own data: the committed ones tracked the built-in cycling session)."""
    return bool(MUSIM["use_pretrained"] and not MUSIM_DATA and MUSIM["pretrained"].get(name))


def _check_musim_controllers():
    """Each controller's env and sac blocks must pass the schema that musim.env/sac pass."""
    blocks = SCHEMA["properties"]["musim"]["properties"]
    for block in ("env", "sac"):
        schema = {"$defs": SCHEMA["$defs"], **blocks[block]}
        for name in MUSIM_CONTROLLERS:
            check_config(musim_controller(name)[block], schema,
                         f"musim.controllers.{name}.{block}")


_check_musim_controllers()


def musim_train_inputs(wildcards):
    """The recordings, and the committed controller when the run loads one
    (:func:`musim_loads_committed`)."""
    inputs = {"recordings": musim_recordings()}
    loads = musim_loads_committed(wildcards.controller)
    path = MUSIM["pretrained"][wildcards.controller] if loads else None
    if path:
        inputs["pretrained"] = path
    return inputs


def musim_first(wildcards):
    """Priority of a session's synthesis and preprocessing: the µSim session's run first, so
    that the default run's longest job (train_musim, which needs only that session) starts
    early and runs beside the other stages."""
    return 50 if wildcards.session == MUSIM["session"] else 0



def musim_recordings():
    """The preprocessed cycling session whose hand paths the µSim controller tracks, or µSim's
    own data (data.musim) in the same schema."""
    if MUSIM_DATA:
        return MUSIM_DATA_RECORDINGS
    return musim_session_recordings()


def musim_session_recordings():
    """The preprocessed cycling session musim.session (built-in or data.nwb)."""
    session = MUSIM["session"]
    if session not in sessions_of("cycling"):
        raise ValueError(f"config musim.session: {session!r} is not a cycling session "
                         f"(cycling sessions: {', '.join(sessions_of('cycling')) or 'none'})")
    return f"results/neural/sessions/{session}.nc"


# P2 reaching (musim_reaching.smk): the centre-out session, the controllers on it, and the
# reaching run's settings.
REACHING = MUSIM["reaching"]
# the reaching run's SAC: the cycling run's algorithm, step sizes and widths, its own sizes
REACHING_SAC = {**MUSIM["sac"], **REACHING["sac"]}
REACHING_CONTROLLERS = ["reaching", "cycling", "random"] + (
    ["snapshots"] if snapshot_rounds(REACHING_SAC["n_rounds"], REACHING_SAC["eval_every"]) else [])
REACHING_TASK = {"task_value": REACHING["task_value"]}
REACHING_MODEL = "results/p2_musim/models/musim_reaching.pt"
REACHING_SNAPSHOTS = "results/p2_musim/models/musim_reaching_snapshots.pt"


def musim_reaching_recordings():
    """The preprocessed centre-out session whose reaches and neurons the reaching µSim meets."""
    session = REACHING["session"]
    if session not in sessions_of("co"):
        raise ValueError(f"config musim.reaching.session: {session!r} is not a centre-out "
                         f"session (CO sessions: {', '.join(sessions_of('co')) or 'none'})")
    return f"results/neural/sessions/{session}.nc"


def musim_reaching_controller(wildcards):
    """The files one controller's policy comes from (random: none, its seed and sizes only)."""
    return {"reaching": {"model": REACHING_MODEL},
            "snapshots": {"model": REACHING_MODEL, "snapshots": REACHING_SNAPSHOTS},
            "cycling": {"model": "results/p2_musim/models/musim.pt"},
            "random": {}}[wildcards.controller]


# Across paradigms (cross_paradigm.smk): the models of both papers scored on each recording.
CROSS = config["cross_paradigm"]
# the tasks whose recordings are scored, each with the recordings its papers score
CROSS_RECORDINGS = {"co": sessions_of("co"), "cycling": [MUSIM["session"]]}
# P1's model families (ModelSpec.family) as the cross-paradigm table names them
CROSS_P1_FAMILIES = {"SR": "SR pretrained", "CO": "CO scratch", "DR": "DR"}
CROSS_ACTIVITY = "results/cross_paradigm/activity"


def _cross_models():
    """Task -> model -> its activity (and P1 behaviour) files, kind, family and paper."""
    if CROSS["untrained_of"] not in P1_MODELS:
        raise ValueError(f"config cross_paradigm.untrained_of: {CROSS['untrained_of']!r} is "
                         f"not a P1 model (models: {', '.join(P1_MODELS)})")
    co = {name: dict(activity=f"results/p1_pretrain/activity/{name}.nc",
                     behaviour=f"results/p1_pretrain/behaviour/{name}.nc", kind="ei_rnn",
                     family=CROSS_P1_FAMILIES[spec.family], paper="P1")
          for name, spec in P1_MODELS.items() if spec.comparison_task == "co"}
    co["ei_rnn_untrained"] = dict(activity=f"{CROSS_ACTIVITY}/ei_rnn_untrained.nc",
                                  behaviour="results/cross_paradigm/behaviour/ei_rnn_untrained.nc",
                                  kind="ei_rnn", family="untrained", paper="P1")
    co["musim_reaching"] = dict(activity="results/p2_musim/activity/reaching_reaching.nc",
                                kind="musim", family="µSim", paper="P2")
    co["musim_untrained"] = dict(activity="results/p2_musim/activity/reaching_random.nc",
                                 kind="musim", family="untrained", paper="P2")
    cycling = {
        "musim": dict(activity="results/p2_musim/activity/musim.nc", kind="musim",
                      family="µSim", paper="P2"),
        "nusim": dict(activity="results/p2_musim/activity/nusim.nc", kind="musim",
                      family="ηµSim", paper="P2"),
        "openloop": dict(activity="results/p2_musim/activity/openloop.nc", kind="openloop",
                         family="open-loop RNN", paper="P2"),
        "musim_untrained": dict(activity=f"{CROSS_ACTIVITY}/musim_untrained.nc", kind="musim",
                                family="untrained", paper="P2"),
        "openloop_untrained": dict(activity=f"{CROSS_ACTIVITY}/openloop_untrained.nc",
                                   kind="openloop", family="untrained", paper="P2"),
    }
    return {"co": co, "cycling": cycling}


CROSS_MODELS = _cross_models()
CROSS_TASK_OF = {session: task for task, sessions in CROSS_RECORDINGS.items()
                 for session in sessions}


def cross_paradigm_inputs(wildcards):
    """The recording, its NWB file (for the split-half ceiling) and every model scored on it."""
    models = CROSS_MODELS[CROSS_TASK_OF[wildcards.session]]
    files = {"recording": f"results/neural/sessions/{wildcards.session}.nc",
             "nwb": get_nwb(wildcards)}
    for name, model in models.items():
        files[f"activity_{name}"] = model["activity"]
        if "behaviour" in model:
            files[f"behaviour_{name}"] = model["behaviour"]
    return files


def cross_paradigm_models(wildcards):
    """Kind, family and paper of each model scored on the recording."""
    return {name: {k: model[k] for k in ("kind", "family", "paper")}
            for name, model in CROSS_MODELS[CROSS_TASK_OF[wildcards.session]].items()}
