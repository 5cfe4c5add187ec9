"""Fixtures shared by the P2 tests."""

import pytest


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
