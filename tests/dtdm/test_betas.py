"""P3 betas: validation, ROI sets, treelet features, beta-distance Weibulls per FIR bin,
lift bins, t-tests and PCA curves (motorloop.dtdm.betas)."""

import numpy as np
import pytest
import xarray as xr
import yaml
from scipy import stats
from tests.conftest import ROOT

from motorloop.dtdm.betas import (
    BETA_DIMS,
    beta_distance_comparison,
    beta_distance_weibulls,
    beta_features,
    beta_ttests,
    check_betas,
    lift_bin_selection,
    pca_variance_curves,
    roi_sets,
    treelet_features,
)
from motorloop.dtdm.conditions import ConditionDesign
from motorloop.errors import InputError

CFG = yaml.safe_load((ROOT / "config.yaml").read_text())["dtdm"]
DESIGN = ConditionDesign.from_config(CFG["conditions"], CFG["block_trials"])
ROIS = [f"{s} {side}" for s in ("GM Cerebellum", "GM Insula Ig1", "GM Visual cortex V1 BA17",
                                "GM Hippocampus subiculum") for side in ("L", "R")]


def _betas(n_subjects=3, n_runs=2, n_bins=4, seed=0, values=None):
    rng = np.random.default_rng(seed)
    shape = (n_subjects, n_runs, len(DESIGN.names), n_bins, len(ROIS))
    return xr.DataArray(
        rng.normal(size=shape) if values is None else values, dims=BETA_DIMS,
        coords={"subject": [f"s{i}" for i in range(n_subjects)], "run": np.arange(1, n_runs + 1),
                "condition": list(DESIGN.names), "fir_bin": np.arange(n_bins), "roi": ROIS},
        name="beta")


def test_check_betas_orders_conditions_as_the_design():
    betas = _betas().isel(condition=[3, 0, 1, 2, 6, 5, 4])
    checked = check_betas(betas, DESIGN, n_fir_bins=4)
    assert list(checked["condition"].values) == list(DESIGN.names)


def test_nan_betas_name_the_first_bad_cell():
    betas = _betas()
    betas[1, 0, 3, 2, 5] = np.nan
    with pytest.raises(InputError, match=r"betas.nc: beta: 1 NaN or infinite values \(first at "
                       r"subject=s1, run=1, condition=rot_11, fir_bin=2, roi=GM Visual cortex V1 BA17 R\)"):
        check_betas(betas, DESIGN, n_fir_bins=4, source="betas.nc")


def test_a_missing_condition_is_an_input_error():
    with pytest.raises(InputError, match=r"condition: missing \['rot_11'\]"):
        check_betas(_betas().drop_sel(condition="rot_11"), DESIGN, n_fir_bins=4)


def test_a_fir_bin_count_other_than_the_config_is_an_input_error():
    with pytest.raises(InputError, match="4 bins, the config .* says 17"):
        check_betas(_betas(), DESIGN, n_fir_bins=17)


def test_sensorimotor_set_takes_both_hemispheres_of_the_listed_structures():
    sets, missing = roi_sets(ROIS, ["GM Cerebellum", "GM Insula Ig1", "GM Insula Id1"])
    assert sets["global"] == ROIS
    assert sets["sensorimotor"] == ROIS[:4]
    assert missing == ["GM Insula Id1"]


def test_no_sensorimotor_roi_is_an_input_error():
    with pytest.raises(InputError, match="0 ROI"):
        roi_sets(ROIS, ["GM Primary motor cortex BA4a"])


def test_treelet_features_match_the_transform_fitted_per_bin():
    from motorloop.preprocess.treelets import TreeletTransform

    betas = _betas()
    sets = {"global": ROIS, "sensorimotor": ROIS[:4]}
    out = treelet_features(betas, sets, n_features=3)
    assert out["features"].dims == ("roi_set", "subject", "run", "condition", "fir_bin",
                                    "feature")
    flat = betas.sel(roi=ROIS[:4]).isel(fir_bin=2).values.reshape(-1, 4)
    expected = TreeletTransform(3).fit(flat).transform(flat)
    got = out["features"].sel(roi_set="sensorimotor").isel(fir_bin=2).values.reshape(-1, 3)
    np.testing.assert_allclose(got, expected)


def test_more_features_than_rois_is_an_input_error():
    with pytest.raises(InputError, match="sensorimotor set has 2 ROIs, fewer than the 3"):
        treelet_features(_betas(), {"global": ROIS, "sensorimotor": ROIS[:2]}, 3)


def _features(shift, n_subjects=4, n_runs=3, n_bins=3, k=2, seed=0):
    """Features whose rotation vectors sit ``shift[subject]`` away in the last bin only."""
    rng = np.random.default_rng(seed)
    f = rng.normal(0, 0.1, (1, n_subjects, n_runs, len(DESIGN.names), n_bins, k))
    rot = DESIGN.names.index("rot_11")
    f[0, :, :, rot, -1, 0] += np.asarray(shift)[:, None]
    return xr.Dataset(
        {"features": (("roi_set", "subject", "run", "condition", "fir_bin", "feature"), f)},
        coords={"roi_set": ["global"], "subject": [f"s{i}" for i in range(n_subjects)],
                "condition": list(DESIGN.names), "fir_bin": np.arange(n_bins)})


def test_beta_deviation_grows_with_the_rotation_shift_in_its_bin_only():
    shift = np.array([1.0, 2.0, 3.0, 4.0])
    w = beta_distance_weibulls(_features(shift), DESIGN)
    dev = w["deviation"].sel(roi_set="global")
    assert np.all(np.abs(dev.isel(fir_bin=0).values) < 0.05)
    error = w["subject_mean"].sel(roi_set="global", distribution="error").isel(fir_bin=-1)
    np.testing.assert_allclose(error.values, shift, atol=0.1)  # error distances ~ the shift
    assert np.all(np.diff(dev.isel(fir_bin=-1).values) > 0.8)
    assert w["condition_mean"].sel(condition="rot_11").isel(fir_bin=-1) > w[
        "condition_mean"].sel(condition="pre_2_4").isel(fir_bin=-1)


def test_subject_weibull_means_are_fits_of_within_subject_distances():
    from motorloop.analysis.weibull import fit_weibull, pairwise_distances, weibull_mean

    feats = _features(np.ones(4))
    w = beta_distance_weibulls(feats, DESIGN)
    f = feats["features"].sel(roi_set="global", subject="s2").isel(fir_bin=1).values
    pp = [DESIGN.names.index(c) for c in DESIGN.prepost]
    rot = [DESIGN.names.index("rot_11")]
    a = f[:, pp].reshape(-1, 2)
    ideal = weibull_mean(fit_weibull(pairwise_distances(a)))
    error = weibull_mean(fit_weibull(pairwise_distances(a, f[:, rot].reshape(-1, 2))))
    got = w["subject_mean"].sel(roi_set="global", subject="s2").isel(fir_bin=1)
    np.testing.assert_allclose(got.values, [ideal, error])


def test_beta_ttests_are_paired_t_of_the_bin_averaged_means():
    rng = np.random.default_rng(1)
    means = xr.DataArray(rng.uniform(1, 2, (5, 2, 4)), dims=("subject", "distribution",
                                                             "fir_bin"),
                         coords={"distribution": ["ideal", "error"], "fir_bin": np.arange(4)})
    bins = xr.Dataset({"is_pre_lift_bin": ("fir_bin", [True, True, False, False]),
                       "is_lift_bin": ("fir_bin", [False, False, True, True])},
                      coords={"fir_bin": np.arange(4)})
    out = beta_ttests(means, bins)
    lift = means.isel(fir_bin=[2, 3]).mean("fir_bin")
    expected = stats.ttest_rel(lift.sel(distribution="ideal"), lift.sel(distribution="error"))
    assert float(out["t"].sel(bin_set="lift")) == pytest.approx(expected.statistic)
    assert float(out["p"].sel(bin_set="lift")) == pytest.approx(expected.pvalue)
    assert int(out["df"].sel(bin_set="pre_lift")) == 4
    assert out["bins"].sel(bin_set="lift").item() == "2 3"


def test_paper_design_selects_lift_bins_15_and_16():
    b = CFG["betas"]
    bins = lift_bin_selection(b["n_fir_bins"], b["fir_bin_s"], b["pre_lift_onset_bin"],
                              b["lift_onset_bin"], b["hrf"], b["hrf_microtime"],
                              b["lift_threshold"], b["pre_lift_bins"])
    assert bins["fir_bin"].values[bins["is_lift_bin"].values].tolist() == [15, 16]
    assert bins["fir_bin"].values[bins["is_pre_lift_bin"].values].tolist() == [0, 1]
    np.testing.assert_allclose(bins["lift_margin"].values,
                               bins["p_lift"].values - b["lift_threshold"])
    assert bins.attrs["lift_threshold"] == b["lift_threshold"]
    # the lift bins are the bins with a positive margin; bin 14 falls just short (issue 21)
    assert (bins["lift_margin"].values > 0).tolist() == bins["is_lift_bin"].values.tolist()
    assert -0.01 < float(bins["lift_margin"].sel(fir_bin=14)) < 0


def test_pre_lift_bins_overlapping_the_lift_bins_are_a_config_error():
    with pytest.raises(InputError, match="pre_lift_bins"):
        lift_bin_selection(17, 0.4, 0, 3, [6, 16, 1, 1, 6, 0, 32], 16, 0.5, [0, 16])


def test_pca_curves_reach_one_and_count_components_of_a_rank_two_signal():
    rng = np.random.default_rng(0)
    n = 3 * 2 * 7
    signal = rng.normal(size=(n, 2)) @ np.array([[10.0] * 8, [0, 5.0] * 4])
    values = (signal + rng.normal(0, 0.01, (n, 8))).reshape(3, 2, 7, 1, 8)
    curves = pca_variance_curves(_betas(n_bins=1, values=values), fraction=0.99)
    c = curves["cumulative_explained_variance"].isel(fir_bin=0).values
    assert c[-1] == pytest.approx(1.0)
    assert np.all(np.diff(c) >= -1e-12)
    assert int(curves["n_pcs_for_fraction"].isel(fir_bin=0)) == 2


def test_beta_features_are_the_treelets_of_both_sets_and_the_global_pca():
    betas = _betas().isel(condition=[3, 0, 1, 2, 6, 5, 4])  # checked: back in design order
    out, missing = beta_features(betas, DESIGN, n_fir_bins=4,
                                 structures=["GM Cerebellum", "GM Insula Id1"], n_features=2,
                                 pca_fraction=0.5, source="betas.nc")
    assert missing == ["GM Insula Id1"]
    checked = check_betas(betas, DESIGN, n_fir_bins=4)
    sets = {"global": ROIS, "sensorimotor": ROIS[:2]}
    xr.testing.assert_equal(out["features"], treelet_features(checked, sets, 2)["features"])
    xr.testing.assert_equal(out["n_pcs_for_fraction"],
                            pca_variance_curves(checked, 0.5)["n_pcs_for_fraction"])
    assert out["n_rois"].values.tolist() == [8, 2]
    assert out.attrs["sensorimotor_rois"] == "GM Cerebellum L; GM Cerebellum R"
    assert out.attrs["fraction"] == 0.5
    with pytest.raises(InputError, match="betas.nc: fir_bin"):
        beta_features(betas, DESIGN, n_fir_bins=5, structures=["GM Cerebellum"], n_features=2,
                      pca_fraction=0.5, source="betas.nc")


def test_mean_beta_deviation_averages_the_deviation_over_the_lift_bins():
    features = _features(np.array([1.0, 2.0, 3.0, 4.0]))
    features = xr.concat([features, features.assign_coords(roi_set=["sensorimotor"])], "roi_set")
    bins = xr.Dataset({"is_pre_lift_bin": ("fir_bin", [True, False, False]),
                       "is_lift_bin": ("fir_bin", [False, True, True]),
                       "time": ("time", [0.0, 0.1])},
                      coords={"fir_bin": np.arange(3)})
    out = beta_distance_comparison(features, DESIGN, bins)
    weibulls = beta_distance_weibulls(features, DESIGN)
    xr.testing.assert_allclose(out["mean_beta_deviation"],
                               weibulls["deviation"].isel(fir_bin=[1, 2]).mean("fir_bin"))
    assert out.attrs["lift_bins"] == "1 2"
    assert "time" not in out.dims
    assert out["t_bins"].sel(bin_set="lift").item() == "1 2"
    assert int(out["t_df"].sel(bin_set="lift")) == 3


def test_the_sensorimotor_set_is_every_sub_area_of_the_papers_eight_structures():
    from motorloop.synth.betas import (OTHER_STRUCTURES, SENSORIMOTOR_GROUPS,
                                       SENSORIMOTOR_STRUCTURES, roi_names)

    configured = CFG["betas"]["sensorimotor_structures"]
    assert sorted(configured) == sorted(SENSORIMOTOR_STRUCTURES)
    assert len(SENSORIMOTOR_GROUPS) == 8
    for area in ("hIP3", "Ig2", "OP2", "OP3", "5L", "5M", "7M", "7P", "7PC"):
        assert any(s.endswith(f" {area}") for s in configured), area
    # no sub-area of a sensorimotor structure is filed under "other"
    stems = ("Anterior intra-parietal sulcus", "Cerebellum", "Insula", "Primary motor cortex",
             "Parietal operculum", "Primary somatosensory cortex", "Superior parietal lobule")
    assert not [s for s in OTHER_STRUCTURES if any(stem in s for stem in stems)]
    # the atlas: 62 structures, 124 left/right labels
    assert len(roi_names(62)) == 124 and len(set(roi_names(62))) == 124
