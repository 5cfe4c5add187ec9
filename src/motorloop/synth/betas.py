"""Synthetic FIR betas (P3): subjects x runs x conditions x FIR bins x atlas ROIs, as a tidy table.

Every condition shares a reach and a lift response shaped by a double-gamma hemodynamic response;
the rotation condition adds, in the bins where the lift response is strong, a deviation along a
fixed ROI pattern whose size is proportional to the subject's roll jump
(:class:`motorloop.synth.lift.SubjectAdaptation`). That proportionality is the ground truth that
P3's relation "DTDM error vs mean beta deviation" must recover.

The recovery design (``synth.betas.deviation_model``, profiles/p3_recovery.yaml) sizes each
subject's deviation from its realised behavioural errors instead (:func:`deviation_targets`):
the sizes correlate with the errors as the paper's R² say and their mean over sd gives the
paper's lift-bin t.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy.stats import gamma

from motorloop.synth.lift import SubjectAdaptation

CONDITIONS = ("pre_2_4", "pre_5_7", "pre_8_10", "rot_11", "post_12_14", "post_15_17",
              "post_18_20")
ROTATION_CONDITION = "rot_11"
# Structures of the Juelich histological atlas (FSL). SENSORIMOTOR_STRUCTURES are every sub-area
# that the atlas labels for P3's eight sensorimotor structures (§2.5: AIPS, cerebellum, insula,
# 4a, 4p, parietal operculum, primary somatosensory cortex, SPL).
SENSORIMOTOR_GROUPS = {
    "anterior intra-parietal sulcus": tuple(
        f"GM Anterior intra-parietal sulcus hIP{k}" for k in (1, 2, 3)),
    "cerebellum": ("GM Cerebellum",),
    "insula": ("GM Insula Id1", "GM Insula Ig1", "GM Insula Ig2"),
    "motor 4a": ("GM Primary motor cortex BA4a",),
    "motor 4p": ("GM Primary motor cortex BA4p",),
    "parietal operculum": tuple(
        f"GM Secondary somatosensory cortex / Parietal operculum OP{k}" for k in (1, 2, 3, 4)),
    "primary somatosensory cortex": tuple(
        f"GM Primary somatosensory cortex BA{k}" for k in ("1", "2", "3a", "3b")),
    "superior parietal lobule": tuple(
        f"GM Superior parietal lobule {k}" for k in ("5Ci", "5L", "5M", "7A", "7M", "7P", "7PC")),
}
SENSORIMOTOR_STRUCTURES = tuple(s for group in SENSORIMOTOR_GROUPS.values() for s in group)
OTHER_STRUCTURES = tuple(
    f"GM {name}" for name in (
        "Amygdala centromedian group", "Amygdala laterobasal group", "Broca's area BA44",
        "Broca's area BA45", "Hippocampus cornu ammonis", "Hippocampus dentate gyrus",
        "Hippocampus entorhinal cortex", "Hippocampus subiculum", "Inferior parietal lobule PF",
        "Inferior parietal lobule PFcm", "Inferior parietal lobule PFm", "Inferior parietal lobule PGa",
        "Inferior parietal lobule PGp", "Lateral geniculate body", "Medial geniculate body",
        "Premotor cortex BA6", "Visual cortex V1 BA17", "Visual cortex V2 BA18", "Visual cortex V3V",
        "Visual cortex V4", "Visual cortex V5", "Mammillary body",
    )
) + tuple(f"WM {name}" for name in (
    "Acoustic radiation", "Callosal body", "Cingulum", "Corticospinal tract", "Fornix",
    "Inferior occipito-frontal fascicle", "Lateral geniculate body", "Mamillary body",
    "Medial geniculate body", "Optic radiation", "Superior longitudinal fascicle I",
    "Superior longitudinal fascicle II", "Superior longitudinal fascicle III",
    "Superior occipito-frontal fascicle", "Uncinate fascicle", "Inferior longitudinal fascicle",
))


def roi_names(n_structures: int) -> list[str]:
    """Left/right labels of the first ``n_structures`` structures (sensorimotor ones first)."""
    structures = (SENSORIMOTOR_STRUCTURES + OTHER_STRUCTURES)[:n_structures]
    if len(structures) < n_structures:
        raise ValueError(f"at most {len(SENSORIMOTOR_STRUCTURES + OTHER_STRUCTURES)} structures")
    return [f"{s} {side}" for s in structures for side in ("L", "R")]


def double_gamma(t_s: np.ndarray) -> np.ndarray:
    """A double-gamma hemodynamic response (peak 6 s, undershoot 16 s, ratio 1/6), zero for t<0."""
    t_s = np.asarray(t_s, dtype=float)
    return np.where(t_s > 0, gamma.pdf(t_s, 6.0) - gamma.pdf(t_s, 16.0) / 6.0, 0.0)


def deviation_targets(errors: np.ndarray, r2: Sequence[float], t: float, seed: int,
                      min_fraction: float = 0.1, max_draws: int = 100) -> np.ndarray:
    """Per-subject rotation-deviation sizes whose relations to the errors have given R² and t.

    With ``z`` the sizes centred and scaled to unit sd, the sample Pearson correlation of
    ``z`` with error column ``k`` is exactly ``sqrt(r2[k])`` (so a least-squares line of that
    error on the sizes has R² ``r2[k]``), and ``mean / sd`` of the sizes is
    ``|t| / sqrt(n)`` (so a one-sample t of the sizes, and of a deviation proportional to them,
    is ``|t|``). ``z = E b + sqrt(1 - rho' C^-1 rho) u``, where ``E`` are the standardised
    errors, ``C`` their correlation matrix, ``b = C^-1 rho`` and ``u`` a unit-sd draw made
    orthogonal to the errors, so the requested correlations hold in the sample, not only in
    expectation. ``u`` is drawn again (up to ``max_draws`` times) until every size is at least
    ``min_fraction`` of the mean, so the sizes are a draw conditional on being positive.

    Parameters
    ----------
    errors : array_like, shape (n_subjects, n_errors)
        Each subject's behavioural errors (e.g. TDM, CVaR, DTDM), one column each.
    r2 : sequence of float
        Target R² in [0, 1) of each column; the correlations are taken positive (a larger
        error, a larger deviation).
    t : float
        Target t of the sizes; only ``|t|`` is used (the P3 t is ideal minus error, negative
        for a positive deviation).
    seed : int
        Seeds ``u``.
    min_fraction : float
        Smallest size kept, as a fraction of the mean size.
    max_draws : int
        Draws of ``u`` tried.

    Returns
    -------
    numpy.ndarray, shape (n_subjects,)
        Positive sizes (arbitrary units: the caller scales them).

    Raises
    ------
    ValueError
        On fewer subjects than errors + 2, non-finite or constant errors, an R² outside [0, 1),
        correlations the errors cannot all have at once (``rho' C^-1 rho > 1``: the errors'
        own correlations rule them out), or a ``|t|`` too small to keep every size above
        ``min_fraction`` of the mean in ``max_draws`` draws.
    """
    e = np.asarray(errors, dtype=float)
    rho = np.sqrt(np.asarray(r2, dtype=float))
    n = e.shape[0] if e.ndim == 2 else 0
    if e.ndim != 2 or e.shape[1] != rho.size or n < e.shape[1] + 2:
        raise ValueError(f"deviation_targets: expected (n_subjects, {rho.size}) errors with at "
                         f"least {rho.size + 2} subjects, got shape {e.shape}")
    if not np.isfinite(e).all() or np.any(e.std(axis=0) == 0):
        raise ValueError("deviation_targets: the errors must be finite and vary over subjects")
    if not np.all((rho >= 0) & (rho < 1)):
        raise ValueError(f"deviation_targets: R² must lie in [0, 1), got {list(r2)}")
    z_e = (e - e.mean(axis=0)) / e.std(axis=0, ddof=1)
    corr = z_e.T @ z_e / (n - 1)
    b = np.linalg.lstsq(corr, rho, rcond=None)[0]
    explained = float(rho @ b)
    # a collinear C (two errors that move together) only admits rho in its column space
    if explained > 1 or not np.allclose(corr @ b, rho, atol=1e-9):
        raise ValueError(f"deviation_targets: no deviation correlates with the errors as "
                         f"R² {list(r2)} say: their correlation matrix {np.round(corr, 3)} "
                         f"needs rho' C^-1 rho <= 1 (got {explained:.3f})")
    design = np.column_stack([np.ones(n), z_e])
    for attempt in range(max_draws):
        # u: a standard normal draw with the mean and the errors projected out, at unit sd
        u = np.random.default_rng([seed, 3, attempt]).standard_normal(n)
        u -= design @ np.linalg.lstsq(design, u, rcond=None)[0]
        u /= u.std(ddof=1)
        z = z_e @ b + np.sqrt(1.0 - explained) * u
        sizes = abs(float(t)) / np.sqrt(n) + z
        # a size near 0 would put a deviation under the noise of the measured distances, where
        # the measured deviation is no longer affine in the size: u is drawn again
        if np.all(sizes >= min_fraction * sizes.mean()):
            return sizes
    raise ValueError(f"deviation_targets: no draw of {max_draws} kept every size above "
                     f"{min_fraction} x the mean at |t| = {abs(t)} (mean / sd "
                     f"{abs(t) / np.sqrt(n):.2f}); a larger |t| is needed")


def simulate_beta_table(subjects: list[SubjectAdaptation], n_runs: int, params: dict,
                        seed: int, deviation: Sequence[float] | None = None) -> pd.DataFrame:
    """Tidy table ``subject, run, condition, fir_bin, roi, beta``.

    Parameters
    ----------
    subjects : list of SubjectAdaptation
    n_runs : int
    params : dict
        ``synth.betas``.
    seed : int
    deviation : sequence of float, optional
        Each subject's relative rotation-deviation size (e.g. :func:`deviation_targets`);
        the subject's size is ``rotation_effect * deviation / mean(deviation)``. None (the
        default design): its roll jump over the mean jump.
    """
    rng = np.random.default_rng(seed)
    rois = roi_names(params["n_structures"])
    bins = np.arange(params["n_fir_bins"])
    bin_s = params["fir_bin_s"]
    # bin centres relative to lift onset, which falls at the start of bin ``lift_bin``
    t_lift = (bins - params["lift_bin"] + 0.5) * bin_s
    lift = double_gamma(t_lift)
    reach = double_gamma(t_lift + params["reach_before_lift_s"])
    roi_gain = rng.uniform(0.5, 1.5, len(rois))
    pattern = rng.standard_normal(len(rois))
    pattern /= np.linalg.norm(pattern) / np.sqrt(len(rois))
    if deviation is None:
        weight = [s.jump_deg for s in subjects]
    else:
        weight = np.asarray(deviation, dtype=float)
        if weight.shape != (len(subjects),) or not np.all(weight > 0):
            raise ValueError(f"deviation: expected {len(subjects)} positive sizes, one per "
                             f"subject, got {weight}")
    mean_weight = np.mean(weight)
    frames = []
    for s in range(len(subjects)):
        offset = rng.normal(0.0, params["subject_sd"], len(rois))
        for run in range(1, n_runs + 1):
            for condition in CONDITIONS:
                response = np.outer(params["lift_amplitude"] * lift
                                    + params["reach_amplitude"] * reach, roi_gain) + offset
                if condition == ROTATION_CONDITION:
                    size = params["rotation_effect"] * weight[s] / mean_weight
                    response = response + size * np.outer(lift / lift.max(), pattern)
                beta = response + rng.normal(0.0, params["noise_sd"], response.shape)
                frames.append(pd.DataFrame({
                    "subject": f"sub-{s + 1:02d}", "run": run, "condition": condition,
                    "fir_bin": np.repeat(bins, len(rois)), "roi": np.tile(rois, bins.size),
                    "beta": beta.ravel(),
                }))
    return pd.concat(frames, ignore_index=True)
