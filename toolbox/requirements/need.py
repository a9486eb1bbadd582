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

Where no model is given (a foreign simulator, a trial log) :func:`need_from_trace`
estimates the need from the recorded rudder itself.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toolbox.errors import ConfigError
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
#: The two rudder angles (rad) whose yaw accelerations fix the holding rudder, (2, 1).
_RUDDER_0_1 = np.array([[0.0], [1.0]])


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

    drift = None if p.current_speed is None else p.current_speed * np.sin(p.current_direction)

    def rudder_and_sway_rate(v: NDArray[np.float64], t: float) -> tuple[Any, Any]:
        d = scale * (dist.bias + dist.amplitude * math.sin(dist.omega * t + dist.phase))
        v_r = v if drift is None else v - drift
        # rudder 0 and 1 in one call, rows (2, N): element-wise the same as two calls
        (v0, v1), (r0, r1) = p.hull_accelerations(v_r, 0.0, _RUDDER_0_1, d)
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


def reported_need(
    settings: RequirementSettings, model: SwayYawModel, dist: DisturbanceSettings
) -> float:
    """The holding need (deg) reported beside a design's rudder peak-to-peak: the one
    the requirement counts (:func:`holding_p2p_exact` with ``p2p_basis =
    "excess_exact"``), else the linear :func:`holding_p2p` (also under ``total``,
    where it is information only)."""
    if settings.p2p_basis == "excess_exact":
        return p2p_need(settings, model, dist)
    return holding_p2p(model, dist)


#: Ways to estimate the holding need from a recorded rudder (:func:`need_from_trace`).
NEED_METHODS: tuple[str, ...] = ("harmonic", "lowpass")
#: Default cut-off of the ``lowpass`` estimate, Hz: above the disturbances a heading
#: autopilot rejects (currents, slow waves), below the noise-driven rudder motion.
LOWPASS_HZ = 0.2


@dataclass(frozen=True)
class HoldingNeed:
    """The rudder that holds the heading, estimated from a recorded rudder (no model).

    Attributes
    ----------
    bias_deg : ndarray, shape (B,)
        Mean holding rudder over the steady window, deg.
    p2p_deg : ndarray, shape (B,)
        Its peak-to-peak, deg: the need ``p2p_basis = "excess"`` does not count.
    method : str
        ``harmonic`` or ``lowpass`` (:func:`need_from_trace`).
    """

    bias_deg: NDArray[np.float64]
    p2p_deg: NDArray[np.float64]
    method: str


def need_from_trace(
    t: ArrayLike,
    delta: ArrayLike,
    window: float,
    method: str = "harmonic",
    omega: float | None = None,
    cutoff_hz: float = LOWPASS_HZ,
) -> HoldingNeed:
    """The holding need of a rudder trace, from the data alone.

    Over the steady window (the last ``round(window / dt)`` samples, as the
    metrics take it) the rudder of a design that holds its heading is the
    holding rudder plus the controller's reaction to noise (and any limit cycle):

    - ``harmonic`` (the disturbance's frequency ``omega`` known, rad/s):
      least squares of ``delta = a + b sin(omega t) + c cos(omega t)``; the need
      is ``2 sqrt(b^2 + c^2)``, the bias ``a`` (the data counterpart of
      :func:`holding_p2p`: the whole sine's peak-to-peak, whatever part of its
      period the window spans). ``omega = 0`` (a constant disturbance): need 0.
    - ``lowpass`` (nothing known): the rudder through a zero-phase second-order
      Butterworth low-pass at ``cutoff_hz`` (``scipy.signal.sosfiltfilt``, over
      the whole trace); the need is its peak-to-peak over the window, the bias its
      mean there.

    Parameters
    ----------
    t : array_like, shape (N,)
        Uniform sample times, s.
    delta : array_like, shape (N,) or (B, N)
        Rudder angle, rad.
    window : float
        Steady window, s (``[metrics] steady_window``).
    method : {"harmonic", "lowpass"}
    omega : float, optional
        Disturbance frequency, rad/s (``harmonic`` needs it).
    cutoff_hz : float
        Low-pass cut-off, Hz, below the Nyquist frequency.

    Raises
    ------
    ConfigError
        An unknown method, ``harmonic`` without ``omega``, a cut-off at or above
        the Nyquist frequency, or a trace too short for the filter.
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    rows = np.atleast_2d(np.asarray(delta, dtype=float))
    dt = float((t[-1] - t[0]) / (t.size - 1))
    n = min(t.size, max(1, int(round(window / dt))))
    if method == "harmonic":
        if omega is None or not (math.isfinite(omega) and omega >= 0):
            raise ConfigError(
                f"holding need: method harmonic needs omega >= 0 rad/s, got {omega!r}"
            )
        bias, p2p = _harmonic(t[-n:], rows[:, -n:], omega)
    elif method == "lowpass":
        smooth = _lowpass(rows, dt, cutoff_hz)[:, -n:]
        bias, p2p = smooth.mean(axis=1), np.ptp(smooth, axis=1)
    else:
        raise ConfigError(f"holding need: method = {method!r} (allowed: {', '.join(NEED_METHODS)})")
    return HoldingNeed(np.degrees(bias), np.degrees(p2p), method)


def _harmonic(t: NDArray[np.float64], rows: NDArray[np.float64], omega: float) -> tuple[Any, Any]:
    """Least-squares bias and peak-to-peak ``2 |harmonic|`` of each row at ``omega``."""
    if omega == 0.0:
        return rows.mean(axis=1), np.zeros(rows.shape[0])
    basis = np.column_stack([np.ones_like(t), np.sin(omega * t), np.cos(omega * t)])
    bias, p2p = np.full(rows.shape[0], np.nan), np.full(rows.shape[0], np.nan)
    ok = np.isfinite(rows).all(axis=1)
    if ok.any():
        coef, *_ = np.linalg.lstsq(basis, rows[ok].T, rcond=None)
        bias[ok], p2p[ok] = coef[0], 2.0 * np.hypot(coef[1], coef[2])
    return bias, p2p


def _lowpass(rows: NDArray[np.float64], dt: float, cutoff_hz: float) -> NDArray[np.float64]:
    """Each row through a zero-phase second-order Butterworth low-pass (NaN rows stay NaN)."""
    from scipy.signal import butter, sosfiltfilt

    nyquist = 0.5 / dt
    if not (0.0 < cutoff_hz < nyquist):
        raise ConfigError(
            f"holding need: cutoff_hz = {cutoff_hz!r} is out of range (allowed: 0 < f < "
            f"{nyquist:g} Hz, the Nyquist frequency of this trace)"
        )
    sos = butter(2, cutoff_hz, fs=1.0 / dt, output="sos")
    pad = 3 * (2 * len(sos) + 1)
    if rows.shape[1] <= pad:
        raise ConfigError(f"holding need: {rows.shape[1]} samples, the low-pass needs > {pad}")
    out = np.full(rows.shape, np.nan)
    ok = np.isfinite(rows).all(axis=1)
    if ok.any():
        out[ok] = sosfiltfilt(sos, rows[ok], axis=1)
    return out
