"""Synthetic FIR betas (P3): subjects x runs x conditions x FIR bins x atlas ROIs, as a tidy table.

Every condition shares a reach and a lift response shaped by a double-gamma hemodynamic response;
the rotation condition adds, in the bins where the lift response is strong, a deviation along a
fixed ROI pattern whose size is proportional to the subject's roll jump
(:class:`motorloop.synth.lift.SubjectAdaptation`). That proportionality is the ground truth that
P3's relation "DTDM error vs mean beta deviation" must recover.
"""

from __future__ import annotations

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


def simulate_beta_table(subjects: list[SubjectAdaptation], n_runs: int, params: dict,
                        seed: int) -> pd.DataFrame:
    """Tidy table ``subject, run, condition, fir_bin, roi, beta``."""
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
    mean_jump = np.mean([s.jump_deg for s in subjects])
    frames = []
    for s, subject in enumerate(subjects):
        offset = rng.normal(0.0, params["subject_sd"], len(rois))
        for run in range(1, n_runs + 1):
            for condition in CONDITIONS:
                response = np.outer(params["lift_amplitude"] * lift
                                    + params["reach_amplitude"] * reach, roi_gain) + offset
                if condition == ROTATION_CONDITION:
                    size = params["rotation_effect"] * subject.jump_deg / mean_jump
                    response = response + size * np.outer(lift / lift.max(), pattern)
                beta = response + rng.normal(0.0, params["noise_sd"], response.shape)
                frames.append(pd.DataFrame({
                    "subject": f"sub-{s + 1:02d}", "run": run, "condition": condition,
                    "fir_bin": np.repeat(bins, len(rois)), "roi": np.tile(rois, bins.size),
                    "beta": beta.ravel(),
                }))
    return pd.concat(frames, ignore_index=True)
