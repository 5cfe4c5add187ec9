"""What a trained P1 model does: its reaches on its test sets (P1 §3.1) and its RNN activity on
the recorded task, in the recordings' schema, for the comparisons with the monkeys."""

from __future__ import annotations

import logging
from collections.abc import Mapping

import xarray as xr

from motorloop.models.controller import Controller
from motorloop.pretrain.conditions import evaluation_conditions
from motorloop.pretrain.registry import ModelSpec, own_test_set
from motorloop.pretrain.similarity import check_activity
from motorloop.train.evaluate import activity, behaviour

log = logging.getLogger("motorloop")


def behaviour_on_test_sets(controller: Controller, spec: ModelSpec, test_sets: Mapping[str, int],
                           tasks: dict, evaluation: dict, dt: float) -> xr.Dataset:
    """Noise-free reaches on each test set: endpoint error, tracking, paths.

    The trials have the training timing (``tasks["timing"]``), so the endpoint error is the
    distance during the hold the model was trained for.

    Parameters
    ----------
    controller : Controller
        The trained model.
    spec : ModelSpec
        Its name, family and task, kept as attributes.
    test_sets : mapping
        Test set name (:func:`motorloop.pretrain.conditions.evaluation_conditions`) -> the seed
        of its random draws and of its trials.
    tasks, evaluation : dict
        The model's ``pretrain.tasks`` settings and ``pretrain.evaluation``.
    dt : float
        Model time step (s).

    Returns
    -------
    xarray.Dataset
        :func:`motorloop.train.evaluate.behaviour` of every test set, concatenated over
        ``condition`` with a ``test_set`` coordinate naming each condition's set.
    """
    parts = []
    for name, seed in test_sets.items():
        conditions, timing = evaluation_conditions(name, tasks, evaluation, dt, seed,
                                                   tasks["timing"])
        ds = behaviour(controller, conditions, timing, seed=seed, paths=True)
        log.info("%s on %s (%d conditions): median endpoint error %.2f cm, path correlation "
                 "%.3f", spec.name, name, len(conditions),
                 100 * ds.attrs["median_endpoint_error_m"], ds.attrs["median_trajectory_cc"])
        parts.append(ds.assign_coords(test_set=("condition", [name] * len(conditions))))
    result = xr.concat(parts, dim="condition", join="outer", combine_attrs="drop")
    result.attrs.update(model=spec.name, family=spec.family, task=spec.task,
                        own_test_set=own_test_set(spec.task))
    return result


def recorded_task_activity(controller: Controller, spec: ModelSpec, tasks: dict,
                           evaluation: dict, dt: float, seed: int) -> xr.Dataset:
    """RNN activity on the recorded task of ``spec``, in the recordings' schema.

    CO and DR: noise-free trials aligned to movement onset on the recordings' time grid, in the
    task's window of ``evaluation["windows_s"]``. RTT: sequences aligned to the first target's
    onset and cropped to the shortest, as the recorded RTT trials are.

    Parameters
    ----------
    tasks, evaluation : dict
        The model's ``pretrain.tasks`` settings and ``pretrain.evaluation`` (its ``timing`` is the
        recordings' trial timing; ``step_s`` their time step; ``onset_threshold``).
    dt : float
        Model time step (s).
    seed : int
        Seed of the conditions and trials.

    Raises
    ------
    ValueError
        If the activity cannot be compared (too few units).
    """
    task = spec.comparison_task
    conditions, timing = evaluation_conditions(task, tasks, evaluation, dt, seed,
                                               evaluation["timing"])
    common = {"seed": seed, "step_s": evaluation["step_s"],
              "onset_threshold": evaluation["onset_threshold"]}
    if task == "rtt":
        shortest = float(conditions.durations.sum(1).min()) + timing.hold_s
        ds = activity(controller, conditions, timing, window_s=(0.0, shortest), onset="go",
                      **common)
    else:
        ds = activity(controller, conditions, timing,
                      window_s=tuple(evaluation["windows_s"][task]), **common)
    check_activity(ds, source=spec.name)
    ds.attrs.update(model=spec.name, family=spec.family, task=task, session=spec.name,
                    subject="model")
    return ds
