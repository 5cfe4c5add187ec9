"""Fixtures that run the real workflow on the tiny profile in a temporary copy of the repository."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import ROOT

from motorloop.steps import TORCH_KERNELS

SNAKEMAKE = [sys.executable, "-m", "snakemake"]
COPIED = ("Snakefile", "config.yaml", "profiles", "workflow", "src")


def pytest_addoption(parser):
    parser.addoption("--update-baselines", action="store_true",
                     help="rewrite tests/baselines from the tiny run on this CPU's own kernels "
                          "(tiny_run_native: with -m slow) instead of comparing")


# torch picks its CPU kernels by machine (AVX-512, AVX2 or portable) and they round differently.
# The workflow tests run every job on the portable ones, while the figure baselines are made on
# a CPU's own vectorised kernels (tiny_run_native), so every baseline comparison in CI is also a
# comparison across CPU code paths: a baseline that holds only on the machine that made it fails.
PORTABLE_KERNELS = {"ATEN_CPU_CAPABILITY": "default"}
PORTABLE = "DEFAULT"  # what torch.backends.cpu.get_cpu_capability() says on those kernels


def job_environment(env: dict | None = None) -> dict[str, str]:
    """The environment of the workflow tests' Snakemake runs: this process's, with
    :data:`PORTABLE_KERNELS`, then ``env`` (a value sets a variable, ``None`` removes it)."""
    merged = {**os.environ, **PORTABLE_KERNELS, **(env or {})}
    return {name: value for name, value in merged.items() if value is not None}


def snakemake(repo: Path, workdir: Path, *args: str, check: bool = True,
              env: dict | None = None):
    """Run Snakemake on ``repo``'s Snakefile in ``workdir`` with the tiny profile, in
    :func:`job_environment` (``env``)."""
    cmd = [*SNAKEMAKE, "--snakefile", str(repo / "Snakefile"), "--directory", str(workdir),
           "--configfile", str(repo / "profiles" / "tiny.yaml"), "--cores", "2", *args]
    result = subprocess.run(cmd, capture_output=True, text=True, env=job_environment(env))
    if check and result.returncode != 0:
        raise AssertionError(f"snakemake failed:\n{result.stdout}\n{result.stderr}")
    return result


@pytest.fixture(scope="session")
def repo_copy(tmp_path_factory) -> Path:
    """A copy of the workflow files, so tests can edit code without touching the checkout."""
    repo = tmp_path_factory.mktemp("repo")
    for name in COPIED:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, repo / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(src, repo / name)
    return repo


def _claim_the_tiny_run(tmp_path_factory) -> None:
    """Fail where a second pytest-xdist worker of this session starts the tiny run: its readers
    are one xdist group (tests/conftest.py), so a second run means that the group was lost."""
    worker = os.environ.get("PYTEST_XDIST_WORKER")
    if worker is None:
        return
    claim = tmp_path_factory.getbasetemp().parent / "tiny_run_worker"  # shared by the workers
    try:
        with open(claim, "x") as file:
            file.write(worker)
    except FileExistsError:
        pytest.fail(f"worker {worker} was asked for the tiny run that worker {claim.read_text()} "
                    "makes: the tests that read it are no longer one xdist group")


@pytest.fixture(scope="session")
def tiny_run(repo_copy, tmp_path_factory) -> Path:
    """Working directory of a finished tiny run, every job on torch's portable kernels."""
    _claim_the_tiny_run(tmp_path_factory)
    workdir = tmp_path_factory.mktemp("tiny")
    snakemake(repo_copy, workdir)
    kernels = torch_kernels(workdir)
    assert set(kernels.values()) == {PORTABLE}, kernels
    return workdir


def copy_run(run: Path, to: Path) -> Path:
    """A copy of a finished run's working directory, Snakemake's records and file times kept,
    so that Snakemake finds it as complete as the original."""
    shutil.copytree(run, to, symlinks=True)
    return to


def torch_kernels(workdir: Path) -> dict[str, str]:
    """The torch CPU kernels each job that ran torch used (``rule/job`` -> name), from the
    line that ``motorloop.steps.run_step`` logs."""
    kernels = {}
    for log in (workdir / "results" / "logs").glob("*/*.log"):
        for line in log.read_text(errors="replace").splitlines():
            if TORCH_KERNELS in line:
                kernels[f"{log.parent.name}/{log.stem}"] = line.split(TORCH_KERNELS)[1].strip()
    return kernels


@pytest.fixture(scope="session")
def tiny_run_native(repo_copy, tiny_run, tmp_path_factory) -> Path:
    """The tiny run with the CPU kernels that torch picks on this machine (AVX-512 or AVX2) in
    place of the portable ones that ``tiny_run`` uses: the run that figure baselines are made
    from (``--update-baselines``), and, compared with them, the slow check on this CPU's own
    path.

    Only torch's results can depend on the kernels, so a copy of ``tiny_run`` reruns every rule
    that imported torch and, through Snakemake, every job downstream of one; the jobs that never
    imported torch (data synthesis, preprocessing, the numpy-only statistics) are kept.
    """
    workdir = copy_run(tiny_run, tmp_path_factory.mktemp("tiny_native") / "run")
    rules = sorted({job.split("/")[0] for job in torch_kernels(workdir)})
    assert rules, "no rule of the tiny run logged its torch kernels"
    snakemake(repo_copy, workdir, "--forcerun", *rules,
              env=dict.fromkeys(PORTABLE_KERNELS))
    return workdir


@pytest.fixture
def update_baselines(request) -> bool:
    return request.config.getoption("--update-baselines")
