"""The same config gives the same artifacts.

A run is deterministic when each of its jobs is: given the same inputs, params and code, a job
writes the same outputs, and the first jobs (data synthesis) take only the config. So the CI
test reruns one job of every rule (its quickest) in a copy of the tiny run (the ``tiny_run``
fixture) on that run's own inputs and compares every result file with the original. A rule's
jobs run one code path and differ only in their wildcards, so what makes a rule irreproducible
(a seed taken from the clock or from Python's per-process string hashing, an unordered
reduction over threads, a set iterated in hash order) shows in any of its jobs. The whole
second run from scratch is kept as the slow test below (``pytest -m slow``), which also covers
what is particular to one wildcard value.

The forced jobs run in layers, one Snakemake call per depth of the rule graph, and after each
layer the result files get back the first run's file times. A layer's rules never depend on
each other, and Snakemake sees no updated input where a forced job rewrote one, so no job
between two forced ones reruns: exactly the forced jobs run.

Measured on the tiny profile (two runs of the same code): every CSV, TSV, NWB and PNG is
byte-identical, every NetCDF variable and every tensor of the models (weights and optimiser
state) is exactly equal, torch stages included (they run on one intra-op thread), so no
tolerance is needed. Provenance is equal too: ``inputs_sha256`` hashes its inputs' content,
not their creation times or timings.
"""

import os
import re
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


def _restore_file_times(first: Path, rerun: Path) -> None:
    """Give each result file of ``rerun`` its file time in ``first``: a file that a forced job
    rewrote (torch archives and NetCDF timestamps differ in bytes, not in content) would
    otherwise make Snakemake rerun the jobs that read it, whatever ``--rerun-triggers`` says."""
    for path in _results(first):
        times = (first / path).stat()
        os.utime(rerun / path, ns=(times.st_atime_ns, times.st_mtime_ns))


def _finished_seconds(log: Path) -> float:
    """A job's own time, from the line ``run_step`` ends its log with (inf when absent)."""
    text = log.read_text(errors="replace") if log.is_file() else ""
    match = re.search(r" finished in ([\d.]+) s", text)
    return float(match[1]) if match else np.inf


def _quickest_output_per_rule(repo: Path, workdir: Path) -> dict[str, str]:
    """An output file of the quickest job of each rule that wrote results (rule -> path), from
    ``snakemake --summary`` and the jobs' logs."""
    summary = snakemake(repo, workdir, "--summary").stdout.splitlines()
    header = summary.index(next(line for line in summary if line.startswith("output_file\t")))
    results, quickest = _results(workdir), {}
    for line in sorted(summary[header + 1:]):
        path, _, rule, logs, *_ = line.split("\t")
        if path in results:
            seconds = _finished_seconds(workdir / logs.split(",")[0])  # "-": no log, inf
            if rule not in quickest or seconds < quickest[rule][0]:
                quickest[rule] = (seconds, path)
    return {rule: path for rule, (_, path) in quickest.items()}


def _rule_depths(repo: Path, workdir: Path) -> dict[str, int]:
    """Each rule's depth in ``snakemake --rulegraph``: the longest path from a rule without
    inputs, so that no rule depends on another rule of its depth.

    Rules can depend on each other in a cycle whose jobs do not (train_model and train_group
    fine-tune each other's models); the edge that closes the cycle is left out, which gives the
    rules of a cycle different depths. The test's job count catches a layering that lets a job
    between two forced ones rerun.
    """
    dot = snakemake(repo, workdir, "--rulegraph").stdout
    names = dict(re.findall(r"^\s*(\d+)\[label = \"(\w+)\"", dot, re.M))
    parents: dict[str, set[str]] = {name: set() for name in names.values()}
    for upstream, downstream in re.findall(r"^\s*(\d+) -> (\d+)", dot, re.M):
        parents[names[downstream]].add(names[upstream])
    depths: dict[str, int] = {}
    on_path: set[str] = set()

    def depth(rule: str) -> int:
        if rule not in depths:
            on_path.add(rule)
            depths[rule] = 1 + max((depth(parent) for parent in parents[rule]
                                    if parent not in on_path), default=-1)
            on_path.discard(rule)
        return depths[rule]

    return {rule: depth(rule) for rule in parents}


def test_one_job_of_every_rule_rerun_on_the_same_inputs_writes_the_same_results(
        repo_copy, tiny_run, tmp_path_factory):
    rerun = copy_run(tiny_run, tmp_path_factory.mktemp("tiny_rerun") / "run")
    targets = _quickest_output_per_rule(repo_copy, rerun)
    assert len(targets) > 50  # every stage's rules: data, P1, P2, P3, cross-paradigm
    depths = _rule_depths(repo_copy, rerun)
    ran: dict[str, int] = {}
    for layer in sorted({depths[rule] for rule in targets}):
        paths = [path for rule, path in targets.items() if depths[rule] == layer]
        result = snakemake(repo_copy, rerun, "--force", *paths)
        _restore_file_times(tiny_run, rerun)
        log = SimpleNamespace(stdout=result.stdout + result.stderr)
        for rule, count in _planned_jobs(log).items():
            ran[rule] = ran.get(rule, 0) + count
    assert ran == dict.fromkeys(targets, 1)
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
