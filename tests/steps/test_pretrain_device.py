"""The config ``device`` of the P1 rules: checked at the step, same numbers on every device,
checkpoints that load on a machine without a GPU.

This machine class has no GPU: the tests marked ``cuda`` run where ``torch.cuda.is_available()``
and compare a CUDA run with a CPU run for real; the others check what a CPU can check (the draws
happen on the CPU whatever the device, a ``meta`` device for placement, a checkpoint file whose
tensors are tagged as CUDA tensors).
"""

import logging
from types import SimpleNamespace

import numpy as np
import pytest
import torch
from snakemake.iocontainers import Namedlist
from tests.steps.test_pretrain import _named, _p1, _train, _train_params

from motorloop.device import randn, resolve_device, to_cpu
from motorloop.errors import InputError
from motorloop.models.controller import build_controller
from motorloop.pretrain.conditions import training_sampler
from motorloop.pretrain.controllers import load_model, new_controller
from motorloop.pretrain.registry import ModelSpec
from motorloop.steps import pretrain as steps
from motorloop.steps import run_step
from motorloop.steps._common import seed_for
from motorloop.tasks.reaching import Timing, center_out_conditions, make_batch
from motorloop.train.evaluate import behaviour
from motorloop.train.supervised import (
    TrainOptions,
    load_checkpoint,
    member_checkpoint,
    save_checkpoint,
    train,
)

cuda = pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")

CONDS = center_out_conditions(radii=(0.05,), reach_duration_s=0.1)
TIMING = Timing(target_on_s=(0.02, 0.04), delay_s=(0.03, 0.05), hold_s=0.03)


def _sample(rng):
    return make_batch(CONDS, TIMING, rng, index=rng.integers(0, len(CONDS), 4),
                      catch_fraction=0.25)


def _controller():
    return build_controller(n_units=12, seed=0, env_options={"feedback_noise": 0.1})


def _no_cuda(monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    monkeypatch.setattr(torch.cuda, "device_count", lambda: 0)


# ---------------------------------------------------------------------------------------------
# the config value


@pytest.mark.parametrize("name", ["cpu", "cuda", "cuda:0", "cuda:12"])
def test_the_schema_and_the_step_accept_the_same_names(name, monkeypatch):
    import re

    import yaml
    from tests.conftest import ROOT

    schema = yaml.safe_load((ROOT / "workflow/schemas/config.schema.yaml").read_text())
    assert re.fullmatch(schema["properties"]["device"]["pattern"], name)
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    monkeypatch.setattr(torch.cuda, "device_count", lambda: 16)
    assert resolve_device(name) == torch.device(name)


@pytest.mark.parametrize("name", ["gpu", "mps", "CPU", "cuda:", "cuda:x", "", None, 0])
def test_an_unknown_device_is_one_config_error(name):
    with pytest.raises(InputError, match=r"^config: device: unknown device .*use cpu, cuda or "
                                         r"cuda:N$"):
        resolve_device(name)


def test_cuda_on_a_machine_without_cuda_is_one_config_error(monkeypatch):
    _no_cuda(monkeypatch)
    with pytest.raises(InputError) as err:
        resolve_device("cuda")
    assert str(err.value) == ("config: device: cuda requested but this machine has no CUDA "
                              "device; use device: cpu")


def test_a_cuda_index_the_machine_does_not_have_is_one_config_error(monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    monkeypatch.setattr(torch.cuda, "device_count", lambda: 2)
    with pytest.raises(InputError, match=r"^config: device: cuda:2 requested but this machine "
                                         r"has 2 CUDA device\(s\), cuda:0 to cuda:1$"):
        resolve_device("cuda:2")


@pytest.mark.parametrize("rule", ["train_group", "evaluate_behaviour", "simulate_activity"])
def test_the_rules_exit_non_zero_and_write_nothing_when_cuda_is_missing(rule, tmp_path,
                                                                         monkeypatch, capsys):
    _no_cuda(monkeypatch)
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)  # run_step sets the rule's threads
    params = _train_params(_p1(), "sr_dense", 1)
    params |= {"device": "cuda", "spec": params["members"]["sr_dense"]["spec"]}
    out = tmp_path / "out"
    outputs = Namedlist(fromdict={"group": str(out / "g.pt"), "model": str(out / "m.pt"),
                                  "curves": str(out / "m.nc")})
    smk = SimpleNamespace(rule=rule, input=_named(model=str(tmp_path / "absent.pt")),
                          output=outputs, params=params, threads=1,
                          log=[str(tmp_path / "rule.log")])
    root = logging.getLogger()
    handlers, level = root.handlers[:], root.level
    try:
        with pytest.raises(SystemExit) as exit_:
            run_step(smk)
    finally:  # run_step points the root logger at the rule's log; give pytest its own back
        for handler in root.handlers:
            handler.close()
        root.handlers[:], root.level = handlers, level
    assert exit_.value.code == 1
    assert "config: device: cuda requested but this machine has no CUDA device" in (
        capsys.readouterr().err)
    assert not out.exists()  # not even the resume folder of train_group


def test_the_running_checkpoint_is_named_the_same_on_every_device():
    params = _train_params(_p1(), "sr_dense", 1)
    names = {steps._resume_path("m/groups/g.pt", params | {"device": d})
             for d in ("cpu", "cuda", "cuda:1")}
    assert len(names) == 1
    other = params | {"pretrained_batches": 5}
    assert steps._resume_path("m/groups/g.pt", other) not in names


# ---------------------------------------------------------------------------------------------
# the same numbers on every device


def test_explicit_cpu_trains_exactly_the_default_model():
    default, explicit = _controller(), _controller().to(resolve_device("cpu"))
    options = TrainOptions(n_batches=2)
    a, b = train(default, _sample, options, seed=3), train(explicit, _sample, options, seed=3)
    assert a["loss"].values.tolist() == b["loss"].values.tolist()
    for (name, x), (_, y) in zip(default.model_state_dict().items(),
                                 explicit.model_state_dict().items()):
        assert torch.equal(x, y), name


def test_the_step_with_device_cpu_equals_the_same_training_called_directly(tmp_path):
    # the rule's path (device from params, resolve, .to) against train() on a fresh controller
    params = _train_params(_p1(), "sr_dense", 2)
    state = _train(tmp_path, params, "step")
    member = params["members"]["sr_dense"]
    spec = ModelSpec(**member["spec"])
    seed = seed_for(spec.seed, spec.name)
    controller = new_controller(spec, params["model"], seed)
    block = params["training"]["tasks"]["grid"]
    training = params["training"]
    from motorloop.train.supervised import LossOptions, LossWeights

    curves = train(controller, training_sampler(spec, member["tasks"], block,
                                                params["model"]["dt_s"]),
                   TrainOptions(n_batches=2, lr=training["lr"], grad_clip=training["grad_clip"]),
                   seed, LossWeights(**training["weights"][spec.loss_key]),
                   LossOptions(position_window=training["position_window"],
                               muscle=training["muscle_loss"]))
    assert state["curves"]["loss"] == curves["loss"].values.tolist()
    for name, tensor in controller.model_state_dict().items():
        assert torch.equal(state["model"][name], tensor), name


def test_draws_come_from_the_cpu_generator_whatever_the_device():
    shape = (3, 5, 7)
    cpu_gen, meta_gen, ref_gen = (torch.Generator().manual_seed(11) for _ in range(3))
    expected = torch.randn(shape, generator=ref_gen)
    on_cpu = randn(shape, cpu_gen, "cpu")
    on_meta = randn(shape, meta_gen, "meta")  # a device without data: placement only
    assert torch.equal(on_cpu, expected)
    assert on_meta.device.type == "meta" and on_meta.shape == shape
    # the generator advanced exactly as by the CPU draw, so the next draws agree too
    assert torch.equal(meta_gen.get_state(), ref_gen.get_state())
    assert torch.equal(cpu_gen.get_state(), ref_gen.get_state())


def test_the_initial_state_of_a_moved_rnn_is_drawn_on_the_cpu():
    on_cpu, on_meta = _controller().rnn, _controller().rnn.to("meta")
    gen_cpu, gen_meta = torch.Generator().manual_seed(5), torch.Generator().manual_seed(5)
    h_cpu, h_meta = on_cpu.initial_state(6, gen_cpu), on_meta.initial_state(6, gen_meta)
    assert h_meta.device.type == "meta" and h_meta.shape == h_cpu.shape
    assert torch.equal(gen_cpu.get_state(), gen_meta.get_state())
    assert on_meta.initial_state(6, random=False).device.type == "meta"


def test_moving_the_controller_moves_the_arm_and_motornets_device_attributes():
    controller = _controller().to("meta")
    assert controller.device.type == "meta"
    tensors = [*controller.parameters(), *controller.buffers()]
    assert tensors and all(t.device.type == "meta" for t in tensors)
    # MotorNet creates its states on `module.device`, a plain attribute nn.Module.to never sets
    tracked = [m for m in controller.env.modules() if hasattr(m, "_device")]
    assert {type(m).__name__ for m in tracked} >= {"ArmEnv", "RigidTendonArm26",
                                                   "RigidTendonHillMuscle", "TwoDofArm"}
    assert all(m.device == torch.device("meta") for m in tracked)


# ---------------------------------------------------------------------------------------------
# checkpoints


def _as_if_saved_on_cuda(monkeypatch):
    """torch.save tags every storage with a location; write "cuda:0", as a GPU run would."""
    monkeypatch.setattr(torch.serialization, "location_tag", lambda storage: "cuda:0")


def test_a_checkpoint_written_on_a_gpu_loads_on_the_cpu(tmp_path, monkeypatch):
    trained = _controller()
    train(trained, _sample, TrainOptions(n_batches=1), seed=2)
    path = tmp_path / "gpu.pt"
    with monkeypatch.context() as patch:
        _as_if_saved_on_cuda(patch)
        save_checkpoint(path, member_checkpoint(
            trained, torch.optim.Adam(trained.parameters()).state_dict(), 1, 2, {}))
    _no_cuda(monkeypatch)
    with pytest.raises(RuntimeError, match="CUDA"):  # the file really names a CUDA device
        torch.load(path, weights_only=True)
    state = load_checkpoint(path, _controller())
    assert all(t.device.type == "cpu" for t in state["model"].values())
    fresh = _controller()
    fresh.load_model_state_dict(state["model"])
    assert np.array_equal(behaviour(fresh, CONDS, TIMING)["endpoint_error"],
                          behaviour(trained, CONDS, TIMING)["endpoint_error"])


def test_checkpoints_hold_cpu_tensors_only(tmp_path):
    # a nested optimiser state as Adam writes it; to_cpu keeps structure and values
    controller = _controller()
    optimizer = torch.optim.Adam(controller.parameters())
    train(controller, _sample, TrainOptions(n_batches=1))
    state = optimizer.state_dict()
    moved = to_cpu({"a": [torch.ones(2), (torch.zeros(1), 3)], "b": state})
    assert moved["a"][1][1] == 3 and isinstance(moved["a"][1], tuple)
    save_checkpoint(tmp_path / "c.pt", member_checkpoint(controller, state, 1, 0, {}))
    raw = torch.load(tmp_path / "c.pt", weights_only=True)
    leaves = [*raw["model"].values(),
              *(v for s in raw["optimizer"]["state"].values() for v in s.values())]
    assert all(t.device.type == "cpu" for t in leaves)


# ---------------------------------------------------------------------------------------------
# on a GPU, for real


@cuda
def test_training_on_cuda_matches_the_cpu(tmp_path):
    p1 = _p1()
    on_cpu = _train(tmp_path, _train_params(p1, "sr_dense", 3), "cpu")
    on_gpu = _train(tmp_path, _train_params(p1, "sr_dense", 3) | {"device": "cuda"}, "gpu")
    # the first loss sees the same weights and noise: float rounding only
    np.testing.assert_allclose(on_gpu["curves"]["loss"][0], on_cpu["curves"]["loss"][0],
                               rtol=1e-4)
    np.testing.assert_allclose(on_gpu["curves"]["loss"], on_cpu["curves"]["loss"], rtol=1e-3)
    # an Adam step moves a weight by about lr at most, so rounding can differ by 2 lr per step
    bound = 2 * p1["training"]["lr"] * 3 + 1e-5
    for name, tensor in on_cpu["model"].items():
        assert on_gpu["model"][name].device.type == "cpu", name
        torch.testing.assert_close(on_gpu["model"][name], tensor, rtol=0, atol=bound)


@cuda
def test_a_cuda_trained_model_evaluates_alike_on_both_devices(tmp_path):
    params = _train_params(_p1(), "sr_dense", 2) | {"device": "cuda"}
    _train(tmp_path, params, "gpu")
    spec = ModelSpec(**params["members"]["sr_dense"]["spec"])
    seed = seed_for(spec.seed, spec.name)
    on_gpu = load_model(tmp_path / "gpu.pt", spec, params["model"], seed, torch.device("cuda"))
    on_cpu = load_model(tmp_path / "gpu.pt", spec, params["model"], seed)
    assert on_gpu.device.type == "cuda" and on_cpu.device.type == "cpu"
    a, b = behaviour(on_gpu, CONDS, TIMING, paths=True), behaviour(on_cpu, CONDS, TIMING,
                                                                   paths=True)
    np.testing.assert_allclose(a["endpoint_error"], b["endpoint_error"], atol=1e-5)
    np.testing.assert_allclose(a["hand_pos"], b["hand_pos"], atol=1e-5)


@cuda
def test_a_noisy_rollout_on_cuda_draws_the_cpu_noise():
    batch = _sample(np.random.default_rng(0))
    outs = []
    for device in ("cpu", "cuda"):
        controller = _controller().to(device)
        with torch.no_grad():
            outs.append(controller.rollout(batch.joint0, batch.task_input, noise=True,
                                           generator=torch.Generator().manual_seed(4)))
    assert outs[1].pos.device.type == "cuda"
    torch.testing.assert_close(outs[1].pos.cpu(), outs[0].pos, rtol=0, atol=1e-5)
