"""The model family of identification: terms, structures and the mass-normalised form.

Every member is the toolbox's sway-yaw model (:func:`toolbox.plant.model.rhs`)
with some of these terms (``phi`` the regressor, the same in both rows)::

    v_dot = sum_k y_k phi_k          r_dot = sum_k n_k phi_k

=========  ===============  ==============================  ===================
term       phi              dimensional pair (Y, N)         meaning
=========  ===============  ==============================  ===================
``Uv``     U v              Yuv, Nuv                        lift/damping ~ U
``Ur``     U r              Yur - m, Nur                    damping ~ U (+ Coriolis)
``v``      v                Yv, Nv                          damping independent of U
``r``      r                Yr, Nr                          damping independent of U
``vv``     v|v|             Yvv, Nvv                        cross-flow drag
``rr``     r|r|             Yrr, Nrr                        cross-flow drag
``vr``     |v| r            Yvr, Nvr                        cross-flow coupling
``rv``     |r| v            Yrv, Nrv                        cross-flow coupling
``Ud``     U^2 delta        -Yuu_delta, -Nuu_delta          rudder force
=========  ===============  ==============================  ===================

**Identifiable parametrisation.** Trials determine accelerations, not forces:
``[y_k; n_k] = M^-1 [Y_k; N_k]`` for the 2x2 mass matrix ``M``. Any ``M`` maps
the same ``(y, n)`` to other dimensional coefficients, so the data determine
the mass-normalised ``y_k, n_k`` (1/s, 1/m, ... as the regressor requires)
and the mass properties (``m``, ``Izz``, added mass) must be given: with
``M = diag(m - Yvdot, Izz - Nrdot)`` (the sway-yaw added-mass coupling
absorbed into the normalised terms) the dimensional set is
``Y_k = (m - Yvdot) y_k``, ``N_k = (Izz - Nrdot) n_k``, with ``+ m`` for
``Yur`` and the rudder sign of :mod:`toolbox.plant.coefficients`. The dynamics
do not depend on that choice; a yaw disturbance ``d`` then enters ``r_dot``
exactly (``(Izz - Nrdot) d`` over ``Izz - Nrdot``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from toolbox.config_io import require
from toolbox.plant.coefficients import Coefficients, ExtendedCoefficients
from toolbox.plant.model import SwayYawModel
from toolbox.plant.parameters import PlantParameters, hull_products

#: Every term of the family, in parameter order.
TERMS: tuple[str, ...] = ("Uv", "Ur", "v", "r", "vv", "rr", "vr", "rv", "Ud")
#: Term -> (Y coefficient, N coefficient) of :class:`ExtendedCoefficients`.
DIMENSIONAL: dict[str, tuple[str, str]] = {
    "Uv": ("Yuv", "Nuv"), "Ur": ("Yur", "Nur"), "v": ("Yv", "Nv"), "r": ("Yr", "Nr"),
    "vv": ("Yvv", "Nvv"), "rr": ("Yrr", "Nrr"), "vr": ("Yvr", "Nvr"), "rv": ("Yrv", "Nrv"),
    "Ud": ("Yuu_delta", "Nuu_delta"),
}  # fmt: skip
#: Units of the normalised parameters ``y_k`` and ``n_k``.
UNITS: dict[str, tuple[str, str]] = {
    "Uv": ("1/m", "rad/m^2"), "Ur": ("1/rad", "1/m"), "v": ("1/s", "rad/(m s)"),
    "r": ("m/(s rad)", "1/s"), "vv": ("1/m", "rad/m^2"), "rr": ("m/rad^2", "1/rad"),
    "vr": ("1/rad", "1/m"), "rv": ("1/rad", "1/m"), "Ud": ("1/(m rad)", "1/m^2"),
}  # fmt: skip
#: The servo's parameters after the hull's: time constant (s), rate limit (rad/s).
SERVO: tuple[str, ...] = ("T_delta", "rate_max")
#: Every parameter of the superset, in order: y_k, n_k, then the servo.
PARAMETERS: tuple[str, ...] = (
    *(f"y{t}" for t in TERMS),
    *(f"n{t}" for t in TERMS),
    *SERVO,
)
#: Rate limit that stands for "none" in the identification simulator, rad/s.
NO_RATE_LIMIT = 1e6


@dataclass(frozen=True)
class Structure:
    """A member of the family: a name and the terms it keeps (in both rows)."""

    name: str
    terms: tuple[str, ...]

    def __post_init__(self) -> None:
        unknown = [t for t in self.terms if t not in TERMS]
        require(not unknown, f"structure {self.name}", list(self.terms), ", ".join(TERMS))
        require("Ud" in self.terms, f"structure {self.name}", list(self.terms), "terms with Ud")

    @property
    def hull_parameters(self) -> tuple[str, ...]:
        """Names of the hull parameters this structure frees, in :data:`PARAMETERS` order."""
        return tuple(p for p in PARAMETERS if p not in SERVO and p[1:] in self.terms)


#: The candidate structures :func:`~toolbox.identification.select.select_structure` compares.
CANDIDATES: tuple[Structure, ...] = (
    Structure("linear", ("Uv", "Ur", "Ud")),
    Structure("linear+U0", ("Uv", "Ur", "v", "r", "Ud")),
    Structure("prestero", ("Uv", "Ur", "vv", "rr", "Ud")),
    Structure("prestero+U0", ("Uv", "Ur", "v", "r", "vv", "rr", "Ud")),
    Structure("prestero+coupling", ("Uv", "Ur", "vv", "rr", "vr", "rv", "Ud")),
    Structure("full", TERMS),
)
STRUCTURES: dict[str, Structure] = {s.name: s for s in CANDIDATES}


@dataclass(frozen=True)
class MassProperties:
    """What identification cannot determine and must be given: mass and inertia.

    Attributes
    ----------
    m : float
        Mass, kg.
    Izz : float
        Yaw moment of inertia, kg m^2.
    Yvdot, Nrdot : float
        Sway added mass (kg) and yaw added inertia (kg m^2), Prestero's sign
        (negative). Defaults: the REMUS 100 values (Prestero 2001).
    """

    m: float = 30.48
    Izz: float = 3.45
    Yvdot: float = -35.5
    Nrdot: float = -4.88

    def __post_init__(self) -> None:
        for key in ("m", "Izz"):
            value = getattr(self, key)
            require(math.isfinite(value) and value > 0, key, value, "> 0")
        require(self.m - self.Yvdot > 0, "m - Yvdot", self.m - self.Yvdot, "> 0")
        require(self.Izz - self.Nrdot > 0, "Izz - Nrdot", self.Izz - self.Nrdot, "> 0")

    @property
    def sway_inertia(self) -> float:
        """Sway inertia ``m - Yvdot``, kg."""
        return self.m - self.Yvdot

    @property
    def yaw_inertia(self) -> float:
        """Yaw inertia ``Izz - Nrdot``, kg m^2."""
        return self.Izz - self.Nrdot


def normalised_plant(
    theta: Mapping[str, Any], U: Any, delta_max: Any, rate_max: Any | None
) -> PlantParameters:
    """The :class:`PlantParameters` of normalised parameters ``theta`` at speed ``U``.

    ``theta`` maps :data:`PARAMETERS` names (missing hull terms are absent) to
    floats, arrays or symbols. ``M^-1`` is the identity and ``Izz_Nrdot = 1``,
    so :func:`~toolbox.plant.model.rhs` computes exactly ``v_dot = sum y_k phi_k``.
    """
    c: dict[str, Any] = {"m": 0.0}
    for term, (y_name, n_name) in DIMENSIONAL.items():
        sign = -1.0 if term == "Ud" else 1.0
        c[y_name] = sign * theta.get(f"y{term}", 0.0)
        c[n_name] = sign * theta.get(f"n{term}", 0.0)
    return PlantParameters(
        **hull_products(c, U), Izz_Nrdot=1.0, m00=1.0, m01=0.0, m10=0.0, m11=1.0,
        speed=U, rudder_time_constant=theta["T_delta"], delta_max=delta_max,
        rate_max=rate_max, current_speed=None, current_direction=0.0,
    )  # fmt: skip


def normalised_from_coefficients(coef: Coefficients) -> dict[str, float]:
    """The true ``y_k, n_k`` of a coefficient set: ``M^-1 [Y_k; N_k]`` with its full ``M``."""
    minv = SwayYawModel(coef).mass_inverse
    values = asdict(coef)
    out: dict[str, float] = {}
    for term, (y_name, n_name) in DIMENSIONAL.items():
        Y, N = float(values.get(y_name, 0.0)), float(values.get(n_name, 0.0))
        if term == "Ur":
            Y -= coef.m
        if term == "Ud":
            Y, N = -Y, -N
        out[f"y{term}"], out[f"n{term}"] = (float(v) for v in minv @ np.array([Y, N]))
    return out


def to_coefficients(
    theta: Mapping[str, float], mass: MassProperties, name: str, description: str
) -> ExtendedCoefficients:
    """Dimensional coefficients of normalised ``theta``, ``M = diag(m - Yvdot, Izz - Nrdot)``."""
    values: dict[str, Any] = {
        "name": name, "description": description, "m": mass.m, "Izz": mass.Izz,
        "Yvdot": mass.Yvdot, "Yrdot": 0.0, "Nvdot": 0.0, "Nrdot": mass.Nrdot,
    }  # fmt: skip
    for term, (y_name, n_name) in DIMENSIONAL.items():
        sign = -1.0 if term == "Ud" else 1.0
        values[y_name] = sign * mass.sway_inertia * float(theta.get(f"y{term}", 0.0))
        values[n_name] = sign * mass.yaw_inertia * float(theta.get(f"n{term}", 0.0))
    values["Yur"] += mass.m
    return ExtendedCoefficients(**values)


def terms_of(names: Sequence[str]) -> tuple[str, ...]:
    """The terms named by hull parameter names (``yUv`` -> ``Uv``), in :data:`TERMS` order."""
    present = {n[1:] for n in names if n not in SERVO}
    return tuple(t for t in TERMS if t in present)
