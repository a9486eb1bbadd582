"""The controller's nominal model given directly: measured coefficients or a Nomoto model.

The sliding-mode laws need ``r_dot = C1h r + C2h beta + C3h delta`` (eq. 6 without
f, d; :class:`~toolbox.control.base.NominalModel`). Outside the toolbox's own plant
a user usually knows one of

* the coefficients themselves, ``C1`` (1/s), ``C2`` (1/s^2), ``C3`` (1/s^2, the
  rudder gain: yaw acceleration per rad of rudder);
* a first-order Nomoto model ``r/delta = K / (1 + T s)`` from a zig-zag or step
  test, ``K`` (1/s) and ``T`` (s), which is ``C1 = -1/T``, ``C2 = 0``, ``C3 = K/T``
  (an open-loop unstable hull has ``T < 0`` and ``K < 0``; ``K/T`` must be > 0).

Measured at one surge speed ``measured_at`` (m/s) and used at another ``speed``,
the model is scaled as the hull's forces scale (damping ~ U, rudder lift ~ U^2,
inertia constant)::

    C1 ~ U,   C2 ~ U^2,   C3 ~ U^2     (equivalently K ~ U, T ~ 1/U)

A hull whose linear damping also has a part independent of U (an identified vehicle
with the ``v`` and ``r`` terms, :class:`~toolbox.plant.coefficients.ExtendedCoefficients`:
``Yuv U + Yv``, ...) has ``C1 = a U + b`` and ``C2 = a' U^2 + b' U``; with the
*speed parts* ``(C1_c, C2_c) = (b, b' U0)`` of the model at ``U0`` and ``rho = U / U0``
(:func:`scaled`)::

    C1(U) = C1(U0) rho + C1_c (1 - rho),   C2(U) = C2(U0) rho^2 + C2_c (rho - rho^2)

which is the linearisation at ``U`` again, and ``C1(U0)`` itself at ``rho = 1``.
"""

from __future__ import annotations

import copy
from typing import Any

from toolbox.config_io import require, require_finite, require_real
from toolbox.control.base import NominalModel
from toolbox.control.settings import CONTROLLERS
from toolbox.errors import ConfigError
from toolbox.plant.params import SPEED_MAX, SPEED_MIN


def nominal_model(
    C1: float | None = None,
    C2: float | None = None,
    C3: float | None = None,
    *,
    K: float | None = None,
    T: float | None = None,
    measured_at: float | None = None,
    speed: float | None = None,
) -> NominalModel:
    """The nominal model from coefficients ``(C1, C2, C3)`` or from Nomoto ``(K, T)``.

    Parameters
    ----------
    C1, C2, C3 : float, optional
        Yaw damping 1/s, sideslip coupling 1/s^2 (default 0), rudder gain 1/s^2 (> 0).
    K, T : float, optional
        First-order Nomoto gain (1/s) and time constant (s), instead of ``C1 .. C3``.
    measured_at, speed : float, optional
        Surge speeds (m/s) at which the numbers were measured and at which the
        controller runs; give both or neither (module docstring for the scaling).

    Raises
    ------
    ConfigError
        Both forms or neither, a missing number, a bad speed, or ``C3 <= 0``.
    """
    c_form = any(v is not None for v in (C1, C2, C3))
    nomoto = K is not None or T is not None
    if c_form == nomoto:
        raise ConfigError("nominal model: give either C1, C2, C3 or Nomoto K, T (not both)")
    if nomoto:
        if K is None or T is None:
            raise ConfigError("nominal model: Nomoto needs both K (1/s) and T (s)")
        require_finite("nominal model", "K", K)
        require_finite("nominal model", "T", T)
        require(T != 0.0, "nominal model: T", T, "!= 0 s")
        C1, C2, C3 = -1.0 / T, 0.0, K / T
    if C1 is None or C3 is None:
        raise ConfigError("nominal model: C1 (1/s) and C3 (1/s^2) are required")
    ratio = _speed_ratio(measured_at, speed)
    c2 = 0.0 if C2 is None else float(C2)
    for name, value in (("C1", C1), ("C2", c2), ("C3", C3)):
        require_finite("nominal model", name, value)
    return scaled(NominalModel(float(C1), c2, float(C3)), ratio)


def scaled(nominal: NominalModel, ratio: Any, parts: tuple[Any, Any] | None = None) -> NominalModel:
    """The model at ``ratio`` times its speed: ``C1h ratio``, ``C2h ratio^2``, ``C3h ratio^2``;
    with the speed ``parts`` ``(C1_c 1/s, C2_c 1/s^2)`` (module docstring)
    ``C1h ratio + C1_c (1 - ratio)`` and ``C2h ratio^2 + C2_c (ratio - ratio^2)``.

    Any backend (floats, numpy arrays, CasADi symbols); ``ratio = 1.0`` returns the
    same numbers bit for bit.
    """
    square = ratio * ratio
    if parts is None:
        return NominalModel(nominal.C1h * ratio, nominal.C2h * square, nominal.C3h * square)
    c1, c2 = parts
    return NominalModel(
        nominal.C1h * ratio + c1 * (1.0 - ratio),
        nominal.C2h * square + c2 * (ratio - square),
        nominal.C3h * square,
    )


def law_at_speed(law: Any, ratio: Any, parts: tuple[Any, Any] | None = None) -> Any:
    """``law`` with its nominal model at ``ratio`` times the speed it was built for
    (:func:`scaled`, with the speed ``parts`` if given); a law without a nominal model
    (or ``ratio`` None) as it is."""
    nominal = getattr(law, "nominal", None)
    if ratio is None or nominal is None:
        return law
    # a copy with the one field changed: the law's own checks already passed, and
    # ``ratio > 0`` keeps C3h > 0 (``dataclasses.replace`` would re-run them every sample)
    out = copy.copy(law)
    object.__setattr__(out, "nominal", scaled(nominal, ratio, parts))
    return out


def _speed_ratio(measured_at: float | None, speed: float | None) -> float:
    """``speed / measured_at`` (1 when neither is given)."""
    if (measured_at is None) != (speed is None):
        raise ConfigError("nominal model: give both measured_at and speed (m/s), or neither")
    if measured_at is None or speed is None:
        return 1.0
    require_real("nominal model", "measured_at", measured_at, SPEED_MIN, SPEED_MAX)
    require_real("nominal model", "speed", speed, SPEED_MIN, SPEED_MAX)
    return float(speed) / float(measured_at)


def nominal_for(
    kind: str,
    model: dict[str, float | None],
    measured_at: float | None,
    speed: float | None,
) -> NominalModel | None:
    """The nominal model law ``kind`` needs, from ``model`` (the keyword arguments of
    :func:`nominal_model`, ``None`` where not given); none for PID, which refuses any."""
    require(kind in CONTROLLERS, "from_nominal: kind", kind, ", ".join(CONTROLLERS))
    if kind != "pid":
        return nominal_model(**model, measured_at=measured_at, speed=speed)
    given = {**model, "measured_at": measured_at, "speed": speed}
    named = [k for k, v in given.items() if v is not None]
    if named:
        raise ConfigError(f"controller pid has no nominal model (drop {', '.join(named)})")
    return None
