"""Figures 3-7 of P1: plot data from the stage's artifacts (``fig*_data``), then the drawing
(``plot_fig*``), a pure function of that data returning a matplotlib Figure.

Inputs are the artifacts of the P1 rules: behaviour (``evaluate_behaviour``), activity
(``simulate_activity``) and model-vs-monkey comparisons (``compare_model_monkey``).
"""

from __future__ import annotations


import numpy as np
import xarray as xr

from motorloop.analysis.pca import pca_project
from motorloop.figures.style import (REFERENCE_COLOUR, banded_figure, category_ticks,
                                     colour_key, grouped_bars, index_colours, key_line,
                                     legend_outside, new_figure, score_limits, styled)

N_EXAMPLE_REACHES = 24
N_EXAMPLE_UNITS = 4
HAND_COLOUR, TARGET_COLOUR = "tab:blue", "tab:red"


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


def _draw_paths(ax, data, prefix="", colours=None):
    """Hand paths over their minimum-jerk references (grey) and targets (red), in cm; one
    colour per path where ``colours`` is given (keyed by the caller), else one for all."""
    pos = 100 * data[f"{prefix}hand_pos"].values
    ref = 100 * data[f"{prefix}reference_pos"].values
    for k in range(pos.shape[0]):
        ax.plot(ref[k, :, 0], ref[k, :, 1], color=REFERENCE_COLOUR, lw=0.6)
        ax.plot(pos[k, :, 0], pos[k, :, 1], lw=0.8,
                color=HAND_COLOUR if colours is None else colours[k])
    targets = 100 * data[f"{prefix}targets"].values.reshape(-1, 2)
    ax.plot(targets[:, 0], targets[:, 1], "o", ms=2, color=TARGET_COLOUR)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (cm)")
    ax.set_ylabel("y (cm)")
    legend_outside(ax, handles=[
        key_line("hand", color=HAND_COLOUR if colours is None else "k"),
        key_line("minimum-jerk\nreference", color=REFERENCE_COLOUR),
        key_line("target", color=TARGET_COLOUR, marker="o", ms=2, ls="none")])


def _draw_cc_curves(ax, data):
    """Mean canonical-correlation curve per model, keyed beside the axes."""
    for model in data.model.values:
        ax.plot(data.cc.values, data["cc_curve"].sel(model=model), "o-", ms=2, label=str(model))
    ax.set_xlabel("canonical component")
    ax.set_ylabel("canonical correlation")
    legend_outside(ax)


def _draw_co_states(ax, states, time, title):
    """Trajectories (condition, time, 2) coloured by CO condition, dotted before movement
    onset; the condition colours are keyed by a colour bar."""
    colours = index_colours(states.shape[0], "hsv", cyclic=True)
    for k, colour in enumerate(colours):
        ax.plot(states[k, time < 0, 0], states[k, time < 0, 1], color=colour, ls=":")
        ax.plot(states[k, time >= 0, 0], states[k, time >= 0, 1], color=colour)
    ax.set_title(title)
    colour_key(ax, colours, np.arange(1, len(colours) + 1), "CO condition", location="bottom")
    legend_outside(ax, handles=[key_line("preparation\n(before onset)", color="k", ls=":"),
                                key_line("execution", color="k")])


@styled
def plot_fig3(data: xr.Dataset):
    """Fig. 3: grid reaches of the densest model, variance of its CO states and their top
    PCs (top); endpoint error and path and velocity correlation per density and test set."""
    fig, axes = new_figure(2, 3, panel_size=(3.2, 2.6))
    _draw_paths(axes[0, 0], data, prefix="example_")
    axes[0, 0].set_title(f"grid reaches ({data.model.values[0]})")
    ax = axes[0, 1]
    for epoch in data.epoch.values:
        ax.plot(data.pc.values, data["cumulative_variance"].sel(epoch=epoch), "o-", ms=2,
                label=str(epoch))
    ax.axhline(0.9, color=REFERENCE_COLOUR, ls="--", lw=0.6, label="90 %")
    ax.set_xlabel("number of PCs")
    ax.set_ylabel("cumulative variance explained")
    ax.set_title("CO states")
    legend_outside(ax)
    _draw_co_states(axes[0, 2], data["pc_trajectory"].values, data.time.values,
                    "CO states, top 2 PCs")
    axes[0, 2].set_xlabel("PC1 (a.u.)")
    axes[0, 2].set_ylabel("PC2 (a.u.)")
    sets, models = data.test_set.values, data.model.values
    bars = [("endpoint_error_cm", "median endpoint error (cm)"),
            ("trajectory_cc", "median path correlation"),
            ("velocity_cc", "median velocity correlation")]
    for ax, (name, ylabel) in zip(axes[1], bars):
        grouped_bars(ax, data[name].values.T, sets, models, ylabel,
                     legend=name == bars[-1][0])
        if name != "endpoint_error_cm":
            score_limits(ax, data[name].values)
    return fig


# ----------------------------------------------------------------------------------- Fig 4


def _table3_auc(table3: xr.Dataset, rows: list[str]) -> xr.Dataset:
    """Table 3's CC-AUC means and bootstrap CIs of ``rows`` (the monkey row, then each model),
    per monkey, read from the table's own artifact so that the bars show the table's numbers."""
    missing = sorted(set(rows) - set(table3["model"].values))
    if missing:
        raise ValueError(f"table3: no row {missing[0]!r} (rows: {list(table3['model'].values)})")
    table = table3[["mean", "ci_low", "ci_high"]].sel(model=rows)
    table = table.rename(model="table_row", monkey="subject").transpose("subject", "table_row")
    for bound in ("ci_low", "ci_high"):
        table[bound].attrs["confidence_level"] = float(table3.attrs["confidence_level"])
    table.attrs = {}
    return table.rename(mean="auc_mean", ci_low="auc_ci_low", ci_high="auc_ci_high")


def _activity_stats(stats: xr.Dataset, models: list[str]) -> xr.Dataset:
    """Roughness and top-3 PC variance of ``models`` and of every recorded CO session, from
    the activity statistics table (``make_activity_stats``)."""
    missing = sorted(set(models) - set(stats["source"].values))
    if missing:
        raise ValueError(f"activity_stats: no row {missing[0]!r}")
    sessions = [str(s) for s, kind, task in zip(stats["source"].values, stats["kind"].values,
                                                stats["task"].values)
                if kind == "session" and task == "co"]
    rows = stats[["roughness", "top3_variance", "group"]].sel(source=[*models, *sessions])
    rows = rows.rename(source="stats_source", roughness="stats_roughness",
                       top3_variance="stats_top3_variance", group="stats_group")
    rows["stats_is_model"] = ("stats_source", np.array([True] * len(models)
                                                       + [False] * len(sessions)))
    rows.attrs = {}
    return rows


def fig4_data(behaviour: xr.Dataset, activity: xr.Dataset, jpca: xr.Dataset,
              comparisons: dict[str, xr.Dataset], monkey_auc: dict[str, np.ndarray],
              table3: xr.Dataset, activity_stats: xr.Dataset) -> xr.Dataset:
    """CO zero-shot reaches and single units of SR Dense, its top jPC plane, CCA curves and
    AUCs of the Table 3 models, Table 3's CC-AUC means with their bootstrap CIs, and the
    activity statistics of the Table 3 models beside the recorded CO sessions'.

    Parameters
    ----------
    behaviour, activity : xarray.Dataset
        SR Dense's behaviour and activity artifacts.
    jpca : xarray.Dataset
        The jPCA of its activity.
    comparisons : dict
        Model name -> CCA comparison with every recorded session (the Table 3 rows, in order).
    monkey_auc : dict
        Monkey -> the monkey row of Table 3: each of its sessions' mean AUC against the same
        monkey's other sessions, sessions in sorted order.
    table3 : xarray.Dataset
        Table 3's artifact (``make_table3``): its ``mean``, ``ci_low`` and ``ci_high``
        (monkey, model) are the bars and their CIs.
    activity_stats : xarray.Dataset
        The activity statistics table (``make_activity_stats``) over ``source``.

    Returns
    -------
    xarray.Dataset
        Paths (``co_*``), ``unit_rates``, ``jpc_projection``, ``jpc_variance``, ``cc_curve``,
        ``auc`` (model, session_index), ``monkey_auc`` (subject, session_index_monkey) and
        ``auc_mean``, ``auc_ci_low``, ``auc_ci_high`` (subject, table_row), and
        ``stats_roughness``, ``stats_top3_variance``, ``stats_group``, ``stats_is_model``
        (stats_source: the Table 3 models, then the CO sessions).
    """
    co = _paths(_test_set(behaviour, "co"))
    co = co.assign_coords(condition=np.arange(co.sizes["condition"]))
    rates = activity["rates"]
    units = np.linspace(0, rates.sizes["unit"] - 1, N_EXAMPLE_UNITS).round().astype(int)
    cc = _cc_summary(comparisons)
    subjects = sorted(monkey_auc)
    table = _table3_auc(table3, ["monkey", *comparisons]).sel(subject=subjects)
    stats = _activity_stats(activity_stats, list(comparisons))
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
        **table.data_vars,
        **stats.data_vars,
    }, coords={"time": rates["time"].values, "jpc_time": jpca["time"].values,
               "example_unit": units, "model": cc.model.values, "cc": cc.cc.values,
               "subject": subjects, "plane_axis": jpca["plane_axis"].values,
               "table_row": table.table_row.values,
               "stats_source": stats.stats_source.values}).rename({"condition": "co_condition"})


@styled
def plot_fig4(data: xr.Dataset):
    """Fig. 4: CO zero-shot reaches, unit profiles and jPCA rotations of SR Dense (top); CCA
    curves and Table 3's CC-AUCs with their bootstrap CIs (middle); the activity statistics
    (bottom)."""
    # the activity statistics get a band of their own: beside the bars they squeeze the bars'
    # tick labels into each other
    fig, (top, bottom, stats) = banded_figure([(1, 3), (1, 2), (1, 1)], panel_size=(3.2, 2.6))
    _draw_paths(top[0, 0], data, prefix="co_")
    top[0, 0].set_title("CO zero-shot (SR Dense)")
    t = data.time.values
    n_cond = data.sizes["condition_co"]
    colours = index_colours(n_cond, "hsv", cyclic=True)
    ax = top[0, 1]
    offsets = 2.0 * np.arange(data.sizes["example_unit"])
    for j, offset in enumerate(offsets):
        for k, colour in enumerate(colours):
            ax.plot(t, data["unit_rates"].values[k, :, j] + offset, color=colour, lw=0.6)
    ax.set_yticks(offsets, [f"unit {u}" for u in data.example_unit.values])
    ax.set_xlabel("time from movement onset (s)")
    ax.set_ylabel("activity (a.u.), units stacked")
    ax.set_title("single units")
    ax = top[0, 2]
    proj = data["jpc_projection"].values
    for k, colour in enumerate(colours):
        ax.plot(proj[k, :, 0], proj[k, :, 1], color=colour)
        ax.plot(proj[k, 0, 0], proj[k, 0, 1], "o", ms=2, color=colour)
    ax.set_xlabel("jPC1 (a.u.)")
    ax.set_ylabel("jPC2 (a.u.)")
    ax.set_title(f"jPC plane 1 ({100 * float(data['jpc_variance']):.1f} % of variance)")
    colour_key(ax, colours, np.arange(1, n_cond + 1), "CO condition", location="bottom")
    legend_outside(ax, handles=[key_line("start", color="k", marker="o", ms=2, ls="none")])
    _draw_cc_curves(bottom[0, 0], data)
    rows = data.table_row.values
    level = float(data["auc_ci_low"].attrs["confidence_level"])
    labels = ["monkey\n(cross-session)", *rows[1:]]
    ci = np.stack([data["auc_ci_low"].transpose("table_row", "subject").values,
                   data["auc_ci_high"].transpose("table_row", "subject").values])
    grouped_bars(bottom[0, 1], data["auc_mean"].transpose("table_row", "subject").values,
                 labels, [f"monkey {s}" for s in data.subject.values],
                 f"CC-AUC, mean and {100 * level:g} % CI", errors=ci)
    _draw_activity_stats(stats[0, 0], data)
    return fig


def _draw_activity_stats(ax, data):
    """Roughness against top-3 PC variance: each Table 3 model (labelled) beside the recorded
    CO sessions (grey, one marker per subject), so that a reader sees whether a model's
    activity looks like the recordings' before reading its CC-AUC or DSA."""
    is_model = data["stats_is_model"].values.astype(bool)
    x, y = data["stats_roughness"].values, data["stats_top3_variance"].values
    groups = data["stats_group"].values.astype(str)
    markers = dict(zip(sorted(set(groups[~is_model])), "sD^vP*X"))
    for subject, marker in markers.items():
        sel = ~is_model & (groups == subject)
        ax.plot(x[sel], y[sel], marker, ls="none", ms=4, color=REFERENCE_COLOUR,
                label=f"session {subject}")
    colours = index_colours(int(is_model.sum()), "tab10")
    for (name, xi, yi), colour in zip(zip(data.stats_source.values[is_model], x[is_model],
                                          y[is_model]), colours):
        ax.plot(xi, yi, "o", ms=4, color=colour, label=str(name))
    ax.set_xlabel("roughness (mean sq. bin change / variance)")
    ax.set_ylabel("variance in top 3 PCs")
    ax.set_title("activity vs recordings")
    legend_outside(ax)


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


@styled
def plot_fig5(data: xr.Dataset):
    """Fig. 5: CC-AUC against model size, one line per monkey (mean and SD over its
    sessions)."""
    fig, axes = new_figure(1, 1, panel_size=(3.2, 2.6))
    ax = axes[0, 0]
    for subject in np.unique(data["subject"].values):
        sel = data["auc"].isel(session=np.flatnonzero(data["subject"].values == subject))
        ax.errorbar(data.n_units.values, sel.mean("session"), yerr=sel.std("session"), fmt="o-",
                    ms=3, capsize=2, label=f"vs monkey {subject}")
    ax.set_xlabel("RNN units N")
    ax.set_ylabel("CC-AUC (mean ± SD over sessions)")
    legend_outside(ax)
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


def _draw_speeds(ax, data, colours):
    """Hand speed (one colour per example) over the minimum-jerk references' (grey)."""
    t = data["time_s"].values
    for k, colour in enumerate(colours):
        ax.plot(t, data["reference_speed"].values[k], color=REFERENCE_COLOUR, lw=0.6)
        ax.plot(t, data["speed"].values[k], color=colour, lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("hand speed (m/s)")


def _draw_examples(axes, data, title):
    """Example paths and their speed profiles, one colour per example, keyed by a colour bar
    beside the speeds."""
    colours = index_colours(data.sizes["condition"])
    _draw_paths(axes[0], data, colours=colours)
    axes[0].set_title(title)
    _draw_speeds(axes[1], data, colours)
    colour_key(axes[1], colours, np.arange(1, len(colours) + 1), "example")


def fig6_data(behaviour: xr.Dataset, n: int = 4) -> xr.Dataset:
    """RTT: example sequences of the fine-tuned SR Dense model."""
    return reach_data(behaviour, "rtt", n)


@styled
def plot_fig6(data: xr.Dataset):
    """Fig. 6: RTT trajectories and velocity profiles against the minimum-jerk references."""
    fig, axes = new_figure(1, 2, panel_size=(3.4, 2.6))
    _draw_examples(axes[0], data, "random target touch")
    return fig


def fig7_data(behaviour: xr.Dataset, comparisons: dict[str, xr.Dataset], test_set: str,
              n: int = 8) -> xr.Dataset:
    """DR: example double reaches of one model on its test set ``test_set`` (its own training
    layout), CCA curves and AUCs of the DR models."""
    reaches = reach_data(behaviour, test_set, n)
    cc = _cc_summary(comparisons)
    return xr.merge([reaches, cc])


@styled
def plot_fig7(data: xr.Dataset):
    """Fig. 7: DR trajectories and velocity profiles (top), CCA curves and AUCs (bottom)."""
    fig, axes = new_figure(2, 2, panel_size=(3.4, 2.6))
    _draw_examples(axes[0], data, "double reach")
    _draw_cc_curves(axes[1, 0], data)
    auc = data["auc"].mean("session_index").values
    ax = axes[1, 1]
    # horizontal bars: one row per model, so that the long model names stay readable
    rows = np.arange(auc.size)[::-1]
    ax.barh(rows, auc, color="0.5")
    ax.set_yticks(rows, [str(m) for m in data.model.values])
    ax.set_xlabel("CC-AUC vs DR sessions (mean)")
    return fig
