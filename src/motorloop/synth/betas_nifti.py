"""The built-in FIR betas written as SPM-style beta images with a label atlas (P3).

SPM writes one beta image per regressor; here the images of one subject and run are the volumes
of one 4D NIfTI, in (condition, fir_bin) order, and a manifest says which volume is which:

- ``atlas.nii.gz``: integer labels on the same 3 mm grid, each ROI a cube of voxels, 0 outside;
- ``labels.tsv``: ``index, name`` (the atlas' label list, as FSL's Juelich XML gives it);
- ``manifest.tsv``: ``subject, run, condition, fir_bin, image, volume`` (image relative to the
  manifest's folder);
- ``<subject>_run-<run>_betas.nii.gz``: the beta volumes.

Inside an ROI the voxels scatter around the table's beta with a mean of exactly that beta (up to
float32 rounding), so reading the images back with a labels masker gives the tidy table again.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

VOXEL_MM = 3.0
ROI_EDGE = 2  # each ROI is a 2 x 2 x 2 cube of voxels


def image_name(subject: str, run) -> str:
    """File name of one subject and run's 4D beta image."""
    return f"{subject}_run-{run}_betas.nii.gz"


def _atlas(n_rois: int) -> np.ndarray:
    per_axis = int(np.ceil(n_rois ** (1 / 3)))
    shape = (per_axis * ROI_EDGE,) * 3
    atlas = np.zeros(shape, dtype=np.int16)
    for k in range(n_rois):
        i, j, m = np.unravel_index(k, (per_axis,) * 3)
        atlas[i * ROI_EDGE:(i + 1) * ROI_EDGE, j * ROI_EDGE:(j + 1) * ROI_EDGE,
              m * ROI_EDGE:(m + 1) * ROI_EDGE] = k + 1
    return atlas


def write_beta_images(frame: pd.DataFrame, folder, seed: int, voxel_sd: float = 0.2) -> Path:
    """Write a tidy beta table (``subject, run, condition, fir_bin, roi, beta``) as beta images.

    Parameters
    ----------
    frame : pandas.DataFrame
        The table, complete (every ROI for every subject, run, condition and FIR bin).
    folder : path
        Output folder (created); receives the atlas, labels, manifest and one image per run.
    seed : int
        Seeds the voxel scatter.
    voxel_sd : float
        Standard deviation of the voxels around their ROI's beta.

    Returns
    -------
    pathlib.Path
        The manifest.
    """
    import nibabel as nib

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rois = list(dict.fromkeys(frame["roi"]))
    atlas = _atlas(len(rois))
    affine = np.diag([VOXEL_MM, VOXEL_MM, VOXEL_MM, 1.0])
    affine[:3, 3] = -VOXEL_MM * np.array(atlas.shape) / 2
    nib.save(nib.Nifti1Image(atlas, affine), folder / "atlas.nii.gz")
    pd.DataFrame({"index": np.arange(1, len(rois) + 1), "name": rois}).to_csv(
        folder / "labels.tsv", sep="\t", index=False)
    rng = np.random.default_rng(seed)
    inside = atlas > 0
    label = atlas[inside] - 1
    manifest = []
    keys = ["subject", "run", "condition", "fir_bin"]
    for (subject, run), block in frame.groupby(["subject", "run"], sort=True):
        table = block.pivot_table(index=["condition", "fir_bin"], columns="roi",
                                  values="beta")[rois]
        volumes = np.zeros(atlas.shape + (len(table),), dtype=np.float32)
        for v, betas in enumerate(table.to_numpy()):
            scatter = rng.normal(0.0, voxel_sd, label.size)
            scatter -= np.bincount(label, scatter)[label] / np.bincount(label)[label]
            volumes[..., v][inside] = betas[label] + scatter
        name = image_name(subject, run)
        nib.save(nib.Nifti1Image(volumes, affine), folder / name)
        manifest.append(pd.DataFrame(
            [dict(zip(keys, (subject, run, *idx)), image=name, volume=v)
             for v, idx in enumerate(table.index)]))
    path = folder / "manifest.tsv"
    pd.concat(manifest, ignore_index=True).to_csv(path, sep="\t", index=False)
    return path
