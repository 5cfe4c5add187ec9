"""What each Snakemake rule does: read its inputs, call one science function, write its outputs.

Every rule runs ``workflow/scripts/run_step.py``, which calls :func:`run_step` with Snakemake's
``snakemake`` object. :func:`run_step` sends the log to the rule's log file, looks the step up by
rule name in ``STEPS`` and turns a bad input into one line on stderr and a non-zero exit, so the
user reads what to fix and Snakemake removes any output.
"""

from __future__ import annotations

import logging
import sys
import zlib
from pathlib import Path

import numpy as np

from motorloop.errors import InputError
from motorloop.io.artifacts import provenance, read_artifact, write_artifact, write_table

log = logging.getLogger("motorloop")


def _seed_for(base: int, *names: str) -> int:
    """A stable seed per named item: the same name always gets the same stream."""
    return int(np.random.SeedSequence([base, *(zlib.crc32(n.encode()) for n in names)])
               .generate_state(1)[0])


def _attrs(rule: str, params: dict, inputs) -> dict:
    return provenance(rule, params, [p for p in inputs if Path(p).is_file()],
                      code_version=params.get("code", ""))


# ---------------------------------------------------------------- built-in data

def synthesize_nwb(inputs, outputs, params):
    """Simulate one session (counts drawn around the configured mean +- sd) and write NWB."""
    from motorloop.synth.nwb import write_session_nwb
    from motorloop.synth.sessions import simulate_session

    spec = params["spec"]
    seed = _seed_for(params["seed"], params["session"])
    rng = np.random.default_rng(seed)
    n_units = max(10, int(round(rng.normal(spec["units_mean"], spec["units_sd"]))))
    n_trials = max(1, int(round(rng.normal(spec["trials_mean"], spec["trials_sd"]))))
    task_params = dict(spec["layout"], latent=params["latent"], population=params["population"])
    log.info("simulating %s: task %s, %d units, %d trials", params["session"], spec["task"],
             n_units, n_trials)
    session = simulate_session(params["session"], spec["task"], spec["subject"], n_trials,
                               n_units, task_params, seed)
    write_session_nwb(session, outputs[0], seed)
    log.info("ground truth: %s", session.truth)


def _subjects(params):
    from motorloop.synth.lift import draw_subjects

    p = params["subjects"]
    return draw_subjects(p["n_subjects"], params["seed"], p["jump_deg"], p["decay_trials"],
                         p["baseline_deg"])


def _write_table(frame, path):
    tmp = Path(path).with_name(f".{Path(path).name}.tmp")
    frame.to_csv(tmp, sep="\t", index=False, float_format="%.6g")
    tmp.replace(path)


def synthesize_betas(inputs, outputs, params):
    """Write the built-in tidy beta table."""
    from motorloop.synth.betas import simulate_beta_table

    subjects = _subjects(params)
    frame = simulate_beta_table(subjects, params["subjects"]["n_runs"], params["betas"],
                                _seed_for(params["seed"], "betas"))
    _write_table(frame, outputs[0])
    log.info("wrote %d beta rows for %d subjects", len(frame), len(subjects))


def synthesize_lift_kinematics(inputs, outputs, params):
    """Write the built-in tidy lift kinematics table."""
    from motorloop.synth.lift import simulate_lift_table

    subjects = _subjects(params)
    frame = simulate_lift_table(subjects, params["subjects"]["n_runs"],
                                params["lift"]["trials_per_run"], params["lift"],
                                _seed_for(params["seed"], "lift"))
    _write_table(frame, outputs[0])
    log.info("wrote %d samples of lift kinematics for %d subjects", len(frame), len(subjects))


# ---------------------------------------------------------------- ingestion and preprocessing

def preprocess_session(inputs, outputs, params):
    """NWB session -> condition-averaged, normalised rates (condition, time, unit)."""
    from motorloop.io.nwb import read_nwb_session
    from motorloop.preprocess.spikes import PreprocessOptions, preprocess_session as run

    options = PreprocessOptions.from_config(params["options"])
    required = [options.align_event, options.condition_column]
    session = read_nwb_session(inputs[0], required_columns=required)
    result = run(session, options)
    result.attrs.update(session=params["session"], task=params["task"],
                        subject=params["subject"])
    write_artifact(result, outputs[0], _attrs("preprocess_session", params, inputs))
    log.info("%s: %d conditions x %d times x %d units", params["session"],
             result.sizes["condition"], result.sizes["time"], result.sizes["unit"])


def ingest_betas(inputs, outputs, params):
    """Tidy beta table -> validated (subject, run, condition, fir_bin, roi) artifact."""
    from motorloop.io.tables import read_beta_table

    betas = read_beta_table(inputs[0])
    write_artifact(betas.to_dataset(), outputs[0], _attrs("ingest_betas", params, inputs))
    log.info("betas: %s", dict(betas.sizes))


def ingest_lift_kinematics(inputs, outputs, params):
    """Tidy lift table -> validated (trial, sample) traces."""
    from motorloop.io.tables import read_lift_table
    from motorloop.preprocess.kinematics import butter_lowpass_sos, filter_padlen

    sos = butter_lowpass_sos(params["filter"]["rate_hz"], params["filter"]["cutoff_hz"],
                             params["filter"]["order"])
    lift = read_lift_table(inputs[0], min_samples=filter_padlen(sos) + 1)
    write_artifact(lift, outputs[0], _attrs("ingest_lift_kinematics", params, inputs))
    log.info("lift kinematics: %d trials", lift.sizes["trial"])


# ---------------------------------------------------------------- analyses of recorded data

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
    write_table(table, outputs.csv, outputs.nc, _attrs("jpca_sessions", params, inputs))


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
            rows.append(dict(a=names[i], b=names[j], subject_a=sessions[i].attrs["subject"],
                             subject_b=sessions[j].attrs["subject"], score=score))
            log.info("%s %s vs %s: %.4f", method, names[i], names[j], score)
    if not rows:
        raise InputError("config", "synth.sessions", f"{method} pairs need at least two sessions")
    table = xr.Dataset({key: ("pair", [r[key] for r in rows]) for key in rows[0]})
    table.attrs["method"] = method
    table["score"].attrs["description"] = ("CC-AUC (higher = more similar)" if method == "cca"
                                           else "DSA angular score (lower = more similar)")
    write_table(table, outputs.csv, outputs.nc, _attrs("compare_session_pairs", params, inputs))


def tabulate_monkey_alignment(inputs, outputs, params):
    """Per monkey: each session's mean score against the other monkey's sessions, with a
    session-level bootstrap CI (the 'Monkey' row of P1 Table 3)."""
    import xarray as xr

    from motorloop.stats.bootstrap import bootstrap_mean

    blocks = []
    for path in inputs:
        pairs_ds = read_artifact(path, attrs=("method",))
        pairs = pairs_ds.to_dataframe()
        across = pairs[pairs.subject_a != pairs.subject_b]
        subjects = sorted(set(across.subject_a) | set(across.subject_b))
        for subject in subjects:
            mine = across[(across.subject_a == subject) | (across.subject_b == subject)]
            session = np.where(mine.subject_a == subject, mine.a, mine.b)
            per_session = mine.groupby(session)["score"].mean()
            values = xr.DataArray(per_session.to_numpy(), dims="session")
            ci = bootstrap_mean(values, dim="session", **params["bootstrap"])
            blocks.append(ci.expand_dims(method=[pairs_ds.attrs["method"]],
                                         subject=[subject])
                          .assign(n_sessions=(("method", "subject"), [[len(per_session)]])))
    table = xr.combine_by_coords(blocks)
    write_table(table, outputs.csv, outputs.nc, _attrs("tabulate_monkey_alignment", params, inputs))


# ---------------------------------------------------------------- figures

def plot_pca_trajectories(inputs, outputs, params):
    """PCA trajectories of condition-averaged CO sessions: plot data (NetCDF) and PNG."""
    from motorloop.figures.neural import pca_trajectory_data, plot_pca_trajectories as draw
    from motorloop.figures.style import save_figure

    sessions = [read_artifact(p, dims={"rates": ("condition", "time", "unit")}) for p in inputs]
    data = pca_trajectory_data(sessions, n_components=params["n_components"])
    write_artifact(data, outputs.data, _attrs("plot_pca_trajectories", params, inputs))
    save_figure(draw(data), outputs.png)


STEPS = {f.__name__: f for f in (
    synthesize_nwb, synthesize_betas, synthesize_lift_kinematics, preprocess_session,
    ingest_betas, ingest_lift_kinematics, jpca_sessions, compare_session_pairs,
    tabulate_monkey_alignment, plot_pca_trajectories,
)}


def run_step(smk) -> None:
    """Run the step named like the Snakemake rule, logging to the rule's log file."""
    logging.basicConfig(
        level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s",
        handlers=[logging.FileHandler(smk.log[0], mode="w"), logging.StreamHandler(sys.stderr)],
        force=True,
    )
    step = STEPS[smk.rule]
    try:
        step(list(smk.input), smk.output, dict(smk.params))
    except InputError as exc:
        log.error("%s", exc)
        sys.exit(1)
