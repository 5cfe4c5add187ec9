"""Steps of the neural stage: spike preprocessing, analyses of recorded sessions, figures."""

from __future__ import annotations

import logging

import numpy as np

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact, write_artifact, write_table
from motorloop.steps._common import attrs_for

# the steps, one per rule
__all__ = [
    "compare_session_pairs",
    "jpca_sessions",
    "plot_pca_trajectories",
    "preprocess_session",
    "tabulate_monkey_alignment",
]

log = logging.getLogger("motorloop")


def preprocess_session(inputs, outputs, params):
    """NWB session -> condition-averaged, normalised rates (condition, time, unit)."""
    from motorloop.io.nwb import read_nwb_session
    from motorloop.preprocess.spikes import PreprocessOptions
    from motorloop.preprocess.spikes import preprocess_session as run

    options = PreprocessOptions.from_config(params["options"])
    required = [options.align_event, options.condition_column]
    session = read_nwb_session(inputs[0], required_columns=required)
    result = run(session, options)
    result.attrs.update(session=params["session"], task=params["task"],
                        subject=params["subject"])
    write_artifact(result, outputs[0], attrs_for("preprocess_session", params, inputs))
    log.info("%s: %d conditions x %d times x %d units", params["session"],
             result.sizes["condition"], result.sizes["time"], result.sizes["unit"])


def _read_sessions(paths):
    sessions = [read_artifact(p, dims={"rates": ("condition", "time", "unit")}) for p in paths]
    return [ds.attrs["session"] for ds in sessions], sessions


def jpca_sessions(inputs, outputs, params):
    """jPCA of every session: fit quality and rotation of the top plane, one row per session."""
    import xarray as xr

    from motorloop.compare import compare

    names, sessions = _read_sessions(inputs)
    rows = []
    for name, ds in zip(names, sessions):
        result, summary = compare("jpca", ds["rates"], **params["options"])
        rows.append(xr.Dataset({
            "subject": ds.attrs["subject"],
            "r2_skew": summary["r2_skew"], "r2_best": summary["r2_best"],
            "top_plane_hz": summary["frequency"][0] / (2 * np.pi),
            "top_plane_variance": summary["variance_captured"][0],
            "mean_cos_to_pi_over_2": float(result["mean_cos_to_pi_over_2"]),
        }))
        log.info("jPCA %s: R2 skew %.3f, best %.3f", name, summary["r2_skew"], summary["r2_best"])
    table = xr.concat(rows, dim="session").assign_coords(session=names)
    write_table(table, outputs.csv, outputs.nc, attrs_for("jpca_sessions", params, inputs))


def compare_session_pairs(inputs, outputs, params):
    """CCA or DSA between every pair of sessions (recorded vs recorded)."""
    import xarray as xr

    from motorloop.compare import compare

    method = params["method"]
    names, sessions = _read_sessions(inputs)
    rows = []
    for i in range(len(sessions)):
        for j in range(i + 1, len(sessions)):
            _, summary = compare(method, sessions[i]["rates"], sessions[j]["rates"],
                                 **params["options"])
            score = summary["auc"] if method == "cca" else summary["score"]
            rows.append({"a": names[i], "b": names[j], "subject_a": sessions[i].attrs["subject"],
                             "subject_b": sessions[j].attrs["subject"], "score": score})
            log.info("%s %s vs %s: %.4f", method, names[i], names[j], score)
    if not rows:
        raise InputError("config", "synth.sessions", f"{method} pairs need at least two sessions")
    table = xr.Dataset({key: ("pair", [r[key] for r in rows]) for key in rows[0]})
    table.attrs["method"] = method
    table["score"].attrs["description"] = ("CC-AUC (higher = more similar)" if method == "cca"
                                           else "DSA angular score (lower = more similar)")
    write_table(table, outputs.csv, outputs.nc, attrs_for("compare_session_pairs", params, inputs))


def tabulate_monkey_alignment(inputs, outputs, params):
    """Per monkey: each session's mean score against the other monkey's sessions, with a
    session-level bootstrap CI: how alike the two monkeys' recordings are. (P1 Table 3's Monkey
    row is within-monkey: :func:`motorloop.pretrain.tables.within_subject_means`.)"""
    import xarray as xr

    from motorloop.pretrain.tables import across_subject_means
    from motorloop.stats.bootstrap import bootstrap_mean

    blocks = []
    for path in inputs:
        pairs_ds = read_artifact(path, attrs=("method",))
        for subject, per_session in across_subject_means(pairs_ds.to_dataframe()).items():
            values = xr.DataArray(per_session.to_numpy(), dims="session")
            ci = bootstrap_mean(values, dim="session", **params["bootstrap"])
            blocks.append(ci.expand_dims(method=[pairs_ds.attrs["method"]],
                                         subject=[subject])
                          .assign(n_sessions=(("method", "subject"), [[len(per_session)]])))
    table = xr.combine_by_coords(blocks)
    attrs = attrs_for("tabulate_monkey_alignment", params, inputs)
    write_table(table, outputs.csv, outputs.nc, attrs)



def plot_pca_trajectories(inputs, outputs, params):
    """PCA trajectories of condition-averaged CO sessions: plot data (NetCDF) and PNG."""
    from motorloop.figures.neural import pca_trajectory_data
    from motorloop.figures.neural import plot_pca_trajectories as draw
    from motorloop.figures.style import save_figure

    sessions = [read_artifact(p, dims={"rates": ("condition", "time", "unit")}) for p in inputs]
    data = pca_trajectory_data(sessions, n_components=params["n_components"])
    write_artifact(data, outputs.data, attrs_for("plot_pca_trajectories", params, inputs))
    save_figure(draw(data), outputs.png)


