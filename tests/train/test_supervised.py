"""Composite loss, pretraining / fine-tuning, checkpoints that resume exactly."""

import numpy as np
import pytest
import torch

from motorloop.models.controller import Rollout, build_controller
from motorloop.tasks.reaching import Timing, center_out_conditions, make_batch
from motorloop.train.supervised import (
    LossOptions,
    LossWeights,
    Member,
    TrainOptions,
    clip_per_model,
    batch_tensors,
    composite_loss,
    load_checkpoint,
    load_group,
    save_checkpoint,
    train,
    train_group,
)

# a tiny, fast task: 8 short centre-out reaches of 5 cm
CONDS = center_out_conditions(radii=(0.05,), reach_duration_s=0.1)
TIMING = Timing(target_on_s=(0.02, 0.04), delay_s=(0.03, 0.05), hold_s=0.03)


def _sample(rng):
    return make_batch(CONDS, TIMING, rng, index=rng.integers(0, len(CONDS), 8),
                      catch_fraction=0.25)


def _controller(n_units=10, seed=0, **rnn):
    return build_controller(n_units=n_units, seed=seed, rnn_options=rnn,
                            env_options={"feedback_noise": 0.1})


def _perfect_rollout(batch):
    t = lambda x: torch.as_tensor(x, dtype=torch.float32)
    b, n = batch.n_trials, batch.n_steps
    zeros = torch.zeros(b, n, 6)
    return Rollout(t(batch.traj), t(batch.vel), zeros, zeros, zeros, None)


def test_perfect_tracking_has_zero_tracking_terms():
    batch = make_batch(CONDS, TIMING, np.random.default_rng(0))
    _, terms = composite_loss(_perfect_rollout(batch), batch_tensors(batch))
    for name in ("position", "hold", "trajectory", "velocity", "muscle"):
        assert float(terms[name]) == pytest.approx(0.0, abs=1e-10), name
    assert float(terms["jerk"]) > 0  # a min-jerk path still has a second velocity difference


def test_loss_terms_known_answers():
    batch = make_batch(CONDS, TIMING, np.random.default_rng(0))
    out = _perfect_rollout(batch)
    out.pos = out.pos + 0.01  # 1 cm off in x and y everywhere
    out.force_norm = torch.full_like(out.force_norm, 0.5)
    out.force = torch.full_like(out.force, 200.0)
    total, terms = composite_loss(out, batch_tensors(batch))
    assert float(terms["position"]) == pytest.approx(0.01, rel=1e-5)
    assert float(terms["hold"]) == pytest.approx(0.01, rel=1e-5)
    assert float(terms["trajectory"]) == pytest.approx(1e-4, rel=1e-4)
    assert float(terms["muscle"]) == pytest.approx(0.25, rel=1e-6)  # f^2 + 0 change
    w = LossWeights()
    expected = sum(getattr(w, k) * float(v) for k, v in terms.items())
    assert float(total) == pytest.approx(expected, rel=1e-6)
    _, newton = composite_loss(out, batch_tensors(batch), options=LossOptions(muscle="l1_newton"))
    assert float(newton["muscle"]) == pytest.approx(200.0)


def test_table2_weights_are_the_defaults():
    w = LossWeights()
    assert (w.position, w.hold, w.trajectory, w.velocity, w.jerk, w.muscle) == (
        1e2, 5e2, 1e3, 5e2, 1e3, 1e-2)
    with pytest.raises(ValueError, match="hold"):
        LossWeights(hold=-1.0)


def test_dale_holds_after_training_steps():
    ctrl = _controller()
    train(ctrl, _sample, TrainOptions(n_batches=3, lr=0.05), seed=1)
    assert ctrl.rnn.dale_violations() == 0
    w = ctrl.rnn.w_rec.detach()
    assert (w[:, :8] >= 0).all() and (w[:, 8:] <= 0).all()


def test_fine_tuning_changes_the_task_net_only():
    ctrl = _controller()
    before = {k: v.clone() for k, v in ctrl.model_state_dict().items()}
    train(ctrl, _sample, TrainOptions(n_batches=2, lr=1e-2, trainable="task_net"), seed=2)
    after = ctrl.model_state_dict()
    for name, value in before.items():
        same = torch.equal(value, after[name])
        assert same != name.startswith("task_net."), name


def test_resume_from_checkpoint_is_bit_identical(tmp_path):
    options = TrainOptions(n_batches=4, lr=1e-2, checkpoint_every=2)
    whole = _controller(seed=5)
    curves_whole = train(whole, _sample, options, seed=3)

    ckpt = tmp_path / "run.pt"
    first = _controller(seed=5)
    train(first, _sample, TrainOptions(n_batches=2, lr=1e-2, checkpoint_every=2), seed=3,
          checkpoint=ckpt)
    resumed = _controller(seed=99)  # different init: everything must come from the checkpoint
    curves_resumed = train(resumed, _sample, options, seed=3, checkpoint=ckpt)

    for name, tensor in whole.model_state_dict().items():
        assert torch.equal(tensor, resumed.model_state_dict()[name]), name
    assert np.array_equal(curves_whole["loss"].values, curves_resumed["loss"].values)
    assert load_group(ckpt)["model"].checkpoint["batch"] == 4


def test_a_continuation_takes_its_own_step_size(tmp_path):
    ckpt = tmp_path / "run.pt"
    first = _controller(seed=5)
    train(first, _sample, TrainOptions(n_batches=2, lr=1e-2), seed=3, checkpoint=ckpt)
    before = {k: v.clone() for k, v in first.model_state_dict().items()}
    # two more batches at a step size 10^6 times smaller: Adam moves each weight by at most
    # about lr per step, so the weights barely move (at 1e-2 they would move by ~1e-2)
    continued = _controller(seed=5)
    train(continued, _sample, TrainOptions(n_batches=4, lr=1e-8), seed=3, checkpoint=ckpt)
    change = max(float((continued.model_state_dict()[k] - v).abs().max())
                 for k, v in before.items())
    assert 0 < change < 1e-6
    optimizer = load_group(ckpt)["model"].checkpoint["optimizer"]
    assert {g["lr"] for g in optimizer["param_groups"]} == {1e-8}


def test_checkpoint_of_the_wrong_shape_is_a_value_error(tmp_path):
    ckpt = tmp_path / "n12.pt"
    train(_controller(n_units=12), _sample, TrainOptions(n_batches=1), seed=0, checkpoint=ckpt)
    with pytest.raises(ValueError, match="shape"):
        train(_controller(n_units=10), _sample, TrainOptions(n_batches=2), seed=0, checkpoint=ckpt)
    model_file = tmp_path / "model.pt"
    save_checkpoint(model_file, load_group(ckpt)["model"].checkpoint)
    with pytest.raises(ValueError, match="shape"):
        load_checkpoint(model_file, _controller(n_units=10))


def test_unreadable_checkpoint_is_a_value_error(tmp_path):
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="readable"):
        load_checkpoint(bad)


def test_training_curves_are_a_dataset_over_batches():
    curves = train(_controller(), _sample, TrainOptions(n_batches=2), seed=0)
    assert curves.sizes["batch"] == 2
    for name in ("loss", "loss_position", "loss_hold", "loss_trajectory", "loss_velocity",
                 "loss_jerk", "loss_muscle", "grad_norm", "wall_s"):
        assert curves[name].dims == ("batch",) and np.isfinite(curves[name]).all()
    assert curves.attrs["weight_position"] == 100.0


def test_trainable_selection_that_matches_nothing_is_a_value_error():
    with pytest.raises(ValueError, match="selects no parameter"):
        train(_controller(), _sample, TrainOptions(n_batches=1, trainable=("nothing",)))


# stacked training: a second task with longer, more varied trials, so that the two models'
# batches differ in length and are padded in the stack
LONG = Timing(target_on_s=(0.02, 0.1), delay_s=(0.03, 0.2), hold_s=0.03)


def _sample_long(rng):
    return make_batch(CONDS, LONG, rng, index=rng.integers(0, len(CONDS), 8),
                      catch_fraction=0.25)


def _members(seeds=(5, 6)):
    return [Member("a", _controller(seed=seeds[0]), _sample, 3),
            Member("b", _controller(seed=seeds[1]), _sample_long, 4, LossWeights(position=50.0))]


def _max_difference(x, y):
    return max(float((x.model_state_dict()[k] - y.model_state_dict()[k]).abs().max())
               for k in x.model_state_dict())


def test_two_stacked_models_train_as_each_would_alone():
    options = TrainOptions(n_batches=4, lr=1e-2)
    alone = _members()
    curves = [train(m.controller, m.sample_batch, options, seed=m.seed, weights=m.weights)
              for m in alone]
    together = _members()
    trained = train_group(together, options)
    for m_alone, m_stacked, own in zip(alone, together, curves):
        assert _max_difference(m_alone.controller, m_stacked.controller) < 1e-5
        stacked_curves = trained[m_stacked.name].curves
        np.testing.assert_allclose(stacked_curves["loss"], own["loss"], rtol=1e-5)
        np.testing.assert_allclose(stacked_curves["grad_norm"], own["grad_norm"], rtol=1e-4)
        assert stacked_curves.attrs["stacked_models"] == 2


def test_a_stacked_job_resumed_equals_an_uninterrupted_one(tmp_path):
    whole = _members()
    train_group(whole, TrainOptions(n_batches=4, lr=1e-2))
    ckpt = tmp_path / "group.pt"
    train_group(_members(), TrainOptions(n_batches=2, lr=1e-2), checkpoint=ckpt)
    resumed = _members(seeds=(98, 99))  # different init: everything comes from the checkpoint
    train_group(resumed, TrainOptions(n_batches=4, lr=1e-2), checkpoint=ckpt)
    for a, b in zip(whole, resumed):
        assert _max_difference(a.controller, b.controller) == 0.0


def test_a_model_of_a_stacked_run_continues_alone_as_it_would_have_in_the_stack(tmp_path):
    # each model's part of the group checkpoint (weights, its slice of the Adam moments,
    # batch counter) is a normal checkpoint that a single run continues
    stacked = _members()
    train_group(stacked, TrainOptions(n_batches=4, lr=1e-2))
    ckpt = tmp_path / "group.pt"
    first = train_group(_members(), TrainOptions(n_batches=2, lr=1e-2), checkpoint=ckpt)
    alone = Member("b", _controller(seed=0), _sample_long, 4, LossWeights(position=50.0),
                   start=first["b"].checkpoint)
    train_group([alone], TrainOptions(n_batches=4, lr=1e-2))
    assert _max_difference(stacked[1].controller, alone.controller) < 1e-5


def test_per_model_clipping_equals_torchs_clip_grad_norm():
    grads = [torch.randn(3, 4, 5), torch.randn(3, 7)]
    params = [torch.zeros_like(g, requires_grad=True) for g in grads]
    for p, g in zip(params, grads):
        p.grad = g.clone()
    norms = clip_per_model(params, 1.0)
    for k in range(3):
        own = [torch.zeros_like(g[k], requires_grad=True) for g in grads]
        for p, g in zip(own, grads):
            p.grad = g[k].clone()
        norm = torch.nn.utils.clip_grad_norm_(own, 1.0)
        assert float(norms[k]) == pytest.approx(float(norm), rel=1e-6)
        for p, q in zip(params, own):
            assert torch.allclose(p.grad[k], q.grad, atol=1e-7)


def test_a_group_whose_models_draw_different_trial_counts_is_a_value_error():
    four = lambda rng: make_batch(CONDS, TIMING, rng, index=rng.integers(0, len(CONDS), 4))
    members = [Member("a", _controller(), _sample, 0), Member("b", _controller(), four, 1)]
    with pytest.raises(ValueError, match="same number of trials"):
        train_group(members, TrainOptions(n_batches=1))


def test_a_group_whose_models_start_at_different_batches_is_a_value_error():
    first = train_group(_members(), TrainOptions(n_batches=1, lr=1e-2))
    members = _members()
    members[0].start = first["a"].checkpoint
    with pytest.raises(ValueError, match="same batch"):
        train_group(members, TrainOptions(n_batches=2))


def test_a_group_checkpoint_of_other_models_is_a_value_error(tmp_path):
    ckpt = tmp_path / "group.pt"
    train_group(_members(), TrainOptions(n_batches=1), checkpoint=ckpt)
    with pytest.raises(ValueError, match="holds the models"):
        train_group([Member("c", _controller(), _sample, 0)], TrainOptions(n_batches=2),
                    checkpoint=ckpt)
