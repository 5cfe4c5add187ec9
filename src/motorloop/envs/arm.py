"""The planar two-link arm of P1: MotorNet's ``RigidTendonArm26`` inside a MotorNet ``Environment``.

All physics (skeleton, Hill muscles, Euler integration at ``dt``) is MotorNet's; this module only
chooses the effector and builds the feedback vector of P1 §2.1.2. The feedback is

    [6 muscle lengths / l0_ce, 6 muscle velocities / vmax, fingertip x, fingertip y]

(proprioception then vision, Table 1), delayed by a whole number of steps (0 in the paper).

The arm returns clean feedback. Its Gaussian noise (``feedback_noise``: sd 0.10 in the paper's
training, 0 at test) is drawn by the controller for the whole rollout before it starts
(:func:`motorloop.models.controller.draw_noise`), from the caller's CPU ``torch.Generator``, so
that a run is one reproducible stream whatever the device and however many arms step together.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from motornet.effector import RigidTendonArm26
from motornet.environment import Environment
from motornet.muscle import RigidTendonHillMuscle

N_MUSCLES = 6
N_FEEDBACK = 2 * N_MUSCLES + 2


@dataclass(frozen=True)
class ArmGeometry:
    """Link lengths (m) and joint limits (rad) of the arm, shoulder at the origin.

    The defaults are MotorNet 0.3.0's ``RigidTendonArm26`` (``TwoDofArm`` l1 = 0.309, l2 = 0.333,
    shoulder 0-135 deg, elbow 0-155 deg); :func:`arm_geometry` reads them from the effector so the
    task code never carries a second copy of the physics.
    """

    l1: float = 0.309
    l2: float = 0.333
    shoulder_limits: tuple[float, float] = (0.0, float(np.deg2rad(135.0)))
    elbow_limits: tuple[float, float] = (0.0, float(np.deg2rad(155.0)))


def make_effector(dt: float = 0.01) -> RigidTendonArm26:
    """MotorNet's arm26 with rigid-tendon Hill muscles, Euler steps of ``dt`` seconds."""
    if not dt > 0:
        raise ValueError(f"dt must be > 0 s, got {dt}")
    return RigidTendonArm26(muscle=RigidTendonHillMuscle(), timestep=dt)


def arm_geometry(effector: RigidTendonArm26 | None = None) -> ArmGeometry:
    """The geometry of a MotorNet arm26 effector (a fresh default one if none is given)."""
    effector = make_effector() if effector is None else effector
    lower = effector.pos_lower_bound.cpu().numpy().astype(float)
    upper = effector.pos_upper_bound.cpu().numpy().astype(float)
    return ArmGeometry(l1=float(effector.skeleton.L1), l2=float(effector.skeleton.L2),
                       shoulder_limits=(lower[0], upper[0]), elbow_limits=(lower[1], upper[1]))


class ArmEnv(Environment):
    """Arm26 environment with P1's feedback and delays.

    Parameters
    ----------
    dt : float
        Integration step (s); P1: 0.01.
    feedback_noise : float
        Standard deviation of the Gaussian noise on every feedback channel in training (P1:
        0.10); the controller draws and adds it.
    proprioception_delay, vision_delay : float
        Feedback delays (s), whole multiples of ``dt``; P1: 0.
    max_ep_duration : float
        Passed to MotorNet; unused by :meth:`rollout`-style stepping, which the caller times.
    """

    def __init__(self, dt: float = 0.01, feedback_noise: float = 0.0,
                 proprioception_delay: float = 0.0, vision_delay: float = 0.0,
                 max_ep_duration: float = 10.0):
        if feedback_noise < 0:
            raise ValueError(f"feedback_noise must be >= 0, got {feedback_noise}")
        delays = {}
        for name, value in (("proprioception_delay", proprioception_delay),
                            ("vision_delay", vision_delay)):
            steps = value / dt
            if value < 0 or abs(steps - round(steps)) > 1e-6:
                raise ValueError(f"{name} must be a non-negative multiple of dt={dt}, got {value}")
            delays[name] = round(steps)
        # MotorNet's own noise stays 0: the controller adds ours (module docstring)
        super().__init__(effector=make_effector(dt), max_ep_duration=max_ep_duration,
                         name="P1Arm26", differentiable=True)
        self.feedback_noise = float(feedback_noise)
        self.delay_steps = delays
        self._delayed = any(delays.values())
        # lengths / l0_ce and velocities / vmax in one multiply of the (length, velocity) rows
        scale = torch.cat([1.0 / self.muscle.l0_ce.reshape(-1), 1.0 / self.muscle.vmax.reshape(-1)])
        self.register_buffer("_proprio_scale", scale[None, :], persistent=False)
        self._history: list[torch.Tensor] = []

    def _apply(self, fn, recurse=True):
        # MotorNet's modules keep their device in a plain attribute that only their own .to()
        # sets, and a parent's .to() (e.g. the controller's) calls _apply, never .to(): follow
        # the buffers, so that the states MotorNet creates land on the buffers' device.
        out = super()._apply(fn, recurse)
        device = self._proprio_scale.device
        for module in self.modules():
            if hasattr(module, "_device"):
                module._device = device
        return out

    def _get_obs_size(self) -> int:
        return N_FEEDBACK

    @property
    def geometry(self) -> ArmGeometry:
        """Link lengths and joint limits of this arm."""
        return arm_geometry(self.effector)

    def _current_feedback(self) -> torch.Tensor:
        muscle = self.states["muscle"]
        prop = muscle[:, 1:3, :].reshape(muscle.shape[0], 2 * N_MUSCLES) * self._proprio_scale
        return torch.cat([prop, self.states["fingertip"]], dim=-1)

    def _delayed_feedback(self) -> torch.Tensor:
        if self._delayed:
            prop = self._history[-1 - self.delay_steps["proprioception_delay"]]
            vis = self._history[-1 - self.delay_steps["vision_delay"]]
            return torch.cat([prop[:, : 2 * N_MUSCLES], vis[:, 2 * N_MUSCLES:]], dim=-1)
        return self._history[-1]

    def _push_history(self) -> None:
        self._history.append(self._current_feedback())
        keep = 1 + max(self.delay_steps.values())
        if len(self._history) > keep:
            del self._history[0]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start a batch at given joint angles, at rest; return the first feedback.

        Parameters
        ----------
        options : dict
            ``joint_state``: tensor (batch, 2) of shoulder and elbow angles (rad), or (batch, 4)
            with velocities.

        Returns
        -------
        feedback : Tensor, shape (batch, 14)
        info : dict with the MotorNet ``states``.
        """
        options = {} if options is None else options
        joint_state = options.get("joint_state")
        if joint_state is None:
            raise ValueError("ArmEnv.reset needs options['joint_state'] (batch, 2) in rad")
        joint_state = torch.as_tensor(joint_state, dtype=torch.float32, device=self.device)
        if joint_state.ndim != 2 or joint_state.shape[1] not in (2, 4):
            raise ValueError(f"joint_state must be (batch, 2) or (batch, 4), got "
                             f"{tuple(joint_state.shape)}")
        self.effector.reset(options={"batch_size": joint_state.shape[0],
                                     "joint_state": joint_state})
        self.elapsed = 0.0
        self.goal = torch.zeros((joint_state.shape[0], 2), device=self.device)
        # before the first step a delayed channel reports the initial state, as in MotorNet
        self._history = [self._current_feedback()] * (1 + max(self.delay_steps.values()))
        return self._delayed_feedback(), {"states": self.states}

    def step(self, action: torch.Tensor, deterministic: bool = False, **kwargs):
        """Advance the arm one ``dt`` with muscle excitations ``action`` (batch, 6) in [0, 1].

        Returns ``(feedback, None, False, False, info)`` in MotorNet's order; ``info['states']``
        holds the effector states after the step (fingertip, cartesian, muscle, joint).
        """
        self.elapsed += self.dt
        self.effector.step(action, **kwargs)
        self._push_history()
        return self._delayed_feedback(), None, False, False, {"states": self.states}

    @staticmethod
    def muscle_force(states: dict) -> torch.Tensor:
        """Muscle forces (N), shape (batch, 6), from MotorNet's muscle state."""
        return states["muscle"][:, 6, :]

    def normalised_force(self, states: dict) -> torch.Tensor:
        """Muscle forces divided by each muscle's maximal isometric force (dimensionless)."""
        return self.muscle_force(states) / self.muscle.max_iso_force[:, 0, :]
