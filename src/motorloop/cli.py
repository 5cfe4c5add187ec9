"""``motorloop`` command line: inspect artifacts and compare datasets."""

from __future__ import annotations

import argparse
import json
import sys

from motorloop.errors import InputError


def _inspect(args) -> dict:
    from motorloop.io.artifacts import read_artifact

    ds = read_artifact(args.artifact)
    return {
        "dims": dict(ds.sizes),
        "variables": {name: list(var.dims) for name, var in ds.data_vars.items()},
        "attrs": {k: (v.item() if hasattr(v, "item") else v) for k, v in ds.attrs.items()},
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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="motorloop", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    inspect = commands.add_parser("inspect", help="print an artifact's dims, variables and "
                                  "provenance as JSON")
    inspect.add_argument("artifact", help="NetCDF artifact written by the workflow")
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
