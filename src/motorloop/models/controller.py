"""The closed loop of P1 (Fig. 2A): task net + feedback -> E/I RNN -> muscles -> arm -> feedback.

:class:`Controller` is a plain ``torch.nn.Module`` holding the RNN and the task net (the trained
parts) and the arm environment (MotorNet physics, no trainable parameters).
:class:`StackedControllers` holds the weights of K controllers of one architecture with a model
axis in front, so that K models train in one rollout: batched matmuls across models, and
MotorNet's arm stepping all K x B arms at once. Both run the one loop of :func:`closed_loop`; a
single controller is a stack of one.

The task net is feed-forward and its input does not depend on the arm, so its output for the whole
trial is computed in one batched call before the loop; only the feedback part of ``W_in u`` is
evaluated step by step. Every random draw of a noisy rollout is made before it starts
(:func:`draw_noise`), per model, from that model's generator: a model's numbers do not depend on
which models it is stacked with, nor on the device.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from motorloop.device import randn
from motorloop.envs.arm import N_FEEDBACK, ArmEnv
from motorloop.models.ei_rnn import EIRNN
from motorloop.models.task_net import TaskNet


@dataclass
class Rollout:
    """Recorded series of a batch; index ``k`` is the state after step ``k`` (time (k+1) dt).

    Attributes: ``pos``, ``vel`` (B, T, 2) fingertip position (m) and velocity (m/s);
    ``force`` (B, T, 6) muscle forces (N); ``force_norm`` (B, T, 6) forces / max isometric force;
    ``excitation`` (B, T, 6) the RNN readout; ``hidden`` (B, T, N) RNN states (None unless recorded).
    A stacked rollout has a model axis in front of each: (K, B, T, ...).
    """

    pos: torch.Tensor
    vel: torch.Tensor
    force: torch.Tensor
    force_norm: torch.Tensor
    excitation: torch.Tensor
    hidden: torch.Tensor | None

    def model(self, k: int) -> Rollout:
        """Model ``k`` of a stacked rollout."""
        return Rollout(self.pos[k], self.vel[k], self.force[k], self.force_norm[k],
                       self.excitation[k], None if self.hidden is None else self.hidden[k])


@dataclass
class RolloutNoise:
    """The scaled random draws of noisy rollouts, with a model axis in front.

    Attributes
    ----------
    feedback0 : Tensor (K, B, 14)
        Feedback noise on the first feedback (after reset).
    feedback : Tensor (T, K, B, 14)
        Feedback noise after each step.
    recurrent : Tensor (K, B, T, N)
        Recurrent noise, ``noise_gain * sigma_rec * xi``.
    h0 : Tensor (K, B, N)
        Initial hidden states.
    """

    feedback0: torch.Tensor
    feedback: torch.Tensor
    recurrent: torch.Tensor
    h0: torch.Tensor

    @staticmethod
    def stack(draws: list[RolloutNoise], n_steps: int) -> RolloutNoise:
        """Stack the draws of several models, each padded with zeros to ``n_steps`` steps."""
        def pad(x, dim):
            missing = n_steps - x.shape[dim]
            if missing < 0:
                raise ValueError(f"noise of {x.shape[dim]} steps is longer than {n_steps}")
            shape = list(x.shape)
            shape[dim] = missing
            return torch.cat([x, x.new_zeros(shape)], dim=dim)

        return RolloutNoise(torch.cat([d.feedback0 for d in draws]),
                            torch.cat([pad(d.feedback, 0) for d in draws], dim=1),
                            torch.cat([pad(d.recurrent, 2) for d in draws]),
                            torch.cat([d.h0 for d in draws]))


def draw_noise(rnn: EIRNN, n_trials: int, n_steps: int, feedback_noise: float,
               generator: torch.Generator, device=None) -> RolloutNoise:
    """Every random draw of one model's noisy rollout, from its CPU ``generator`` in a fixed
    order (first feedback, recurrent, initial state, per-step feedback), moved to ``device``.

    A zero sd draws nothing from the generator for that part (its values are zeros).
    """
    zeros = lambda *shape: torch.zeros(shape, device=device)
    fb_shape = (1, n_trials, N_FEEDBACK)
    feedback0 = (feedback_noise * randn(fb_shape, generator, device) if feedback_noise > 0
                 else zeros(*fb_shape))
    rec_shape = (1, n_trials, n_steps, rnn.n_units)
    recurrent = ((rnn.noise_gain * rnn.sigma_rec) * randn(rec_shape, generator, device)
                 if rnn.sigma_rec > 0 else zeros(*rec_shape))
    h0 = rnn.initial_state(n_trials, generator)[None].to(device)
    step_shape = (n_steps, 1, n_trials, N_FEEDBACK)
    feedback = (feedback_noise * randn(step_shape, generator, device) if feedback_noise > 0
                else zeros(*step_shape))
    return RolloutNoise(feedback0, feedback, recurrent, h0)


def closed_loop(weights: dict[str, torch.Tensor], rnn: EIRNN, env: ArmEnv, joint0: torch.Tensor,
                task_input: torch.Tensor, noise: RolloutNoise | None,
                record_hidden: bool) -> Rollout:
    """Run K models' trials through the loop; every tensor has the model axis K in front.

    Parameters
    ----------
    weights : dict of str -> Tensor
        The trained parameters by :meth:`Controller.model_state_dict` name, each (K, ...).
    rnn : EIRNN
        Any one of the K RNNs: gives the constants (``alpha``, ``n_exc``) they share.
    env : ArmEnv
        The arm; it steps K x B arms.
    joint0 : Tensor (K, B, 2)
    task_input : Tensor (K, B, T, n_task_inputs)
    noise : RolloutNoise or None
        The draws of :func:`draw_noise` (stacked); None: noise-free, h0 = 0.
    """
    n_models, b, t_len, n_in = task_input.shape
    n = rnn.n_units
    t = lambda w: w.transpose(1, 2)
    # The loop below is EIRNN.step + EIRNN.readout with the constant parts hoisted out:
    # transposed weights once per rollout, and the task drive, bias and recurrent noise summed
    # for all steps in one batched call. Fewer autograd nodes per step make the backward pass
    # cheaper. unbind (not indexing) lets the backward pass stack the per-step gradients
    # instead of scattering each into a full (K, B, T, N) zero tensor.
    x = task_input.reshape(n_models, b * t_len, n_in)
    hidden = torch.tanh(torch.baddbmm(weights["task_net.hidden.bias"][:, None], x,
                                      t(weights["task_net.hidden.weight"])))
    task = torch.baddbmm(weights["task_net.output.bias"][:, None], hidden,
                         t(weights["task_net.output.weight"]))
    w_in = weights["rnn.w_in"]
    drive = torch.baddbmm(weights["rnn.b"][:, None], task, t(w_in[:, :, N_FEEDBACK:]))
    drive = drive.reshape(n_models, b, t_len, n)
    if noise is not None:
        drive = drive + noise.recurrent
        h = noise.h0
    else:
        h = drive.new_zeros((n_models, b, n))
    drive = drive.unbind(2)
    w_rec_t, w_fb_t, w_out_t = t(weights["rnn.w_rec"]), t(w_in[:, :, :N_FEEDBACK]), t(
        weights["rnn.w_out"])
    b_out = weights["rnn.b_out"][:, None]
    fb, _ = env.reset(options={"joint_state": joint0.reshape(n_models * b, -1)})
    fb = fb.reshape(n_models, b, N_FEEDBACK)
    if noise is not None:
        fb = fb + noise.feedback0
    alpha, n_exc = rnn.alpha, rnn.n_exc
    pos, vel, force, exc, hid = [], [], [], [], []
    for k in range(t_len):
        pre = torch.baddbmm(torch.baddbmm(drive[k], fb, w_fb_t), h, w_rec_t)
        h = torch.lerp(h, torch.tanh(pre), alpha)               # (1 - a) h + a tanh(.)
        a = torch.sigmoid(torch.baddbmm(b_out, h[..., :n_exc], w_out_t))
        fb, _, _, _, info = env.step(a.reshape(n_models * b, -1))
        fb = fb.reshape(n_models, b, N_FEEDBACK)
        if noise is not None:
            fb = fb + noise.feedback[k]
        states = info["states"]
        pos.append(states["fingertip"])
        vel.append(states["cartesian"][:, 2:])
        force.append(states["muscle"][:, 6, :])
        exc.append(a)
        if record_hidden:
            hid.append(h)
    stack = lambda xs: torch.stack(xs, dim=2)
    per_model = lambda xs: torch.stack(xs, dim=1).reshape(n_models, b, t_len, -1)
    force = per_model(force)
    return Rollout(per_model(pos), per_model(vel), force,
                   force / env.muscle.max_iso_force.reshape(1, 1, 1, -1), stack(exc),
                   stack(hid) if record_hidden else None)


def _as_tensor(x, device) -> torch.Tensor:
    return torch.as_tensor(np.asarray(x), dtype=torch.float32, device=device)


class Controller(nn.Module):
    """RNN + task net driving the arm.

    Parameters
    ----------
    rnn : EIRNN
        Its ``n_inputs`` must be 14 feedback channels + the task net's outputs.
    task_net : TaskNet
    env : ArmEnv
    """

    def __init__(self, rnn: EIRNN, task_net: TaskNet, env: ArmEnv):
        super().__init__()
        if rnn.n_inputs != N_FEEDBACK + task_net.n_outputs:
            raise ValueError(f"the RNN takes {rnn.n_inputs} inputs, but feedback ({N_FEEDBACK}) + "
                             f"task net ({task_net.n_outputs}) give {N_FEEDBACK + task_net.n_outputs}")
        if rnn.n_outputs != env.n_muscles:
            raise ValueError(f"the RNN drives {rnn.n_outputs} muscles, the arm has {env.n_muscles}")
        if abs(rnn.dt - env.dt) > 1e-12:
            raise ValueError(f"RNN dt {rnn.dt} s differs from the arm's {env.dt} s")
        self.rnn, self.task_net, self.env = rnn, task_net, env

    @property
    def device(self) -> torch.device:
        """The device of the model's tensors; ``controller.to(device)`` moves RNN, task net and
        arm together."""
        return self.rnn.w_rec.device

    def model_state_dict(self) -> dict:
        """The trained parameters only (RNN and task net), as checkpoints store them."""
        return {f"rnn.{k}": v for k, v in self.rnn.state_dict().items()} | {
            f"task_net.{k}": v for k, v in self.task_net.state_dict().items()}

    def load_model_state_dict(self, state: dict, parts=("rnn", "task_net"), source="checkpoint"):
        """Load the RNN and/or task-net weights from ``state`` after checking every shape.

        Raises
        ------
        ValueError
            Naming the first missing or mis-shaped tensor.
        """
        for part in parts:
            module = getattr(self, part)
            expected = module.state_dict()
            sub = {k[len(part) + 1:]: v for k, v in state.items() if k.startswith(part + ".")}
            for name, tensor in expected.items():
                if name not in sub:
                    raise ValueError(f"{source}: {part}.{name} missing")
                if tuple(sub[name].shape) != tuple(tensor.shape):
                    raise ValueError(f"{source}: {part}.{name} has shape {tuple(sub[name].shape)},"
                                     f" the model expects {tuple(tensor.shape)}")
            module.load_state_dict(sub, strict=True)

    def named_weights(self) -> list[tuple[str, nn.Parameter]]:
        """The trained parameters (RNN and task net) by checkpoint name, in a fixed order."""
        return [(name, p) for name, p in self.named_parameters() if not name.startswith("env.")]

    def rollout(self, joint0, task_input, noise: bool = True,
                generator: torch.Generator | None = None, record_hidden: bool = True,
                feedback_noise: float | None = None) -> Rollout:
        """Run trials from joint angles ``joint0`` (B, 2) with task inputs (B, T, n_task_in).

        Parameters
        ----------
        noise : bool
            Training conditions: recurrent noise, feedback noise and a random h0 (False: all
            zero, the test conditions of P1).
        generator : torch.Generator
            Source of every random draw of this rollout (required when ``noise``), drawn by
            :func:`draw_noise`: a CPU generator whatever the controller's device, so every
            device draws the same numbers. The inputs go to the controller's device and so do
            the returned series.
        feedback_noise : float, optional
            Override the environment's feedback noise sd (used only when ``noise``).
        """
        joint0, task_input = _as_tensor(joint0, self.device), _as_tensor(task_input, self.device)
        if task_input.ndim != 3 or task_input.shape[0] != joint0.shape[0]:
            raise ValueError(f"task_input must be (batch={joint0.shape[0]}, time, channels), got "
                             f"{tuple(task_input.shape)}")
        if noise and generator is None:
            raise ValueError("a noisy rollout needs a torch.Generator")
        drawn = None
        if noise:
            sd = self.env.feedback_noise if feedback_noise is None else feedback_noise
            drawn = draw_noise(self.rnn, task_input.shape[0], task_input.shape[1], sd, generator,
                               self.device)
        weights = {name: p.unsqueeze(0) for name, p in self.named_weights()}
        return closed_loop(weights, self.rnn, self.env, joint0[None], task_input[None], drawn,
                           record_hidden).model(0)


class StackedControllers(nn.Module):
    """The weights of K controllers of one architecture, each with a model axis in front.

    The K models share the arm (its K x B arms step together) and the RNN's constants; every
    weight, and so every gradient and every Adam moment, is its own per model.

    Parameters
    ----------
    controllers : list of Controller
        Same RNN size, time constants, noise settings and Dale setting, same task-net shape and
        arm settings. Their weights are copied; :meth:`write_back` copies them back.

    Raises
    ------
    ValueError
        If the controllers differ in any of the above.
    """

    def __init__(self, controllers: list[Controller]):
        super().__init__()
        if not controllers:
            raise ValueError("StackedControllers needs at least one controller")
        first = controllers[0]
        for k, other in enumerate(controllers[1:], start=1):
            theirs = _architecture(other)
            for key, value in _architecture(first).items():
                if theirs[key] != value:
                    raise ValueError(f"controller {k} differs from controller 0 in {key}: "
                                     f"{theirs[key]!r} vs {value!r}; only models of one "
                                     "architecture train stacked")
        self.controllers = controllers
        self.names = [name for name, _ in first.named_weights()]
        self.weights = nn.ParameterList(
            torch.stack([dict(c.named_weights())[name].detach() for c in controllers]).clone()
            for name in self.names)
        # the constants and the physics, shared; a tuple, so that they are not submodules whose
        # parameters would count as the stack's
        self._shared = (first.rnn, first.env)

    @property
    def rnn(self) -> EIRNN:
        return self._shared[0]

    @property
    def env(self) -> ArmEnv:
        return self._shared[1]

    def __len__(self) -> int:
        return len(self.controllers)

    @property
    def device(self) -> torch.device:
        return self.weights[0].device

    def named_stacked(self) -> list[tuple[str, nn.Parameter]]:
        """The stacked weights by checkpoint name, in :meth:`Controller.named_weights` order."""
        return list(zip(self.names, self.weights))

    def rollout(self, joint0, task_input, noise: RolloutNoise | None,
                record_hidden: bool = False) -> Rollout:
        """Run every model's trials: ``joint0`` (K, B, 2), ``task_input`` (K, B, T, n_in);
        ``noise`` from :meth:`RolloutNoise.stack` of each model's :func:`draw_noise`."""
        joint0, task_input = _as_tensor(joint0, self.device), _as_tensor(task_input, self.device)
        if task_input.ndim != 4 or task_input.shape[:2] != joint0.shape[:2] or (
                task_input.shape[0] != len(self)):
            raise ValueError(f"task_input must be (models={len(self)}, batch, time, channels) "
                             f"with joint0 (models, batch, 2); got {tuple(task_input.shape)} and "
                             f"{tuple(joint0.shape)}")
        return closed_loop(dict(self.named_stacked()), self.rnn, self.env, joint0, task_input,
                           noise, record_hidden)

    @torch.no_grad()
    def project_(self) -> None:
        """Dale's law and the sign masks on every model (:meth:`EIRNN.project_`)."""
        if not self.rnn.enforce_dale:
            return
        w = dict(self.named_stacked())
        s = self.rnn.column_sign.to(self.device)[None, None, :]
        w["rnn.w_rec"].copy_(s * torch.relu(s * w["rnn.w_rec"]))
        w["rnn.w_in"].clamp_(min=0.0)
        w["rnn.w_out"].clamp_(min=0.0)

    @torch.no_grad()
    def write_back(self) -> None:
        """Copy each model's stacked weights into its :class:`Controller`."""
        for k, controller in enumerate(self.controllers):
            own = dict(controller.named_weights())
            for name, stacked in self.named_stacked():
                own[name].copy_(stacked[k])


def _architecture(controller: Controller) -> dict:
    """What models must share to train stacked: shapes, constants and arm settings."""
    rnn, env = controller.rnn, controller.env
    return {"shapes": {n: tuple(p.shape) for n, p in controller.named_weights()},
            **{k: getattr(rnn, k) for k in ("n_exc", "alpha", "noise_gain", "sigma_rec",
                                            "h0_std", "enforce_dale")},
            "feedback_noise": env.feedback_noise, "delays": env.delay_steps, "dt": env.dt,
            "device": str(controller.device)}


def build_controller(n_units: int = 100, n_task_inputs: int = 4, task_hidden: int = 64,
                     task_outputs: int = 12, seed: int = 0, rnn_options: dict | None = None,
                     env_options: dict | None = None) -> Controller:
    """A fresh controller: EIRNN(14 + task_outputs inputs), TaskNet, ArmEnv.

    ``rnn_options`` go to :class:`EIRNN` (frac_exc, tau, dt, sigma_rec, noise_scaling,
    spectral_radius, init_std, b_out_init, h0_std, enforce_dale), ``env_options`` to
    :class:`ArmEnv` (dt, feedback_noise, delays). The RNN and the task net get seeds derived
    from ``seed``.
    """
    rnn_options = dict(rnn_options or {})
    env_options = dict(env_options or {})
    seeds = np.random.SeedSequence(int(seed)).generate_state(2)
    rnn = EIRNN(n_inputs=N_FEEDBACK + task_outputs, n_units=n_units, seed=int(seeds[0]),
                **rnn_options)
    task_net = TaskNet(n_task_inputs, task_hidden, task_outputs, seed=int(seeds[1]))
    env = ArmEnv(dt=rnn.dt, **env_options)
    return Controller(rnn, task_net, env)
