"""Reader of SPM-style FIR beta images with a label atlas (P3), into the tidy-table array.

Inputs, all local files:

- a manifest (TSV/CSV) with ``subject, run, condition, fir_bin, image`` and optionally ``volume``
  (index into a 4D image; 0 when absent), image paths relative to the manifest's folder;
- a label atlas (integer NIfTI, 0 = background), resampled to each beta image's grid by nearest
  neighbour when the grids differ;
- its label list (TSV/CSV ``index, name``), the names being the ROI labels of the result.

Each ROI's beta is the mean over its voxels (nilearn ``NiftiLabelsMasker``). nilearn replaces
non-finite voxels by 0 with a warning; here any non-finite voxel inside an ROI is an error naming
the image, the volume and the ROI (SPM writes NaN outside its analysis mask, so such an ROI is
missing from that run), as is a listed label without voxels or an incomplete design.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from motorloop.errors import InputError
from motorloop.io.tables import BETA_DIMS, _read_table

MANIFEST_COLUMNS = ("subject", "run", "condition", "fir_bin", "image")
LABEL_COLUMNS = ("index", "name")


def _load(path: Path, what: str):
    import nibabel as nib

    if not path.is_file():
        raise InputError(path, what, "not found")
    try:
        return nib.load(path)
    except Exception as exc:  # nibabel raises several types for unreadable files
        raise InputError(path, what, f"not a readable NIfTI image ({exc})") from exc


def _atlas_on(atlas, image, cache: dict):
    key = (image.shape[:3], image.affine.round(6).tobytes())
    if key not in cache:
        same = atlas.shape[:3] == image.shape[:3] and np.allclose(atlas.affine, image.affine)
        if same:
            cache[key] = atlas
        else:
            from nilearn.image import resample_to_img

            cache[key] = resample_to_img(atlas, image, interpolation="nearest",
                                         force_resample=True, copy_header=True)
    return cache[key]


def read_beta_images(manifest: str | os.PathLike, atlas: str | os.PathLike,
                     labels: str | os.PathLike) -> xr.DataArray:
    """Read beta images into a complete (subject, run, condition, fir_bin, roi) array.

    Raises
    ------
    InputError
        For a missing or unreadable file, a missing column, a label without voxels, a
        non-finite voxel inside an ROI, duplicated or missing design cells.
    """
    import nibabel as nib
    from nilearn.maskers import NiftiLabelsMasker

    manifest, atlas_path, labels = Path(manifest), Path(atlas), Path(labels)
    rows = _read_table(manifest, MANIFEST_COLUMNS)
    names = _read_table(labels, LABEL_COLUMNS)
    atlas_img = _load(atlas_path, "atlas")
    atlas_data = np.asarray(atlas_img.dataobj)
    if atlas_data.ndim != 3 or not np.issubdtype(atlas_data.dtype, np.integer):
        raise InputError(atlas_path, "atlas", f"expected a 3-D integer label image, got "
                         f"{atlas_data.ndim}-D {atlas_data.dtype}")
    name_of = dict(zip(names["index"].astype(int), names["name"].astype(str)))
    present = set(np.unique(atlas_data).tolist()) - {0}
    empty = [f"{name} (index {i})" for i, name in name_of.items() if i not in present]
    if empty:
        raise InputError(atlas_path, "label", f"no voxel for {', '.join(empty[:5])}"
                         + (f" and {len(empty) - 5} more" if len(empty) > 5 else ""))
    if "volume" not in rows:
        rows["volume"] = 0
    # Check every image, then extract each atlas grid's volumes with one masker call (nilearn
    # collects garbage on every image access, which dominates when called per image).
    cache, grids = {}, {}
    for image_name, block in rows.groupby("image", sort=False):
        path = manifest.parent / str(image_name)
        image = _load(path, "image")
        labels_img = _atlas_on(atlas_img, image, cache)
        label_data = np.asarray(labels_img.dataobj).astype(np.int64)
        data = np.asarray(image.dataobj, dtype=np.float64)
        data = data[..., None] if data.ndim == 3 else data
        volumes = block["volume"].astype(int).to_numpy()
        if volumes.min() < 0 or volumes.max() >= data.shape[3]:
            raise InputError(path, "volume", f"manifest asks for volume {volumes.max()}, the "
                             f"image has {data.shape[3]}")
        for v in np.unique(volumes):
            bad = ~np.isfinite(data[..., v]) & (label_data > 0)
            if bad.any():
                i = int(np.bincount(label_data[bad]).argmax())
                n_bad = int(np.sum(bad & (label_data == i)))
                raise InputError(path, f"volume {v}, ROI {name_of.get(i, i)}",
                                 f"{n_bad} of {int(np.sum(label_data == i))} voxels are NaN or "
                                 "infinite: the ROI is missing in this image")
        grid = grids.setdefault(id(labels_img), dict(labels=labels_img, affine=image.affine,
                                                     data=[], keys=[]))
        grid["data"].append(data[..., volumes])
        grid["keys"].append(block[list(BETA_DIMS[:-1])])
    tidy = []
    for grid in grids.values():
        masker = NiftiLabelsMasker(labels_img=grid["labels"], strategy="mean").fit()
        values = masker.transform(nib.Nifti1Image(np.concatenate(grid["data"], axis=3),
                                                  grid["affine"]))
        ids = [masker.region_ids_[k] for k in range(values.shape[1])]
        frame = pd.DataFrame(values, columns=[name_of.get(int(i), str(i)) for i in ids])
        frame = frame[[name_of[i] for i in sorted(name_of) if name_of[i] in frame]]
        keys = pd.concat(grid["keys"], ignore_index=True)
        frame = pd.concat([keys, frame], axis=1)
        tidy.append(frame.melt(id_vars=list(BETA_DIMS[:-1]), var_name="roi", value_name="beta"))
    table = pd.concat(tidy, ignore_index=True)
    duplicated = table.duplicated(list(BETA_DIMS))
    if duplicated.any():
        row = table.loc[duplicated].iloc[0]
        raise InputError(manifest, "rows", "two images for " + ", ".join(
            f"{k}={row[k]}" for k in BETA_DIMS[:-1]))
    full = table.set_index(list(BETA_DIMS))["beta"].to_xarray()
    if full.isnull().any():
        missing = full.where(full.isnull(), drop=True)
        first = ", ".join(f"{d}={missing[d].values[0]}" for d in BETA_DIMS)
        raise InputError(manifest, "rows", f"{int(full.isnull().sum())} design cells have no "
                         f"image, first {first}")
    full.name = "beta"
    full.attrs.update(source=str(manifest), atlas=str(atlas_path), units="a.u.")
    return full.transpose(*BETA_DIMS)
