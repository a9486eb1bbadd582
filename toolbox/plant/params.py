"""Plant settings: coefficient set, surge speed, rudder servo, current, disturbance.

These are the ``[plant]`` and ``[disturbance]`` sections of a config file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toolbox.config_io import require, require_fields

#: Range of the surge speed U, m/s: the linearisation degenerates at 0, and the
#: coefficients are not meant for more than 10 m/s.
SPEED_MIN, SPEED_MAX = 1e-3, 10.0
#: Largest rudder position limit, deg (the plant's, the step API's and the export's).
RUDDER_MAX_DEG = 45.0
#: Largest amplitude of the yaw disturbance, rad/s^2 (also of a scaled one: a plant of
#: the ``[uncertainty]`` box or of the campaign's robustness draws).
AMPLITUDE_MAX = 1.0


@dataclass(frozen=True)
class PlantSettings:
    """Operating condition and actuator of the sway-yaw plant (SPEC section 1).

    Attributes
    ----------
    coefficients : str
        Shipped coefficient set name (``remus100``, ``nomoto_stable``) or a TOML path.
    speed : float
        Frozen surge speed U through the water, m/s.
    rudder_time_constant : float
        Servo time constant T_delta, s: ``delta_dot = (sat(delta_c) - delta) / T_delta``.
    rudder_max_deg : float
        Rudder saturation delta_max, deg.
    rudder_rate_max_deg_s : float
        Rudder rate limit, deg/s; ``inf`` (the default) switches it off.
    current_speed : float
        Constant ocean current speed V_c, m/s (0 = none).
    current_direction_deg : float
        Direction the current flows towards, deg from north.
    """

    coefficients: str = "remus100"
    speed: float = 1.5
    rudder_time_constant: float = 0.1
    rudder_max_deg: float = 15.0
    rudder_rate_max_deg_s: float = math.inf
    current_speed: float = 0.0
    current_direction_deg: float = 0.0

    def __post_init__(self) -> None:
        require_fields(self, "plant.")  # replace() skips the loader
        require(
            SPEED_MIN <= self.speed <= SPEED_MAX,
            "plant.speed",
            self.speed,
            f"{SPEED_MIN:g} <= speed <= {SPEED_MAX:g} m/s",
        )
        require(
            0.0 < self.rudder_time_constant <= 5.0,
            "plant.rudder_time_constant",
            self.rudder_time_constant,
            "0 < T_delta <= 5 s",
        )
        require(
            0.0 < self.rudder_max_deg <= RUDDER_MAX_DEG,
            "plant.rudder_max_deg",
            self.rudder_max_deg,
            f"0 < delta_max <= {RUDDER_MAX_DEG:g} deg",
        )
        require(
            self.rudder_rate_max_deg_s > 0.0,
            "plant.rudder_rate_max_deg_s",
            self.rudder_rate_max_deg_s,
            "> 0 deg/s, or inf for no limit",
        )
        require(
            0.0 <= self.current_speed <= 3.0,
            "plant.current_speed",
            self.current_speed,
            "0 <= V_c <= 3 m/s",
        )

    @property
    def delta_max(self) -> float:
        """Rudder saturation, rad."""
        return math.radians(self.rudder_max_deg)

    @property
    def rate_max(self) -> float:
        """Rudder rate limit, rad/s (``inf`` when off)."""
        return math.radians(self.rudder_rate_max_deg_s)


@dataclass(frozen=True)
class DisturbanceSettings:
    """Yaw-acceleration disturbance ``d(t) = bias + amplitude sin(omega t + phase)``, rad/s^2.

    It enters the yaw equation as the moment ``(Izz - Nrdot) d(t)`` (SPEC section 1).
    """

    bias: float = 0.02
    amplitude: float = 0.05
    omega: float = 0.5
    phase: float = 0.0

    def __post_init__(self) -> None:
        require(abs(self.bias) <= 1.0, "disturbance.bias", self.bias, "|bias| <= 1 rad/s^2")
        require(
            0.0 <= self.amplitude <= AMPLITUDE_MAX,
            "disturbance.amplitude",
            self.amplitude,
            f"0 <= amplitude <= {AMPLITUDE_MAX:g} rad/s^2",
        )
        require(0.0 <= self.omega <= 100.0, "disturbance.omega", self.omega, "0..100 rad/s")

    def value(self, t: ArrayLike) -> NDArray[np.float64]:
        """d(t), rad/s^2, for a scalar or an array of times t (s)."""
        return self.bias + self.amplitude * np.sin(self.omega * np.asarray(t) + self.phase)

    def rate(self, t: ArrayLike) -> NDArray[np.float64]:
        """d'(t), rad/s^3."""
        return self.amplitude * self.omega * np.cos(self.omega * np.asarray(t) + self.phase)
