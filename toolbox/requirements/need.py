"""The rudder a plant needs to hold its heading against the disturbance.

Holding the heading exactly (``psi = r = 0``) against the yaw disturbance
``d(t) = s (bias + amplitude sin(omega t + phase))`` of ``[disturbance]`` (``s``
the plant's disturbance factor) fixes the rudder: with ``r = r_dot = 0`` the
linear sway-yaw equations (:mod:`toolbox.plant.model`; mass matrix ``M``,
forces ``A0``, ``B0``) are, for one harmonic ``v = V e^{j w t}``,
``delta = D e^{j w t}``, ``d = d_w e^{j w t}``::

    (j w M[:, 0] - A0[:, 0]) V - B0 D = [0, (Izz - Nrdot) d_w]

(``w = 0`` for the bias, ``w = omega`` for the sine). Any controller that keeps
the heading error small commands at least this rudder; its steady peak-to-peak is
``2 |D_sine|`` (:func:`holding_p2p`). With ``[requirements] p2p_basis = "excess"``
the ``final_rudder_p2p_deg`` requirement is checked on the peak-to-peak beyond
this need (:func:`p2p_need`): the limit-cycle and noise part of the rudder motion.
With ``"excess_exact"`` the need is that of the nonlinear plant itself
(:func:`holding_p2p_exact`), which the linear need underestimates where the
cross-flow terms matter (slow plants, strong disturbance).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toolbox.plant.model import SwayYawModel
from toolbox.plant.parameters import PlantParameters
from toolbox.plant.params import DisturbanceSettings
from toolbox.requirements.settings import RequirementSettings


def holding_rudder(model: SwayYawModel, d: float, omega: float) -> tuple[complex, complex]:
    """Rudder ``D`` (rad) and sway ``V`` (m/s) phasors holding ``psi = 0``.

    Parameters
    ----------
    model : SwayYawModel
        The true plant (coefficients, speed).
    d : float
        Amplitude of the disturbance harmonic, rad/s^2.
    omega : float
        Its angular frequency, rad/s (0: a constant).
    """
    c = model.coefficients
    A0, B0 = model.linear_forces
    lhs = np.column_stack([1j * omega * model.mass_matrix[:, 0] - A0[:, 0], -B0])
    V, D = np.linalg.solve(lhs, np.array([0.0, (c.Izz - c.Nrdot) * d]))
    return complex(D), complex(V)


def holding_p2p(model: SwayYawModel, dist: DisturbanceSettings, scale: float = 1.0) -> float:
    """Steady rudder peak-to-peak ``2 |D_sine|`` (deg) holding ``psi = 0`` against
    ``scale`` times the sine part of ``dist`` (the bias adds no peak-to-peak)."""
    D, _ = holding_rudder(model, scale * dist.amplitude, dist.omega)
    return 2.0 * math.degrees(abs(D))


#: Samples per disturbance period, and periods let settle, of :func:`holding_p2p_exact`.
EXACT_SAMPLES, EXACT_SETTLE = 256, 4


def _stacked(models: Sequence[SwayYawModel]) -> PlantParameters:
    """The hull parameters of ``models`` as one :class:`PlantParameters` of (N,) arrays
    (servo and rate limit left out: holding does not involve them)."""
    fields = [f.name for f in dataclasses.fields(PlantParameters)]
    rows = [m.parameters for m in models]
    out: dict[str, Any] = {f: np.array([getattr(r, f) or 0.0 for r in rows]) for f in fields}
    out["rate_max"] = None
    if not any(m.current_speed for m in models):
        out["current_speed"] = None
    return PlantParameters(**out)


def holding_p2p_exact(
    models: Sequence[SwayYawModel], dist: DisturbanceSettings, scales: Sequence[float]
) -> NDArray[np.float64]:
    """Steady rudder peak-to-peak (deg) holding ``psi = r = 0`` on the **nonlinear**
    plants ``models`` against ``scales`` times ``dist`` (vectorised over the plants).

    With ``r = r_dot = 0`` the yaw row of the equations of motion
    (:meth:`~toolbox.plant.parameters.PlantParameters.hull_accelerations`, linear in
    the rudder) fixes the rudder for the current sway ``v`` and disturbance ``d(t)``::

        delta*(v, t) = -r_dot(v, 0, 0, d) / (r_dot(v, 0, 1, d) - r_dot(v, 0, 0, d))

    and the sway row then drives ``v``: ``v_dot = v_dot(v, 0, delta*, d)``, which
    RK4 integrates (``EXACT_SAMPLES`` steps per disturbance period) until it is
    periodic (``EXACT_SETTLE`` periods); the peak-to-peak of ``delta*`` over the next
    period is returned. Unlike :func:`holding_p2p` it keeps the cross-flow terms
    ``Yvv v|v|``, ``Nvv v|v|`` and the constant part of the disturbance, which the
    linear need leaves out: on slow, strongly disturbed plants the linear need is
    short of the rudder any controller must move by up to about 0.9 deg.
    """
    scale = np.asarray(scales, dtype=float)
    if dist.omega == 0.0 or not len(models):
        return np.zeros(len(models))
    p = _stacked(models)
    period = 2.0 * math.pi / dist.omega
    h = period / EXACT_SAMPLES

    def rudder_and_sway_rate(v: NDArray[np.float64], t: float) -> tuple[Any, Any]:
        d = scale * (dist.bias + dist.amplitude * math.sin(dist.omega * t + dist.phase))
        v_r = v if p.current_speed is None else v - p.current_speed * np.sin(p.current_direction)
        v0, r0 = p.hull_accelerations(v_r, 0.0, 0.0, d)
        v1, r1 = p.hull_accelerations(v_r, 0.0, 1.0, d)
        delta = -r0 / (r1 - r0)
        return delta, v0 + delta * (v1 - v0)

    v = np.zeros(len(models))
    low, high = np.full(len(models), math.inf), np.full(len(models), -math.inf)
    for k in range((EXACT_SETTLE + 1) * EXACT_SAMPLES):
        t = k * h
        delta, k1 = rudder_and_sway_rate(v, t)
        if k >= EXACT_SETTLE * EXACT_SAMPLES:
            low, high = np.minimum(low, delta), np.maximum(high, delta)
        k2 = rudder_and_sway_rate(v + 0.5 * h * k1, t + 0.5 * h)[1]
        k3 = rudder_and_sway_rate(v + 0.5 * h * k2, t + 0.5 * h)[1]
        k4 = rudder_and_sway_rate(v + h * k3, t + h)[1]
        v = v + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return np.degrees(high - low)


def p2p_needs(
    settings: RequirementSettings,
    models: Sequence[SwayYawModel],
    dist: DisturbanceSettings,
    scales: Sequence[float] | None = None,
) -> list[float]:
    """The peak-to-peak (deg) the ``final_rudder_p2p_deg`` requirement does not count on
    each of ``models`` under its factor of ``scales`` (default 1) times ``dist``:
    :func:`holding_p2p` with ``p2p_basis = "excess"``, :func:`holding_p2p_exact` with
    ``"excess_exact"`` (one vectorised run for all plants), 0 with ``total``."""
    factors = [1.0] * len(models) if scales is None else [float(s) for s in scales]
    if settings.p2p_basis == "excess":
        return [holding_p2p(m, dist, f) for m, f in zip(models, factors, strict=True)]
    if settings.p2p_basis == "excess_exact":
        return holding_p2p_exact(models, dist, factors).tolist()
    return [0.0] * len(models)


def p2p_need(
    settings: RequirementSettings,
    model: SwayYawModel,
    dist: DisturbanceSettings,
    scale: float = 1.0,
) -> float:
    """:func:`p2p_needs` of one plant ``model`` under ``scale`` times ``dist``."""
    return p2p_needs(settings, [model], dist, [scale])[0]
