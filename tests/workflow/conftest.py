"""Fixtures that run the real workflow on the tiny profile in a temporary copy of the repository."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import ROOT

SNAKEMAKE = [sys.executable, "-m", "snakemake"]
COPIED = ("Snakefile", "config.yaml", "profiles", "workflow", "src")


def pytest_addoption(parser):
    parser.addoption("--update-baselines", action="store_true",
                     help="rewrite tests/baselines from the tiny run instead of comparing")


def snakemake(repo: Path, workdir: Path, *args: str, check: bool = True):
    """Run Snakemake on ``repo``'s Snakefile in ``workdir`` with the tiny profile."""
    cmd = [*SNAKEMAKE, "--snakefile", str(repo / "Snakefile"), "--directory", str(workdir),
           "--configfile", str(repo / "profiles" / "tiny.yaml"), "--cores", "2", *args]
    result = subprocess.run(cmd, capture_output=True, text=True)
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


@pytest.fixture(scope="session")
def tiny_run(repo_copy, tmp_path_factory) -> Path:
    """Working directory of a finished tiny run."""
    workdir = tmp_path_factory.mktemp("tiny")
    snakemake(repo_copy, workdir)
    return workdir


@pytest.fixture
def update_baselines(request) -> bool:
    return request.config.getoption("--update-baselines")
