"""`motorloop score`: a user's activity against a run's recordings, as the table scores it."""

import json
import shutil

import numpy as np
import pytest
import xarray as xr
import yaml

from motorloop.cli import main
from motorloop.cross_paradigm.scores import metric_options, score_on_recording
from motorloop.io.artifacts import provenance, write_artifact
from tests.conftest import ROOT

TIME = -0.495 + 0.01 * np.arange(100)


def _rates(rng, n_units, latent):
    values = latent @ rng.normal(size=(latent.shape[-1], n_units))
    values = values + 0.1 * rng.normal(size=values.shape)
    return xr.DataArray(values, dims=("condition", "time", "unit"), coords={"time": TIME})


@pytest.fixture(scope="module")
def run_directory(tmp_path_factory):
    """A workflow directory with its config, schema and two recorded CO sessions."""
    directory = tmp_path_factory.mktemp("run")
    shutil.copy(ROOT / "config.yaml", directory / "config.yaml")
    (directory / "workflow/schemas").mkdir(parents=True)
    shutil.copy(ROOT / "workflow/schemas/config.schema.yaml", directory / "workflow/schemas")
    (directory / "tiny.yaml").write_text(yaml.safe_dump({"analysis": {"dsa": {"rank": 6}}}))
    rng = np.random.default_rng(0)
    latent = np.sin(np.linspace(0, 4, 100)[None, :, None] * np.arange(1, 7)
                    + rng.uniform(0, 6, size=(8, 1, 6)))
    sessions = directory / "results/neural/sessions"
    for name, subject in (("C_co_1", "C"), ("M_co_1", "M")):
        ds = xr.Dataset({"rates": _rates(rng, 30, latent)},
                        attrs={"session": name, "subject": subject, "task": "co"})
        write_artifact(ds, sessions / f"{name}.nc", provenance("preprocess_session"))
    model = _rates(rng, 20, latent).values
    np.save(directory / "model.npy", model)
    return directory, latent


def test_rows_are_the_tables_scores_with_the_runs_options(run_directory, capsys):
    directory, _ = run_directory
    argv = ["score", str(directory / "model.npy"), "--directory", str(directory),
            "--configfile", str(directory / "tiny.yaml"), "--name", "mine"]
    assert main(argv) == 0
    shown = json.loads(capsys.readouterr().out)
    assert [row["recording"] for row in shown["rows"]] == ["C_co_1", "M_co_1"]
    config = yaml.safe_load((directory / "config.yaml").read_text())
    config["analysis"]["dsa"]["rank"] = 6
    config["cross_paradigm"] = {"lra_mode": "leave_one_condition_out"}
    options = metric_options(config)
    assert shown["options"]["dsa"]["rank"] == 6
    model = xr.DataArray(np.load(directory / "model.npy"), dims=("condition", "time", "unit"),
                         coords={"time": TIME})
    recording = xr.load_dataarray(directory / "results/neural/sessions/M_co_1.nc",
                                  engine="h5netcdf")
    expected = score_on_recording(model, recording, [None, None], options, ("m", "r"))
    for metric, value in expected.items():
        assert shown["rows"][1][metric] == pytest.approx(value, rel=1e-9)
    assert shown["rows"][1]["model"] == "mine"


def test_an_array_of_another_length_is_one_error_naming_it(run_directory, capsys, tmp_path):
    directory, _ = run_directory
    path = tmp_path / "short.npy"
    np.save(path, np.zeros((8, 50, 20)))
    assert main(["score", str(path), "--directory", str(directory)]) == 1
    error = capsys.readouterr().err
    assert "short.npy" in error and "50 time points" in error


def test_no_recordings_of_the_task_is_an_error(run_directory, capsys):
    directory, _ = run_directory
    assert main(["score", str(directory / "model.npy"), "--directory", str(directory),
                 "--task", "cycling"]) == 1
    assert "no recorded cycling session" in capsys.readouterr().err
