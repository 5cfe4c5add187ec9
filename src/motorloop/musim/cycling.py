"""The P2 cycling task: which recorded speeds train and test, and the kinematic and neural score
tables.

The paper (§2.2) trains the µSim controller on 4 of the 8 recorded cycling speeds and tests it on
speeds it has not seen: *interpolated* ones (between the slowest and the fastest training speed)
and *extrapolated* ones (outside that range). The quality of a controller is its kinematic MSE
(§3.3, cm²) per speed next to two baselines: the hand held still at its start (the trivial
controller) and the same networks before training. Its neural fit (§2.2, §3.14-3.17) compares
the RNN activity with the recorded neurons by CCA, ridge LRA (next to EMG- and kinematics-based
baselines) and Procrustes, per split and over all speeds.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
import xarray as xr

from motorloop.errors import InputError

__all__ = ["SPLITS", "condition_speeds", "condition_splits", "kinematics_table",
           "neural_fit_table", "seen_unseen_groups", "speed_splits"]

# test: a condition of µSim's own data format (data.musim) that is only tested
SPLITS = ("train", "interpolated", "extrapolated", "test")


def speed_splits(speeds_hz: Sequence[float], train: Sequence[int],
                 source="config", field="musim.task.train_speeds") -> list[str]:
    """The split of each speed: ``train``, ``interpolated`` or ``extrapolated``.

    Parameters
    ----------
    speeds_hz : sequence of float
        The speed of each condition.
    train : sequence of int
        Indices of the training speeds (distinct, at least one).
    source, field : str
        Named in the error about a bad index.

    Returns
    -------
    list of str, one per speed.

    Raises
    ------
    InputError
        An index out of range or repeated.
    """
    speeds = np.asarray(speeds_hz, dtype=float)
    train = [int(i) for i in train]
    if not train or len(set(train)) != len(train) or not all(0 <= i < speeds.size for i in train):
        raise InputError(source, field, f"need distinct indices in [0, {speeds.size}) of the "
                         f"{speeds.size} recorded speeds, got {train}")
    low, high = speeds[train].min(), speeds[train].max()
    return ["train" if i in train else "interpolated" if low <= s <= high else "extrapolated"
            for i, s in enumerate(speeds)]


def condition_speeds(recordings: xr.Dataset, task: Mapping, path) -> np.ndarray:
    """The cycling speed (Hz) of each recorded condition, from ``musim.task.speeds_hz``.

    Raises
    ------
    InputError
        Naming ``path`` if the config gives another number of speeds than it has conditions.
    """
    speeds = np.asarray(task["speeds_hz"], dtype=float)
    if speeds.shape != (recordings.sizes["condition"],):
        raise InputError(path, "condition", f"{recordings.sizes['condition']} conditions, the "
                         f"config gives {speeds.size} speeds (musim.task.speeds_hz)")
    return speeds


def condition_splits(recordings: xr.Dataset, task: Mapping, path) -> tuple[np.ndarray,
                                                                             list[str]]:
    """Each condition's task scalar and split.

    Recordings in µSim's own format (``data.musim``, :func:`motorloop.io.musim_data.
    read_musim_data`) carry both (``task_value``, ``split``: its train and test conditions);
    for a cycling session they are the config's speeds (:func:`condition_speeds`) and the splits
    that its training speeds give (:func:`speed_splits`).
    """
    if "split" in recordings and "task_value" in recordings:
        return (recordings["task_value"].values.astype(float),
                [str(s) for s in recordings["split"].values])
    speeds = condition_speeds(recordings, task, path)
    return speeds, speed_splits(speeds, task["train_speeds"])


def seen_unseen_groups(splits: np.ndarray) -> list[tuple[str, np.ndarray]]:
    """(name, condition indices): seen = the training speeds, unseen = all the others, and
    overall = every speed."""
    return [("seen", np.flatnonzero(splits == "train")),
            ("unseen", np.flatnonzero(splits != "train")),
            ("overall", np.arange(splits.size))]


def kinematics_table(trained: xr.Dataset, untrained: xr.Dataset, speeds_hz: Sequence[float],
                     splits: Sequence[str]) -> pd.DataFrame:
    """Kinematic MSE (cm²) per speed and per split: trained, holding still, untrained.

    Parameters
    ----------
    trained, untrained : xarray.Dataset
        Simulations (``hand``, ``target`` (condition, time, axis) and ``hand_start``
        (condition, axis), in m) of the trained and the untrained controller on the same
        conditions, as :func:`motorloop.train.musim_rollout.simulate` writes them.
    speeds_hz, splits : sequence
        Speed and split (:func:`speed_splits`) of each condition.

    Returns
    -------
    pandas.DataFrame
        One row per speed (``level`` = ``speed``) and then one per split present (``level`` =
        ``split``, means over its speeds, ``speed_hz`` NaN); columns ``level, split, speed_hz,
        trained, hold_still, untrained`` (cm²) and the ratios ``trained_vs_hold_still``,
        ``trained_vs_untrained``.
    """
    n = trained.sizes["condition"]
    if untrained.sizes["condition"] != n or len(speeds_hz) != n or len(splits) != n:
        raise ValueError(f"need one speed, split and untrained run per condition ({n}), got "
                         f"{len(speeds_hz)}, {len(splits)}, {untrained.sizes['condition']}")
    from motorloop.train.musim_rollout import hold_still_mse, kinematic_mse

    rows = pd.DataFrame({"level": "speed", "split": [str(s) for s in splits],
                         "speed_hz": np.asarray(speeds_hz, dtype=float),
                         "trained": kinematic_mse(trained).values,
                         "hold_still": hold_still_mse(trained).values,
                         "untrained": kinematic_mse(untrained).values})
    scores = ["trained", "hold_still", "untrained"]
    means = (rows.groupby("split", sort=False)[scores].mean()
             .reindex([s for s in SPLITS if s in set(rows.split)]).reset_index())
    means.insert(0, "level", "split")
    means.insert(2, "speed_hz", np.nan)
    table = pd.concat([rows, means], ignore_index=True)
    table["trained_vs_hold_still"] = table.trained / table.hold_still
    table["trained_vs_untrained"] = table.trained / table.untrained
    return table


def neural_fit_table(rates: xr.DataArray, recorded: xr.DataArray,
                     baselines: Mapping[str, xr.DataArray], splits: Sequence[str], *,
                     n_pcs: int, n_reconstructed: int, ridge_alpha: float,
                     equalise: str = "auto", model: str = "musim") -> pd.DataFrame:
    """How well network activity matches the recorded neurons, per split and over all speeds.

    * ``cca_r2``: both sides reduced to ``n_pcs`` PCs and aligned by CCA, separately within each
      split (as the paper does for the interpolated and extrapolated speeds) and over all
      conditions; the top ``n_reconstructed`` recorded PCs are reconstructed from the network's
      canonical variables (inverse CCA) and scored by their variance-weighted R²
      (:func:`motorloop.analysis.cca.inverse_cca`).
    * ``lra_r2``: ridge regression from the network (and from each baseline) to every recorded
      neuron, each condition predicted by a model fitted on all the others
      (:func:`motorloop.analysis.lra.ridge_lra`); the R² of each neuron within a held-out
      condition, averaged over neurons (units without variance left out), then over the
      split's conditions.
    * ``procrustes_disparity``: :func:`motorloop.analysis.procrustes.procrustes_disparity` per
      condition, unit counts equalised by ``equalise``, averaged over the split's conditions.

    Parameters
    ----------
    rates : xarray.DataArray
        Network activity (condition, time, unit).
    recorded : xarray.DataArray
        Recorded rates (condition, time, unit), the same conditions and time grid.
    baselines : mapping of str to xarray.DataArray
        Further predictors for LRA only (e.g. ``"emg"``: recorded EMG), each (condition, time,
        unit) on the same grid.
    splits : sequence of str
        Split of each condition (:func:`speed_splits`).
    n_pcs, n_reconstructed : int
        PCs per side before CCA (paper 10) and recorded PCs reconstructed (paper 3).
    ridge_alpha : float
        Ridge penalty of LRA (paper 5e-2).
    equalise : str
        Procrustes unit-count rule (``"auto"``: the paper's PCA or zero padding of the network).
    model : str
        Name of the network in the ``model`` column.

    Returns
    -------
    pandas.DataFrame
        Columns ``analysis, model, split, n_conditions, score``: for each analysis and model, one
        row per split present (in :data:`SPLITS` order) and a last one, ``split`` =
        ``overall``, over all conditions.
    """
    from motorloop.analysis.cca import inverse_cca
    from motorloop.analysis.lra import ridge_lra
    from motorloop.analysis.procrustes import procrustes_disparity

    splits = np.asarray(splits, dtype=str)
    if splits.shape != (recorded.sizes["condition"],):
        raise ValueError(f"splits: need one per condition ({recorded.sizes['condition']}), got "
                         f"{splits.size}")
    groups = [(s, np.flatnonzero(splits == s)) for s in SPLITS if s in set(splits)]
    groups.append(("overall", np.arange(splits.size)))
    rows = []

    def add(analysis, name, per_group):
        rows.extend({"analysis": analysis, "model": name, "split": split,
                     "n_conditions": index.size, "score": per_group(index)}
                    for split, index in groups)

    add("cca_r2", model, lambda index: float(inverse_cca(
        rates.isel(condition=index), recorded.isel(condition=index), n_pcs,
        n_reconstructed)["r2_total"]))
    for name, source in {model: rates, **baselines}.items():
        per_neuron = ridge_lra(source, recorded, "leave_one_condition_out",
                               ridge_alpha)["r2_per_neuron"]
        per_condition = per_neuron.mean("unit", skipna=True).values
        add("lra_r2", name, lambda index, r2=per_condition: float(r2[index].mean()))
    disparity = procrustes_disparity(recorded, rates, equalise)["disparity"].values
    add("procrustes_disparity", model, lambda index: float(disparity[index].mean()))
    return pd.DataFrame(rows)
