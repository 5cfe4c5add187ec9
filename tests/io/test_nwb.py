import datetime as dt

import numpy as np
import pytest
from pynwb import NWBHDF5IO, NWBFile

from motorloop.errors import InputError
from motorloop.io.nwb import read_nwb_session


def test_written_file_has_the_nlb_layout(co_nwb):
    with NWBHDF5IO(co_nwb, "r") as io:
        nwb = io.read()
        assert {"spike_times", "obs_intervals", "heldout"} <= set(nwb.units.colnames)
        assert {"target_on_time", "go_cue_time", "move_onset_time", "target_pos",
                "trial_type", "success", "split"} <= set(nwb.trials.colnames)
        behavior = nwb.processing["behavior"].data_interfaces
        assert {"hand_pos", "hand_vel", "cursor_pos"} <= set(behavior)
        assert behavior["hand_pos"].rate == 1000.0


def test_nwbinspector_finds_no_critical_issue(co_nwb):
    from nwbinspector import Importance, inspect_nwbfile

    messages = list(inspect_nwbfile(nwbfile_path=str(co_nwb)))
    assert not [m for m in messages if m.importance == Importance.CRITICAL]


def test_round_trip_keeps_spikes_trials_and_behaviour(co_session, co_nwb):
    ds = read_nwb_session(co_nwb, ["move_onset_time", "trial_type"])
    assert ds.sizes["unit"] == len(co_session.spike_times)
    assert ds.sizes["trial"] == len(co_session.trials)
    unit3 = ds["spike_time"].values[ds["spike_unit"].values == 3]
    np.testing.assert_allclose(unit3, co_session.spike_times[3], atol=1 / 30000)
    np.testing.assert_allclose(ds["move_onset_time"].values,
                               co_session.trials["move_onset_time"].values)
    np.testing.assert_allclose(ds["hand_pos"].values, co_session.behavior["hand_pos"], atol=1e-4)
    assert ds["target_pos"].dims == ("trial", "target_pos_item", "target_pos_dim0")


def _nwb(path, units=None, trials=True):
    nwb = NWBFile(session_description="bad", identifier="bad",
                  session_start_time=dt.datetime(2020, 1, 1, tzinfo=dt.timezone.utc))
    if trials:
        nwb.add_trial(start_time=0.0, stop_time=1.0)
    for times in units or []:
        nwb.add_unit(spike_times=times)
    with NWBHDF5IO(path, "w") as io:
        io.write(nwb)
    return path


def test_file_without_units_is_an_error_naming_units(tmp_path):
    path = _nwb(tmp_path / "no_units.nwb")
    with pytest.raises(InputError, match=r"no_units.nwb: /units: missing"):
        read_nwb_session(path)


def test_unsorted_spike_times_name_the_unit(tmp_path):
    path = _nwb(tmp_path / "unsorted.nwb", units=[[0.1, 0.2], [0.5, 0.3]])
    with pytest.raises(InputError, match=r"unit 1\): not sorted ascending"):
        read_nwb_session(path)


def test_negative_spike_times_are_an_error(tmp_path):
    path = _nwb(tmp_path / "negative.nwb", units=[[-0.1, 0.2]])
    with pytest.raises(InputError, match=r"unit 0\): negative spike times"):
        read_nwb_session(path)


def test_trials_missing_the_alignment_column_name_it(tmp_path):
    path = _nwb(tmp_path / "no_event.nwb", units=[[0.1]])
    with pytest.raises(InputError, match=r"/intervals/trials/move_onset_time: column missing"):
        read_nwb_session(path, ["move_onset_time"])


def test_a_file_that_is_not_nwb_is_an_error(tmp_path):
    path = tmp_path / "garbage.nwb"
    path.write_bytes(b"not hdf5")
    with pytest.raises(InputError, match="not a readable NWB file"):
        read_nwb_session(path)


def test_the_same_session_and_seed_write_byte_identical_files(co_session, co_nwb, tmp_path):
    from motorloop.synth.nwb import write_session_nwb

    again = write_session_nwb(co_session, tmp_path / "again.nwb", seed=7)
    assert again.read_bytes() == co_nwb.read_bytes()
    other = write_session_nwb(co_session, tmp_path / "other.nwb", seed=8)
    assert other.read_bytes() != co_nwb.read_bytes()
