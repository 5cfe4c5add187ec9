"""A spiking population driven by low-dimensional latent dynamics with known ground truth.

The latent state has ``n_planes`` rotational planes plus one condition-invariant dimension. Each
movement ("event") first drives the planes towards a condition-dependent preparatory state and then,
shortly before movement onset, lets that state rotate at the plane's frequency while it decays, the
structure that jPCA finds in motor cortex (Churchland et al. 2012). Rates are
``baseline * exp(loadings @ z)`` and spikes are Poisson draws at 1 ms resolution.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SPIKE_DT = 1e-3  # s; spike times are drawn on this grid and jittered inside each bin


@dataclass(frozen=True)
class LatentDynamics:
    """Ground-truth latent dynamics of a synthetic population.

    Attributes
    ----------
    rotation_hz : tuple of float
        Rotation frequency of each plane (Hz).
    decay_per_s : float
        Exponential decay rate of the rotation after its start (1/s).
    prep_tau_s : float
        Time constant of the approach to the preparatory state (s).
    lead_s : float
        How long before movement onset the rotation starts (s).
    prep_radius : float
        Norm of the preparatory state in each plane.
    cis_amplitude : float
        Peak of the condition-invariant signal around movement onset.
    """

    rotation_hz: tuple[float, ...] = (1.5, 3.0)
    decay_per_s: float = 2.0
    prep_tau_s: float = 0.1
    lead_s: float = 0.1
    prep_radius: float = 1.0
    cis_amplitude: float = 0.5

    @property
    def n_latents(self) -> int:
        return 2 * len(self.rotation_hz) + 1

    def event_latents(self, t, target_time: float, move_time: float, angle: float, gain=1.0):
        """Latent response (time, n_latents) to one reach in direction ``angle`` (rad)."""
        t = np.asarray(t, dtype=float)
        z = np.zeros((t.size, self.n_latents))
        rot_start = move_time - self.lead_s
        prep = self.prep_radius * gain
        for plane, freq in enumerate(self.rotation_hz):
            phase = angle + plane * np.pi / 3  # planes see the condition at different phases
            z0 = prep * np.array([np.cos(phase), np.sin(phase)])
            ramp = 1.0 - np.exp(-np.clip(t - target_time, 0.0, None) / self.prep_tau_s)
            ramp = np.where(t < target_time, 0.0, ramp)
            ramp_at_start = 1.0 - np.exp(-max(rot_start - target_time, 0.0) / self.prep_tau_s)
            s = np.clip(t - rot_start, 0.0, None)
            omega = 2 * np.pi * freq
            cos, sin = np.cos(omega * s), np.sin(omega * s)
            rotated = np.stack([cos * z0[0] - sin * z0[1], sin * z0[0] + cos * z0[1]], axis=-1)
            rotated *= (ramp_at_start * np.exp(-self.decay_per_s * s))[:, None]
            before = t < rot_start
            z[:, 2 * plane : 2 * plane + 2] = np.where(before[:, None], ramp[:, None] * z0, rotated)
        z[:, -1] = self.cis_amplitude * np.exp(-0.5 * ((t - move_time - 0.1) / 0.15) ** 2)
        return z

    def cycling_latents(self, t, move_time: float, duration: float, freq: float, speed: float):
        """Latent state while cycling at ``freq`` Hz: a rotation per plane at a multiple of the
        cycling frequency and a speed-dependent offset that stacks the ellipses (Saxena 2022)."""
        t = np.asarray(t, dtype=float)
        z = np.zeros((t.size, self.n_latents))
        moving = ((t >= move_time) & (t < move_time + duration)).astype(float)
        s = t - move_time
        for plane in range(len(self.rotation_hz)):
            amp = self.prep_radius * (0.6 + 0.4 * speed) / (plane + 1)
            omega = 2 * np.pi * freq * (plane + 1)
            z[:, 2 * plane] = amp * np.cos(omega * s) * moving
            z[:, 2 * plane + 1] = amp * np.sin(omega * s) * moving
        z[:, -1] = self.cis_amplitude * speed * moving
        return z


@dataclass(frozen=True)
class Population:
    """Units with log-normal baseline rates and random latent loadings.

    A fraction of units fires far below 1 Hz with no tuning, so the preprocessing's rate criterion
    has a known number of units to drop (``n_low_rate``).
    """

    baseline_hz: np.ndarray
    loadings: np.ndarray

    @classmethod
    def draw(
        cls,
        n_units: int,
        n_latents: int,
        rng: np.random.Generator,
        median_rate_hz: float = 8.0,
        rate_log_sd: float = 0.6,
        loading_scale: float = 0.6,
        low_rate_fraction: float = 0.1,
        low_rate_hz: float = 0.3,
    ) -> "Population":
        if n_units < 1:
            raise ValueError(f"n_units must be >= 1, got {n_units}")
        baseline = median_rate_hz * np.exp(rate_log_sd * rng.standard_normal(n_units))
        loadings = loading_scale * rng.standard_normal((n_units, n_latents)) / np.sqrt(n_latents)
        n_low = int(round(low_rate_fraction * n_units))
        low = rng.choice(n_units, size=n_low, replace=False)
        baseline[low] = low_rate_hz
        loadings[low] = 0.0
        return cls(baseline_hz=baseline, loadings=loadings)

    @property
    def n_units(self) -> int:
        return self.baseline_hz.size

    @property
    def n_low_rate(self) -> int:
        return int(np.sum(~self.loadings.any(axis=1)))

    def rates(self, z: np.ndarray) -> np.ndarray:
        """Firing rates (time, unit) in Hz for latent states (time, n_latents)."""
        return self.baseline_hz * np.exp(np.clip(z @ self.loadings.T, -10.0, 4.0))


def poisson_spike_times(rates_hz: np.ndarray, t0: float,
                        rng: np.random.Generator) -> list[np.ndarray]:
    """Draw spike times per unit from rates (time, unit) sampled every ``SPIKE_DT`` from ``t0``."""
    counts = rng.poisson(rates_hz * SPIKE_DT)
    spikes = []
    for unit in range(counts.shape[1]):
        bins = np.repeat(np.arange(counts.shape[0]), counts[:, unit])
        times = t0 + (bins + rng.random(bins.size)) * SPIKE_DT
        spikes.append(np.sort(times))
    return spikes
