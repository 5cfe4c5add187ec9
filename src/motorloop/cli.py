"""``motorloop`` command line: inspect artifacts (and, with the analysis layer, compare datasets)."""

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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="motorloop", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    inspect = commands.add_parser("inspect", help="print an artifact's dims, variables and "
                                  "provenance as JSON")
    inspect.add_argument("artifact", help="NetCDF artifact written by the workflow")
    inspect.set_defaults(run=_inspect)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        result = args.run(args)
    except InputError as exc:
        print(f"motorloop: error: {exc}", file=sys.stderr)
        return 1
    json.dump(result, sys.stdout, indent=2, default=str)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
