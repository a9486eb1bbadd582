"""PID heading autopilot (baseline), optionally speed-scheduled with model feed-forward.

::

    delta_c = delta_ff - sigma (kp e + ki I + kd e_dot),   I_dot = e

with ``e = ssa(psi - psi_d)``, ``e_dot = r - psi_d_dot`` (derivative on the
measured yaw rate, no derivative kick) and conditional integration while the
command saturates. The minus sign: a positive rudder turns the vehicle to
starboard (positive yaw acceleration).

``sigma`` and ``delta_ff`` come from the controller's nominal model at the measured
speed (:mod:`toolbox.control.schedule`): ``schedule = "none"`` gives ``sigma = 1``
(the gains act on the rudder directly), ``"speed"`` gives ``sigma = C3h_design / C3h(U)``
(the gains are those of the design speed ``U_design``); ``feedforward = "none"`` gives
``delta_ff = 0``, ``"reference"`` ``psi_d_ddot / C3h`` (the reference's yaw
acceleration), ``"model"`` ``(psi_d_ddot - C1h r - C2h beta) / C3h`` (the model inverted
on the measured state, as in the super-twisting ``U_eq``). With both off (the default)
the law is the plain PID and needs no model.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from numpy.typing import ArrayLike

from toolbox.control.base import (
    Array,
    Measurement,
    NominalModel,
    Reference,
    batch_step,
    check_gain_matrix,
    conditional_integration,
    tracking_errors,
)
from toolbox.control.gains import GainSpec, names_of
from toolbox.control.schedule import (
    check_design,
    check_feedforward,
    feedforward_rudder,
    scheduled,
)
from toolbox.ops.numeric import NUMPY, Ops

#: The gains of the PID law, in column order.
PID_GAINS = (
    GainSpec("kp", "rad/rad", 1.5, (0.05, 10.0), True, "proportional gain"),
    GainSpec("ki", "1/s", 0.3, (0.0, 2.0), False, "integral gain"),
    GainSpec("kd", "s", 2.0, (0.0, 10.0), False, "derivative gain (on the yaw rate)"),
)


@dataclass(frozen=True)
class PID:
    """PID law; gains ``(kp, ki, kd)`` (kp > 0, ki >= 0, kd >= 0).

    Parameters
    ----------
    delta_max : float
        Rudder saturation, rad (for anti-windup).
    dt : float
        Controller sample period, s.
    anti_windup : bool
        Conditional integration of ``I`` while saturated.
    nominal : NominalModel, optional
        C1h, C2h, C3h at the measured speed; needed by the schedule and the feed-forward.
    use_beta : bool
        ``model`` feed-forward uses the measured sideslip (``C2h beta``).
    schedule : {"none", "speed"}
        ``speed``: the feedback times ``C3h_design / C3h(U)``.
    feedforward : {"none", "reference", "model"}
        The model-based feed-forward ``delta_ff`` (module docstring).
    design_C3h : float, optional
        ``C3h_design``, the nominal rudder effectiveness at the design speed, 1/s^2
        (``schedule = "speed"``).
    """

    delta_max: float
    dt: float = 0.01
    anti_windup: bool = True
    nominal: NominalModel | None = None
    use_beta: bool = True
    schedule: str = "none"
    feedforward: str = "none"
    design_C3h: float | None = None

    name = "pid"
    gain_specs = PID_GAINS
    gain_names = names_of(PID_GAINS)
    n_states = 1

    def __post_init__(self) -> None:
        check_design(self.name, self.schedule, self.design_C3h)
        check_feedforward(self.name, self.feedforward)

    def check_gains(self, gains: ArrayLike) -> Array:
        """Gains as (B, 3): kp > 0, ki >= 0, kd >= 0, all finite."""
        return check_gain_matrix(gains, self.gain_specs, self.name)

    def control(
        self, g: Sequence[Any], z0: Any, meas: Measurement, ref: Reference, ops: Ops = NUMPY
    ) -> tuple[Any, Any, dict[str, Any]]:
        """The law for gain columns ``g = (kp, ki, kd)`` and state ``z0`` = the integral of e."""
        kp, ki, kd = g[0], g[1], g[2]
        e, e_dot = tracking_errors(meas, ref, ops)
        u_fb = -(kp * e + ki * z0 + kd * e_dot)
        u_fb = scheduled(self.name, u_fb, self.nominal, self.design_C3h, self.schedule)
        u_ff = feedforward_rudder(
            self.name, self.nominal, meas, ref, self.feedforward, self.use_beta
        )
        delta_c = u_fb if u_ff is None else u_ff + u_fb
        # The integral enters delta_c with the sign of -ki (sigma > 0).
        integral_next = conditional_integration(
            z0, e, -ki, delta_c, self.delta_max, self.dt, self.anti_windup, ops
        )
        # PID has no sliding variable: x is reported as zero; u_eq is the feed-forward.
        u_eq = 0.0 if u_ff is None else u_ff
        aux = {"e": e, "e_dot": e_dot, "x": 0.0, "nu": z0, "u_eq": u_eq, "u_st": u_fb}
        return delta_c, integral_next, aux

    def step(
        self, gains: Array, z: Array, meas: Measurement, ref: Reference
    ) -> tuple[Array, Array, dict[str, Array]]:
        """One controller sample for a batch (shapes in :mod:`toolbox.control.base`)."""
        return batch_step(self, gains, z, meas, ref)
