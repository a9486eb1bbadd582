"""The numbers of the plant's equations, apart from the model that computes them.

:class:`PlantParameters` holds what :func:`toolbox.plant.model.rhs` reads: the
coefficient products of the equations of motion, the entries of M^-1 and the
servo's settings. :attr:`SwayYawModel.parameters <toolbox.plant.model.SwayYawModel.parameters>`
gives them as floats for one plant; the same fields as arrays of shape (B,) give
one plant per candidate (the numpy path), as CasADi symbols the compiled kernel's
run-time plant inputs. :func:`hull_products` forms them from a coefficient table
and a speed (a float, an array or a symbol): the one place where the terms of
the model family meet the speed.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from toolbox.ops.numeric import NUMPY, Ops
from toolbox.plant.actuator import servo_rate


@dataclass(frozen=True)
class PlantParameters:
    """The numbers :func:`rhs` reads: floats, arrays of shape (B,) or CasADi symbols.

    The products of coefficients and speed are formed here, in the order the
    equations of motion group them (``Yuv_U = Yuv * U``, ...), so a plant given
    as numbers, as one row per candidate or as kernel parameters is evaluated
    with the same floating-point operations. SI units as in :class:`SwayYawModel`;
    ``m00 .. m11`` are the entries of M^-1.

    ``rate_max`` and ``current_speed`` are ``None`` when the rate limit or the
    current is absent: those terms are then left out of the equations. So are
    the cross-flow couplings ``Yvr, Nvr`` (``|v| r``) and ``Yrv, Nrv``
    (``|r| v``) of the wider model family, each pair ``None`` when absent.
    The linear damping fields hold both parts of the family's linear damping,
    ``Yuv_U = Yuv U + Yv`` and so on (:func:`hull_products`).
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
    Yvr: Any | None = None
    Nvr: Any | None = None
    Yrv: Any | None = None
    Nrv: Any | None = None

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
        if self.Yvr is not None:
            Y, N = Y + self.Yvr * fabs(v_r) * r, N + self.Nvr * fabs(v_r) * r
        if self.Yrv is not None:
            Y, N = Y + self.Yrv * fabs(r) * v_r, N + self.Nrv * fabs(r) * v_r
        return Y, N

    def hull_accelerations(
        self, v_r: Any, r: Any, delta: Any, d: Any, ops: Ops = NUMPY
    ) -> tuple[Any, Any]:
        """(v_dot m/s^2, r_dot rad/s^2) = M^-1 [Y; N]; element-wise (see :meth:`hull_forces`)."""
        Y, N = self.hull_forces(v_r, r, delta, d, ops)
        return self.m00 * Y + self.m01 * N, self.m10 * Y + self.m11 * N

    def servo_rate(self, delta: Any, delta_c_sat: Any, ops: Ops = NUMPY) -> Any:
        """Rudder rate, rad/s, for an already saturated command: the fin model's
        servo side (:func:`toolbox.plant.actuator.servo_rate`)."""
        return servo_rate(delta, delta_c_sat, self.rudder_time_constant, self.rate_max, ops)


#: Coefficient pairs of the optional cross-flow couplings, ``(Y name, N name)``.
COUPLINGS: tuple[tuple[str, str], ...] = (("Yvr", "Nvr"), ("Yrv", "Nrv"))
#: The U-independent linear damping beside each speed-proportional product.
LINEAR_PARTS: dict[str, str] = {"Yuv_U": "Yv", "Yur_m_U": "Yr", "Nuv_U": "Nv", "Nur_U": "Nr"}


def hull_products(c: Mapping[str, Any], U: Any) -> dict[str, Any]:
    """The coefficient fields of :class:`PlantParameters` at surge speed ``U``.

    ``c`` maps coefficient names (those of
    :class:`~toolbox.plant.coefficients.ExtendedCoefficients`; extended ones may
    be missing) to floats, arrays or symbols; ``U`` is m/s, any backend. The
    products are formed as the equations group them (``Yuv_U = Yuv * U``, then
    ``+ Yv`` when the U-independent part is present: a term that is absent,
    or exactly 0 as a float, is never added). The couplings are ``None`` when
    both coefficients of the pair are absent or 0. ``Izz_Nrdot`` and the
    entries of M^-1 are not formed here.
    """
    out: dict[str, Any] = {
        "Yvv": c["Yvv"], "Yrr": c["Yrr"], "Yuv_U": c["Yuv"] * U,
        "Yur_m_U": (c["Yur"] - c["m"]) * U, "Yuu_delta_U2": c["Yuu_delta"] * U**2,
        "Nvv": c["Nvv"], "Nrr": c["Nrr"], "Nuv_U": c["Nuv"] * U, "Nur_U": c["Nur"] * U,
        "Nuu_delta_U2": c["Nuu_delta"] * U**2,
    }  # fmt: skip
    for product, part in LINEAR_PARTS.items():
        if _present(c.get(part)):
            out[product] = out[product] + c[part]
    for y, n in COUPLINGS:
        present = _present(c.get(y)) or _present(c.get(n))
        out[y], out[n] = (c.get(y, 0.0), c.get(n, 0.0)) if present else (None, None)
    return out


def _present(value: Any) -> bool:
    """A term is present unless it is missing or the float 0 (symbols are present)."""
    return value is not None and not (isinstance(value, (int, float)) and value == 0.0)
