"""ηµSim's fit table: the Procrustes disparity it reports is the pooled one, not the mean of the
per-condition disparities that the cycling and reaching tables report."""

import numpy as np
import pytest
import xarray as xr

from motorloop.analysis.procrustes import procrustes_disparity
from motorloop.musim.nusim import nusim_fit_table, pooled_procrustes_disparity

SPLITS = ["train", "interpolated", "train", "extrapolated"]


def _rotated_per_condition(recorded, rng):
    """Each condition of ``recorded`` turned by a rotation of its own."""
    n = recorded.shape[-1]
    return np.stack([c @ np.linalg.qr(rng.normal(size=(n, n)))[0] for c in recorded])


def test_pooling_the_conditions_sees_rotations_that_differ_between_them():
    rng = np.random.default_rng(0)
    recorded = rng.normal(size=(4, 30, 3))
    turned = _rotated_per_condition(recorded, rng)
    per_condition = procrustes_disparity(xr.DataArray(recorded, dims=("condition", "time", "unit")),
                                         xr.DataArray(turned, dims=("condition", "time", "unit")))
    np.testing.assert_allclose(per_condition["disparity"].values, 0.0, atol=1e-12)
    assert pooled_procrustes_disparity(recorded, turned) > 0.1
    # one rotation for every condition is forgiven pooled too
    same = recorded @ np.linalg.qr(rng.normal(size=(3, 3)))[0]
    assert pooled_procrustes_disparity(recorded, same) == pytest.approx(0.0, abs=1e-12)


def test_the_table_reports_the_pooled_disparity_of_each_split_by_that_name():
    rng = np.random.default_rng(1)
    recorded = rng.normal(size=(4, 30, 3))
    turned = _rotated_per_condition(recorded, rng)
    table = nusim_fit_table({"turned": turned}, recorded, SPLITS, ["a", "b", "c"])
    rows = table[table.analysis == "procrustes_disparity_pooled"].set_index("split").score
    assert "procrustes_disparity" not in set(table.analysis)
    seen, unseen = [0, 2], [1, 3]
    assert rows["seen"] == pooled_procrustes_disparity(recorded[seen], turned[seen])
    assert rows["unseen"] == pooled_procrustes_disparity(recorded[unseen], turned[unseen])
    assert rows["overall"] == pooled_procrustes_disparity(recorded, turned)
