"""The same config gives the same artifacts: a second tiny run from scratch, file by file
against the first (the `tiny_run` fixture).

Measured on the tiny profile (two runs of the same code): every CSV, TSV, NWB and PNG is
byte-identical, every NetCDF variable and every tensor of the models (weights and optimiser
state) is exactly equal, torch stages included (they run on one intra-op thread), so no
tolerance is needed. Provenance is equal too: ``inputs_sha256`` hashes its inputs' content,
not their creation times or timings.
"""

from pathlib import Path

import numpy as np
import pytest
import torch
import xarray as xr
from tests.workflow.conftest import snakemake

from motorloop.io.artifacts import TIMINGS, content_equal

pytestmark = pytest.mark.workflow

# What a run writes that is not a result: timings (logs, benchmarks, the run summary and the
# report made from it). Everything else is compared.
NOT_RESULTS = ("results/logs/", "results/benchmarks/", "results/report/", "results/report.html")


def _results(workdir: Path) -> set[str]:
    return {str(p.relative_to(workdir)) for p in (workdir / "results").rglob("*")
            if p.is_file() and not str(p.relative_to(workdir)).startswith(NOT_RESULTS)}


def _same_netcdf(a: Path, b: Path) -> bool:
    with xr.open_dataset(a) as x, xr.open_dataset(b) as y:
        x, y = (ds.load().drop_vars([v for v in TIMINGS if v in ds.variables]) for ds in (x, y))
    return content_equal(x, y)  # exact; created_utc is ignored


def _same_value(x, y) -> bool:
    if isinstance(x, dict):
        return isinstance(y, dict) and x.keys() == y.keys() and all(
            _same_value(x[k], y[k]) for k in x)
    if isinstance(x, (list, tuple)):
        return (isinstance(y, (list, tuple)) and len(x) == len(y)
                and all(_same_value(u, v) for u, v in zip(x, y)))
    if isinstance(x, torch.Tensor):
        return isinstance(y, torch.Tensor) and x.dtype == y.dtype and torch.equal(x, y)
    if isinstance(x, float):
        return np.array_equal(x, y, equal_nan=True)
    return x == y


def _same_checkpoint(a: Path, b: Path) -> bool:
    x, y = torch.load(a, weights_only=True), torch.load(b, weights_only=True)
    for state in (x, y):
        # a model's checkpoint, or a training group's with one per model
        for model in [state, *state.get("members", {}).values()]:
            for name in TIMINGS:
                model.get("curves", {}).pop(name, None)
    return _same_value(x, y)


def _differing(first: Path, second: Path, paths) -> list[str]:
    """The paths whose files differ in more than created_utc and timings."""
    different = []
    for path in sorted(paths):
        a, b = first / path, second / path
        if a.read_bytes() == b.read_bytes():
            continue
        if a.suffix == ".nc" and _same_netcdf(a, b):
            continue
        # torch.save's archive is not byte-stable; its tensors are
        if a.suffix == ".pt" and _same_checkpoint(a, b):
            continue
        different.append(path)
    return different


def test_a_second_run_from_scratch_writes_the_same_results(repo_copy, tiny_run, tmp_path_factory):
    second = tmp_path_factory.mktemp("tiny_again")
    snakemake(repo_copy, second)
    paths = _results(tiny_run)
    assert paths == _results(second)
    assert len(paths) > 100  # the whole tiny run: sessions, models, figures, tables
    assert _differing(tiny_run, second, paths) == []
