import numpy as np
import pytest
import xarray as xr

from motorloop.io.artifacts import (
    PROVENANCE_ATTRS,
    ArtifactError,
    content_equal,
    provenance,
    read_artifact,
    sha256_of_files,
    write_artifact,
)


def _rates():
    return xr.Dataset({"rates": (("condition", "time", "unit"), np.arange(24.0).reshape(2, 3, 4))},
                      coords={"time": [0.0, 0.01, 0.02]})


def test_written_artifact_carries_provenance_and_reads_back(tmp_path):
    attrs = provenance("preprocess_session", {"bin_ms": 30}, code_version="abc")
    path = write_artifact(_rates(), tmp_path / "a.nc", attrs)
    ds = read_artifact(path, dims={"rates": ("condition", "time", "unit")})
    assert set(PROVENANCE_ATTRS) <= set(ds.attrs)
    assert ds.attrs["code_version"] == "abc"
    np.testing.assert_array_equal(ds["rates"].values, _rates()["rates"].values)


def test_params_hash_ignores_key_order():
    assert provenance("r", {"a": 1, "b": 2})["params_sha256"] == \
        provenance("r", {"b": 2, "a": 1})["params_sha256"]


def test_failed_write_leaves_no_file(tmp_path):
    bad = xr.Dataset({"x": ("a", np.array([object()], dtype=object))})
    with pytest.raises(Exception):
        write_artifact(bad, tmp_path / "b.nc", provenance("r"))
    assert list(tmp_path.iterdir()) == []


def test_reading_checks_dims_and_names_the_variable(tmp_path):
    path = write_artifact(_rates(), tmp_path / "a.nc", provenance("r"))
    with pytest.raises(ArtifactError, match=r"variable rates: dims"):
        read_artifact(path, dims={"rates": ("time", "condition", "unit")})
    with pytest.raises(ArtifactError, match=r"variable spikes: missing"):
        read_artifact(path, dims={"spikes": ("unit",)})


def test_reading_a_plain_netcdf_without_provenance_is_an_error(tmp_path):
    _rates().to_netcdf(tmp_path / "plain.nc", engine="h5netcdf")
    with pytest.raises(ArtifactError, match="attribute motorloop_version: missing"):
        read_artifact(tmp_path / "plain.nc")


def test_content_equality_ignores_the_creation_time_only(tmp_path):
    a = write_artifact(_rates(), tmp_path / "a.nc", provenance("r") | {"created_utc": "t1"})
    b = write_artifact(_rates(), tmp_path / "b.nc", provenance("r") | {"created_utc": "t2"})
    assert content_equal(read_artifact(a), read_artifact(b))
    changed = _rates()
    changed["rates"][0, 0, 0] = 1e-9
    c = write_artifact(changed, tmp_path / "c.nc", provenance("r"))
    assert not content_equal(read_artifact(a), read_artifact(c))
    assert content_equal(read_artifact(a), read_artifact(c), atol=1e-6)


def test_content_equality_takes_nan_attributes_as_equal_and_compares_array_attributes():
    ds = xr.Dataset({"x": ("t", [1.0, 2.0])}, attrs={"round": np.nan, "low": np.array([1, 2])})
    assert content_equal(ds, ds.copy(deep=True))
    other = ds.copy(deep=True)
    other.attrs["low"] = np.array([1, 3])
    assert not content_equal(ds, other)
    other.attrs.update(low=np.array([1, 2]), round=3.0)
    assert not content_equal(ds, other)
    other.attrs["round"] = "nan"  # a string is not a number
    assert not content_equal(ds, other)


def test_inputs_hash_follows_content_not_creation_time_or_timings(tmp_path):
    timed = _rates().assign(wall_s=("time", [0.1, 0.2, 0.3]))
    a = write_artifact(timed, tmp_path / "a.nc", provenance("r") | {"created_utc": "t1"})
    later = timed.assign(wall_s=("time", [0.5, 0.6, 0.7]))
    b = write_artifact(later, tmp_path / "b.nc", provenance("r") | {"created_utc": "t2"})
    assert a.read_bytes() != b.read_bytes()
    assert sha256_of_files([a]) == sha256_of_files([b])
    changed = timed.copy(deep=True)
    changed["rates"][1, 2, 3] += 1e-12
    c = write_artifact(changed, tmp_path / "c.nc", provenance("r"))
    assert sha256_of_files([c]) != sha256_of_files([a])
    other_rule = write_artifact(timed, tmp_path / "d.nc", provenance("q"))
    assert sha256_of_files([other_rule]) != sha256_of_files([a])
    assert sha256_of_files([a, c]) != sha256_of_files([c, a])  # the order of inputs counts


def test_inputs_hash_of_a_checkpoint_is_its_tensors_without_timings(tmp_path):
    torch = pytest.importorskip("torch")
    state = {"model": {"w": torch.arange(6.0).reshape(2, 3), "mask": torch.tensor([True, False])},
             "batch": 3, "curves": {"loss": [1.0, 0.5], "wall_s": [0.1, 0.2]}}
    torch.save(state, tmp_path / "a.pt")
    state["curves"]["wall_s"] = [9.0, 9.5]
    torch.save(state, tmp_path / "b.pt")
    assert sha256_of_files([tmp_path / "a.pt"]) == sha256_of_files([tmp_path / "b.pt"])
    state["model"]["w"][1, 2] = 5.000001
    torch.save(state, tmp_path / "c.pt")
    assert sha256_of_files([tmp_path / "c.pt"]) != sha256_of_files([tmp_path / "a.pt"])
    state["model"]["w"] = state["model"]["w"].double()  # same values, another dtype
    torch.save(state, tmp_path / "d.pt")
    assert sha256_of_files([tmp_path / "d.pt"]) != sha256_of_files([tmp_path / "c.pt"])


def test_inputs_hash_of_other_files_is_their_bytes(tmp_path):
    import hashlib

    (tmp_path / "t.csv").write_text("a,b\n1,2\n")
    assert sha256_of_files([tmp_path / "t.csv"]) == hashlib.sha256(b"a,b\n1,2\n").hexdigest()
