"""PID heading autopilot (baseline).

::

    delta_c = -(kp e + ki I + kd e_dot),   I_dot = e

with ``e = ssa(psi - psi_d)``, ``e_dot = r - psi_d_dot`` (derivative on the
measured yaw rate, no derivative kick) and conditional integration while the
command saturates. The minus sign: a positive rudder turns the vehicle to
starboard (positive yaw acceleration).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from toolbox.control.base import (
    Array,
    Measurement,
    Reference,
    batch_step,
    check_gain_matrix,
    conditional_integration,
    tracking_errors,
)
from toolbox.control.gains import GainSpec, names_of
from toolbox.control.ops import NUMPY, Ops

#: The gains of the PID law, in column order.
PID_GAINS = (
    GainSpec("kp", "rad/rad", 1.5, (0.05, 10.0), True, "proportional gain"),
    GainSpec("ki", "1/s", 0.3, (0.0, 2.0), False, "integral gain"),
    GainSpec("kd", "s", 2.0, (0.0, 10.0), False, "derivative gain (on the yaw rate)"),
)


@dataclass(frozen=True)
class PID:
    """PID law; gains ``(kp, ki, kd)`` (kp > 0, ki >= 0, kd >= 0)."""

    delta_max: float
    dt: float = 0.01
    anti_windup: bool = True

    name = "pid"
    gain_specs = PID_GAINS
    gain_names = names_of(PID_GAINS)
    n_states = 1

    def check_gains(self, gains: Array) -> Array:
        """Gains as (B, 3): kp > 0, ki >= 0, kd >= 0, all finite."""
        return check_gain_matrix(gains, self.gain_specs, self.name)

    def control(
        self, g: Sequence[Any], z0: Any, meas: Measurement, ref: Reference, ops: Ops = NUMPY
    ) -> tuple[Any, Any, dict[str, Any]]:
        """The law for gain columns ``g = (kp, ki, kd)`` and state ``z0`` = the integral of e."""
        kp, ki, kd = g[0], g[1], g[2]
        e, e_dot = tracking_errors(meas, ref, ops)
        delta_c = -(kp * e + ki * z0 + kd * e_dot)
        integral_next = conditional_integration(
            z0, e, -ki, delta_c, self.delta_max, self.dt, self.anti_windup, ops
        )
        # PID has no sliding variable: x is reported as zero.
        aux = {"e": e, "e_dot": e_dot, "x": 0.0, "nu": z0, "u_eq": 0.0, "u_st": delta_c}
        return delta_c, integral_next, aux

    def step(
        self, gains: Array, z: Array, meas: Measurement, ref: Reference
    ) -> tuple[Array, Array, dict[str, Array]]:
        """One controller sample for a batch (shapes in :mod:`toolbox.control.base`)."""
        return batch_step(self, gains, z, meas, ref)
