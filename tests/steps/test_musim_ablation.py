"""P2 Fig. 4 test-time ablations: the ablated policy, the ablations step and its bad config."""

import numpy as np
import pandas as pd
import pytest
import torch
import xarray as xr
from snakemake.iocontainers import Namedlist
from tests.steps.test_musim import ENV, SAC, SPEEDS, TASK, _recordings

from motorloop.errors import InputError
from motorloop.io.artifacts import read_artifact
from motorloop.models.musim_controller import MuSimPolicy, ablated_policy
from motorloop.musim.ablation import ablation_plan
from motorloop.musim.environments import recorded_env
from motorloop.steps.musim import simulate_musim, train_musim
from motorloop.steps.musim_ablation import ablate_musim, plot_musim_fig4

# every channel on, so that each feedback group has something to remove
CHANNELS = {c: True for c in ("muscle_activation", "muscle_length", "muscle_velocity",
                              "joint_angle", "joint_velocity", "hand_position", "hand_velocity",
                              "target_position", "target_velocity", "hand_target_difference",
                              "task")}
FULL_ENV = {**ENV, "channels": CHANNELS}
PROPRIOCEPTION = ["muscle_activation", "muscle_length", "muscle_velocity", "joint_angle",
                  "joint_velocity"]
VISION = ["hand_position", "hand_velocity", "target_position", "target_velocity",
          "hand_target_difference"]
REMOVED = {"recurrent": ["recurrent"], "task": ["task"], "proprioception": PROPRIOCEPTION,
           "vision": VISION, "proprioception_vision": PROPRIOCEPTION + VISION}
JPCA = {"n_pcs": 4, "windows_ms": [150, 620], "onset_ms": 0.0,
        "subtract_cross_condition_mean": False, "soft_norm_offset": 1.0}
ABLATIONS = {"controller": "musim", "removed": REMOVED, "jpca": JPCA, "figure_speeds": [0, 2]}


def _policy(n_obs=10, seed=1):
    return MuSimPolicy(n_obs, 3, n_ff=8, n_rnn=6, seed=seed)


def _obs(n_obs=10, steps=7, seed=0):
    return torch.as_tensor(np.random.default_rng(seed).normal(size=(1, steps, n_obs)),
                           dtype=torch.float32)


def test_an_ablated_input_is_the_policy_fed_zero_there_and_nothing_else_changes():
    policy = _policy()
    before = {k: v.clone() for k, v in policy.state_dict().items()}
    removed = [2, 3, 7]
    ablated = ablated_policy(policy, removed)
    obs = _obs()
    zeroed = obs.clone()
    zeroed[..., removed] = 0.0
    with torch.no_grad():
        got, want = ablated(obs), policy(zeroed)
        assert torch.equal(got.rates, want.rates) and torch.equal(got.mean, want.mean)
        # whatever the removed slots hold is ignored; every kept slot still counts
        noisy = obs.clone()
        noisy[..., removed] += 100.0
        assert torch.equal(ablated(noisy).rates, got.rates)
        for slot in sorted(set(range(10)) - set(removed)):
            moved = obs.clone()
            moved[..., slot] += 1.0
            assert not torch.equal(ablated(moved).rates, got.rates), slot
    # the trained policy itself is untouched
    assert all(torch.equal(before[k], v) for k, v in policy.state_dict().items())


def test_without_recurrence_the_rnn_state_is_a_function_of_the_current_input_only():
    policy = _policy()
    ablated = ablated_policy(policy, recurrent=True)
    obs = _obs(steps=9)
    with torch.no_grad():
        rates = ablated(obs).rates[0]
        # known answer: x_t = tanh(W_I tanh(W_U s_t + b_U) + b_I + b_H), the biases kept
        rnn = policy.rnn
        u = torch.tanh(obs[0] @ policy.fc.weight.T + policy.fc.bias)
        expected = torch.tanh(u @ rnn.weight_ih_l0.T + rnn.bias_ih_l0 + rnn.bias_hh_l0)
        torch.testing.assert_close(rates, expected, rtol=0, atol=1e-6)
        # the order of the inputs no longer matters, step by step
        order = torch.randperm(9, generator=torch.Generator().manual_seed(0))
        torch.testing.assert_close(ablated(obs[:, order]).rates[0], rates[order], rtol=0,
                                   atol=1e-6)
        assert not torch.allclose(policy(obs).rates[0], rates, atol=1e-3)  # W_hh mattered


def test_a_slot_outside_the_observation_is_refused():
    with pytest.raises(ValueError, match=r"zero_inputs \[10\] outside the 10"):
        ablated_policy(_policy(), [10])


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    path = _recordings(tmp_path_factory.mktemp("rec") / "D_cycling.nc")
    return recorded_env(read_artifact(path), np.asarray(SPEEDS), FULL_ENV, path)


def test_each_ablation_removes_exactly_the_slots_of_its_channels(env):
    plan = ablation_plan(REMOVED, env.obs_slices)
    assert list(plan) == ["intact", *REMOVED]

    def slots(channels):
        return sorted(i for c in channels for i in range(*env.obs_slices[c].indices(10**6)))

    assert plan["intact"][0].size == 0 and not plan["intact"][1]
    assert plan["recurrent"][0].size == 0 and plan["recurrent"][1]
    for name in ("task", "proprioception", "vision", "proprioception_vision"):
        assert sorted(plan[name][0].tolist()) == slots(REMOVED[name]) and not plan[name][1]
    # the two feedback groups together are the whole observation but the task scalar
    n_obs = env.observation_space.shape[0]
    assert slots(PROPRIOCEPTION + VISION) == sorted(set(range(n_obs)) - set(slots(["task"])))
    # and on the env's own observation: the policy sees zeros exactly there
    obs, _ = env.reset(seed=0, options={"condition": 1})
    policy = _policy(n_obs)
    zeroed = obs.copy()
    zeroed[plan["vision"][0]] = 0.0
    with torch.no_grad():
        got = ablated_policy(policy, plan["vision"][0])(torch.as_tensor(obs)[None, None])
        want = policy(torch.as_tensor(zeroed)[None, None])
    assert torch.equal(got.rates, want.rates)


@pytest.mark.parametrize("removed, key, message", [
    ({"vision": ["target_velocity"]}, "musim.ablations.removed.vision",
     "target_velocity: not a channel the environment observes"),
    ({"sight": ["hand_target_difference", "eyes"]}, "musim.ablations.removed.sight",
     "eyes: not a channel the environment observes"),
    ({"intact": ["task"]}, "musim.ablations.removed.intact",
     "the name is the controller without ablation"),
])
def test_an_ablation_of_a_channel_the_env_lacks_names_its_config_key(env, removed, key, message):
    slices = {c: s for c, s in env.obs_slices.items() if c != "target_velocity"}
    with pytest.raises(InputError, match=f"^config: {key}: {message}"):
        ablation_plan(removed, slices)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A controller of the full observation trained for 2 rounds, its recordings, and the
    simulate_musim run of it."""
    tmp = tmp_path_factory.mktemp("ablate")
    recordings = str(_recordings(tmp / "D_cycling.nc"))
    model = Namedlist(fromdict={"model": str(tmp / "musim.pt"),
                                "curves": str(tmp / "musim_curves.nc")})
    train_musim(Namedlist(fromdict={"recordings": recordings}), model,
                {"session": "D_cycling", "controller": "musim", "env": FULL_ENV, "task": TASK,
                 "sac": SAC, "nusim": None})
    inputs = Namedlist(fromdict={"model": model.model, "recordings": recordings})
    simulate_musim(inputs, Namedlist([str(tmp / "musim.nc")]),
                   {"session": "D_cycling", "controller": "musim", "env": FULL_ENV, "task": TASK,
                    "seed": 3})
    return tmp, inputs


def _ablate(tmp, inputs, ablations=ABLATIONS, name="ablations"):
    outputs = Namedlist(fromdict={"activity": str(tmp / f"{name}.nc"),
                                  "csv": str(tmp / f"{name}_table.csv"),
                                  "nc": str(tmp / f"{name}_table.nc")})
    ablate_musim(inputs, outputs, {"session": "D_cycling", "env": FULL_ENV, "task": TASK,
                                   "seed": 3, "ablations": ablations})
    return outputs


def test_the_intact_run_is_simulate_musims_and_the_table_scores_every_run(trained):
    tmp, inputs = trained
    out = _ablate(tmp, inputs)
    runs = read_artifact(out.activity, dims={"rates": ("ablation", "condition", "time", "unit")})
    assert runs.ablation.values.tolist() == ["intact", *REMOVED]
    musim = read_artifact(tmp / "musim.nc")
    intact = runs.sel(ablation="intact")
    for var in ("rates", "hand_pos", "hand", "target", "excitation", "distance"):
        np.testing.assert_array_equal(intact[var].values, musim[var].values, err_msg=var)
    for name in REMOVED:  # every ablation changes the activity
        assert not np.array_equal(runs["rates"].sel(ablation=name).values, intact.rates.values)
    table = pd.read_csv(out.csv, keep_default_na=False, na_values=[""])
    mse = table[table.metric == "kinematic_mse"].set_index(["ablation", "split"]).value
    per_speed = (runs["distance"] ** 2).mean("time") * 1e4  # cm²
    splits = runs["split"].values
    for name in runs.ablation.values:
        for split in ("train", "interpolated"):
            want = per_speed.sel(ablation=name).values[splits == split].mean()
            assert mse[name, split] == pytest.approx(want, rel=1e-5)
        assert mse[name, "all"] == pytest.approx(
            float(per_speed.sel(ablation=name).mean()), rel=1e-5)
    ratio = table[table.metric == "kinematic_mse_vs_intact"].set_index(["ablation", "split"])
    assert (ratio.loc["intact"].value == 1).all()
    jpca = table[table.metric == "jpc_variance"]
    assert len(jpca) == len(runs.ablation) * 2 and set(jpca.window_ms) == {150, 620}
    fitted = jpca[jpca.note.isna()]
    assert fitted.value.between(0, 1).all() and len(fitted) >= 2


def test_the_intact_jpca_is_fig2s_pooled_jpca_of_the_same_controller(trained):
    """Figs. 2 and 4 fit jPCA to the same normalised rates: the intact run's numbers are the
    pooled fit that jpca_musim reports."""
    from motorloop.musim.cycling import speed_splits
    from motorloop.musim.dynamics import cycling_jpca

    tmp, inputs = trained
    table = pd.read_csv(_ablate(tmp, inputs).csv, keep_default_na=False, na_values=[""])
    musim = read_artifact(tmp / "musim.nc")
    fig2, _ = cycling_jpca({"musim": musim["rates"]}, SPEEDS,
                           speed_splits(np.asarray(SPEEDS), TASK["train_speeds"]),
                           onset=0.0, windows=[0.15], n_pcs=4, soft_norm_offset=1.0)
    pooled = fig2[fig2.fit == "pooled"].set_index("window_ms")
    intact = table[(table.ablation == "intact")].set_index(["metric", "window_ms"]).value
    # the table's csv keeps 6 significant digits
    assert intact["jpc_variance", 150] == pytest.approx(pooled.loc[150, "jpc1_variance"],
                                                        rel=1e-5)
    assert intact["r2_skew", 150] == pytest.approx(pooled.loc[150, "r2_skew"], rel=1e-5)


def test_fig4_draws_from_the_ablations_and_repeats_exactly(trained):
    tmp, inputs = trained
    out = _ablate(tmp, inputs)
    params = {"jpca": JPCA, "figure_speeds": [0, 2]}
    figs = []
    for k in range(2):
        fig = Namedlist(fromdict={"png": str(tmp / f"fig4_{k}.png"),
                                  "data": str(tmp / f"fig4_{k}.nc")})
        plot_musim_fig4(Namedlist(fromdict={"activity": out.activity, "table": out.nc}), fig,
                     params)
        figs.append(read_artifact(fig.data).drop_attrs())
    xr.testing.assert_identical(*figs)
    data = figs[0]
    assert data.example.values.tolist() == [SPEEDS[0], SPEEDS[2]]
    assert data["jpc_projection"].dims == ("ablation", "window_ms", "condition", "jpc_step",
                                           "plane_axis")
    shares = data["angle_fraction"].sum("angle")
    assert np.allclose(shares.values[np.isfinite(shares.values)], 1.0)
    with pytest.raises(InputError, match=r"config: musim.ablations.figure_speeds: \[0, 3\]"):
        plot_musim_fig4(Namedlist(fromdict={"activity": out.activity, "table": out.nc}),
                     Namedlist(fromdict={"png": str(tmp / "x.png"), "data": str(tmp / "x.nc")}),
                     {**params, "figure_speeds": [0, 3]})
    assert not (tmp / "x.png").exists() and not (tmp / "x.nc").exists()


def test_a_bad_ablation_stops_the_step_before_any_output(trained):
    tmp, inputs = trained
    env = {**FULL_ENV, "channels": {**CHANNELS, "task": False}}
    outputs = Namedlist(fromdict={"activity": str(tmp / "bad.nc"), "csv": str(tmp / "bad.csv"),
                                  "nc": str(tmp / "bad_table.nc")})
    with pytest.raises(InputError, match="config: musim.ablations.removed.task: task: not a "
                                         "channel the environment observes"):
        ablate_musim(inputs, outputs, {"session": "D_cycling", "env": env, "task": TASK,
                                       "seed": 3, "ablations": ABLATIONS})
    assert not any((tmp / n).exists() for n in ("bad.nc", "bad.csv", "bad_table.nc"))
