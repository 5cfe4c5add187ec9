"""The tiny run is made by one pytest-xdist worker per session (tests/conftest.py groups its
readers); a second worker that asks for it fails instead of making a second run."""

import pytest
from tests.workflow.conftest import _claim_the_tiny_run


class _Factory:
    """The part of pytest's tmp_path_factory that the claim reads: a worker's base folder."""

    def __init__(self, session, worker):
        self._base = session / f"popen-{worker}"
        self._base.mkdir(exist_ok=True)

    def getbasetemp(self):
        return self._base


def test_the_first_worker_claims_the_tiny_run_and_a_second_one_fails(tmp_path, monkeypatch):
    monkeypatch.setenv("PYTEST_XDIST_WORKER", "gw0")
    _claim_the_tiny_run(_Factory(tmp_path, "gw0"))
    assert (tmp_path / "tiny_run_worker").read_text() == "gw0"
    monkeypatch.setenv("PYTEST_XDIST_WORKER", "gw1")
    with pytest.raises(pytest.fail.Exception, match="worker gw1 .* worker gw0 makes"):
        _claim_the_tiny_run(_Factory(tmp_path, "gw1"))


def test_without_xdist_nothing_is_claimed(tmp_path, monkeypatch):
    monkeypatch.delenv("PYTEST_XDIST_WORKER", raising=False)
    _claim_the_tiny_run(_Factory(tmp_path, "main"))
    assert not (tmp_path / "tiny_run_worker").exists()
