"""µSim's two-pickle data format (data.musim): read into the P2 stage's recordings, and one
clear error per problem, naming the file and the field."""

import pickle

import numpy as np
import pytest
from snakemake.iocontainers import Namedlist

from motorloop.errors import InputError
from motorloop.io.musim_data import (DEFAULT_SCALE_MM, DEFAULT_TIME_STEP_S, read_musim_data,
                                     write_musim_data)
from motorloop.steps.musim import ingest_musim_data

T, N_UNITS = 12, 4


def _circle(speed, radius=0.5, t=T):
    phase = 2 * np.pi * speed * np.arange(t) * 0.01
    return radius * np.stack([np.cos(phase), np.sin(phase)], -1)  # (T, 2) in [-1, 1]


def _files(tmp_path, axes=(0, 1), conditions=(("train", "0.5"), ("train", "1.5"),
                                               ("test", "1"))):
    """µSim-format pickles: one marker ('hand') tracing a circle in the plane of ``axes``, the
    other axis NaN; firing rates (T, n_units)."""
    rng = np.random.default_rng(0)
    kinematics = {"marker_names": ["hand", "elbow"], "train": {}, "test": {}}
    neural = {"train": {}, "test": {}}
    for split, name in conditions:
        path = np.full((2, 3, T), np.nan)
        speed = float(name) if name[0].isdigit() else 1.0
        path[0, list(axes)] = _circle(speed).T
        path[1] = 0.1  # the elbow: every axis used
        kinematics[split][name] = path
        neural[split][name] = rng.random((T, N_UNITS)) * 20
    return kinematics, neural


def _dump(tmp_path, kinematics, neural):
    paths = tmp_path / "kinematics.pkl", tmp_path / "neural.pkl"
    for path, data in zip(paths, (kinematics, neural)):
        path.write_bytes(pickle.dumps(data))
    return paths


def test_the_files_become_recordings_with_their_splits_used_axes_and_a_scale(tmp_path):
    kinematics, neural = _files(tmp_path, axes=(0, 2))
    ds = read_musim_data(*_dump(tmp_path, kinematics, neural))
    assert ds.sizes == {"condition": 3, "time": T, "hand_pos_channel": 2, "unit": N_UNITS}
    assert ds.split.values.tolist() == ["train", "train", "test"]  # train first, file order
    assert ds.condition_name.values.tolist() == ["0.5", "1.5", "1"]
    # names that are numbers are the task scalars (e.g. cycling speeds)
    assert ds.task_value.values.tolist() == [0.5, 1.5, 1.0]
    # the used axes are the non-NaN ones; the default scale maps [-1, 1] to +-40 mm
    assert np.atleast_1d(ds.attrs["hand_axes"]).tolist() == [0, 2] and ds.attrs["marker"] == "hand"
    assert ds.hand_pos_channel.values.tolist() == ["x", "z"]
    np.testing.assert_allclose(ds.hand_pos.values[2], _circle(1.0) * DEFAULT_SCALE_MM)
    assert ds.hand_pos.attrs["units"] == "mm"
    np.testing.assert_allclose(ds.rates.values[1], neural["train"]["1.5"])
    np.testing.assert_allclose(np.diff(ds.time.values), DEFAULT_TIME_STEP_S)


def test_scale_time_step_marker_units_and_task_values_can_be_set(tmp_path):
    kinematics, neural = _files(tmp_path)
    ds = read_musim_data(*_dump(tmp_path, kinematics, neural), scale_mm=10.0,
                         time_step_s=0.02, marker="elbow", units=[3, 1],
                         task_values={"0.5": 7.0, "1.5": 8.0, "1": 9.0})
    np.testing.assert_allclose(ds.hand_pos.values, 1.0)  # the elbow at 0.1 x 10 mm
    assert np.atleast_1d(ds.attrs["hand_axes"]).tolist() == [0, 1, 2]
    np.testing.assert_allclose(ds.time.values, np.arange(T) * 0.02)
    assert ds.unit.values.tolist() == [3, 1]
    np.testing.assert_allclose(ds.rates.values[0], neural["train"]["0.5"][:, [3, 1]])
    assert ds.task_value.values.tolist() == [7.0, 8.0, 9.0]
    # names that are not numbers: the index, train conditions first
    kinematics, neural = _files(tmp_path, conditions=(("train", "a"), ("test", "b")))
    assert read_musim_data(*_dump(tmp_path, kinematics, neural)).task_value.values.tolist() == [
        0.0, 1.0]


def test_written_files_read_back_as_the_session_they_came_from(tmp_path):
    hand = np.stack([_circle(s) for s in (0.5, 1.0, 1.5)]) * 40.0
    rates = np.random.default_rng(1).random((3, T, N_UNITS))
    k, n = tmp_path / "k.pkl", tmp_path / "n.pkl"
    write_musim_data(k, n, hand, rates, ["train", "test", "train"], ["0.5", "1", "1.5"], [0, 1])
    ds = read_musim_data(k, n)
    # train conditions first, in the order written
    assert ds.condition_name.values.tolist() == ["0.5", "1.5", "1"]
    np.testing.assert_allclose(ds.hand_pos.values, hand[[0, 2, 1]], atol=1e-12)
    np.testing.assert_allclose(ds.rates.values, rates[[0, 2, 1]])
    with open(k, "rb") as handle:
        raw = pickle.load(handle)
    assert np.isnan(raw["train"]["0.5"][0, 2]).all()  # the unused axis
    assert np.nanmax(np.abs(raw["train"]["0.5"])) <= 1.0
    with pytest.raises(ValueError, match=r"exceed \[-1, 1\]"):
        write_musim_data(k, n, hand * 3, rates, ["train"] * 3, ["a", "b", "c"], [0, 1])


def _break(change):
    """A case of bad input: ``change(kinematics, neural)`` edits the good files in place."""
    return change


BAD_INPUT = {
    "no marker names": (_break(lambda k, n: k.pop("marker_names")), "kinematics",
                        "marker_names: missing key"),
    "no train in kinematics": (_break(lambda k, n: k.pop("train")), "kinematics",
                               "train: missing key"),
    "no test in neural": (_break(lambda k, n: n.pop("test")), "neural", "test: missing key"),
    "T disagrees between the files": (
        _break(lambda k, n: n["test"].update({"1": n["test"]["1"][:-2]})), "neural",
        r"test\['1'\]: T = 10 time points, the kinematics file .* has 12"),
    "kinematics not (n_markers, 3, T)": (
        _break(lambda k, n: k["train"].update({"0.5": k["train"]["0.5"][:, :2]})),
        "kinematics", r"train\['0.5'\]: shape \(2, 2, 12\), expected \(n_markers = 2, 3, T\)"),
    "neural not (T, n_units)": (
        _break(lambda k, n: n["train"].update({"0.5": n["train"]["0.5"][None]})), "neural",
        r"train\['0.5'\]: shape \(1, 12, 4\), expected \(T, n_units\)"),
    "conditions differ": (_break(lambda k, n: n["test"].update({"2": n["test"].pop("1")})),
                          "neural", r"test: conditions \['2'\], the kinematics file"),
    "NaN in a used axis": (
        _break(lambda k, n: k["test"]["1"].__setitem__((0, 1, 5), np.nan)), "kinematics",
        r"test\['1'\]: marker 'hand', axis y: 1 NaN/inf values in a used axis, first at time "
        r"index 5"),
    "NaN firing rate": (_break(lambda k, n: n["train"]["1.5"].__setitem__((3, 2), np.nan)),
                        "neural", r"train\['1.5'\]: 1 NaN/inf firing rates, first at time "
                                  r"index 3, unit 2"),
    "conditions of different lengths": (
        _break(lambda k, n: (k["test"].update({"1": k["test"]["1"][..., :8]}),
                             n["test"].update({"1": n["test"]["1"][:8]}))), "kinematics",
        r"test\['1'\]: T = 8 time points, train\['0.5'\] has 12: the stage needs every "
        r"condition on one time base"),
    "no training condition": (_break(lambda k, n: (k["train"].clear(), n["train"].clear())),
                              "kinematics", "train: no condition"),
}


@pytest.mark.parametrize("case", list(BAD_INPUT))
def test_each_bad_input_is_one_error_naming_the_file_and_field(tmp_path, case):
    change, culprit, message = BAD_INPUT[case]
    kinematics, neural = _files(tmp_path)
    change(kinematics, neural)
    paths = dict(zip(("kinematics", "neural"), _dump(tmp_path, kinematics, neural)))
    with pytest.raises(InputError, match=rf"^{paths[culprit]}: {message}"):
        read_musim_data(paths["kinematics"], paths["neural"])


def test_a_file_that_is_not_a_pickle_of_a_dict_names_the_file(tmp_path):
    kinematics, neural = _dump(tmp_path, *_files(tmp_path))
    kinematics.write_text("not a pickle")
    with pytest.raises(InputError, match=rf"^{kinematics}: file: not a readable pickle"):
        read_musim_data(kinematics, neural)
    (tmp_path / "good").mkdir()
    good = _dump(tmp_path / "good", *_files(tmp_path))
    neural.write_bytes(pickle.dumps([1, 2]))
    with pytest.raises(InputError, match=rf"^{neural}: file: expected a dict"):
        read_musim_data(good[0], neural)
    with pytest.raises(InputError, match=r"missing.pkl: file: not found"):
        read_musim_data(tmp_path / "missing.pkl", neural)


@pytest.mark.parametrize("options, message", [
    ({"marker": "wrist"}, r"^config: data.musim.marker: 'wrist' is not one of the markers"),
    ({"units": [0, 9]}, r"^config: data.musim.units: indices \[9\] are not among the 4 units"),
    ({"task_values": {"0.5": 1.0}}, r"^config: data.musim.task_values: no value for "
                                    r"conditions \['1.5', '1'\]"),
])
def test_a_bad_option_names_its_config_key(tmp_path, options, message):
    with pytest.raises(InputError, match=message):
        read_musim_data(*_dump(tmp_path, *_files(tmp_path)), **options)


def test_the_ingest_step_writes_the_recordings_or_nothing(tmp_path):
    kinematics, neural = _files(tmp_path)
    paths = _dump(tmp_path, kinematics, neural)
    inputs = Namedlist(fromdict={"kinematics": str(paths[0]), "neural": str(paths[1])})
    params = {"musim_data": {"scale_mm": 40.0, "time_step_s": 0.01, "marker": None,
                             "units": None, "task_values": None}}
    out = tmp_path / "out" / "recordings.nc"
    ingest_musim_data(inputs, Namedlist([str(out)]), params)
    from motorloop.steps._musim import read_recordings

    assert read_recordings(out).sizes["condition"] == 3
    kinematics["train"].pop("0.5")
    paths = _dump(tmp_path, kinematics, neural)
    bad = tmp_path / "bad" / "recordings.nc"
    with pytest.raises(InputError, match=r"neural.pkl: train: conditions"):
        ingest_musim_data(inputs, Namedlist([str(bad)]), params)
    assert not bad.exists() and not (tmp_path / "bad").exists()
