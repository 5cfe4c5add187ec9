"""`motorloop compare` and the shared compare() entry point."""

import json

import numpy as np
import pytest
import xarray as xr

from motorloop.cli import main
from motorloop.compare import compare, load_activity
from motorloop.io.artifacts import provenance, write_artifact


def _rotating(seed, n_units=15, freq_hz=2.0, n_conditions=6, n_times=60, dt=0.01):
    """Conditions rotating in a random 2-D plane of unit space, plus a little noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(n_times) * dt
    phases = np.linspace(0, 2 * np.pi, n_conditions, endpoint=False)
    latent = np.stack([np.cos(2 * np.pi * freq_hz * t[None] + phases[:, None]),
                       np.sin(2 * np.pi * freq_hz * t[None] + phases[:, None])], -1)
    latent = latent * np.exp(-t)[None, :, None]
    extra = rng.normal(0, 1, (n_conditions, n_times, 10))
    loadings = rng.normal(0, 1, (12, n_units))
    x = np.concatenate([latent, 0.002 * extra], -1) @ loadings
    return xr.DataArray(x, dims=("condition", "time", "unit"),
                        coords={"time": ("time", t - 0.2, {"units": "s"})})


@pytest.fixture
def artifacts(tmp_path):
    paths = []
    for seed in (0, 1):
        ds = _rotating(seed).to_dataset(name="rates")
        paths.append(write_artifact(ds, tmp_path / f"s{seed}.nc", provenance("test")))
    return paths


def test_cli_cca_prints_the_same_scores_as_the_library(artifacts, capsys):
    assert main(["compare", "cca", str(artifacts[0]), str(artifacts[1]),
                 "--set", "n_components=4"]) == 0
    printed = json.loads(capsys.readouterr().out)
    _, summary = compare("cca", load_activity(artifacts[0]), load_activity(artifacts[1]),
                         n_components=4)
    assert printed["auc"] == pytest.approx(summary["auc"])
    assert len(printed["canonical_correlation"]) == 4


def test_cli_reads_npy_arrays(artifacts, tmp_path, capsys):
    npy = tmp_path / "a.npy"
    np.save(npy, load_activity(artifacts[0]).values)
    assert main(["compare", "procrustes", str(npy), str(artifacts[0])]) == 0
    assert json.loads(capsys.readouterr().out)["mean_disparity"] == pytest.approx(0, abs=1e-9)


def test_jpca_through_compare_finds_the_rotation_frequency(artifacts):
    _, summary = compare("jpca", load_activity(artifacts[0]), n_pcs=2, epoch_ms=[-200, 300])
    assert summary["frequency"][0] / (2 * np.pi) == pytest.approx(2.0, rel=0.1)
    assert summary["r2_skew"] > 0.8


def test_epoch_selects_the_window_before_scoring():
    a = _rotating(0)
    part, _ = compare("cca", a, a.isel(time=slice(20, 41)), n_components=3, epoch_ms=[0, 200])
    # after the window both sides are the same 21 samples: every CC is 1, AUC of 3 points is 2
    assert float(part["auc"]) == pytest.approx(2.0)


def test_cli_errors_are_one_line_and_exit_non_zero(artifacts, tmp_path, capsys):
    assert main(["compare", "cca", str(artifacts[0])]) == 1
    message = "motorloop: error: compare: B: cca compares two datasets"
    assert capsys.readouterr().err.strip() == message
    bad = tmp_path / "flat.npy"
    np.save(bad, np.zeros((3, 4)))
    assert main(["compare", "jpca", str(bad)]) == 1
    assert "expected (condition, time, unit)" in capsys.readouterr().err
    assert main(["compare", "cca", str(artifacts[0]), str(artifacts[1]), "--set", "oops"]) == 1
    assert "expected key=value" in capsys.readouterr().err
