"""The P2 stage on µSim's own data format (data.musim) on the tiny profile: the workflow writes
the built-in cycling session as µSim's two pickles, and a run given only their paths and a body
(a 39-muscle, 7-hinge arm MJCF with a body named hand, unedited: ``musim.env: {model, hand}``)
trains and simulates on them; a bad file stops the run with one line naming it, and leaves
nothing."""

import pickle

import numpy as np
import pytest
from tests.envs.arm7_mjcf import arm7_xml
from tests.workflow.conftest import snakemake

from motorloop.io.artifacts import read_artifact

pytestmark = pytest.mark.workflow

FILES = "results/data/musim_format"
ACTIVITY = "results/p2_musim/activity/musim.nc"


def _data(kinematics, neural):
    return f"data={{musim: {{kinematics: {kinematics}, neural: {neural}}}}}"


@pytest.fixture(scope="module")
def musim_data_run(repo_copy, tmp_path_factory):
    """A run of the µSim controller on the cycling session written in µSim's format."""
    workdir = tmp_path_factory.mktemp("musim_data")
    snakemake(repo_copy, workdir, f"{FILES}/kinematics.pkl", f"{FILES}/neural.pkl")
    arm = workdir / "arm39.xml"
    arm.write_text(arm7_xml(heads=2, extra_heads=7))
    # the targets before --config, which takes every value after it
    result = snakemake(repo_copy, workdir, ACTIVITY, "results/p2_musim/tables/kinematics.csv",
                       "--config", _data(f"{FILES}/kinematics.pkl", f"{FILES}/neural.pkl"),
                       f"musim={{env: {{model: {arm}, hand: hand}}}}")
    return workdir, result


def test_the_workflow_writes_the_cycling_session_in_musims_format(musim_data_run, config):
    workdir, _ = musim_data_run
    with open(workdir / FILES / "kinematics.pkl", "rb") as handle:
        kinematics = pickle.load(handle)
    with open(workdir / FILES / "neural.pkl", "rb") as handle:
        neural = pickle.load(handle)
    speeds = config["synth"]["layouts"]["cycling"]["speeds_hz"]
    train = [f"{speeds[i]:g}" for i in config["musim"]["task"]["train_speeds"]]
    assert list(kinematics["train"]) == train == list(neural["train"])
    assert len(kinematics["test"]) == len(speeds) - len(train)
    path = kinematics["train"][train[0]]
    assert path.shape[:2] == (1, 3) and np.isnan(path[0, 2]).all()       # z unused
    assert np.nanmax(np.abs(path)) <= 1.0
    assert neural["train"][train[0]].shape[0] == path.shape[2]           # one time base


def test_a_run_given_musim_files_trains_and_simulates_on_them(musim_data_run, config):
    workdir, result = musim_data_run
    activity = read_artifact(workdir / ACTIVITY, dims={"rates": ("condition", "time", "unit")})
    recordings = read_artifact(workdir / "results/p2_musim/data/recordings.nc")
    assert activity.attrs["recordings"] == "data.musim"
    n_train = len(config["musim"]["task"]["train_speeds"])
    assert activity.split.values.tolist() == (["train"] * n_train
                                              + ["test"] * (activity.sizes["condition"] - n_train))
    assert activity.sizes["time"] == recordings.sizes["time"]
    assert activity.sizes["muscle"] == 39                                # the MJCF's
    # the task scalar is the condition's name: the cycling speed
    np.testing.assert_allclose(activity.speed_hz, recordings.task_value)
    # the files were the built-in session's, centred and normalised: read back at the default
    # scale (40 mm per unit), the same paths up to a shift and the session's own half-range / 40
    session = read_artifact(workdir / f"results/neural/sessions/{config['musim']['session']}.nc")
    order = [*config["musim"]["task"]["train_speeds"],
             *[c for c in range(session.sizes["condition"])
               if c not in config["musim"]["task"]["train_speeds"]]]
    recorded = session.hand_pos.values[order]
    centred = recorded - 0.5 * (recorded.min((0, 1)) + recorded.max((0, 1)))
    read = recordings.hand_pos.values
    ratio = np.abs(read).max() / np.abs(centred).max()
    assert ratio == pytest.approx(1.0, abs=1e-3)   # the built-in circles: 40 mm radius
    np.testing.assert_allclose(read, centred * ratio, atol=1e-9)
    # no committed controller is taken for other data: it was trained here
    assert "committed controller" not in (workdir / "results/logs/train_musim/musim.log"
                                          ).read_text()
    # the run says which results µSim's format cannot give
    assert "data.musim: µSim's format has no EMG or hand velocity: not made: " \
        "results/p2_musim/tables/neural_fit.csv" in result.stderr
    assert (workdir / "results/p2_musim/tables/kinematics.csv").stat().st_size > 0


def test_a_bad_musim_file_stops_the_run_with_one_line_and_no_output(repo_copy, tmp_path):
    kinematics = {"marker_names": ["hand"], "train": {"a": np.zeros((1, 3, 20))}, "test": {}}
    neural = {"train": {"a": np.zeros((18, 4))}, "test": {}}
    for name, data in (("k.pkl", kinematics), ("n.pkl", neural)):
        (tmp_path / name).write_bytes(pickle.dumps(data))
    result = snakemake(repo_copy, tmp_path, "results/p2_musim/data/recordings.nc", "--config",
                       _data(tmp_path / "k.pkl", tmp_path / "n.pkl"), check=False)
    assert result.returncode != 0
    expected = (f"{tmp_path / 'n.pkl'}: train['a']: T = 18 time points, the kinematics file "
                f"{tmp_path / 'k.pkl'} has 20 for this condition")
    assert expected in result.stderr
    assert not (tmp_path / "results/p2_musim/data/recordings.nc").exists()
