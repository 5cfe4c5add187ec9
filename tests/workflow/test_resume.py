"""Work a run does not repeat: a killed training resumes from its checkpoint, and a second
clone of the workflow takes trained models from the output cache (`--cache`)."""

import os
import signal
import subprocess
import time

import pytest
import torch
import xarray as xr

from motorloop.io.artifacts import content_equal
from tests.workflow.conftest import SNAKEMAKE, job_environment, snakemake

pytestmark = pytest.mark.workflow

MODEL = "results/p1_pretrain/models/sr_dense.pt"
CURVES = "results/p1_pretrain/models/sr_dense_curves.nc"
# SR Dense on the tiny grid, checkpointed every 2 batches: killed after its first checkpoint,
# it has batches left to resume
N_BATCHES = 8
LONGER = ("--config", (f"pretrain={{training: {{checkpoint_every: 2, tasks: {{grid: "
                       f"{{n_batches: {N_BATCHES}, batch_size: 8}}}}}}}}"))


GROUPS = "results/p1_pretrain/models/groups"


def _resume_batch(workdir) -> int:
    """The batch of the running checkpoint of SR Dense's training group, 0 while there is none
    to read."""
    for path in (workdir / GROUPS / "resume").glob("*.pt"):
        try:
            members = torch.load(path, weights_only=True)["members"]
        except (OSError, RuntimeError, EOFError):  # replaced while we read it
            continue
        if "sr_dense" in members:
            return int(members["sr_dense"]["batch"])
    return 0


def _group_log(workdir):
    """The log of the training group that holds SR Dense."""
    logs = [p for p in (workdir / "results/logs/train_group").glob("*.log")
            if "sr_dense" in p.read_text()]
    assert len(logs) == 1, logs
    return logs[0]


def _start(repo, workdir, *args) -> subprocess.Popen:
    cmd = [*SNAKEMAKE, "--snakefile", str(repo / "Snakefile"), "--directory", str(workdir),
           "--configfile", str(repo / "profiles" / "tiny.yaml"), "--cores", "2", *args]
    # its own process group, so that the kill reaches the job Snakemake runs
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True, env=job_environment())


def _kill_after_checkpoint(process: subprocess.Popen, workdir, timeout_s=600) -> int:
    deadline = time.monotonic() + timeout_s
    while (batch := _resume_batch(workdir)) < 2:
        assert process.poll() is None, "the run ended before its first checkpoint"
        assert time.monotonic() < deadline, "no checkpoint within the timeout"
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGKILL)  # as a lost node or an OOM kill: no clean-up
    process.wait()
    return batch


def _state(path) -> dict:
    return torch.load(path, weights_only=True)


def test_a_killed_training_resumes_from_its_checkpoint_and_ends_as_an_uninterrupted_run(
        repo_copy, tmp_path):
    killed, whole = tmp_path / "killed", tmp_path / "whole"
    batch = _kill_after_checkpoint(_start(repo_copy, killed, MODEL, *LONGER), killed)
    assert batch < N_BATCHES and not (killed / MODEL).exists()

    snakemake(repo_copy, killed, "--unlock", *LONGER)  # SIGKILL leaves Snakemake's lock
    snakemake(repo_copy, killed, MODEL, "--rerun-incomplete", *LONGER)
    snakemake(repo_copy, whole, MODEL, *LONGER)

    log = _group_log(killed).read_text()
    resumed = int(log.split("resumed from ", 1)[1].split(" at batch ", 1)[1].split()[0])
    assert 2 <= resumed < N_BATCHES
    resumed_state, whole_state = _state(killed / MODEL), _state(whole / MODEL)
    assert resumed_state["batch"] == whole_state["batch"] == N_BATCHES
    for name, tensor in whole_state["model"].items():  # bit for bit: same batches, same order
        assert torch.equal(resumed_state["model"][name], tensor), name
    with xr.open_dataset(killed / CURVES) as a, xr.open_dataset(whole / CURVES) as b:
        assert a.sizes["batch"] == N_BATCHES
        # wall_s is the time the batches took, the one curve that is not a result
        assert content_equal(a.load().drop_vars("wall_s"), b.load().drop_vars("wall_s"))


def test_a_second_clone_takes_the_trained_models_from_the_cache(repo_copy, tmp_path,
                                                                monkeypatch):
    cache = tmp_path / "cache"
    cache.mkdir()
    monkeypatch.setenv("SNAKEMAKE_OUTPUT_CACHE", str(cache))
    first, second = tmp_path / "first", tmp_path / "second"
    stored = snakemake(repo_copy, first, MODEL, "--cache")
    assert "to cache" in stored.stdout + stored.stderr

    taken = snakemake(repo_copy, second, MODEL, "--cache")
    assert "from cache" in taken.stdout + taken.stderr
    # it did not train: Snakemake leaves the training job's log empty
    group, = (first / GROUPS).glob("*.pt")
    name = group.relative_to(first)
    assert (second / "results/logs/train_group" / f"{group.stem}.log").read_text() == ""
    # both clones read the one group file the first run stored
    assert (second / name).is_symlink() and (first / name).is_symlink()
    assert (second / name).resolve() == (first / name).resolve()
    assert (second / name).resolve().parent == cache.resolve()
    for path in (MODEL, CURVES):  # and unpack the same model from it
        assert _state(second / MODEL)["batch"] == _state(first / MODEL)["batch"]
        assert (second / path).is_file()
    assert all(torch.equal(t, _state(first / MODEL)["model"][k])
               for k, t in _state(second / MODEL)["model"].items())
