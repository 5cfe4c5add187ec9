"""Figures 3-7 of P1: plot data from the stage's artifacts (``fig*_data``), then the drawing
(``plot_fig*``), a pure function of that data returning a matplotlib Figure.

Inputs are the artifacts of the P1 rules: behaviour (``evaluate_behaviour``), activity
(``simulate_activity``) and model-vs-monkey comparisons (``compare_model_monkey``).
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib import colormaps

from motorloop.analysis.pca import pca_project
from motorloop.figures.style import grouped_bars, new_figure

N_EXAMPLE_REACHES = 24
N_EXAMPLE_UNITS = 4


def _test_set(behaviour: xr.Dataset, name: str) -> xr.Dataset:
    sel = behaviour.isel(condition=np.flatnonzero(behaviour["test_set"].values == name))
    if sel.sizes["condition"] == 0:
        raise ValueError(f"{behaviour.attrs.get('model', 'behaviour')}: no test set {name!r}")
    return sel


def _examples(ds: xr.Dataset, n: int) -> xr.Dataset:
    """``n`` conditions spread evenly over a test set, on a plain integer index."""
    index = np.unique(np.linspace(0, ds.sizes["condition"] - 1, min(n, ds.sizes["condition"]))
                      .round().astype(int))
    return ds.isel(condition=index).assign_coords(condition=np.arange(index.size))


def _paths(ds: xr.Dataset) -> xr.Dataset:
    keep = ["hand_pos", "reference_pos", "hand_vel", "reference_vel", "targets", "start"]
    return ds[keep].drop_vars("test_set", errors="ignore")


def _cc_summary(comparisons: dict[str, xr.Dataset]) -> xr.Dataset:
    """Mean canonical-correlation curve and AUC per model, over the sessions compared."""
    names = list(comparisons)
    return xr.Dataset({
        "cc_curve": (("model", "cc"), np.stack(
            [comparisons[m]["canonical_correlation"].mean("session").values for m in names])),
        "auc": (("model", "session_index"), _padded([comparisons[m]["score"].values
                                                     for m in names])),
    }, coords={"model": names, "cc": comparisons[names[0]]["cc"].values})


def _padded(rows) -> np.ndarray:
    width = max(len(r) for r in rows)
    out = np.full((len(rows), width), np.nan)
    for i, r in enumerate(rows):
        out[i, :len(r)] = r
    return out


# ----------------------------------------------------------------------------------- Fig 3


def fig3_data(behaviours: dict[str, xr.Dataset], activity: xr.Dataset,
              n_pcs: int = 10) -> xr.Dataset:
    """SR models: example grid reaches of the first, error and tracking per test set, PCA of the
    preparatory (before onset) and execution (after) states of its CO activity.

    ``behaviours`` maps model name -> behaviour artifact (SR models, densest first).
    """
    names = list(behaviours)
    test_sets = ["grid", "cartesian", "random"]
    median = lambda var: np.array([[float(np.nanmedian(_test_set(behaviours[m], t)[var]))
                                    for t in test_sets] for m in names])
    reference = _examples(_test_set(behaviours[names[0]], "grid"), N_EXAMPLE_REACHES)
    rates = activity["rates"]
    n_pcs = min(n_pcs, rates.sizes["unit"])
    prep = pca_project(rates.sel(time=rates.time < 0), n_pcs)["explained_variance_ratio"]
    execution = pca_project(rates.sel(time=rates.time >= 0), n_pcs)["explained_variance_ratio"]
    both = pca_project(rates, 2)["scores"]
    return xr.Dataset({
        **{f"example_{k}": v for k, v in _paths(reference).data_vars.items()},
        "endpoint_error_cm": (("model", "test_set"), 100 * median("endpoint_error")),
        "trajectory_cc": (("model", "test_set"), median("trajectory_cc")),
        "velocity_cc": (("model", "test_set"), median("velocity_cc")),
        "cumulative_variance": (("epoch", "pc"), np.cumsum(np.stack([prep.values,
                                                                     execution.values]), 1)),
        "pc_trajectory": (("condition_co", "time", "pc2"), both.values),
    }, coords={"model": names, "test_set": test_sets, "epoch": ["preparation", "execution"],
               "pc": np.arange(1, n_pcs + 1), "time": rates["time"].values,
               "pc2": [1, 2]}).rename({"condition": "example"})


def _draw_paths(ax, data, prefix="", n=None, color_by_index=True):
    pos = data[f"{prefix}hand_pos"].values
    ref = data[f"{prefix}reference_pos"].values
    cmap = colormaps["viridis"]
    count = pos.shape[0] if n is None else min(n, pos.shape[0])
    for k in range(count):
        color = cmap(k / max(count - 1, 1)) if color_by_index else "k"
        ax.plot(100 * ref[k, :, 0], 100 * ref[k, :, 1], color="0.7", lw=0.6)
        ax.plot(100 * pos[k, :, 0], 100 * pos[k, :, 1], color=color, lw=0.8)
    targets = data[f"{prefix}targets"].values[:count].reshape(-1, 2)
    ax.plot(100 * targets[:, 0], 100 * targets[:, 1], "o", ms=2, color="tab:red")
    ax.set_aspect("equal")
    ax.set_xlabel("x (cm)")
    ax.set_ylabel("y (cm)")


def _draw_cc_curves(ax, data):
    """Mean canonical-correlation curve per model."""
    for model in data.model.values:
        ax.plot(data.cc.values, data["cc_curve"].sel(model=model), "o-", ms=2, label=str(model))
    ax.set_xlabel("canonical component")
    ax.set_ylabel("correlation")
    ax.legend(fontsize=6, frameon=False)


def plot_fig3(data: xr.Dataset):
    """Fig. 3: reaches, tracking and endpoint error per density and test set, PCA."""
    fig, axes = new_figure(1, 5)
    _draw_paths(axes[0, 0], data, prefix="example_")
    axes[0, 0].set_title(f"{data.model.values[0]}: grid reaches")
    sets = data.test_set.values
    grouped_bars(axes[0, 1], data["endpoint_error_cm"].values.T, sets, data.model.values,
                  "median endpoint error (cm)")
    grouped_bars(axes[0, 2], data["trajectory_cc"].values.T, sets, data.model.values,
                  "median path correlation")
    axes[0, 2].set_ylim(min(0.0, float(np.nanmin(data["trajectory_cc"]))), 1.0)
    for epoch in data.epoch.values:
        axes[0, 3].plot(data.pc.values, data["cumulative_variance"].sel(epoch=epoch), "o-",
                        ms=2, label=str(epoch))
    axes[0, 3].axhline(0.9, color="0.6", ls="--", lw=0.6)
    axes[0, 3].set_xlabel("PCs")
    axes[0, 3].set_ylabel("cumulative variance")
    axes[0, 3].legend(fontsize=6, frameon=False)
    traj = data["pc_trajectory"].values
    cmap = colormaps["hsv"]
    t = data.time.values
    for k in range(traj.shape[0]):
        color = cmap(k / traj.shape[0])
        axes[0, 4].plot(traj[k, t < 0, 0], traj[k, t < 0, 1], color=color, ls=":")
        axes[0, 4].plot(traj[k, t >= 0, 0], traj[k, t >= 0, 1], color=color)
    axes[0, 4].set_title("CO states (dotted: preparation)")
    axes[0, 4].set_xlabel("PC1")
    axes[0, 4].set_ylabel("PC2")
    return fig


# ----------------------------------------------------------------------------------- Fig 4


def fig4_data(behaviour: xr.Dataset, activity: xr.Dataset, jpca: xr.Dataset,
              comparisons: dict[str, xr.Dataset], monkey_auc: dict[str, np.ndarray]) -> xr.Dataset:
    """CO zero-shot reaches and single units of SR Dense, its top jPC plane, CCA curves and
    AUCs of the Table 3 models (and the monkey-vs-monkey AUCs per monkey)."""
    co = _paths(_test_set(behaviour, "co"))
    co = co.assign_coords(condition=np.arange(co.sizes["condition"]))
    rates = activity["rates"]
    units = np.linspace(0, rates.sizes["unit"] - 1, N_EXAMPLE_UNITS).round().astype(int)
    cc = _cc_summary(comparisons)
    subjects = sorted(monkey_auc)
    return xr.Dataset({
        **{f"co_{k}": v for k, v in co.data_vars.items()},
        "unit_rates": (("condition_co", "time", "example_unit"),
                       rates.isel(unit=units).values),
        "jpc_projection": (("condition_co", "jpc_time", "plane_axis"),
                           jpca["projection"].isel(plane=0).values),
        "jpc_variance": float(jpca["variance_captured"].isel(plane=0)),
        **cc.data_vars,
        "monkey_auc": (("subject", "session_index_monkey"),
                       _padded([monkey_auc[s] for s in subjects])),
    }, coords={"time": rates["time"].values, "jpc_time": jpca["time"].values,
               "example_unit": units, "model": cc.model.values, "cc": cc.cc.values,
               "subject": subjects, "plane_axis": jpca["plane_axis"].values}).rename(
        {"condition": "co_condition"})


def plot_fig4(data: xr.Dataset):
    """Fig. 4: CO zero-shot reaches, unit profiles, jPCA rotations, CCA curves and AUCs."""
    fig, axes = new_figure(1, 5)
    _draw_paths(axes[0, 0], data, prefix="co_")
    axes[0, 0].set_title("CO zero-shot (SR Dense)")
    t = data.time.values
    cmap = colormaps["hsv"]
    n_cond = data.sizes["condition_co"]
    for j, unit in enumerate(data.example_unit.values):
        for k in range(n_cond):
            axes[0, 1].plot(t, data["unit_rates"].values[k, :, j] + 2.0 * j,
                            color=cmap(k / n_cond), lw=0.6)
    axes[0, 1].set_xlabel("time from onset (s)")
    axes[0, 1].set_title("single units")
    proj = data["jpc_projection"].values
    for k in range(proj.shape[0]):
        axes[0, 2].plot(proj[k, :, 0], proj[k, :, 1], color=cmap(k / n_cond))
        axes[0, 2].plot(proj[k, 0, 0], proj[k, 0, 1], "o", ms=2, color=cmap(k / n_cond))
    axes[0, 2].set_title(f"jPC1 ({100 * float(data['jpc_variance']):.0f}% var.)")
    _draw_cc_curves(axes[0, 3], data)
    means = [float(np.nanmean(data["monkey_auc"].sel(subject=s))) for s in data.subject.values]
    labels = [f"monkey {s}" for s in data.subject.values] + list(data.model.values)
    values = means + [float(np.nanmean(data["auc"].sel(model=m))) for m in data.model.values]
    axes[0, 4].bar(np.arange(len(values)), values, color="0.5")
    axes[0, 4].set_xticks(np.arange(len(values)), labels, rotation=60)
    axes[0, 4].set_ylabel("CC-AUC")
    return fig


# ----------------------------------------------------------------------------------- Fig 5


def fig5_data(comparisons: dict[str, xr.Dataset], sizes: list[int]) -> xr.Dataset:
    """CC-AUC per model size and recorded session (SR Dense at N = 50, 100, 200)."""
    names = list(comparisons)
    sessions = comparisons[names[0]]["session"].values
    auc = np.stack([comparisons[m]["score"].sel(session=sessions).values for m in names])
    subject = comparisons[names[0]]["subject"].sel(session=sessions).values
    return xr.Dataset({"auc": (("n_units", "session"), auc)},
                      coords={"n_units": list(sizes), "session": sessions,
                              "subject": ("session", subject), "model": ("n_units", names)})


def plot_fig5(data: xr.Dataset):
    """Fig. 5: CC-AUC against model size, one line per monkey (mean over its sessions)."""
    fig, axes = new_figure(1, 1)
    ax = axes[0, 0]
    for subject in np.unique(data["subject"].values):
        sel = data["auc"].isel(session=np.flatnonzero(data["subject"].values == subject))
        ax.errorbar(data.n_units.values, sel.mean("session"), yerr=sel.std("session"), fmt="o-",
                    ms=3, capsize=2, label=f"vs monkey {subject}")
    ax.set_xlabel("RNN units N")
    ax.set_ylabel("CC-AUC")
    ax.legend(fontsize=6, frameon=False)
    return fig


# ----------------------------------------------------------------------------------- Fig 6, 7


def _speed(v):
    return np.linalg.norm(v, axis=-1)


def reach_data(behaviour: xr.Dataset, test_set: str, n: int) -> xr.Dataset:
    """Example paths of one test set with hand and reference speed over time."""
    ds = _paths(_examples(_test_set(behaviour, test_set), n))
    dt = float(behaviour["step"].attrs.get("dt_s", 0.01))
    return ds.assign(speed=(("condition", "step"), _speed(ds["hand_vel"].values)),
                     reference_speed=(("condition", "step"), _speed(ds["reference_vel"].values))
                     ).assign_coords(time_s=("step", dt * (ds["step"].values + 1)))


def _draw_speeds(ax, data):
    t = data["time_s"].values
    cmap = colormaps["viridis"]
    n = data.sizes["condition"]
    for k in range(n):
        ax.plot(t, data["reference_speed"].values[k], color="0.7", lw=0.6)
        ax.plot(t, data["speed"].values[k], color=cmap(k / max(n - 1, 1)), lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("hand speed (m/s)")


def fig6_data(behaviour: xr.Dataset, n: int = 4) -> xr.Dataset:
    """RTT: example sequences of the fine-tuned SR Dense model."""
    return reach_data(behaviour, "rtt", n)


def plot_fig6(data: xr.Dataset):
    """Fig. 6: RTT trajectories and velocity profiles (grey: minimum-jerk references)."""
    fig, axes = new_figure(1, 2)
    _draw_paths(axes[0, 0], data)
    axes[0, 0].set_title("random target touch")
    _draw_speeds(axes[0, 1], data)
    return fig


def fig7_data(behaviour: xr.Dataset, comparisons: dict[str, xr.Dataset],
              n: int = 8) -> xr.Dataset:
    """DR: example double reaches of one model, CCA curves and AUCs of the DR models."""
    reaches = reach_data(behaviour, "dr", n)
    cc = _cc_summary(comparisons)
    return xr.merge([reaches, cc])


def plot_fig7(data: xr.Dataset):
    """Fig. 7: DR trajectories, velocity profiles, CCA curves and AUCs."""
    fig, axes = new_figure(1, 4)
    _draw_paths(axes[0, 0], data)
    axes[0, 0].set_title("double reach")
    _draw_speeds(axes[0, 1], data)
    _draw_cc_curves(axes[0, 2], data)
    auc = data["auc"].mean("session_index").values
    axes[0, 3].bar(np.arange(auc.size), auc, color="0.5")
    axes[0, 3].set_xticks(np.arange(auc.size), data.model.values, rotation=60)
    axes[0, 3].set_ylabel("CC-AUC vs DR recording")
    return fig
