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
               lift_height_mm: float, rng, lifted: bool = True, noise: bool = True):
    """Height (mm) and roll (deg) traces of one trial sampled at ``rate_hz``.

    The object rises by a minimum-jerk profile from ``onset_s``; the roll follows a bump that
    peaks at ``peak_deg`` 120 ms after onset and is then corrected. ``noise=False`` leaves out
    the measurement noise (and draws nothing from ``rng``).
    """
    t = np.arange(int(round(duration_s * rate_hz))) / rate_hz
    if lifted:
        height = min_jerk([0.0], [lift_height_mm], t, 0.6, onset_s)[0][:, 0]
    else:
        height = np.zeros_like(t)
    s = t - onset_s
    bump = np.where(s > 0, (s / 0.12) * np.exp(1 - s / 0.12), 0.0) if lifted else 0.0 * s
    roll = peak_deg * bump
    if noise:
        height = height + rng.normal(0.0, 0.05, t.size)
        roll = roll + rng.normal(0.0, 0.1, t.size)
    return t, height, roll


@dataclass(frozen=True)
class StateModel:
    """Lift states drawn from fixed distributions (the recovery design, no per-subject jump).

    A pre/post state is ``floor_deg + Gamma(prepost_shape, prepost_scale)``, a rotation state
    (the first trial after a switch) ``floor_deg + Gamma(rot_shape, rot_scale)``, both in deg
    of the measured state (max |roll| after lift onset). Subject ``i`` adds
    ``subject_offset_deg * q_i`` to all its states (``q_i`` in [0, 1), its place in the
    offsets): within-subject distances, and so the Weibulls, do not change, but the pooled
    pre/post and rotation states overlap more, which lowers their A² (0: no offsets). With
    subject scales (:func:`subject_state_scales`), subject ``i``'s pre/post and rotation gamma
    draws are multiplied by its two scales: subjects differ in how variable their pre/post
    lifts are and in how large their errors after a switch are, and the gamma parameters are
    those whose pooled distances have the target Weibulls.
    """

    floor_deg: float
    prepost_shape: float
    prepost_scale: float
    rot_shape: float
    rot_scale: float
    subject_offset_deg: float = 0.0


def _distance_weibull(x: np.ndarray, y: np.ndarray | None = None) -> np.ndarray:
    """Weibull (shape, scale) of |x - y| elementwise (y None: x against x shifted by one along
    its last axis, so that rows, one per subject, pair only their own states), the maximum
    likelihood fit with location 0 (scipy; the generator sits below the analyses)."""
    import scipy.stats

    d = np.abs(x - (np.roll(x, 1, axis=-1) if y is None else y)).ravel()
    shape, _, scale = scipy.stats.weibull_min.fit(d[d > 0], floc=0.0)
    return np.array([shape, scale])


def _state_a2(prepost: np.ndarray, rot: np.ndarray) -> float:
    """Two-sample Anderson-Darling A² (scipy's standardized midrank statistic, as the P3 state
    test takes it)."""
    import warnings

    from scipy import stats

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*p-value.*", category=UserWarning)
        return float(stats.anderson_ksamp([prepost, rot], variant="midrank").statistic)


def subject_state_scales(n_subjects: int, prepost_sd: float, rot_sd: float,
                         seed: int) -> np.ndarray:
    """Each subject's pre/post and rotation state scales, shape (2, n_subjects).

    Row 0 is ``exp(prepost_sd * z_i)``, row 1 ``exp(rot_sd * z'_i)``; ``z`` and ``z'`` are the
    standard normal quantiles at ``(k + 0.5) / n_subjects``, each in an order of the seed's own
    (so each row's geometric mean is 1 and its log-spread is the sd whatever the draw; sd 0:
    every scale 1).
    """
    from scipy import stats

    for name, sd in (("prepost_scale_sd", prepost_sd), ("rot_scale_sd", rot_sd)):
        if not sd >= 0:
            raise ValueError(f"{name}: expected a value >= 0, got {sd}")
    z = stats.norm.ppf((np.arange(n_subjects) + 0.5) / n_subjects)
    return np.exp(np.array([float(sd) * np.random.default_rng([seed, 4, row]).permutation(z)
                            for row, sd in enumerate((prepost_sd, rot_sd))]))


def _checked_scales(subject_scales, n_subjects: int) -> np.ndarray:
    """``subject_scales`` as a (2, ``n_subjects``) array of positive values (None: all 1)."""
    if subject_scales is None:
        return np.ones((2, n_subjects))
    m = np.asarray(subject_scales, dtype=float)
    if m.shape != (2, n_subjects) or not np.all(m > 0):
        raise ValueError(f"subject_scales: expected (2, {n_subjects}) positive values, got {m}")
    return m


def calibrate_subject_offset(model: StateModel, state_a2: float, subject_q, n_prepost: int,
                             n_rot: int, subject_scales=None, n_repeats: int = 10,
                             seed: int = 0) -> StateModel:
    """``model`` with the subject offset whose pooled pre/post vs rotation A² is ``state_a2``.

    The A² of each candidate offset is the mean over ``n_repeats`` Monte Carlo designs of the
    subjects ``subject_q`` (their places in the offsets, as :func:`simulate_lift_table` draws
    them; ``subject_scales``: their state scales, None for none), ``n_prepost`` pre/post and
    ``n_rot`` rotation states each, from fixed uniforms; the offset is found by Brent's method
    (the A² falls as the offset grows).

    Raises
    ------
    ValueError
        When ``state_a2`` is above the A² without offsets (offsets can only lower it).
    """
    from scipy import optimize, stats

    q = np.asarray(subject_q, dtype=float)
    if not state_a2 > 0 or q.ndim != 1 or q.size < 1 or min(n_prepost, n_rot) < 1:
        raise ValueError(f"state_a2: expected a value > 0, subjects and states, got "
                         f"{state_a2}, {q.size} subjects, {n_prepost}/{n_rot} states")
    m = _checked_scales(subject_scales, q.size)
    u = np.random.default_rng([seed, 1]).uniform(1e-9, 1 - 1e-9,
                                                 (int(n_repeats), q.size, n_prepost + n_rot))
    prepost = model.floor_deg + m[0, :, None] * model.prepost_scale * stats.gamma.ppf(
        u[..., :n_prepost], model.prepost_shape)
    rot = model.floor_deg + m[1, :, None] * model.rot_scale * stats.gamma.ppf(
        u[..., n_prepost:], model.rot_shape)

    def excess(offset):
        shift = offset * q[:, None]
        return np.mean([_state_a2((p + shift).ravel(), (r + shift).ravel())
                        for p, r in zip(prepost, rot)]) - state_a2

    if excess(0.0) < 0:
        raise ValueError(f"state_a2: {state_a2} is above the A² of states without subject "
                         f"offsets ({excess(0.0) + state_a2:.1f}); offsets only lower it")
    top = 10.0 * (model.rot_shape * model.rot_scale + model.prepost_shape * model.prepost_scale)
    while excess(top) > 0:
        top *= 2
    offset = optimize.brentq(excess, 0.0, top, xtol=1e-3)
    return StateModel(model.floor_deg, model.prepost_shape, model.prepost_scale,
                      model.rot_shape, model.rot_scale, float(offset))


def calibrate_state_model(weibull_ideal, weibull_error, floor_deg: float = 1.0,
                          subject_scales=None, n_samples: int = 20_000,
                          seed: int = 0) -> StateModel:
    """The state distributions whose distances have the given Weibulls (location 0).

    The ideal distances are |x - x'| of two pre/post states, the error distances |x - y| of a
    pre/post and a rotation state, both of one subject, pooled over the subjects (as
    :mod:`motorloop.dtdm.states` takes them). The gamma shape and scale of each are found by
    Nelder-Mead on the log-parameters, the Weibull fitted to ``n_samples`` Monte Carlo pairs
    drawn from fixed uniforms (so the objective is smooth and the same seed gives the same
    result), split evenly over the subjects: first the pre/post distribution from
    ``weibull_ideal``, then the rotation distribution from ``weibull_error``.

    Parameters
    ----------
    weibull_ideal, weibull_error : (shape, scale)
        Targets, e.g. the paper's (1.062, 2.047) and (1.504, 4.947) (§3.1).
    floor_deg : float
        Smallest state, >= 0 (keeps every state above the measurement noise).
    subject_scales : array_like, shape (2, n_subjects), optional
        Each subject's pre/post and rotation state scales (:func:`subject_state_scales`); None:
        one subject, scales 1.
    n_samples : int
    seed : int

    Returns
    -------
    StateModel
    """
    from scipy import optimize, stats

    targets = [np.log(np.asarray(w, dtype=float)) for w in (weibull_ideal, weibull_error)]
    if any(t.shape != (2,) or not np.isfinite(t).all() for t in targets):
        raise ValueError("weibull_ideal, weibull_error: expected positive (shape, scale) pairs, "
                         f"got {weibull_ideal}, {weibull_error}")
    if not floor_deg >= 0:
        raise ValueError(f"floor_deg: expected a value >= 0, got {floor_deg}")
    m = _checked_scales(subject_scales,
                        1 if subject_scales is None else np.shape(subject_scales)[-1])
    n_subjects = m.shape[1]
    u = np.random.default_rng(seed).uniform(
        1e-9, 1 - 1e-9, (2, n_subjects, max(2, int(n_samples) // n_subjects)))

    def draw(log_params, row):  # row 0: pre/post states, 1: rotation states; one subject a row
        k, theta = np.exp(log_params)
        return floor_deg + m[row][:, None] * theta * stats.gamma.ppf(u[row], k)

    def solve(loss, start):
        return optimize.minimize(loss, start, method="Nelder-Mead",
                                 options={"xatol": 1e-4, "fatol": 1e-10, "maxiter": 1000}).x

    def reached(name, distances_weibull, target):
        # a spread of subject scales too wide for the target (the pooled distances of scaled
        # gamma states are more spread than any one subject's) leaves the solver far off it
        if np.max(np.abs(np.log(distances_weibull) - target)) > 0.02:
            raise ValueError(f"{name}: no gamma states reach (shape, scale) "
                             f"{np.round(np.exp(target), 3).tolist()} with these subject "
                             f"scales (closest {np.round(distances_weibull, 3).tolist()}); a "
                             f"smaller prepost_scale_sd or rot_scale_sd can")

    ideal = solve(lambda lp: np.sum((np.log(_distance_weibull(draw(lp, 0))) - targets[0]) ** 2),
                  np.array([0.0, targets[0][1]]))
    x = draw(ideal, 0)
    reached("weibull_ideal", _distance_weibull(x), targets[0])
    rot = solve(lambda lp: np.sum((np.log(_distance_weibull(x, draw(lp, 1))) - targets[1]) ** 2),
                np.array([np.log(2.0), targets[1][1] - np.log(2.0)]))
    reached("weibull_error", _distance_weibull(x, draw(rot, 1)), targets[1])
    return StateModel(float(floor_deg), *map(float, np.exp(ideal)), *map(float, np.exp(rot)))


def measured_gain(onset_s: float, params: dict) -> float:
    """Measured state of a noise-free trial whose roll bump peaks at 1 deg.

    What the P3 pipeline sees (max |roll| of the filtered trace after the detected lift onset,
    the paper's criteria of `motorloop.preprocess.kinematics.LiftCriteria` at
    ``params["rate_hz"]``) per deg of ``peak_deg``.
    """
    from motorloop.preprocess.kinematics import LiftCriteria, lift_state

    _, height, roll = lift_trace(1.0, onset_s, params["trial_duration_s"], params["rate_hz"],
                                 params["lift_height_mm"], None, noise=False)
    return float(lift_state(height, roll, LiftCriteria(fs=params["rate_hz"])).state_deg)


def _state_model_peaks(model: StateModel, trial_index: np.ndarray, rng,
                       offset_q: float = 0.0, scales=(1.0, 1.0)) -> np.ndarray:
    """Signed target states (deg) of one run's trials under ``model`` (a subject at
    ``offset_q`` of the offsets, with pre/post and rotation scales ``scales``)."""
    rot = trial_index % SWITCH_EVERY == 0
    side = np.where((trial_index // SWITCH_EVERY) % 2 == 0, 1.0, -1.0)
    state = np.where(rot, scales[1] * rng.gamma(model.rot_shape, model.rot_scale,
                                                trial_index.size),
                     scales[0] * rng.gamma(model.prepost_shape, model.prepost_scale,
                                           trial_index.size))
    return side * (model.floor_deg + model.subject_offset_deg * offset_q + state)


def analysed_state_counts(trials_per_run: int, n_runs: int) -> tuple[int, int]:
    """Pre/post and rotation states of one subject that the P3 conditions analyse: per block of
    20 trials, trials 2-10 and 12-20 are pre/post, trial 11 (the switch) rotation, trial 1 none
    (config dtdm.conditions)."""
    tib = np.arange(trials_per_run) % TRIALS_PER_BLOCK + 1
    return int(n_runs * np.sum(tib != 1) - n_runs * np.sum(tib == 11)), int(
        n_runs * np.sum(tib == 11))


def simulate_lift_table(subjects: list[SubjectAdaptation], n_runs: int, trials_per_run: int,
                        params: dict, seed: int) -> pd.DataFrame:
    """Tidy table ``subject, run, block, trial, trial_in_block, weight_side, grasp, time,
    height_mm, roll_deg`` of every trial's traces.

    With ``params["state_model"]`` set (``weibull_ideal``, ``weibull_error``, ``floor_deg``:
    the recovery design), every subject's states are drawn from the distributions of
    :func:`calibrate_state_model` instead of its adaptation, and each trial's roll peak is
    scaled by :func:`measured_gain` so that the measured state is the drawn one. With its
    ``state_a2`` too, the subjects' states are offset (:func:`calibrate_subject_offset`, on
    the states the conditions analyse, :func:`analysed_state_counts`, less the no-lift
    fraction) so that the pooled pre/post vs rotation A² is ``state_a2``. With its
    ``prepost_scale_sd`` and ``rot_scale_sd``, each subject's pre/post and rotation states have
    scales of their own (:func:`subject_state_scales`), and the calibrations draw with them.
    """
    rng = np.random.default_rng(seed)
    spec = params.get("state_model")
    scales = None if spec is None else subject_state_scales(
        len(subjects), spec.get("prepost_scale_sd", 0.0), spec.get("rot_scale_sd", 0.0), seed)
    model = None if spec is None else calibrate_state_model(
        spec["weibull_ideal"], spec["weibull_error"], spec["floor_deg"], scales, seed=seed)
    offset_q = np.zeros(len(subjects))
    if spec is not None and spec.get("state_a2") is not None:
        # the subjects' places in the offsets: evenly spread, in an order of their own seed
        offset_q = np.random.default_rng([seed, 2]).permutation(len(subjects)) / len(subjects)
        n_prepost, n_rot = analysed_state_counts(trials_per_run, n_runs)
        keep = 1.0 - params["no_lift_fraction"]
        model = calibrate_subject_offset(model, spec["state_a2"], offset_q,
                                         max(1, round(keep * n_prepost)),
                                         max(1, round(keep * n_rot)), scales, seed=seed)
    frames = []
    trial_index = np.arange(trials_per_run)
    for s, subject in enumerate(subjects):
        for run in range(1, n_runs + 1):
            peaks = (peak_roll(subject, trial_index, rng) if model is None
                     else _state_model_peaks(model, trial_index, rng, offset_q[s], scales[:, s]))
            lifted = rng.random(trials_per_run) >= params["no_lift_fraction"]
            for i in trial_index:
                onset = rng.uniform(*params["lift_onset_s"])
                peak = peaks[i] if model is None else peaks[i] / measured_gain(onset, params)
                t, height, roll = lift_trace(peak, onset, params["trial_duration_s"],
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
