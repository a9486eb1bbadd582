"""What :func:`toolbox.validate` needs of a plant: the :class:`HeadingPlant` protocol.

A plant is any object with three methods (SI units, radians)::

    reset(start: PlantStart) -> None         # to this state, time 0
    advance(dt: float, delta_c: float) -> None   # integrate dt seconds, fin command held
    output() -> PlantOutput | Mapping         # psi, r, and v or beta (u, delta optional)

and, optionally, the inputs the toolbox's simulator has::

    set_disturbance(d: Callable[[float], float]) -> None   # yaw acceleration d(t), rad/s^2
    set_current(speed: float, direction: float) -> None    # m/s, rad (flowing towards)

and the attributes ``delta_max`` (rad), ``rate_max`` (rad/s) and
``rudder_time_constant`` (s) of its fin servo, which the rudder metrics read
(default: the design's ``[plant]`` values). The conventions (where ``d(t)``
enters, time, heading wrap, sideslip) are in ``docs/validation.md``.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np

from toolbox.errors import ConfigError

#: Methods every plant has, with their call signatures for the error message.
REQUIRED: dict[str, str] = {
    "reset": "reset(start)",
    "advance": "advance(dt, delta_c)",
    "output": "output()",
}


@dataclass(frozen=True)
class PlantStart:
    """The state :meth:`HeadingPlant.reset` puts the plant in, at time 0.

    Attributes
    ----------
    u : float
        Surge speed through the water, m/s (the design's operating speed); a
        plant with a propeller trims it to hold this speed running straight.
    v : float
        Sway velocity, m/s.
    r : float
        Yaw rate, rad/s.
    psi : float
        Heading, rad.
    delta : float
        Fin (rudder) angle, rad.
    """

    u: float
    v: float = 0.0
    r: float = 0.0
    psi: float = 0.0
    delta: float = 0.0


class PlantOutput(NamedTuple):
    """What :meth:`HeadingPlant.output` returns (a mapping with these keys also works).

    ``psi`` heading (rad; wrapped or not), ``r`` yaw rate (rad/s) and one of
    ``v`` (sway velocity, m/s) or ``beta`` (sideslip, rad); optionally ``u``
    (surge speed, m/s: the sideslip is then ``v / u``) and ``delta`` (the fin
    angle, rad: without it the rudder metrics measure the command).
    """

    psi: float
    r: float
    v: float | None = None
    beta: float | None = None
    u: float | None = None
    delta: float | None = None


@runtime_checkable
class HeadingPlant(Protocol):
    """A vehicle simulator the toolbox can validate a design on (module docstring)."""

    def reset(self, start: PlantStart) -> None:
        """Put the plant in state ``start`` at time 0 (forget inputs set before)."""

    def advance(self, dt: float, delta_c: float) -> None:
        """Integrate ``dt`` seconds with the fin command ``delta_c`` (rad) held."""

    def output(self) -> PlantOutput | Mapping[str, float]:
        """The plant's present ``psi``, ``r`` and ``v`` or ``beta`` (``u``, ``delta``)."""


@dataclass(frozen=True)
class Capabilities:
    """What a plant offers beyond the required methods.

    ``name`` labels it in reports; ``disturbance`` and ``current`` say whether it
    has ``set_disturbance`` and ``set_current``.
    """

    name: str
    disturbance: bool
    current: bool


def plant_name(plant: object) -> str:
    """``plant.name`` when the plant has one (a printable string), else the class name.

    Raises
    ------
    ConfigError
        A ``name`` attribute that is not a printable string (a label read wrong
        would misname every report and record).
    """
    name = getattr(plant, "name", None)
    cls = type(plant).__name__
    if name is not None and not (isinstance(name, str) and name.isprintable()):
        raise ConfigError(f"plant {cls}: name = {name!r:.40} must be a string (the plant's label)")
    return name or cls


def check_plant(plant: object, name: str | None = None) -> Capabilities:
    """Check ``plant`` against the protocol and return what it offers.

    Raises
    ------
    ConfigError
        One line naming every required method ``plant`` lacks.
    """
    if name is not None and not (isinstance(name, str) and name.isprintable()):
        raise ConfigError(f"validate: name = {name!r:.40} must be a string (the plant's label)")
    label = name or plant_name(plant)
    missing = [sig for meth, sig in REQUIRED.items() if not callable(getattr(plant, meth, None))]
    if missing:
        raise ConfigError(
            f"plant {label}: missing method {', '.join(missing)} (a plant needs "
            f"{', '.join(REQUIRED.values())}; see docs/validation.md)"
        )
    return Capabilities(
        label,
        callable(getattr(plant, "set_disturbance", None)),
        callable(getattr(plant, "set_current", None)),
    )


class Reading(NamedTuple):
    """One :meth:`HeadingPlant.output`, checked: floats (``delta`` and ``u`` NaN when
    not given)."""

    psi: float
    r: float
    v: float
    beta: float
    delta: float
    u: float


def read_output(raw: object, speed: float, label: str) -> Reading:
    """Check one ``output()`` and complete it: ``beta = v / u`` (``u`` the plant's surge
    speed if given, else ``speed``), ``v = beta u`` when only ``beta`` is given.

    Raises
    ------
    ConfigError
        Not a mapping or named tuple, ``psi`` or ``r`` missing, neither ``v`` nor
        ``beta``, or a value that is not a real number (NaN and inf pass: the run
        diverged).
    """
    values = raw._asdict() if hasattr(raw, "_asdict") else raw
    if not isinstance(values, Mapping):
        raise ConfigError(
            f"plant {label}: output() returned {type(raw).__name__}, expected a PlantOutput "
            "or a mapping with psi, r and v or beta"
        )
    got = {k: _real(label, k, values.get(k)) for k in ("psi", "r", "v", "beta", "u", "delta")}
    for key in ("psi", "r"):
        if got[key] is None:
            raise ConfigError(f"plant {label}: output() has no {key}")
    psi, r = got["psi"], got["r"]
    assert psi is not None and r is not None  # checked just above
    v, beta, u = got["v"], got["beta"], got["u"]
    if v is None and beta is None:
        raise ConfigError(f"plant {label}: output() has neither v nor beta")
    measured = math.nan if u is None else u
    u = speed if u is None else u
    if beta is None:
        assert v is not None  # one of v and beta is given (checked above)
        beta = v / u if u else math.nan
    if v is None:
        v = beta * u
    delta = math.nan if got["delta"] is None else got["delta"]
    return Reading(psi, r, v, beta, delta, measured)


def _real(label: str, key: str, value: Any) -> float | None:
    """``value`` as a float (``None`` stays ``None``): a real number or a 0-d numeric
    array; a bool, a string or anything else is an error (``float("1.5")`` or
    ``float(True)`` would read a plant's bug as a measurement)."""
    if value is None:
        return None
    if isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)):
        return float(value)
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        return float(value)
    raise ConfigError(f"plant {label}: output() {key} = {value!r} is not a real number")


DisturbanceFunction = Callable[[float], float]
