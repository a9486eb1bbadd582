"""The numbers of the plant's equations, apart from the model that computes them.

:class:`PlantParameters` holds what :func:`toolbox.plant.model.rhs` reads: the
coefficient products of the equations of motion, the entries of M^-1 and the
servo's settings. :attr:`SwayYawModel.parameters <toolbox.plant.model.SwayYawModel.parameters>`
gives them as floats for one plant; the same fields as arrays of shape (B,) give
one plant per candidate (the numpy path), as CasADi symbols the compiled kernel's
run-time plant inputs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from toolbox.control.actuator import servo_rate
from toolbox.control.ops import NUMPY, Ops


@dataclass(frozen=True)
class PlantParameters:
    """The numbers :func:`rhs` reads: floats, arrays of shape (B,) or CasADi symbols.

    The products of coefficients and speed are formed here, in the order the
    equations of motion group them (``Yuv_U = Yuv * U``, ...), so a plant given
    as numbers, as one row per candidate or as kernel parameters is evaluated
    with the same floating-point operations. SI units as in :class:`SwayYawModel`;
    ``m00 .. m11`` are the entries of M^-1.

    ``rate_max`` and ``current_speed`` are ``None`` when the rate limit or the
    current is absent: those terms are then left out of the equations.
    """

    Yvv: Any
    Yrr: Any
    Yuv_U: Any
    Yur_m_U: Any
    Yuu_delta_U2: Any
    Nvv: Any
    Nrr: Any
    Nuv_U: Any
    Nur_U: Any
    Nuu_delta_U2: Any
    Izz_Nrdot: Any
    m00: Any
    m01: Any
    m10: Any
    m11: Any
    speed: Any
    rudder_time_constant: Any
    delta_max: Any
    rate_max: Any | None
    current_speed: Any | None
    current_direction: Any

    def hull_forces(
        self, v_r: Any, r: Any, delta: Any, d: Any, ops: Ops = NUMPY
    ) -> tuple[Any, Any]:
        """Sway force Y (N) and yaw moment N (N m), right-hand sides of the EoM.

        Element-wise on numpy arrays of shape (B,), scalars or CasADi symbols
        (``ops``); ``v_r`` is the relative sway velocity (m/s), ``r`` the yaw rate
        (rad/s), ``delta`` the rudder (rad), ``d`` the disturbance (rad/s^2).
        """
        fabs = ops.fabs
        Y = (
            self.Yvv * v_r * fabs(v_r)
            + self.Yrr * r * fabs(r)
            + self.Yuv_U * v_r
            + self.Yur_m_U * r
            - self.Yuu_delta_U2 * delta
        )
        N = (
            self.Nvv * v_r * fabs(v_r)
            + self.Nrr * r * fabs(r)
            + self.Nuv_U * v_r
            + self.Nur_U * r
            - self.Nuu_delta_U2 * delta
            + self.Izz_Nrdot * d
        )
        return Y, N

    def hull_accelerations(
        self, v_r: Any, r: Any, delta: Any, d: Any, ops: Ops = NUMPY
    ) -> tuple[Any, Any]:
        """(v_dot m/s^2, r_dot rad/s^2) = M^-1 [Y; N]; element-wise (see :meth:`hull_forces`)."""
        Y, N = self.hull_forces(v_r, r, delta, d, ops)
        return self.m00 * Y + self.m01 * N, self.m10 * Y + self.m11 * N

    def servo_rate(self, delta: Any, delta_c_sat: Any, ops: Ops = NUMPY) -> Any:
        """Rudder rate, rad/s, for an already saturated command: the fin model's
        servo side (:func:`toolbox.control.actuator.servo_rate`)."""
        return servo_rate(delta, delta_c_sat, self.rudder_time_constant, self.rate_max, ops)
