"""Steps of the data stage: built-in data in the real formats, and their ingestion."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from motorloop.io.artifacts import write_artifact
from motorloop.steps._common import attrs_for, seed_for

# the steps, one per rule
__all__ = [
    "ingest_betas",
    "ingest_lift_kinematics",
    "synthesize_betas",
    "synthesize_lift_kinematics",
    "synthesize_nwb",
]

log = logging.getLogger("motorloop")


def synthesize_nwb(inputs, outputs, params):
    """Simulate one session (counts drawn around the configured mean +- sd) and write NWB."""
    from motorloop.synth.nwb import write_session_nwb
    from motorloop.synth.sessions import simulate_session

    spec = params["spec"]
    seed = seed_for(params["seed"], params["session"])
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


def _subject_errors(states_path, counts_path, cvar_alpha: float):
    """Each included subject's TDM, CVaR and DTDM errors from the P3 lift states, as the rule
    fit_error_distributions computes them (:func:`motorloop.dtdm.states.
    subject_error_distributions`), without its tests and intervals."""
    from motorloop.dtdm.states import subject_error_distributions
    from motorloop.io.artifacts import read_artifact

    states = read_artifact(states_path, dims={"state_deg": ("trial",)})
    counts = read_artifact(counts_path, dims={"included": ("subject",)})
    subjects = [str(s) for s in counts["subject"].values[counts["included"].values]]
    return subject_error_distributions(states, subjects, cvar_alpha)[0]


def _deviation_from_errors(errors, source, n_subjects: int, model: dict,
                           seed: int) -> np.ndarray:
    """The recovery design's per-subject deviation sizes from the subjects' errors.

    Parameters
    ----------
    errors : xarray.Dataset
        ``tdm_error``, ``cvar_error``, ``dtdm_error`` over ``subject``; every built-in subject
        (``sub-01`` ...) must be there.
    source : str
        Named in the error message (the lift states).
    n_subjects : int
    model : dict
        ``synth.betas.deviation_model``: the sizes relate to the errors with its R² and t
        (:func:`motorloop.synth.betas.deviation_targets`).
    seed : int
    """
    from motorloop.errors import InputError
    from motorloop.synth.betas import deviation_targets

    names = [f"sub-{s + 1:02d}" for s in range(n_subjects)]
    missing = sorted(set(names) - set(errors["subject"].values))
    if missing:
        raise InputError(source, "subject", f"{', '.join(missing)} have no behavioural errors; "
                         "synth.betas.deviation_model sizes every subject's deviation from them")
    kinds = list(model["r2"])
    e = np.column_stack([errors[f"{k}_error"].sel(subject=names).values for k in kinds])
    sizes = deviation_targets(e, [model["r2"][k] for k in kinds], model["t"], seed)
    for k in ("tdm", "cvar", "dtdm"):  # an error left out gets what the others imply
        column = errors[f"{k}_error"].sel(subject=names).values
        log.info("deviation sizes vs %s error: R2 %.3f (%s)", k,
                 np.corrcoef(sizes, column)[0, 1] ** 2,
                 f"target {model['r2'][k]:.3f}" if k in model["r2"] else "not configured")
    log.info("deviation sizes: mean / sd * sqrt(n) = %.3f (target |t| %.3f)",
             sizes.mean() / sizes.std(ddof=1) * np.sqrt(sizes.size), abs(model["t"]))
    return sizes


def synthesize_betas(inputs, outputs, params):
    """Write the built-in tidy beta table (with ``synth.betas.deviation_model``: each
    subject's rotation deviation sized from its errors, computed from ``inputs.states`` and
    ``inputs.counts``, the P3 lift states and exclusions)."""
    from motorloop.synth.betas import simulate_beta_table

    subjects = _subjects(params)
    model = params["betas"].get("deviation_model")
    deviation = None
    if model is not None:
        errors = _subject_errors(inputs.states, inputs.counts, params["cvar_alpha"])
        deviation = _deviation_from_errors(errors, inputs.states, len(subjects), model,
                                           seed_for(params["seed"], "beta_deviation"))
    frame = simulate_beta_table(subjects, params["subjects"]["n_runs"], params["betas"],
                                seed_for(params["seed"], "betas"), deviation=deviation)
    _write_table(frame, outputs[0])
    log.info("wrote %d beta rows for %d subjects", len(frame), len(subjects))


def synthesize_lift_kinematics(inputs, outputs, params):
    """Write the built-in tidy lift kinematics table."""
    from motorloop.synth.lift import simulate_lift_table

    subjects = _subjects(params)
    frame = simulate_lift_table(subjects, params["subjects"]["n_runs"],
                                params["lift"]["trials_per_run"], params["lift"],
                                seed_for(params["seed"], "lift"))
    _write_table(frame, outputs[0])
    log.info("wrote %d samples of lift kinematics for %d subjects", len(frame), len(subjects))



def ingest_betas(inputs, outputs, params):
    """Tidy beta table -> validated (subject, run, condition, fir_bin, roi) artifact."""
    from motorloop.io.tables import read_beta_table

    betas = read_beta_table(inputs[0])
    write_artifact(betas.to_dataset(), outputs[0], attrs_for("ingest_betas", params, inputs))
    log.info("betas: %s", dict(betas.sizes))


def ingest_lift_kinematics(inputs, outputs, params):
    """Tidy lift table -> validated (trial, sample) traces."""
    from motorloop.io.tables import read_lift_table
    from motorloop.preprocess.kinematics import butter_lowpass_sos, filter_padlen

    sos = butter_lowpass_sos(params["filter"]["rate_hz"], params["filter"]["cutoff_hz"],
                             params["filter"]["order"])
    lift = read_lift_table(inputs[0], min_samples=filter_padlen(sos) + 1)
    write_artifact(lift, outputs[0], attrs_for("ingest_lift_kinematics", params, inputs))
    log.info("lift kinematics: %d trials", lift.sizes["trial"])


