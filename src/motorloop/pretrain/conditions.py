"""The reach conditions of P1's tasks (P1 §2.2, Table 2) from the ``pretrain.tasks`` config block.

Training draws batches from :func:`training_sampler`; evaluation and the activity compared with
the monkeys use the test sets of :func:`evaluation_conditions`. A layout that the task builders
refuse (a target out of reach, say) is one config error naming the block.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

import numpy as np

from motorloop.errors import InputError
from motorloop.pretrain.registry import ModelSpec
from motorloop.tasks.reaching import (
    Conditions,
    ReachBatch,
    Timing,
    cartesian_grid_conditions,
    center_out_conditions,
    double_reach_conditions,
    double_reach_turn_conditions,
    grid_conditions,
    make_batch,
    random_conditions,
    rtt_conditions,
)

# RTT has no delay: the next target appears when the current one is reached
NO_DELAY_S = (0.0, 0.0)


@contextlib.contextmanager
def layout_error(key: str) -> Iterator[None]:
    """Turn a task builder's ``ValueError`` (e.g. targets out of reach) into one config error.

    Parameters
    ----------
    key : str
        The config key the message names, e.g. ``pretrain.tasks.co_single``.

    Raises
    ------
    InputError
        ``config: <key>: <the builder's message>``; an ``InputError`` passes unchanged.
    """
    try:
        yield
    except InputError:
        raise
    except ValueError as exc:
        raise InputError("config", key, str(exc)) from exc


def _rings(layout: dict) -> dict:
    """The rings of a centre-out or double-reach block: centres, radii, reach duration."""
    return {"centres_joint_deg": [tuple(c) for c in layout["centres_joint_deg"]],
            "radii": tuple(layout["radii_m"]), "reach_duration_s": layout["reach_s"]}


def co_conditions(layout: dict, key: str = "pretrain.tasks.co_single") -> Conditions:
    """Centre-out reaches of a ``pretrain.tasks.co_*`` block (rings around each centre).

    Parameters
    ----------
    layout : dict
        ``centres_joint_deg``, ``radii_m``, ``n_directions``, ``reach_s``.
    key : str
        The block's config key, named by a layout error.
    """
    with layout_error(key):
        return center_out_conditions(n_directions=layout["n_directions"], **_rings(layout))


def dr_conditions(layout: dict, key: str) -> Conditions:
    """Double reaches of a ``pretrain.tasks.dr_*`` block (two targets per trial).

    Parameters
    ----------
    layout : dict
        ``centres_joint_deg``, ``radii_m``, ``angle_intervals_deg``, ``reach_s``.
    key : str
        The block's config key, named by a layout error.
    """
    with layout_error(key):
        return double_reach_conditions(
            angle_intervals_deg=tuple(layout["angle_intervals_deg"]), **_rings(layout))


def joint_grid_conditions(tasks: dict, density: str, dt: float) -> Conditions:
    """The SR task: point-to-point reaches between the points of a joint-space grid.

    Parameters
    ----------
    tasks : dict
        ``pretrain.tasks`` (or the part of it a model reads): ``densities`` (grid spacing in degrees by
        density name), ``speeds_m_s``, ``distance_range_m``, ``shoulder_range_deg``,
        ``elbow_range_deg``.
    density : str
        A key of ``tasks["densities"]``.
    dt : float
        Time step (s) of the reach durations.
    """
    with layout_error("pretrain.tasks.densities"):
        return grid_conditions(tasks["densities"][density], speeds=tuple(tasks["speeds_m_s"]),
                               distance_range=tuple(tasks["distance_range_m"]),
                               shoulder_range_deg=tuple(tasks["shoulder_range_deg"]),
                               elbow_range_deg=tuple(tasks["elbow_range_deg"]), dt=dt)


def trial_timing(timing: dict, dt: float, delay: tuple[float, float] | None = None,
                 gap_s: float = 0.0) -> Timing:
    """The trial timing of a ``timing`` block (``target_on_s``, ``delay_s``, ``hold_s``).

    Parameters
    ----------
    delay : (float, float), optional
        Replaces the block's ``delay_s`` range.
    gap_s : float
        Pause between the reaches of a sequence.
    """
    return Timing(dt=dt, target_on_s=tuple(timing["target_on_s"]),
                  delay_s=tuple(timing["delay_s"] if delay is None else delay),
                  gap_s=gap_s, hold_s=timing["hold_s"])


def _rtt_sequences(n: int, rng: np.random.Generator, rtt: dict, dt: float) -> Conditions:
    """``n`` random target touch sequences of a ``pretrain.tasks.rtt`` block."""
    return rtt_conditions(n, rng, n_targets=rtt["n_targets"],
                          distance_range=tuple(rtt["distance_range_m"]), speed=rtt["speed_m_s"],
                          dt=dt)


def _rtt_timing(timing: dict, rtt: dict, dt: float) -> Timing:
    return trial_timing(timing, dt, delay=NO_DELAY_S, gap_s=rtt["gap_s"])


def training_sampler(spec: ModelSpec, tasks: dict, block: dict,
                     dt: float) -> Callable[[np.random.Generator], ReachBatch]:
    """``sample_batch(rng)`` of a model's training task (P1 §2.2, Table 2).

    Parameters
    ----------
    spec : ModelSpec
        The model: its ``task`` (and ``density`` for the grid) picks the conditions.
    tasks : dict
        ``pretrain.tasks`` (or :func:`motorloop.pretrain.registry.task_settings` of the model).
    block : dict
        The task's ``pretrain.training.tasks`` block: ``batch_size`` (None: every condition, in order,
        once per batch; for RTT one fresh sequence).
    dt : float
        Model time step (s).

    Returns
    -------
    callable
        ``sample_batch(rng) -> ReachBatch``. RTT draws fresh sequences each batch; the other
        tasks draw ``batch_size`` of their fixed conditions, a ``catch_fraction`` of them catch
        trials (none for DR).
    """
    size = block["batch_size"]
    if spec.task == "rtt":
        rtt = tasks["rtt"]
        timing = _rtt_timing(tasks["timing"], rtt, dt)
        n = size or 1

        def sample(rng):
            return make_batch(_rtt_sequences(n, rng, rtt, dt), timing, rng)
        return sample
    if spec.task == "grid":
        conditions = joint_grid_conditions(tasks, spec.density, dt)
        catch = tasks["catch_fraction"]
    elif spec.task.startswith("co"):
        conditions = co_conditions(tasks[spec.task], f"pretrain.tasks.{spec.task}")
        catch = tasks["catch_fraction"]
    else:
        conditions, catch = dr_conditions(tasks[spec.task], f"pretrain.tasks.{spec.task}"), 0.0
    timing = trial_timing(tasks["timing"], dt)

    def sample(rng):
        index = None if size is None else rng.integers(0, len(conditions), size)
        return make_batch(conditions, timing, rng, index=index, catch_fraction=catch)
    return sample


def evaluation_conditions(name: str, tasks: dict, evaluation: dict, dt: float, seed: int,
                    timing_block: dict) -> tuple[Conditions, Timing]:
    """The conditions and timing of one test set (P1 §3.1), drawn with ``seed`` where random.

    Parameters
    ----------
    name : str
        ``grid`` (the dense joint grid), ``cartesian``, ``random`` (random point pairs), ``co``
        (centre-out, ``pretrain.tasks.co_single``), ``dr`` (the recorded double reaches, a turn
        of ``pretrain.evaluation.dr_conditions``), ``dr_single`` or ``dr_multi`` (a DR model's
        training layout, ``pretrain.tasks.dr_*``) or ``rtt``.
    tasks : dict
        ``pretrain.tasks`` (or :func:`motorloop.pretrain.registry.evaluation_settings` of the model).
    evaluation : dict
        ``pretrain.evaluation``: ``cartesian_spacing_m``, ``n_random``, ``dr_conditions``,
        ``rtt_sequences``.
    dt : float
        Model time step (s).
    seed : int
        Seed of the random test sets (``random``, ``rtt``).
    timing_block : dict
        The ``timing`` block of the trials (training or recording timing).

    Raises
    ------
    ValueError
        For an unknown test set.
    """
    timing = trial_timing(timing_block, dt)
    rng = np.random.default_rng(seed)
    if name in ("cartesian", "random"):
        pairs = {"speeds": tuple(tasks["speeds_m_s"]),
                 "distance_range": tuple(tasks["distance_range_m"]), "dt": dt}
    if name == "grid":
        return joint_grid_conditions(tasks, "dense", dt), timing
    if name == "cartesian":
        return cartesian_grid_conditions(evaluation["cartesian_spacing_m"], **pairs), timing
    if name == "random":
        return random_conditions(evaluation["n_random"], rng, **pairs), timing
    if name == "co":
        return co_conditions(tasks["co_single"]), timing
    if name in ("dr_single", "dr_multi"):  # a DR model's own training layout
        return dr_conditions(tasks[name], f"pretrain.tasks.{name}"), timing
    if name == "dr":
        d = evaluation["dr_conditions"]
        with layout_error("pretrain.evaluation.dr_conditions"):
            return double_reach_turn_conditions(
                tuple(d["centre_joint_deg"]), d["radius_m"], d["n_directions"],
                tuple(d["separations_deg"]), d["reach_s"]), timing
    if name == "rtt":
        rtt = tasks["rtt"]
        return (_rtt_sequences(evaluation["rtt_sequences"], rng, rtt, dt),
                _rtt_timing(timing_block, rtt, dt))
    raise ValueError(f"unknown test set {name!r}")
