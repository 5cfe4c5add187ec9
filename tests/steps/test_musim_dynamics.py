"""P2 dynamics steps and Figure 2: any controller's activity file in, tables and plot data out;
bad input stops the step naming the file and the field, with no output."""

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from snakemake.iocontainers import Namedlist
from tests.analysis.test_ellipses import SPEEDS, circles

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact, write_artifact, write_table
from motorloop.steps._common import attrs_for
from motorloop.steps.musim_dynamics import ellipses_musim, jpca_musim, plot_musim_fig2

SPLITS = ["train", "interpolated", "train", "extrapolated"]
JPCA = {"n_pcs": 4, "windows_ms": [150, 620], "subtract_cross_condition_mean": False,
        "soft_norm_offset": 1.0, "min_pc_variance": 0.9, "angle_bins": 12}
ELLIPSES = {"phase_bins": 20, "soft_norm_offset": 1.0}


def _hand(rates: xr.DataArray) -> np.ndarray:
    phase = 2 * np.pi * SPEEDS[:, None] * rates["time"].values
    return 40.0 * np.stack([np.cos(phase) - 1.0, np.sin(phase)], axis=-1)


def _files(tmp_path, drop=None, nan_in_recordings=False):
    """An activity file in the simulate_musim schema and a recorded session on its grid."""
    model, _ = circles(noise=0.02, seed=0, n_units=8)
    recorded, _ = circles(noise=0.05, seed=1, n_units=10)
    if nan_in_recordings:
        recorded[2, 17, 3] = np.nan
    hand = ("condition", "time", "hand_pos_channel")
    activity = xr.Dataset({"rates": model, "hand_pos": (hand, _hand(model) + 1.0),
                           "speed_hz": ("condition", SPEEDS), "split": ("condition", SPLITS)},
                          attrs={"model": "musim"})
    recordings = xr.Dataset({"rates": recorded, "hand_pos": (hand, _hand(recorded))})
    paths = tmp_path / "activity.nc", tmp_path / "D_cycling.nc"
    for ds, path in zip((activity.drop_vars(drop or []), recordings), paths):
        write_artifact(ds.assign_coords(condition=np.arange(4)), path, attrs_for("test", {}, []))
    return Namedlist(fromdict={"activity": str(paths[0]), "recordings": str(paths[1])})


def _jpca(tmp_path, inputs, settings=JPCA):
    outputs = Namedlist(fromdict={name: str(tmp_path / f"jpca_{name}.{ext}") for name, ext in
                                  (("csv", "csv"), ("nc", "nc"), ("plot", "nc"))})
    jpca_musim(inputs, outputs, {"controller": "nusim", "onset_ms": 0.0, "jpca": settings})
    return outputs


def _ellipses(tmp_path, inputs):
    outputs = Namedlist([str(tmp_path / "ellipses.nc")])
    ellipses_musim(inputs, outputs, {"controller": "nusim", "onset_ms": 0.0,
                                     "ellipses": ELLIPSES})
    return outputs


def test_jpca_step_tables_the_controller_and_the_recordings_per_window_and_fit(tmp_path):
    outputs = _jpca(tmp_path, _files(tmp_path))
    table = pd.read_csv(outputs.csv)
    assert list(pd.unique(table.source)) == ["nusim", "recorded"]
    assert len(table) == 2 * 2 * (1 + len(SPEEDS))
    # constructed circles: 3 latent dimensions and a little noise, nearly all in 4 PCs
    assert table[table.fit == "pooled"].meets_pc_variance.all()
    read_artifact(outputs.nc, dims={"r2_skew": ("row",)})
    plot = read_artifact(outputs.plot, dims={
        "projection": ("source", "window_ms", "condition", "time", "plane_axis")})
    assert plot["window_ms"].values.tolist() == [150, 620]


def test_ellipses_step_recovers_the_stacking_of_both_sources(tmp_path):
    result = read_artifact(_ellipses(tmp_path, _files(tmp_path))[0],
                           dims={"projection": ("source", "condition", "phase", "ellipse_axis")})
    assert result["source"].values.tolist() == ["nusim", "recorded"]
    assert (result["speed_r2"] > 0.99).all() and (result["plane_variance"] > 0.95).all()
    assert result["split"].values.tolist() == SPLITS
    assert result["n_cycles"].dims == ("condition",)


def test_an_activity_file_without_speeds_names_the_file_and_variable(tmp_path):
    inputs = _files(tmp_path, drop=["speed_hz"])
    with pytest.raises(InputError, match=rf"{inputs.activity}: variable speed_hz: missing"):
        _jpca(tmp_path, inputs)
    with pytest.raises(InputError, match="variable speed_hz"):
        _ellipses(tmp_path, inputs)
    assert not list(tmp_path.glob("jpca_*")) and not (tmp_path / "ellipses.nc").exists()


def test_nan_recorded_rates_name_the_recordings_and_the_field(tmp_path):
    inputs = _files(tmp_path, nan_in_recordings=True)
    with pytest.raises(InputError, match=rf"{inputs.recordings}: rates: 1 NaN/inf values, "
                                         "first at condition position 2, time index 17"):
        _jpca(tmp_path, inputs)
    assert not list(tmp_path.glob("jpca_*"))


def test_a_window_past_the_recording_names_the_config_block(tmp_path):
    inputs = _files(tmp_path)
    with pytest.raises(InputError, match=r"config musim.jpca on .*activity.nc: rates: windows: "
                                         r"onset \+ 5 = 5 ends after the data, which end at 2"):
        _jpca(tmp_path, inputs, {**JPCA, "windows_ms": [150, 5000]})
    assert not list(tmp_path.glob("jpca_*"))


def _tables(tmp_path):
    """Kinematics and neural-fit tables as evaluate_musim and compare_musim write them, with
    a model the figure has never heard of (``openloop``)."""
    kinematics = pd.DataFrame({"level": ["speed"] * 4 + ["split"] * 3, "split": SPLITS + [
        "train", "interpolated", "extrapolated"], "speed_hz": [*SPEEDS, np.nan, np.nan, np.nan],
        "trained": [1.0, 2.0, 3.0, 4.0, 2.0, 2.0, 4.0], "hold_still": 30.0, "untrained": 900.0})
    # evaluate_musim scores every controller: the figure takes its own simulation's rows
    kinematics = pd.concat([kinematics.assign(controller="musim"),
                            kinematics.assign(controller="nusim", trained=99.0)])
    rows = [("cca_r2", "musim", split, 0.5 + i / 10) for i, split in
            enumerate(["train", "interpolated", "extrapolated", "overall"])]
    rows += [("lra_r2", model, split, score) for model, score in
             (("musim", 0.4), ("emg", 0.2), ("openloop", 0.3))
             for split in ("train", "interpolated", "extrapolated", "overall")]
    neural = pd.DataFrame(rows, columns=["analysis", "model", "split", "score"])
    paths = {}
    for name, table in (("kinematics", kinematics), ("neural_fit", neural)):
        paths[name] = str(tmp_path / f"{name}.nc")
        write_table(xr.Dataset.from_dataframe(table.rename_axis("row")),
                    tmp_path / f"{name}.csv", paths[name], attrs_for("test", {}, []))
    return paths


def test_figure_2_plots_every_model_of_the_neural_fit_table(tmp_path):
    inputs = _files(tmp_path)
    jpca = _jpca(tmp_path, inputs)
    inputs = Namedlist(fromdict={**dict(inputs.items()), **_tables(tmp_path), "jpca": jpca.nc,
                                 "jpca_plot": jpca.plot,
                                 "ellipses": _ellipses(tmp_path, inputs)[0]})
    outputs = Namedlist(fromdict={"png": str(tmp_path / "fig2.png"),
                                  "data": str(tmp_path / "fig2.nc")})
    plot_musim_fig2(inputs, outputs, {})
    data = read_artifact(outputs.data)
    assert data["lra_model"].values.tolist() == ["musim", "emg", "openloop"]
    np.testing.assert_allclose(data["lra_r2"].sel(lra_model="openloop"), 0.3)
    assert data["cca_split"].values.tolist() == ["train", "interpolated", "extrapolated",
                                                 "overall"]
    np.testing.assert_allclose(data["cca_r2"].sel(cca_model="musim"), [0.5, 0.6, 0.7, 0.8])
    np.testing.assert_allclose(data["kinematic_mse"].sel(controller="trained"), [2.0, 2.0, 4.0])
    np.testing.assert_allclose(data["hand_simulated"] - data["hand_recorded"], 1.0)
    assert data["ellipse_projection"].dims == ("source", "condition", "phase", "ellipse_axis")
    assert (tmp_path / "fig2.png").stat().st_size > 0
