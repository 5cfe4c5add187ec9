"""``motorloop`` command line: inspect artifacts and compare datasets."""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

from motorloop.errors import InputError


# checkpoint keys that count the training done: P1 batches, P2 SAC rounds, the rounds at which
# the reaching run kept its policy snapshots
_COUNTERS = ("batch", "round", "rounds")
# a longer list (a training curve, the snapshots) is shown as its length and end items
_MAX_LIST = 8


def _inspect(args) -> dict:
    if Path(args.artifact).suffix == ".pt":
        return _inspect_checkpoint(args.artifact)
    from motorloop.io.artifacts import read_artifact

    ds = read_artifact(args.artifact)
    return {
        "dims": dict(ds.sizes),
        "variables": {name: list(var.dims) for name, var in ds.data_vars.items()},
        "attrs": {k: (v.item() if hasattr(v, "item") else v) for k, v in ds.attrs.items()},
    }


def _tensors(value):
    """Every tensor in a checkpoint's nested dicts and lists."""
    if hasattr(value, "numel"):
        yield value
    elif isinstance(value, dict):
        for item in value.values():
            yield from _tensors(item)
    elif isinstance(value, (list, tuple)):
        for item in value:
            yield from _tensors(item)


def _summary(value):
    """``value`` as JSON data: a tensor as ``"<dtype> [shape]"``, a long list as its length and
    first and last items, everything else as it is."""
    if hasattr(value, "numel"):
        return f"{str(value.dtype).removeprefix('torch.')} {list(value.shape)}"
    if isinstance(value, dict):
        return {str(key): _summary(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        if len(value) <= _MAX_LIST:
            return [_summary(item) for item in value]
        return {"length": len(value), "first": _summary(value[0]),
                "last": _summary(value[-1])}
    return value


def _inspect_checkpoint(path) -> dict:
    """A ``.pt`` file's format, training counters, meta, content hash and tensor shapes.

    Parameters
    ----------
    path : str
        A checkpoint or model file of the workflow (P1, P2 SAC, open-loop, snapshots, robot
        priors), or any file ``torch.load(weights_only=True)`` reads.

    Returns
    -------
    dict
        ``format``, ``counters`` (batches or rounds done), ``meta`` (the settings it was trained
        with), ``content_sha256``, ``tensors`` (count and elements) and ``contents`` (the rest,
        each tensor as its dtype and shape).

    Raises
    ------
    InputError
        If the file is missing, or ``torch.load(weights_only=True)`` cannot read it.
    """
    import torch

    from motorloop.io.artifacts import sha256_of_files

    if not Path(path).is_file():
        raise InputError(path, "file", "not found")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises several types for unreadable files
        # torch's message is a page that suggests loading unsafely; its cause is one sentence
        text = str(exc)
        cause = re.search(r"WeightsUnpickler error:\s*(.+)", text)
        reason = (cause[1] if cause else text.strip() or type(exc).__name__).splitlines()[0]
        reason = reason.split(". ")[0].rstrip(".")
        raise InputError(path, "file", f"not a readable torch checkpoint ({reason})") from exc
    # the robot's prior policies are a bare list of state dicts: no format, counters or meta
    fields = state if isinstance(state, dict) else {}
    rest = {key: value for key, value in fields.items()
            if key not in ("format", "meta", *_COUNTERS)} if fields else state
    tensors = list(_tensors(state))
    return {
        "format": fields.get("format"),
        "counters": {key: _summary(fields[key]) for key in _COUNTERS if key in fields},
        "meta": _summary(fields.get("meta", {})),
        # the workflow's hash of the file (its values, not its wall times): a rule whose only
        # input this file is records it as inputs_sha256
        "content_sha256": sha256_of_files([path]),
        "tensors": {"count": len(tensors), "elements": sum(t.numel() for t in tensors)},
        "contents": _summary(rest),
    }


def _parse_set(items) -> dict:
    import yaml

    options = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise InputError("command line", "--set", f"expected key=value, got {item!r}")
        options[key] = yaml.safe_load(value)
    return options


def _compare(args) -> dict:
    from motorloop.compare import PAIR_METHODS, compare, load_activity

    a = load_activity(args.a, args.time_step_s)
    b = load_activity(args.b, args.time_step_s) if args.b else None
    if args.method not in PAIR_METHODS and b is not None:
        raise InputError("command line", "B", f"{args.method} takes one dataset")
    _, summary = compare(args.method, a, b, **_parse_set(args.set))
    return {"method": args.method, "a": args.a, "b": args.b, **summary}


def _run_config(directory: Path, overlays) -> dict:
    """The workflow's config as a run in ``directory`` reads it: config.yaml, then each
    ``--configfile`` overlay (merged as Snakemake merges them), checked with the schema's
    defaults filled in."""
    import yaml
    from snakemake.utils import update_config

    from motorloop.config import check_config, load_schema

    path = directory / "config.yaml"
    if not path.is_file():
        raise InputError(path, "file", "not found (--directory: the workflow's directory)")
    config = yaml.safe_load(path.read_text())
    for overlay in overlays or []:
        if not Path(overlay).is_file():
            raise InputError(overlay, "file", "not found")
        update_config(config, yaml.safe_load(Path(overlay).read_text()) or {})
    check_config(config, load_schema(directory / "workflow/schemas/config.schema.yaml"),
                 set_default=True)
    return config


def _score(args) -> dict:
    """The cross-paradigm rows a model's activity would add: it against every recording of
    ``args.task`` in the run's results, with the run's window and metric options."""
    from motorloop.compare import load_activity
    from motorloop.cross_paradigm.scores import metric_options, score_on_recording
    from motorloop.io.artifacts import read_artifact

    directory = Path(args.directory)
    config = _run_config(directory, args.configfile)
    rates = load_activity(args.activity)
    sessions = directory / "results" / "neural" / "sessions"
    recordings = {path: read_artifact(path) for path in sorted(sessions.glob("*.nc"))}
    recordings = {path: r for path, r in recordings.items() if r.attrs.get("task") == args.task
                  and (args.task != "cycling" or  # the recording µSim tracks, as in the run
                       r.attrs["session"] == config["musim"]["session"])}
    if not recordings:
        raise InputError(sessions, "task", f"no recorded {args.task} session (run the workflow "
                         "first, or give --directory)")
    window = config["cross_paradigm"]["windows_s"][args.task]
    options = metric_options(config)
    rows = []
    for path, recording in recordings.items():
        mine = rates
        if Path(args.activity).suffix == ".npy":  # no time axis: the recording's, by position
            if rates.sizes["time"] != recording.sizes["time"]:
                raise InputError(args.activity, "array", f"{rates.sizes['time']} time points; "
                                 f"{path} has {recording.sizes['time']}")
            mine = rates.assign_coords(time=recording["time"].values)
        rows.append({"recording": recording.attrs["session"],
                     "subject": recording.attrs["subject"], "task": args.task,
                     "model": args.name, "family": args.family, "paper": "user",
                     **score_on_recording(mine, recording["rates"], window, options,
                                          (args.activity, path))})
    return {"window_s": window, "options": options, "rows": rows}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="motorloop", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    inspect = commands.add_parser(
        "inspect", help="print an artifact's dims, variables and provenance, or a checkpoint's "
        "format, counters, meta and tensor shapes, as JSON")
    inspect.add_argument("artifact", help="NetCDF artifact or .pt checkpoint written by the "
                         "workflow")
    inspect.set_defaults(run=_inspect)
    compare = commands.add_parser(
        "compare", help="score two datasets (cca, dsa, procrustes, lra) or one (jpca) and print "
        "JSON", description="Datasets are workflow artifacts (NetCDF with 'rates') or .npy "
        "arrays shaped (condition, time, unit). Options are those of config.analysis.<method>, "
        "e.g. --set n_components=10 --set 'epoch_ms=[-280, 220]'.")
    compare.add_argument("method", choices=["cca", "dsa", "procrustes", "lra", "jpca"])
    compare.add_argument("a", help="first dataset (for lra: the model, the predictor)")
    compare.add_argument("b", nargs="?", help="second dataset (for lra: the recording)")
    compare.add_argument("--set", action="append", metavar="KEY=VALUE",
                         help="method option (YAML value); repeatable")
    compare.add_argument("--time-step-s", type=float, default=None,
                         help="time step of .npy inputs (s); default: time in bins")
    compare.set_defaults(run=_compare)
    score = commands.add_parser(
        "score", help="score a model's activity against a run's recordings as the cross-paradigm "
        "table does (CC-AUC, DSA, Procrustes, LRA R²) and print its rows as JSON",
        description="ACTIVITY is a NetCDF artifact with 'rates' (condition, time, unit) on the "
        "recordings' time axis, or a .npy array (condition, time, unit) with as many time "
        "points as the recordings, paired by position. The window and the metric options are "
        "the run's (config.yaml and the --configfile overlays of --directory).")
    score.add_argument("activity", help="the model's activity (.nc with 'rates', or .npy)")
    score.add_argument("--task", choices=["co", "cycling"], default="co",
                       help="recordings to score against (default: co)")
    score.add_argument("--directory", default=".",
                       help="the workflow's directory: config.yaml, results/ (default: .)")
    score.add_argument("--configfile", action="append", metavar="PROFILE",
                       help="config overlay of the run (e.g. profiles/tiny.yaml); repeatable")
    score.add_argument("--name", default="user_model", help="the model column (default: "
                       "user_model)")
    score.add_argument("--family", default="user", help="the family column (default: user)")
    score.set_defaults(run=_score)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        result = args.run(args)
    except (InputError, ValueError) as exc:
        print(f"motorloop: error: {exc}", file=sys.stderr)
        return 1
    json.dump(result, sys.stdout, indent=2, default=str)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
