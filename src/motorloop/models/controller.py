"""The closed loop of P1 (Fig. 2A): task net + feedback -> E/I RNN -> muscles -> arm -> feedback.

:class:`Controller` is a plain ``torch.nn.Module`` holding the RNN and the task net (the trained
parts) and the arm environment (MotorNet physics, no trainable parameters). :meth:`Controller.rollout`
runs a batch of trials and returns every recorded series as tensors over (trial, time, ...).

The task net is feed-forward and its input does not depend on the arm, so its output for the whole
trial is computed in one batched call before the loop; only the feedback part of ``W_in u`` is
evaluated step by step.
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
    """

    pos: torch.Tensor
    vel: torch.Tensor
    force: torch.Tensor
    force_norm: torch.Tensor
    excitation: torch.Tensor
    hidden: torch.Tensor | None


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
            Source of every random draw of this rollout (required when ``noise``): a CPU
            generator whatever the controller's device, so every device draws the same numbers.
            The inputs go to the controller's device and so do the returned series.
        feedback_noise : float, optional
            Override the environment's feedback noise sd (used only when ``noise``).
        """
        joint0 = torch.as_tensor(np.asarray(joint0), dtype=torch.float32, device=self.device)
        task_input = torch.as_tensor(np.asarray(task_input), dtype=torch.float32,
                                     device=self.device)
        if task_input.ndim != 3 or task_input.shape[0] != joint0.shape[0]:
            raise ValueError(f"task_input must be (batch={joint0.shape[0]}, time, channels), got "
                             f"{tuple(task_input.shape)}")
        if noise and generator is None:
            raise ValueError("a noisy rollout needs a torch.Generator")
        b, t_len, _ = task_input.shape
        rnn = self.rnn
        fb_noise = (self.env.feedback_noise if feedback_noise is None else feedback_noise)
        fb, _ = self.env.reset(options={"joint_state": joint0,
                                        "noise": fb_noise if noise else 0.0,
                                        "generator": generator})
        # The loop below is EIRNN.step + EIRNN.readout with the constant parts hoisted out:
        # transposed weights once per rollout, and the task drive, bias and scaled recurrent
        # noise summed for all steps in one batched call. Fewer autograd nodes per step make
        # the backward pass cheaper. unbind (not indexing) lets the backward pass stack the
        # per-step gradients instead of scattering each into a full (B, T, N) zero tensor.
        w_rec_t = rnn.w_rec.t()
        w_fb_t = rnn.w_in[:, :N_FEEDBACK].t()
        w_out_t = rnn.w_out.t()
        drive = self.task_net(task_input) @ rnn.w_in[:, N_FEEDBACK:].t() + rnn.b  # (B, T, N)
        if noise and rnn.sigma_rec > 0:
            drive = drive + (rnn.noise_gain * rnn.sigma_rec) * randn(
                (b, t_len, rnn.n_units), generator, self.device)
        drive = drive.unbind(1)
        h = rnn.initial_state(b, generator, random=noise)
        alpha, n_exc = rnn.alpha, rnn.n_exc
        pos, vel, force, exc, hid = [], [], [], [], []
        for k in range(t_len):
            pre = torch.addmm(torch.addmm(drive[k], fb, w_fb_t), h, w_rec_t)
            h = torch.lerp(h, torch.tanh(pre), alpha)               # (1 - a) h + a tanh(.)
            a = torch.sigmoid(torch.addmm(rnn.b_out, h[:, :n_exc], w_out_t))
            fb, _, _, _, info = self.env.step(a)
            states = info["states"]
            pos.append(states["fingertip"])
            vel.append(states["cartesian"][:, 2:])
            force.append(states["muscle"][:, 6, :])
            exc.append(a)
            if record_hidden:
                hid.append(h)
        stack = lambda xs: torch.stack(xs, dim=1)
        force = stack(force)
        return Rollout(stack(pos), stack(vel), force,
                       force / self.env.muscle.max_iso_force.reshape(1, 1, -1), stack(exc),
                       stack(hid) if record_hidden else None)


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
