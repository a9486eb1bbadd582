"""Sampled inputs of one scenario, shared by every candidate of a batch.

Reference, disturbance and sensor noise are computed once per scenario and seed,
so that all candidates see the same realisation (common random numbers). A
compiled kernel takes exactly these arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toolbox.config_io import require
from toolbox.plant.params import DisturbanceSettings
from toolbox.sim.scenarios import Prefilter, Scenario, reference

Array = NDArray[np.float64]


@dataclass(frozen=True)
class SensorSettings:
    """Gaussian white measurement noise, standard deviations (``[sensors]`` section).

    ``heading_noise_deg`` deg, ``yaw_rate_noise_deg_s`` deg/s, ``sway_noise`` m/s (the
    velocity log behind the sideslip measurement ``beta = v / U``).
    """

    heading_noise_deg: float = 0.1
    yaw_rate_noise_deg_s: float = 0.05
    sway_noise: float = 0.0

    def __post_init__(self) -> None:
        for key in ("heading_noise_deg", "yaw_rate_noise_deg_s", "sway_noise"):
            value = getattr(self, key)
            require(0.0 <= value <= 10.0, f"sensors.{key}", value, "0 <= sigma <= 10")


@dataclass(frozen=True)
class ScenarioSignals:
    """Everything time-varying that one scenario feeds the closed loop.

    Attributes
    ----------
    name : str
        Scenario name.
    dt : float
        Integration step, s.
    hold : int
        Integration steps per controller sample (zero-order hold).
    t : ndarray, shape (N,)
        Sample times, s.
    ref : ndarray, shape (3, N)
        ``psi_d`` (rad), ``psi_d_dot`` (rad/s), ``psi_d_ddot`` (rad/s^2).
    dist : ndarray, shape (3, N)
        Disturbance d at ``t``, ``t + dt/2`` and ``t + dt`` (rad/s^2), for RK4.
    noise : ndarray, shape (ceil(N / hold), 3)
        Noise added to the measured ``psi`` (rad), ``r`` (rad/s) and ``beta`` (rad)
        at each controller sample.
    command_deg : float
        The final heading command, deg.
    """

    name: str
    dt: float
    hold: int
    t: Array
    ref: Array
    dist: Array
    noise: Array
    command_deg: float

    @property
    def n_steps(self) -> int:
        """Number of integration steps N."""
        return int(self.t.size)


def make_signals(
    scenario: Scenario,
    dt: float,
    hold: int,
    prefilter: Prefilter,
    disturbance: DisturbanceSettings,
    sensors: SensorSettings,
    speed: float,
    rng: np.random.Generator,
) -> ScenarioSignals:
    """Sample reference, disturbance and noise for one scenario.

    ``rng`` draws the noise; pass a generator spawned per scenario from the run seed.
    """
    n = int(round(scenario.duration / dt))
    t = np.arange(n, dtype=np.float64) * dt
    ref = np.stack(reference(scenario, t, prefilter, dt))
    dist = np.stack(
        [disturbance.value(t), disturbance.value(t + dt / 2), disturbance.value(t + dt)]
    )
    noise = sensor_noise(-(-n // hold), sensors, speed, rng)
    return ScenarioSignals(scenario.name, dt, hold, t, ref, dist, noise, scenario.final_command_deg)


def sensor_noise(
    samples: int, sensors: SensorSettings, speed: float, rng: np.random.Generator
) -> Array:
    """White Gaussian noise (samples, 3) on the measured ``psi`` (rad), ``r`` (rad/s) and
    ``beta`` (rad) at each controller sample, drawn from ``rng``."""
    sigma = np.array(
        [
            math.radians(sensors.heading_noise_deg),
            math.radians(sensors.yaw_rate_noise_deg_s),
            sensors.sway_noise / speed,
        ]
    )
    return np.asarray(rng.standard_normal((samples, 3)) * sigma, dtype=np.float64)
