"""Shared fixtures: small built-in sessions written in the real formats."""

from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
# pytest-xdist (one worker per core, pyproject.toml) sends each group of tests to one worker, and
# a worker makes its own copy of every session and module fixture. So each test module is one
# group, and every test that reads the tiny run (tests/workflow/conftest.py) is in one more, so
# that one worker makes the run once and the tests that read it follow. The hook adds the group
# to the tests that request the run as a fixture; a module that reaches it through
# request.getfixturevalue adds it itself.
TINY_RUN_GROUP = pytest.mark.xdist_group("tiny_run")


def pytest_collection_modifyitems(items):
    for item in items:
        if {"tiny_run", "tiny_run_native"} & set(item.fixturenames):
            item.add_marker(TINY_RUN_GROUP)
        elif item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::")[0]))


@pytest.fixture(scope="session")
def config():
    """The default configuration (config.yaml) as a dict."""
    return yaml.safe_load((ROOT / "config.yaml").read_text())


def task_params(config, task):
    """Layout + latent + population parameters of a task, as ``simulate_session`` takes them."""
    synth = config["synth"]
    return dict(synth["layouts"][task], latent=synth["latent"], population=synth["population"])


@pytest.fixture(scope="session")
def co_session(config):
    from motorloop.synth.sessions import simulate_session

    return simulate_session("C_co_1", "co", "C", 80, 40, task_params(config, "co"), seed=7)


@pytest.fixture(scope="session")
def co_nwb(co_session, tmp_path_factory):
    from motorloop.synth.nwb import write_session_nwb

    return write_session_nwb(co_session, tmp_path_factory.mktemp("nwb") / "C_co_1.nwb", seed=7)


@pytest.fixture(scope="session", autouse=True)
def one_torch_thread():
    """Torch on one thread, as every rule runs it (``run_step`` gives it the rule's threads, 1):
    a fixed count keeps its reductions in one order, so tests and workflow outputs agree."""
    import torch

    torch.set_num_threads(1)


@pytest.fixture(scope="session", autouse=True)
def one_blas_thread():
    """BLAS and OpenMP on one thread, as every rule runs them: the test workers (pytest-xdist,
    one per core) would otherwise each start a pool as large as the machine, and oversubscribed
    cores slow BLAS down many times."""
    import scipy.linalg  # noqa: F401  (loads scipy's own BLAS, so that the limit covers it)
    import sklearn.utils  # noqa: F401  (loads OpenMP)
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        yield


class TrainingKilled(Exception):
    """Raised inside a SAC round: stands in for a job killed mid-training."""


class _SACKiller:
    error = TrainingKilled

    def __init__(self, monkeypatch):
        from motorloop.train import sac

        self._sac, self._real, self._monkeypatch = sac, sac.train, monkeypatch

    def at(self, round_index: int) -> None:
        """From now on ``sac.train`` raises :class:`TrainingKilled` in round ``round_index``
        (0-based), after that round's work and before its checkpoint."""
        real = self._real

        def killed(*args, **kwargs):
            def kill(r, record):
                if r == round_index:
                    raise TrainingKilled
            return real(*args, on_round=kill, **kwargs)

        self._monkeypatch.setattr(self._sac, "train", killed)

    def off(self) -> None:
        """Training runs to its end again."""
        self._monkeypatch.setattr(self._sac, "train", self._real)


@pytest.fixture
def kill_sac_training(monkeypatch):
    """Kill SAC training in a given round (``.at(r)``; it raises ``.error``) and let it run again
    (``.off()``)."""
    return _SACKiller(monkeypatch)
