"""Synthetic object-lift kinematics (P3) and the per-subject adaptation that drives them.

Every 10 trials the object's centre of mass is rotated by 180 deg; the roll at lift onset jumps by a
subject-specific amount and is corrected over the following trials with a subject-specific time
constant. The same per-subject jump drives the synthetic BOLD betas (:mod:`motorloop.synth.betas`),
so the relation between behavioural error and neural deviation has a known ground truth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from motorloop.tasks.minjerk import min_jerk

TRIALS_PER_BLOCK = 20
SWITCH_EVERY = 10  # trials between centre-of-mass rotations


@dataclass(frozen=True)
class SubjectAdaptation:
    """Ground truth of one subject: roll jump at a COM switch (deg) and its decay (trials)."""

    jump_deg: float
    decay_trials: float
    baseline_deg: float


def draw_subjects(n_subjects: int, seed: int, jump_deg=(8.0, 30.0), decay_trials=(0.5, 1.5),
                  baseline_deg=(1.0, 2.5)) -> list[SubjectAdaptation]:
    """Draw per-subject adaptation parameters uniformly from the given ranges."""
    if n_subjects < 1:
        raise ValueError(f"n_subjects must be >= 1, got {n_subjects}")
    rng = np.random.default_rng(seed)
    return [SubjectAdaptation(float(rng.uniform(*jump_deg)), float(rng.uniform(*decay_trials)),
                              float(rng.uniform(*baseline_deg))) for _ in range(n_subjects)]


def peak_roll(subject: SubjectAdaptation, trial_index: np.ndarray, rng) -> np.ndarray:
    """Signed peak roll (deg) of each trial (0-based index within the run)."""
    since_switch = trial_index % SWITCH_EVERY
    side = np.where((trial_index // SWITCH_EVERY) % 2 == 0, 1.0, -1.0)
    error = subject.jump_deg * np.exp(-since_switch / subject.decay_trials)
    noise = np.abs(rng.normal(0.0, subject.baseline_deg, trial_index.size))
    return side * (error + noise)


def lift_trace(peak_deg: float, onset_s: float, duration_s: float, rate_hz: float,
               lift_height_mm: float, rng, lifted: bool = True):
    """Height (mm) and roll (deg) traces of one trial sampled at ``rate_hz``.

    The object rises by a minimum-jerk profile from ``onset_s``; the roll follows a bump that
    peaks at ``peak_deg`` 120 ms after onset and is then corrected.
    """
    t = np.arange(int(round(duration_s * rate_hz))) / rate_hz
    if lifted:
        height = min_jerk([0.0], [lift_height_mm], t, 0.6, onset_s)[0][:, 0]
    else:
        height = np.zeros_like(t)
    s = t - onset_s
    bump = np.where(s > 0, (s / 0.12) * np.exp(1 - s / 0.12), 0.0) if lifted else 0.0 * s
    roll = peak_deg * bump
    height = height + rng.normal(0.0, 0.05, t.size)
    roll = roll + rng.normal(0.0, 0.1, t.size)
    return t, height, roll


def simulate_lift_table(subjects: list[SubjectAdaptation], n_runs: int, trials_per_run: int,
                        params: dict, seed: int) -> pd.DataFrame:
    """Tidy table ``subject, run, block, trial, trial_in_block, weight_side, grasp, time,
    height_mm, roll_deg`` of every trial's traces."""
    rng = np.random.default_rng(seed)
    frames = []
    trial_index = np.arange(trials_per_run)
    for s, subject in enumerate(subjects):
        for run in range(1, n_runs + 1):
            peaks = peak_roll(subject, trial_index, rng)
            lifted = rng.random(trials_per_run) >= params["no_lift_fraction"]
            for i in trial_index:
                onset = rng.uniform(*params["lift_onset_s"])
                t, height, roll = lift_trace(peaks[i], onset, params["trial_duration_s"],
                                             params["rate_hz"], params["lift_height_mm"], rng,
                                             lifted=bool(lifted[i]))
                frames.append(pd.DataFrame({
                    "subject": f"sub-{s + 1:02d}", "run": run,
                    "block": i // TRIALS_PER_BLOCK + 1, "trial": i + 1,
                    "trial_in_block": i % TRIALS_PER_BLOCK + 1,
                    "weight_side": "left" if (i // SWITCH_EVERY) % 2 == 0 else "right",
                    "grasp": "unconstrained", "time": t, "height_mm": height, "roll_deg": roll,
                }))
    return pd.concat(frames, ignore_index=True)
