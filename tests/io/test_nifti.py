"""SPM-style beta images + label atlas: the built-in writer and the reader (motorloop.io.nifti)."""

import nibabel as nib
import numpy as np
import pandas as pd
import pytest

from motorloop.errors import InputError
from motorloop.io.nifti import read_beta_images
from motorloop.synth.betas_nifti import image_name, write_beta_images

ROIS = ["GM Cerebellum L", "GM Cerebellum R", "GM Insula Ig1 L"]


def _table(seed=0):
    rng = np.random.default_rng(seed)
    rows = [dict(subject=s, run=r, condition=c, fir_bin=b, roi=roi, beta=rng.normal())
            for s in ("sub-01", "sub-02") for r in (1, 2) for c in ("pre_2_4", "rot_11")
            for b in range(3) for roi in ROIS]
    return pd.DataFrame(rows)


@pytest.fixture
def images(tmp_path):
    frame = _table()
    manifest = write_beta_images(frame, tmp_path, seed=1)
    return frame, manifest, tmp_path / "atlas.nii.gz", tmp_path / "labels.tsv"


def _as_table(betas):
    return betas.to_dataframe().reset_index()


def test_images_read_back_as_the_table_they_were_written_from(images):
    frame, *paths = images
    betas = read_beta_images(*paths)
    assert betas.dims == ("subject", "run", "condition", "fir_bin", "roi")
    got = _as_table(betas).merge(frame, on=["subject", "run", "condition", "fir_bin", "roi"])
    assert len(got) == len(frame)
    np.testing.assert_allclose(got.beta_x, got.beta_y, atol=1e-6)


def test_voxels_scatter_inside_each_roi(images):
    _, manifest, atlas, _ = images
    data = nib.load(manifest.parent / image_name("sub-01", 1)).get_fdata()
    labels = nib.load(atlas).get_fdata()
    assert np.std(data[..., 0][labels == 1]) > 0.05


def test_an_atlas_on_a_finer_grid_is_resampled_to_the_images(images, tmp_path):
    _, manifest, atlas, labels = images
    coarse = nib.load(atlas)
    fine = np.repeat(np.repeat(np.repeat(np.asarray(coarse.dataobj), 2, 0), 2, 1), 2, 2)
    affine = coarse.affine.copy()
    affine[:3, :3] /= 2
    affine[:3, 3] -= 0.75  # voxel centres of the 1.5 mm grid inside the 3 mm voxels
    path = tmp_path / "fine_atlas.nii.gz"
    nib.save(nib.Nifti1Image(fine.astype(np.int16), affine), path)
    np.testing.assert_allclose(read_beta_images(manifest, path, labels).values,
                               read_beta_images(manifest, atlas, labels).values, atol=1e-6)


def test_an_roi_missing_in_one_runs_image_names_image_volume_and_roi(images):
    _, manifest, atlas, labels = images
    path = manifest.parent / image_name("sub-02", 2)
    img = nib.load(path)
    data = np.asarray(img.dataobj).copy()
    data[..., 4][np.asarray(nib.load(atlas).dataobj) == 3] = np.nan
    nib.save(nib.Nifti1Image(data, img.affine), path)
    with pytest.raises(InputError, match=r"sub-02_run-2_betas.nii.gz: volume 4, ROI GM Insula "
                                         r"Ig1 L: 8 of 8 voxels are NaN or infinite"):
        read_beta_images(manifest, atlas, labels)


def test_a_label_without_voxels_is_an_input_error(images):
    _, manifest, atlas, labels = images
    with open(labels, "a") as handle:
        handle.write("4\tGM Insula Id1 L\n")
    with pytest.raises(InputError, match=r"label: no voxel for GM Insula Id1 L \(index 4\)"):
        read_beta_images(manifest, atlas, labels)


def test_a_missing_image_file_is_an_input_error(images):
    _, manifest, atlas, labels = images
    (manifest.parent / image_name("sub-01", 2)).unlink()
    with pytest.raises(InputError, match="sub-01_run-2_betas.nii.gz: image: not found"):
        read_beta_images(manifest, atlas, labels)


def test_a_design_cell_without_an_image_is_an_input_error(images):
    _, manifest, atlas, labels = images
    rows = pd.read_csv(manifest, sep="\t")
    rows = rows[~((rows.subject == "sub-02") & (rows.run == 1) & (rows.condition == "rot_11")
                  & (rows.fir_bin == 2))]
    rows.to_csv(manifest, sep="\t", index=False)
    with pytest.raises(InputError, match=r"rows: 3 design cells have no image, first "
                                         r"subject=sub-02, run=1, condition=rot_11, fir_bin=2"):
        read_beta_images(manifest, atlas, labels)
