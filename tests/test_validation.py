"""The shared scalar and array checks of motorloop.validation: known answers and each rejection."""

import numpy as np
import pytest

from motorloop.validation import (
    check_integer,
    check_positive_real,
    check_real,
    check_real_array,
    check_seed,
)


@pytest.mark.parametrize("value", [3, np.int64(3), np.int32(3)])
def test_check_integer_returns_python_ints(value):
    result = check_integer(value, "n", 1)
    assert result == 3 and type(result) is int


@pytest.mark.parametrize("value", [0, -1, True, 2.0, "2", None])
def test_check_integer_names_the_argument_and_the_bound(value):
    with pytest.raises(ValueError, match=r"^n_steps: expected an integer >= 1, got "):
        check_integer(value, "n_steps", 1)


@pytest.mark.parametrize("value", [0.5, 1, np.float64(0.5), np.float32(0.5), -3.0])
def test_check_real_without_bounds_returns_floats(value):
    result = check_real(value, "x")
    assert result == float(value) and type(result) is float


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf, True, "1", None, 1j, [1.0]])
def test_check_real_rejects_what_is_no_finite_real_number(value):
    with pytest.raises(ValueError, match=r"^x: expected a finite real number, got "):
        check_real(value, "x")


@pytest.mark.parametrize("kwargs, accepted, rejected, bounds", [
    ({"minimum": 0}, [0, 2.5], [-0.1], ">= 0"),
    ({"minimum": 0, "exclusive_minimum": True}, [1e-9, 4], [0, -1], "> 0"),
    ({"maximum": 1}, [-5, 1], [1.5], "<= 1"),
    ({"maximum": 1, "exclusive_maximum": True}, [0.99], [1, 2], "< 1"),
    ({"minimum": 0, "maximum": 1}, [0, 0.5, 1], [-0.1, 1.1], "in [0, 1]"),
    ({"minimum": 0, "maximum": 1, "exclusive_minimum": True}, [1], [0], "in (0, 1]"),
    ({"minimum": 0, "maximum": 1, "exclusive_maximum": True}, [0], [1], "in [0, 1)"),
    ({"minimum": 0, "maximum": 1, "exclusive_minimum": True, "exclusive_maximum": True},
     [0.5], [0, 1], "in (0, 1)"),
    ({"minimum": 0.0, "maximum": 1.0}, [0.5], [2.0], "in [0.0, 1.0]"),
])
def test_check_real_bounds(kwargs, accepted, rejected, bounds):
    for value in accepted:
        assert check_real(value, "gamma", **kwargs) == value
    for value in rejected:
        with pytest.raises(ValueError) as info:
            check_real(value, "gamma", **kwargs)
        assert str(info.value) == f"gamma: expected a number {bounds}, got {value!r}"


def test_check_positive_real_is_check_real_bounded_below_by_zero():
    assert check_positive_real(2, "lr") == 2.0
    assert check_positive_real(0, "weight", allow_zero=True) == 0.0
    with pytest.raises(ValueError, match=r"^lr: expected a number > 0, got 0$"):
        check_positive_real(0, "lr")
    with pytest.raises(ValueError, match=r"^weight: expected a number >= 0, got -1$"):
        check_positive_real(-1, "weight", allow_zero=True)
    with pytest.raises(ValueError, match=r"^lr: expected a finite real number, got nan$"):
        check_positive_real(float("nan"), "lr")


@pytest.mark.parametrize("seed", [0, 7, np.int64(7)])
def test_check_seed_returns_integer_seeds_as_int(seed):
    result = check_seed(seed)
    assert result == int(seed) and type(result) is int


def test_check_seed_passes_generators_on_only_where_allowed():
    generator, sequence = np.random.default_rng(0), np.random.SeedSequence(0)
    assert check_seed(generator, generators=True) is generator
    assert check_seed(sequence, generators=True) is sequence
    with pytest.raises(TypeError, match=r"^seed: expected an int, got Generator$"):
        check_seed(generator)


@pytest.mark.parametrize("seed", [None, True, False])
@pytest.mark.parametrize("generators, kinds", [(False, "an int"),
                                               (True, "an int or a numpy Generator")])
def test_check_seed_needs_an_explicit_seed(seed, generators, kinds):
    with pytest.raises(ValueError,
                       match=rf"^random_state: expected {kinds} \(an explicit seed\), got "):
        check_seed(seed, "random_state", generators=generators)


@pytest.mark.parametrize("seed, kind", [(1.5, "float"), ("0", "str")])
def test_check_seed_rejects_other_types_with_a_type_error(seed, kind):
    with pytest.raises(TypeError, match=rf"^seed: expected an int or a numpy Generator, got {kind}$"):
        check_seed(seed, generators=True)


@pytest.mark.parametrize("values", [np.arange(3), np.zeros((2, 2), dtype=np.float32),
                                    np.array([], dtype=float)])
def test_check_real_array_accepts_finite_real_numbers(values):
    check_real_array(values, "values")


@pytest.mark.parametrize("values, message", [
    (np.array([True, False]), r"^values: expected real numbers, got dtype bool$"),
    (np.array(["a"]), r"^values: expected real numbers, got dtype <U1$"),
    (np.array([1 + 2j]), r"^values: expected real numbers, got complex dtype complex128$"),
    (np.array([1.0, np.nan, np.inf]),
     r"^values: expected finite values, found 2 NaN or infinite entries$"),
])
def test_check_real_array_rejections(values, message):
    with pytest.raises(ValueError, match=message):
        check_real_array(values, "values")
