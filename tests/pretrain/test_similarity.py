"""A model's activity against each recorded session (motorloop.pretrain.similarity)."""

import numpy as np
import pytest
import xarray as xr

from motorloop.analysis.cca import cc_auc
from motorloop.errors import InputError
from motorloop.pretrain.similarity import model_vs_sessions

N_COND, N_TIME = 8, 30


def _activity(rates, **attrs):
    ds = xr.Dataset({"rates": (("condition", "time", "unit"), rates)},
                    coords={"time": np.arange(rates.shape[1]) * 0.01})
    ds.attrs.update(attrs)
    return ds


def _model(rng, n_units=20):
    return _activity(rng.normal(size=(N_COND, N_TIME, n_units)), model="sr_dense", family="SR")


def test_a_session_that_rotates_the_models_units_scores_a_perfect_cca():
    rng = np.random.default_rng(0)
    model = _model(rng)
    # the model's units in another orthonormal basis: the same principal subspaces, so CCA
    # finds every correlation 1
    rotation, _ = np.linalg.qr(rng.normal(size=(20, 20)))
    rotated = model["rates"].values @ rotation
    sessions = {"C.nc": _activity(rotated, subject="C", session="C_co_1"),
                "M.nc": _activity(rng.normal(size=(N_COND, N_TIME, 15)), subject="M",
                                  session="M_co_1")}
    ds = model_vs_sessions("cca", model, sessions, {"n_components": 5})
    assert ds["session"].values.tolist() == ["C_co_1", "M_co_1"]
    assert ds["subject"].values.tolist() == ["C", "M"]
    assert ds["cc"].values.tolist() == [1, 2, 3, 4, 5]
    np.testing.assert_allclose(ds["canonical_correlation"].sel(session="C_co_1"), 1.0,
                               atol=1e-6)
    assert float(ds["score"].sel(session="C_co_1")) == pytest.approx(cc_auc(np.ones(5)))
    assert float(ds["score"].sel(session="M_co_1")) < float(ds["score"].sel(session="C_co_1"))
    assert ds.attrs == {"method": "cca", "model": "sr_dense", "family": "SR"}


def test_dsa_scores_each_session_without_a_correlation_curve():
    rng = np.random.default_rng(1)
    model = _model(rng)
    sessions = {f"{s}.nc": _activity(rng.normal(size=(N_COND, N_TIME, 12)), subject=s[0],
                                     session=s) for s in ("C_co_1", "C_co_2")}
    ds = model_vs_sessions("dsa", model, sessions, {"n_delays": 3, "rank": 5})
    assert set(ds.data_vars) == {"subject", "score"} and "cc" not in ds.dims
    assert ds["session"].values.tolist() == ["C_co_1", "C_co_2"]
    assert np.isfinite(ds["score"].values).all()


def test_cca_refuses_a_session_of_another_number_of_conditions_naming_it():
    rng = np.random.default_rng(2)
    short = _activity(rng.normal(size=(N_COND - 2, N_TIME, 12)), subject="C", session="C_co_1")
    with pytest.raises(InputError) as err:
        model_vs_sessions("cca", _model(rng), {"short.nc": short}, {})
    assert str(err.value) == ("short.nc: rates: CCA pairs conditions and times: the model has "
                              f"{N_COND} x {N_TIME}, the session {N_COND - 2} x {N_TIME}")


def test_a_session_with_too_few_units_is_refused_naming_it():
    rng = np.random.default_rng(3)
    few = _activity(rng.normal(size=(N_COND, N_TIME, 6)), subject="C", session="C_co_1")
    with pytest.raises(InputError, match=r"^few\.nc: rates: 6 units, at least 10"):
        model_vs_sessions("dsa", _model(rng), {"few.nc": few}, {})
