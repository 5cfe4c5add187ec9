"""The same config gives the same artifacts.

A run is deterministic when each of its jobs is: given the same inputs, params and code, a job
writes the same outputs, and the first jobs (data synthesis) take only the config. So the CI
test reruns one job of every rule (and the jobs between two of those) in a copy of the tiny
run (the ``tiny_run`` fixture) on that run's own inputs and compares every result file with
the original. A rule's jobs run one code
path and differ only in their wildcards, so what makes a rule irreproducible (a seed taken from
the clock or from Python's per-process string hashing, an unordered reduction over threads, a
set iterated in hash order) shows in any of its jobs. The whole second run from scratch is kept
as the slow test below (``pytest -m slow``), which also covers what is particular to one
wildcard value.

Measured on the tiny profile (two runs of the same code): every CSV, TSV, NWB and PNG is
byte-identical, every NetCDF variable and every tensor of the models (weights and optimiser
state) is exactly equal, torch stages included (they run on one intra-op thread), so no
tolerance is needed. Provenance is equal too: ``inputs_sha256`` hashes its inputs' content,
not their creation times or timings.
"""

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import torch
import xarray as xr
from tests.workflow.conftest import copy_run, snakemake
from tests.workflow.test_tiny_workflow import _planned_jobs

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


def _one_output_per_rule(repo: Path, workdir: Path) -> dict[str, str]:
    """An output file of one job of each rule that wrote results (rule -> path): the first
    in path order, from ``snakemake --summary``."""
    summary = snakemake(repo, workdir, "--summary").stdout.splitlines()
    header = summary.index(next(line for line in summary if line.startswith("output_file\t")))
    results, outputs = _results(workdir), {}
    for line in sorted(summary[header + 1:]):
        path, _, rule, *_ = line.split("\t")
        if path in results:
            outputs.setdefault(rule, path)
    return outputs


def test_one_job_of_every_rule_rerun_on_the_same_inputs_writes_the_same_results(
        repo_copy, tiny_run, tmp_path_factory):
    rerun = copy_run(tiny_run, tmp_path_factory.mktemp("tiny_rerun") / "run")
    targets = _one_output_per_rule(repo_copy, rerun)
    assert len(targets) > 50  # every stage's rules: data, P1, P2, P3, cross-paradigm
    result = snakemake(repo_copy, rerun, "--force", *targets.values())
    log = SimpleNamespace(stdout=result.stdout + result.stderr)
    # every rule ran; so do the jobs between two targets, whose inputs a forced job rewrote
    assert set(_planned_jobs(log)) == set(targets)
    paths = _results(tiny_run)
    assert paths == _results(rerun)
    assert _differing(tiny_run, rerun, paths) == []


@pytest.mark.slow
def test_a_second_run_from_scratch_writes_the_same_results(repo_copy, tiny_run, tmp_path_factory):
    second = tmp_path_factory.mktemp("tiny_again")
    snakemake(repo_copy, second)
    paths = _results(tiny_run)
    assert paths == _results(second)
    assert len(paths) > 100  # the whole tiny run: sessions, models, figures, tables
    assert _differing(tiny_run, second, paths) == []
