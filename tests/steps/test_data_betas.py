"""The synthesize_betas step with the recovery design (synth.betas.deviation_model): the
subjects' deviation sizes come from their errors, fitted from the P3 lift states."""

import numpy as np
import pytest
import xarray as xr
from scipy import stats

from motorloop.errors import InputError
from motorloop.steps.data import _deviation_from_errors

MODEL = {"r2": {"tdm": 0.44, "dtdm": 0.55}, "t": -8.73572}


def _errors(subjects, seed=0):
    rng = np.random.default_rng(seed)
    common = rng.gamma(4.0, 1.0, len(subjects))
    return xr.Dataset({f"{k}_error": ("subject", common + rng.normal(0, s, len(subjects)) + 5)
                       for k, s in (("tdm", 0.8), ("cvar", 1.0), ("dtdm", 1.2))},
                      coords={"subject": subjects})


def test_the_sizes_follow_the_errors_in_subject_order():
    names = [f"sub-{s + 1:02d}" for s in range(16)]
    # stored in another order: the step must align the errors to sub-01 ... sub-16
    errors = _errors(names[::-1])
    sizes = _deviation_from_errors(errors, "states.nc", 16, MODEL, seed=1)
    for kind, target in MODEL["r2"].items():
        column = errors[f"{kind}_error"].sel(subject=names).values
        assert stats.linregress(sizes, column).rvalue ** 2 == pytest.approx(target, abs=1e-9)
    assert stats.ttest_1samp(sizes, 0.0).statistic == pytest.approx(-MODEL["t"])


def test_a_subject_without_errors_is_an_input_error():
    errors = _errors([f"sub-{s + 1:02d}" for s in range(15)])
    with pytest.raises(InputError, match="sub-16"):
        _deviation_from_errors(errors, "states.nc", 16, MODEL, seed=1)
