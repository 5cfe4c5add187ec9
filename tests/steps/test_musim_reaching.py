"""P2 µSim on centre-out reaching (Fig. 5): the env on reaches, the score table's known answers,
bad inputs, and train -> simulate -> evaluate -> figure with the training snapshots."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
import xarray as xr
from snakemake.iocontainers import Namedlist

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact, write_artifact
from motorloop.steps._common import attrs_for
from motorloop.steps.musim_reaching import (
    evaluate_musim_reaching,
    plot_musim_fig5,
    simulate_musim_reaching,
    train_musim_reaching,
)
from motorloop.musim.reaching import (
    Controller,
    lra_r2,
    movement_period,
    mse_disparity_relation,
    reaching_table,
    snapshot_rounds,
)
from tests.steps.test_musim import ENV
from tests.steps.test_musim import SAC as CYCLING_SAC

# the cycling step tests' settings, with one more round and a larger replay
SAC = {**CYCLING_SAC, "n_rounds": 3, "buffer_episodes": 8}
REACHING = {"task_value": 0.0}
ANALYSIS = {"n_pcs": 3, "n_reconstructed": 2, "ridge_alpha": 0.05, "procrustes_equalise": "auto"}
EVALUATION = {"movement_window_s": [0.0, None], "baselines": {"kinematics": ["hand_pos",
                                                                            "hand_vel"]}}
N_TARGETS, RADIUS_MM = 8, 80.0
TIME = np.round(np.arange(-0.1, 0.2, 0.01) + 0.005, 6)  # 10 ms bins, movement onset at 0


def _reaches():
    """8 straight centre-out reaches of 80 mm: at rest before 0 s, then a smooth 0.15 s reach."""
    s = np.clip(TIME / 0.15, 0.0, 1.0)
    progress = 10 * s**3 - 15 * s**4 + 6 * s**5  # minimum jerk
    angles = 2 * np.pi * np.arange(N_TARGETS) / N_TARGETS
    direction = np.stack([np.cos(angles), np.sin(angles)], -1)
    return RADIUS_MM * progress[None, :, None] * direction[:, None, :]


def _session(path, drop=None):
    """A preprocessed centre-out session: reaches, their velocity, rates of 6 neurons."""
    pos = _reaches()
    rng = np.random.default_rng(0)
    ds = xr.Dataset({
        "hand_pos": (("condition", "time", "hand_pos_channel"), pos, {"units": "mm"}),
        "hand_vel": (("condition", "time", "hand_vel_channel"), np.gradient(pos, 0.01, axis=1)),
        "rates": (("condition", "time", "unit"), rng.standard_normal((N_TARGETS, TIME.size, 6)))},
        coords={"condition": np.arange(N_TARGETS), "time": ("time", TIME, {"units": "s"})})
    write_artifact(ds.drop_vars(drop or []), path, attrs_for("preprocess_session", {}, []))
    return path


# --- the environment on reaching paths ------------------------------------------------------

def test_reaches_start_at_the_home_hand_and_end_80_mm_out_in_their_direction(tmp_path):
    from motorloop.musim.reaching import reaching_env
    from motorloop.steps._musim import read_recordings

    path = _session(tmp_path / "C_co_1.nc")
    env = reaching_env(read_recordings(path), ENV, 0.25, path)
    home = env._hand_at(env._home)[:2]
    for c in range(N_TARGETS):
        start, end = env.targets.positions[c][0, :2], env.targets.positions[c][-1, :2]
        np.testing.assert_allclose(start, home, atol=1e-12)  # every reach from the centre
        angle = 2 * np.pi * c / N_TARGETS
        np.testing.assert_allclose(end - start, 0.08 * np.array([np.cos(angle), np.sin(angle)]),
                                   atol=1e-9)
    obs, _ = env.reset(options={"condition": 5})
    assert obs[env.obs_slices["task"]].tolist() == [0.25]  # one task scalar for every target
    # the hand starts on the path (inverse kinematics), so the error starts at zero
    np.testing.assert_allclose(obs[env.obs_slices["hand_target_difference"]], 0.0, atol=1e-3)


def test_the_reaching_env_observes_what_the_cycling_env_does(tmp_path):
    """The cross-task test needs one observation layout: same channels, one task scalar."""
    from motorloop.envs.musim import MuSimEnv
    from motorloop.musim.reaching import reaching_env
    from motorloop.steps._musim import read_recordings

    path = _session(tmp_path / "C_co_1.nc")
    reaching = reaching_env(read_recordings(path), ENV, REACHING["task_value"], path)
    t = np.arange(50) * 0.01
    circle = 40.0 * np.stack([np.cos(2 * np.pi * t), np.sin(2 * np.pi * t)], -1)[None]
    cycling = MuSimEnv(circle, {k: v for k, v in ENV.items() if k != "terminate_distance"},
                       task_values=[1.0])
    assert reaching.observation_space == cycling.observation_space
    assert reaching.obs_slices == cycling.obs_slices
    assert reaching.action_space == cycling.action_space


# --- the score table ------------------------------------------------------------------------

def _activity(rates, offset_cm=0.0, start_cm=2.0):
    """A simulation on the recordings' grid: the hand ``offset_cm`` off the target along x,
    starting ``start_cm`` from it along y."""
    n_cond, n_time = rates.shape[:2]
    target = np.zeros((n_cond, n_time, 2))
    return xr.Dataset({
        "rates": (("condition", "time", "unit"), rates),
        "hand": (("condition", "time", "axis"), target + [offset_cm / 100, 0.0]),
        "target": (("condition", "time", "axis"), target),
        "hand_start": (("condition", "axis"), np.tile([0.0, start_cm / 100], (n_cond, 1)))},
        coords={"condition": np.arange(n_cond), "time": TIME})


def _recorded(n_units=6, seed=1):
    values = np.random.default_rng(seed).standard_normal((N_TARGETS, TIME.size, n_units))
    return xr.DataArray(values, dims=("condition", "time", "unit"),
                        coords={"condition": np.arange(N_TARGETS), "time": TIME})


def _table(controllers, recorded, baselines=None, window=(0.0, None)):
    return reaching_table(controllers, recorded, baselines or {}, window, n_pcs=3,
                          n_reconstructed=2, ridge_alpha=1e-6, equalise="auto")


def test_a_rotated_scaled_copy_of_the_neurons_scores_perfectly_and_noise_does_not():
    recorded = _recorded()
    rotation, _ = np.linalg.qr(np.random.default_rng(2).standard_normal((6, 6)))
    copy = 3.0 * recorded.values @ rotation + 0.5
    noise = np.random.default_rng(3).standard_normal(recorded.shape)
    table = _table([Controller("reaching", "reaching", 5, _activity(copy, 1.0)),
                    Controller("random", "random", 0, _activity(noise, 3.0))], recorded)
    good, bad = table.set_index("model").loc[["reaching", "random"]].itertuples()
    assert good.cca_r2 == pytest.approx(1.0, abs=1e-6)
    assert good.lra_r2 == pytest.approx(1.0, abs=1e-6)
    assert good.procrustes_disparity == pytest.approx(0.0, abs=1e-9)
    # 6 noise units cannot reproduce 6 other noise neurons over 20 time points
    assert bad.cca_r2 < 0.8 and bad.lra_r2 < 0.8 and bad.procrustes_disparity > 0.3


def test_kinematic_mse_is_the_squared_offset_in_cm2_next_to_holding_still():
    recorded = _recorded()
    table = _table([Controller("reaching", "reaching", 5, _activity(recorded.values, 1.0)),
                    Controller("cycling", "cycling", np.nan, _activity(recorded.values, 3.0))],
                   recorded)
    rows = table.set_index("model")
    assert rows.loc["reaching", "kinematic_mse"] == pytest.approx(1.0)
    assert rows.loc["cycling", "kinematic_mse"] == pytest.approx(9.0)
    assert rows.loc["hold_still", "kinematic_mse"] == pytest.approx(4.0)  # 2 cm from the start
    assert rows.mse_vs_hold_still.tolist() == pytest.approx([0.25, 2.25, 1.0])
    assert rows.loc["hold_still", ["cca_r2", "lra_r2", "procrustes_disparity"]].isna().all()


def test_the_table_orders_controllers_and_scores_baselines_by_lra_only():
    recorded = _recorded()
    act = _activity(recorded.values)
    controllers = [Controller("round_0002", "snapshot", 2, act),
                   Controller("random", "random", 0, act),
                   Controller("round_0001", "snapshot", 1, act),
                   Controller("cycling", "cycling", np.nan, act),
                   Controller("reaching", "reaching", 3, act)]
    table = _table(controllers, recorded, {"kinematics": recorded, "noise": _recorded(seed=9)})
    assert table.model.tolist() == ["reaching", "cycling", "random", "round_0001", "round_0002",
                                    "hold_still", "kinematics", "noise"]
    assert table["round"].tolist()[:5] == [3, pytest.approx(np.nan, nan_ok=True), 0, 1, 2]
    rows = table.set_index("model")
    assert rows.loc["kinematics", "lra_r2"] == pytest.approx(1.0, abs=1e-6)  # itself
    assert rows.loc["noise", "lra_r2"] < 0.8
    assert rows.loc[["kinematics", "noise"], ["kinematic_mse", "cca_r2"]].isna().all().all()


def test_the_neural_scores_use_the_movement_period_only():
    recorded = _recorded()
    before = recorded["time"].values < 0
    rates = recorded.values.copy()
    rates[:, before] = np.random.default_rng(4).standard_normal(rates[:, before].shape)
    act = _activity(rates)
    moving = _table([Controller("reaching", "reaching", 1, act)], recorded, window=(0.0, None))
    whole = _table([Controller("reaching", "reaching", 1, act)], recorded, window=(-1.0, None))
    assert moving.procrustes_disparity[0] == pytest.approx(0.0, abs=1e-9)
    assert whole.procrustes_disparity[0] > 0.05
    assert movement_period(recorded, (0.0, 0.1)).sizes["time"] == 10  # 0.005 .. 0.095 s
    with pytest.raises(ValueError, match="holds 0 of the time points"):
        movement_period(recorded, (1.0, None))


def test_lra_fits_each_condition_on_its_own():
    """A different linear map per condition: one per-condition fit each is exact, while one
    map for every condition is not (leave-one-condition-out would fail here)."""
    from motorloop.analysis.lra import ridge_lra

    recorded = _recorded(n_units=3)
    rng = np.random.default_rng(5)
    source = np.stack([recorded.values[c] @ rng.standard_normal((3, 3)) for c in
                       range(N_TARGETS)])
    source = xr.DataArray(source, dims=recorded.dims, coords=recorded.coords)
    assert lra_r2(source, recorded, 1e-8) == pytest.approx(1.0, abs=1e-6)
    held_out = ridge_lra(source, recorded, "leave_one_condition_out", 1e-8)
    assert float(held_out["r2_per_neuron"].mean()) < 0.5


def test_disparity_follows_mse_over_the_reaching_run_only():
    table = pd.DataFrame({
        "kind": ["reaching", "cycling", "random", "snapshot", "snapshot", "baseline"],
        "kinematic_mse": [1.0, 0.5, 900.0, 30.0, 5.0, 18.0],
        "procrustes_disparity": [0.2, 0.9, 0.8, 0.5, 0.3, np.nan]})
    relation = mse_disparity_relation(table)
    assert relation["n"] == 4  # random, 2 snapshots, trained: not the cycling µSim
    assert relation["rho"] == pytest.approx(1.0)
    few = mse_disparity_relation(table[table.kind.isin(["reaching", "random"])])
    assert few["n"] == 2 and np.isnan(few["rho"])


@pytest.mark.parametrize("n_rounds, every, rounds", [(10, 3, [3, 6, 9]), (9, 3, [3, 6]),
                                                      (5, 0, []), (3, 5, [])])
def test_snapshots_every_eval_round_before_the_last(n_rounds, every, rounds):
    assert snapshot_rounds(n_rounds, every) == rounds


# --- the steps ------------------------------------------------------------------------------

def _train(tmp_path, recordings, sac=SAC):
    tmp_path.mkdir(exist_ok=True)
    outputs = Namedlist(fromdict={"model": str(tmp_path / "musim_reaching.pt"),
                                  "snapshots": str(tmp_path / "musim_reaching_snapshots.pt"),
                                  "curves": str(tmp_path / "musim_reaching_curves.nc")})
    train_musim_reaching(Namedlist(fromdict={"recordings": str(recordings)}), outputs,
                         {"session": "C_co_1", "env": ENV, "reaching": REACHING, "sac": sac})
    return outputs


def _policy(path):
    return torch.load(path, weights_only=True)["agent"]["policy"]


def _same(a, b):
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("reaching")
    recordings = _session(tmp / "C_co_1.nc")
    return recordings, _train(tmp / "run", recordings)


def test_snapshots_are_the_policies_of_shorter_uninterrupted_runs(trained):
    """The sweep is real: the policy kept at round k is that of a run of k rounds, and the
    staged run ends with the policy of one uninterrupted run."""
    from motorloop.train.sac import SACSettings, train

    recordings, outputs = trained
    snapshots = torch.load(outputs.snapshots, weights_only=True)
    assert snapshots["rounds"] == [1, 2]
    curves = read_artifact(outputs.curves)
    assert curves.sizes["round"] == 3
    assert snapshots["eval_mse"] == pytest.approx(curves["eval_mse"].values[:2].tolist())
    assert not list((Path(outputs.model).parent / "resume").glob("*.pt"))  # removed at the end
    from motorloop.musim.environments import subset_env
    from motorloop.musim.reaching import reaching_env
    from motorloop.steps._musim import read_recordings

    rec = read_recordings(recordings)
    full = reaching_env(rec, ENV, REACHING["task_value"], recordings)
    every, values = list(range(N_TARGETS)), np.zeros(N_TARGETS)
    for n_rounds, expected in ((1, snapshots["policies"][0]), (2, snapshots["policies"][1]),
                               (3, _policy(outputs.model))):
        agent, _ = train(lambda: subset_env(full, every, values, ENV, 0.08),
                         SACSettings.from_mapping({**SAC, "n_rounds": n_rounds}), eval_env=full)
        assert _same(agent.policy.state_dict(), expected), n_rounds


def test_a_killed_reaching_training_resumes_with_its_snapshots(trained, tmp_path,
                                                              kill_sac_training):
    recordings, whole = trained
    kill_sac_training.at(2)
    with pytest.raises(kill_sac_training.error):  # after snapshots 1 and 2, in the last stage
        _train(tmp_path / "resumed", recordings)
    kill_sac_training.off()
    resumed = _train(tmp_path / "resumed", recordings)
    assert _same(_policy(whole.model), _policy(resumed.model))
    a, b = (torch.load(o.snapshots, weights_only=True) for o in (whole, resumed))
    assert a["rounds"] == b["rounds"] == [1, 2]
    assert all(_same(x, y) for x, y in zip(a["policies"], b["policies"]))


def _simulate(tmp_path, controller, inputs, recordings):
    out = tmp_path / f"reaching_{controller}.nc"
    params = {"controller": controller, "session": "C_co_1", "env": ENV, "reaching": REACHING,
              "sac": SAC, "seed": 3}
    simulate_musim_reaching(Namedlist(fromdict={**inputs, "recordings": str(recordings)}),
                            Namedlist([str(out)]), params)
    return out


def test_simulate_evaluate_and_plot_every_controller(trained, tmp_path):
    recordings, model = trained
    inputs = {"reaching": {"model": model.model},
              "snapshots": {"model": model.model, "snapshots": model.snapshots},
              # any µSim of the same observation layout stands in for the cycling one here
              "cycling": {"model": model.model}, "random": {}}
    activity = {c: _simulate(tmp_path, c, files, recordings) for c, files in inputs.items()}
    reaching = read_artifact(activity["reaching"], dims={"rates": ("condition", "time", "unit")})
    assert reaching.sizes["time"] == TIME.size and reaching.attrs["round"] == 3
    snaps = read_artifact(activity["snapshots"],
                          dims={"rates": ("round", "condition", "time", "unit")})
    assert snaps["round"].values.tolist() == [1, 2]
    # the random µSim is the reaching run's start: not a trained policy
    random = read_artifact(activity["random"])
    assert not np.allclose(random.rates, reaching.rates)
    xr.testing.assert_identical(reaching.drop_attrs(),
                                read_artifact(activity["cycling"]).drop_attrs())
    out = Namedlist(fromdict={"csv": str(tmp_path / "reaching.csv"),
                              "nc": str(tmp_path / "reaching.nc")})
    evaluate_musim_reaching(Namedlist(fromdict={**{c: str(p) for c, p in activity.items()},
                                                "recordings": str(recordings)}), out,
                            {"reaching": EVALUATION, "analysis": ANALYSIS})
    table = pd.read_csv(out.csv)
    assert table.model.tolist() == ["reaching", "cycling", "random", "round_0001",
                                    "round_0002", "hold_still", "kinematics"]
    expected = float((reaching.distance ** 2).mean("time").mean()) * 1e4
    assert table.kinematic_mse[0] == pytest.approx(expected, rel=1e-6)
    assert table.procrustes_disparity[:5].between(0, 1).all()
    assert read_artifact(out.nc).attrs["mse_disparity_n"] == 4
    figure = Namedlist(fromdict={"png": str(tmp_path / "fig5.png"),
                                 "data": str(tmp_path / "fig5.nc")})
    plot_musim_fig5(Namedlist(fromdict={"table": out.nc, "activity": str(activity["reaching"]),
                                     "recordings": str(recordings)}), figure, {})
    data = read_artifact(figure.data)
    np.testing.assert_allclose(data.recorded_hand.values, _reaches() / 10)  # cm
    assert (tmp_path / "fig5.png").stat().st_size > 0


# --- bad inputs -----------------------------------------------------------------------------

def test_a_session_without_hand_paths_stops_training_naming_the_file_and_field(tmp_path):
    path = _session(tmp_path / "C_co_1.nc", drop=["hand_pos"])
    with pytest.raises(InputError, match=rf"{path}: variable hand_pos: missing"):
        _train(tmp_path / "run", path)
    assert not (tmp_path / "run/musim_reaching.pt").exists()


def test_a_session_without_a_baseline_field_stops_the_evaluation_naming_it(trained, tmp_path):
    recordings, model = trained
    activity = {c: _simulate(tmp_path, c, files, recordings) for c, files in
                {"reaching": {"model": model.model}, "cycling": {"model": model.model},
                 "random": {}}.items()}
    no_velocity = _session(tmp_path / "no_vel.nc", drop=["hand_vel"])
    out = Namedlist(fromdict={"csv": str(tmp_path / "r.csv"), "nc": str(tmp_path / "r.nc")})
    with pytest.raises(InputError, match=rf"{no_velocity}: hand_vel: need a \(condition, time, "):
        evaluate_musim_reaching(Namedlist(fromdict={**{c: str(p) for c, p in activity.items()},
                                                    "recordings": str(no_velocity)}), out,
                                {"reaching": EVALUATION, "analysis": ANALYSIS})
    assert not (tmp_path / "r.csv").exists()


def test_a_cycling_model_of_another_observation_layout_is_refused(trained, tmp_path):
    from motorloop.train.sac import EpisodeReplay, SACAgent, SACSettings, save_checkpoint

    recordings, _ = trained
    settings = SACSettings.from_mapping(SAC)
    agent = SACAgent(7, 6, np.zeros(6), np.ones(6), settings)  # 7 observed values, not 3
    other = tmp_path / "musim.pt"
    save_checkpoint(other, agent, EpisodeReplay(2), 1, {}, {})
    with pytest.raises(InputError, match=rf"{other}: dims.n_obs: the controller observes 7"):
        _simulate(tmp_path, "cycling", {"model": str(other)}, recordings)
