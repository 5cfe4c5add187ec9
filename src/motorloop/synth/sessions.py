"""Synthetic recording sessions of the four tasks, with their ground truth.

Each task function lays out the trials (event times, reach targets); :func:`simulate_session` turns
that layout into hand kinematics at 1 kHz, latent states, rates and Poisson spikes. Positions are
in mm and times in s, as in the Neural Latents Benchmark files.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from motorloop.synth.population import SPIKE_DT, LatentDynamics, Population, poisson_spike_times
from motorloop.tasks.minjerk import min_jerk

BEHAVIOR_RATE_HZ = 1000.0
TASKS = ("co", "rtt", "dr", "cycling")


@dataclass
class Reach:
    """One reach of a trial: target shown at ``target_time``, movement from ``move_time``."""

    start: np.ndarray
    end: np.ndarray
    target_time: float
    move_time: float
    duration: float

    @property
    def angle(self) -> float:
        delta = self.end - self.start
        return float(np.arctan2(delta[1], delta[0]))


@dataclass
class TrialLayout:
    """Timing and content of one trial before simulation."""

    start_time: float
    stop_time: float
    columns: dict
    reaches: list[Reach] = field(default_factory=list)
    cycling: dict | None = None


@dataclass
class SessionData:
    """A simulated session in memory, ready to be written as NWB."""

    name: str
    task: str
    subject: str
    trials: pd.DataFrame
    spike_times: list[np.ndarray]
    behavior: dict[str, np.ndarray]
    behavior_units: dict[str, str]
    truth: dict


def _timing(rng, p, start):
    target_on = start + p["pre_s"]
    go_cue = target_on + rng.uniform(*p["delay_s"])
    move = go_cue + rng.uniform(*p["reaction_s"])
    return target_on, go_cue, move


def layout_co(n_trials: int, rng: np.random.Generator, p: dict) -> list[TrialLayout]:
    """Delayed center-out reaches to ``n_targets`` targets at ``radius_mm``."""
    trials, start = [], 0.0
    angles = 2 * np.pi * np.arange(p["n_targets"]) / p["n_targets"]
    for i in range(n_trials):
        target = i % p["n_targets"]
        end = p["radius_mm"] * np.array([np.cos(angles[target]), np.sin(angles[target])])
        target_on, go_cue, move = _timing(rng, p, start)
        stop = move + p["post_s"]
        reach = Reach(np.zeros(2), end, target_on, move, p["reach_s"])
        columns = dict(
            target_on_time=target_on, go_cue_time=go_cue, move_onset_time=move,
            trial_type=target, target_pos=end[None, :],
        )
        trials.append(TrialLayout(start, stop, columns, [reach]))
        start = stop
    return trials


def layout_dr(n_trials: int, rng: np.random.Generator, p: dict) -> list[TrialLayout]:
    """Double reaches: both targets shown together, two reaches after the GO cue.

    The configurations cross ``n_directions`` first-reach directions with the angular separations
    of the second reach (``separations_deg``), e.g. 8 x 2 = 16.
    """
    trials, start = [], 0.0
    n_dir, seps = p["n_directions"], np.deg2rad(p["separations_deg"])
    n_configs = n_dir * len(seps)
    for i in range(n_trials):
        config = i % n_configs
        a1 = 2 * np.pi * (config % n_dir) / n_dir
        a2 = a1 + seps[config // n_dir]
        t1 = p["radius_mm"] * np.array([np.cos(a1), np.sin(a1)])
        t2 = t1 + p["radius_mm"] * np.array([np.cos(a2), np.sin(a2)])
        target_on, go_cue, move1 = _timing(rng, p, start)
        move2 = move1 + p["reach_s"] + rng.uniform(*p["pause_s"])
        stop = move2 + p["post_s"]
        reaches = [Reach(np.zeros(2), t1, target_on, move1, p["reach_s"]),
                   Reach(t1, t2, target_on, move2, p["reach_s"])]
        columns = dict(
            target_on_time=target_on, go_cue_time=go_cue, move_onset_time=move1,
            second_move_onset_time=move2, trial_type=config, target_pos=np.stack([t1, t2]),
        )
        trials.append(TrialLayout(start, stop, columns, reaches))
        start = stop
    return trials


def layout_rtt(n_trials: int, rng: np.random.Generator, p: dict) -> list[TrialLayout]:
    """Random target touch: each target appears when the previous one is reached."""
    trials, start = [], 0.0
    half = p["workspace_mm"] / 2
    for _ in range(n_trials):
        n_reaches = int(rng.choice(p["reaches_per_trial"], p=p["reaches_probability"]))
        position, t, reaches = np.zeros(2), start + p["pre_s"], []
        for _ in range(n_reaches):
            while True:  # rejection sampling keeps targets inside the workspace
                angle = rng.uniform(0, 2 * np.pi)
                dist = rng.uniform(*p["target_distance_mm"])
                end = position + dist * np.array([np.cos(angle), np.sin(angle)])
                if np.all(np.abs(end) <= half):
                    break
            move = t + rng.uniform(*p["reaction_s"])
            reaches.append(Reach(position, end, t, move, p["reach_s"]))
            position, t = end, move + p["reach_s"]
        stop = t + p["post_s"]
        columns = dict(
            move_onset_time=reaches[0].move_time, trial_type=0,
            target_pos=np.stack([r.end for r in reaches]),
            reach_onset_times=np.array([r.move_time for r in reaches]),
        )
        trials.append(TrialLayout(start, stop, columns, reaches))
        start = stop
    return trials


def layout_cycling(n_trials: int, rng: np.random.Generator, p: dict) -> list[TrialLayout]:
    """Cycling at ``len(speeds_hz)`` speeds for a fixed duration, hand on a circle."""
    trials, start = [], 0.0
    speeds = np.asarray(p["speeds_hz"], dtype=float)
    for i in range(n_trials):
        speed = i % speeds.size
        move = start + p["pre_s"] + rng.uniform(*p["reaction_s"])
        stop = move + p["cycle_duration_s"] + p["post_s"]
        columns = dict(move_onset_time=move, trial_type=speed, target_pos=np.zeros((1, 2)))
        cycling = dict(freq=speeds[speed], speed=speed / max(speeds.size - 1, 1),
                       move_time=move, duration=p["cycle_duration_s"])
        trials.append(TrialLayout(start, stop, columns, cycling=cycling))
        start = stop
    return trials


LAYOUTS = {"co": layout_co, "rtt": layout_rtt, "dr": layout_dr, "cycling": layout_cycling}


def _kinematics(trial: TrialLayout, t: np.ndarray, radius_mm: float):
    if trial.cycling is not None:
        c = trial.cycling
        s = np.clip(t - c["move_time"], 0.0, c["duration"])
        phase = 2 * np.pi * c["freq"] * s
        pos = radius_mm * np.stack([np.cos(phase) - 1.0, np.sin(phase)], axis=-1)
        vel = radius_mm * 2 * np.pi * c["freq"] * np.stack([-np.sin(phase), np.cos(phase)], -1)
        vel *= ((t >= c["move_time"]) & (t < c["move_time"] + c["duration"]))[:, None]
        return pos, vel
    pos = np.tile(trial.reaches[0].start, (t.size, 1))
    vel = np.zeros_like(pos)
    for reach in trial.reaches:
        p, v = min_jerk(reach.start, reach.end, t, reach.duration, reach.move_time)
        pos += p - reach.start
        vel += v
    return pos, vel


def _emg(trial: TrialLayout, t: np.ndarray, n_muscles: int) -> np.ndarray:
    """Rectified cosine bursts, one phase per muscle, growing with speed."""
    c = trial.cycling
    s = t - c["move_time"]
    moving = ((s >= 0) & (s < c["duration"])).astype(float)
    phases = 2 * np.pi * np.arange(n_muscles) / n_muscles
    drive = np.cos(2 * np.pi * c["freq"] * s[:, None] - phases)
    return (0.05 + (0.5 + 0.5 * c["speed"]) * np.clip(drive, 0, None) * moving[:, None])


def simulate_session(
    name: str, task: str, subject: str, n_trials: int, n_units: int, params: dict, seed: int
) -> SessionData:
    """Simulate one session of ``task`` with its ground truth.

    Parameters
    ----------
    name, subject : str
        Session and subject identifiers written into the file.
    task : {"co", "rtt", "dr", "cycling"}
    n_trials, n_units : int
        Counts; each must be >= 1.
    params : dict
        Task layout parameters (see ``config.yaml`` ``synth.tasks``) plus ``latent`` and
        ``population`` sub-mappings.
    seed : int
        Seeds every draw of the session.
    """
    if task not in LAYOUTS:
        raise ValueError(f"task must be one of {TASKS}, got {task!r}")
    if n_trials < 1:
        raise ValueError(f"n_trials must be >= 1, got {n_trials}")
    rng = np.random.default_rng(seed)
    dynamics = LatentDynamics(**{k: tuple(v) if isinstance(v, list) else v
                                 for k, v in params["latent"].items()})
    population = Population.draw(n_units, dynamics.n_latents, rng, **params["population"])
    layout = LAYOUTS[task](n_trials, rng, params)

    spikes_per_trial, positions, velocities, emgs = [], [], [], []
    for trial in layout:
        # floor, not round: every spike of a trial must fall before the next trial starts
        n_samples = int(np.floor((trial.stop_time - trial.start_time) / SPIKE_DT))
        t = trial.start_time + SPIKE_DT * np.arange(n_samples)
        if trial.cycling is not None:
            c = trial.cycling
            z = dynamics.cycling_latents(t, c["move_time"], c["duration"], c["freq"], c["speed"])
            emgs.append(_emg(trial, t, params["n_muscles"]))
        else:
            z = sum(dynamics.event_latents(t, r.target_time, r.move_time, r.angle)
                    for r in trial.reaches)
        spikes_per_trial.append(poisson_spike_times(population.rates(z), t[0], rng))
        pos, vel = _kinematics(trial, t, params.get("radius_mm", 0.0))
        positions.append(pos)
        velocities.append(vel)

    spike_times = [np.concatenate([trial[u] for trial in spikes_per_trial])
                   for u in range(n_units)]
    trials = pd.DataFrame(
        [dict(start_time=tr.start_time, stop_time=tr.stop_time, **tr.columns) for tr in layout]
    )
    trials["success"] = True
    trials["split"] = np.where(rng.random(len(trials)) < 0.8, "train", "val")
    hand_pos = np.concatenate(positions).astype(np.float32)
    behavior = {"hand_pos": hand_pos, "hand_vel": np.concatenate(velocities).astype(np.float32),
                "cursor_pos": hand_pos}
    units = {"hand_pos": "mm", "hand_vel": "mm/s", "cursor_pos": "mm"}
    if emgs:
        behavior["emg"] = np.concatenate(emgs).astype(np.float32)
        units["emg"] = "a.u."
    truth = dict(
        task=task,
        rotation_hz=list(dynamics.rotation_hz),
        n_conditions=int(trials["trial_type"].nunique()),
        n_units=n_units,
        n_low_rate_units=population.n_low_rate,
        n_trials=n_trials,
    )
    return SessionData(name, task, subject, trials, spike_times, behavior, units, truth)
