"""Step-response, tracking and rudder metrics of SPEC section 3, for a batch.

All metrics are computed from a :class:`Trace` (time, heading, reference,
rudder and rudder command on a uniform time grid) with the *true* heading error
``ssa(psi - psi_d)`` (not the noisy measurement). The toolbox's simulators give
one through :meth:`Trace.from_trajectories`; any other source (a foreign
simulator, a trial log, arrays) through :meth:`Trace.from_arrays`, so a recorded
trace is measured by exactly the code that measures the toolbox's own
trajectories. Angles are reported in degrees (the paper's unit), times in seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toolbox.config_io import require
from toolbox.control.base import ssa
from toolbox.sim.closed_loop import Trajectories
from toolbox.sim.scenarios import DURATION_MAX
from toolbox.sim.trace import Trace, as_trace

Array = NDArray[np.float64]
Mask = NDArray[np.bool_]


@dataclass(frozen=True)
class MetricSettings:
    """How the metrics are measured (``[metrics]`` section).

    Attributes
    ----------
    settle_fraction : float
        Settling band as a fraction of the step size (0.02 = 2 %).
    settle_floor_deg : float
        Smallest settling band, deg (noise and disturbance make tiny bands meaningless).
    final_window : float
        Window at the end of the run over which the final error is averaged, s.
    steady_window : float
        Window at the end of the run for the max |e| "after settling", s.
    hf_cutoff_hz : float
        Rudder energy above this frequency counts as chattering, Hz.
    """

    settle_fraction: float = 0.02
    settle_floor_deg: float = 0.5
    final_window: float = 1.0
    steady_window: float = 10.0
    hf_cutoff_hz: float = 2.0

    def __post_init__(self) -> None:
        require(
            0 < self.settle_fraction < 1, "metrics.settle_fraction", self.settle_fraction, "0..1"
        )
        require(
            self.settle_floor_deg >= 0, "metrics.settle_floor_deg", self.settle_floor_deg, ">= 0"
        )
        for key in ("final_window", "steady_window"):  # a time within one scenario
            value = getattr(self, key)
            allowed = f"0 < s <= {DURATION_MAX:g}, the longest scenario"
            require(0 < value <= DURATION_MAX, f"metrics.{key}", value, allowed)
        require(
            0 < self.hf_cutoff_hz < math.inf, "metrics.hf_cutoff_hz", self.hf_cutoff_hz, "> 0 Hz"
        )


#: Metric names, in the order :func:`compute_metrics` returns them.
METRIC_NAMES: tuple[str, ...] = (
    "rmse_deg",
    "iae_deg_s",
    "itae_deg_s2",
    "final_error_deg",
    "final_max_abs_error_deg",
    "rise_time_s",
    "settling_time_s",
    "overshoot_pct",
    "rudder_tv_deg",
    "rudder_tv_rate_deg_s",
    "rudder_rate_rms_deg_s",
    "saturated_fraction",
    "hf_energy_fraction",
    "final_rudder_p2p_deg",
    "limit_fraction",
)


def heading_error(data: Trajectories | Trace) -> Array:
    """True tracking error ``ssa(psi - psi_d)``, rad, shape (B, N)."""
    tr = as_trace(data)
    psi_d = tr.psi_d[None, :] if tr.psi_d.ndim == 1 else tr.psi_d
    return ssa(tr.psi - psi_d)


def compute_metrics(
    data: Trajectories | Trace,
    s: MetricSettings,
    delta_max: Any,
    rate_max: Any = math.inf,
    time_constant: Any = 1.0,
) -> dict[str, Array]:
    """Every metric of :data:`METRIC_NAMES` as an array of shape (B,).

    ``data`` is a simulator's :class:`~toolbox.sim.closed_loop.Trajectories` or
    any :class:`Trace`. Rise time (10-90 %), settling time and overshoot refer
    to the step from the initial heading to the final command; they are NaN
    when the command ends at the start heading (e.g. a sine). Times (rise,
    settling, ITAE's weight) count from the trace's first sample.
    ``delta_max`` is the rudder limit (rad),
    ``rate_max`` the rudder rate limit (rad/s, ``inf`` or ``None`` = off) and
    ``time_constant`` the servo's T_delta (s); each a float or one value per
    candidate, shape (B,) or (B, 1) (see :func:`rudder_limits`).
    """
    tr = as_trace(data)
    dt = tr.dt
    err = np.degrees(heading_error(tr))
    abs_err = np.abs(err)
    n_final = max(1, int(round(s.final_window / dt)))
    n_steady = max(1, int(round(s.steady_window / dt)))
    elapsed = tr.t - tr.t[0]
    out = {
        "rmse_deg": np.sqrt(np.mean(err**2, axis=1)),
        "iae_deg_s": abs_err.sum(axis=1) * dt,
        "itae_deg_s2": (abs_err * elapsed[None, :]).sum(axis=1) * dt,
        "final_error_deg": err[:, -n_final:].mean(axis=1),
        "final_max_abs_error_deg": abs_err[:, -n_steady:].max(axis=1),
    }
    out.update(_step_metrics(tr, err, s))
    out.update(rudder_metrics(tr, s, delta_max, rate_max, time_constant))
    return out


def rudder_limits(model: Any) -> tuple[Any, Any, Any]:
    """``(delta_max, rate_max, time_constant)`` of a plant for :func:`compute_metrics`.

    ``model`` is a :class:`~toolbox.plant.model.SwayYawModel` or a
    :class:`~toolbox.plant.parameters.PlantParameters` (floats or (B,) arrays;
    a missing rate limit, ``None``, becomes ``inf``).
    """
    rate = math.inf if model.rate_max is None else model.rate_max
    return model.delta_max, rate, model.rudder_time_constant


def _step_metrics(tr: Trace, err: Array, s: MetricSettings) -> dict[str, Array]:
    psi = np.degrees(tr.psi)
    step = tr.command_deg - psi[:, 0]
    B = psi.shape[0]
    nan = np.full(B, np.nan)
    if np.all(np.abs(step) < 1e-9):
        return {"rise_time_s": nan, "settling_time_s": nan, "overshoot_pct": nan}
    progress = (psi - psi[:, :1]) / step[:, None]  # 0 at start, 1 at the command
    band = np.maximum(s.settle_fraction * np.abs(step), s.settle_floor_deg)
    outside = np.abs(err) > band[:, None]
    last_out = np.where(
        outside.any(axis=1), tr.n_steps - 1 - np.argmax(outside[:, ::-1], axis=1), -1
    )
    settling = np.where(last_out == tr.n_steps - 1, np.nan, (last_out + 1) * tr.dt)
    t10 = _first_time(progress >= 0.1, tr.dt)
    t90 = _first_time(progress >= 0.9, tr.dt)
    overshoot = np.maximum(progress.max(axis=1) - 1.0, 0.0) * 100.0
    return {"rise_time_s": t90 - t10, "settling_time_s": settling, "overshoot_pct": overshoot}


def _first_time(mask: NDArray[np.bool_], dt: float) -> Array:
    """Time of the first True per row, NaN where never."""
    first = np.argmax(mask, axis=1).astype(float) * dt
    return np.where(mask.any(axis=1), first, np.nan)


def rudder_metrics(
    data: Trajectories | Trace,
    s: MetricSettings,
    delta_max: Any,
    rate_max: Any = math.inf,
    time_constant: Any = 1.0,
) -> dict[str, Array]:
    """Rudder activity: total variation, rates, saturation and chattering energy, the
    rudder's peak-to-peak over the steady window (a limit cycle keeps it large), deg,
    and the share of steps at a limit (:func:`limit_mask`). Limits as for
    :func:`compute_metrics`."""
    tr = as_trace(data)
    n_steady = max(1, int(round(s.steady_window / tr.dt)))
    delta = np.degrees(tr.delta)
    d_delta = np.diff(delta, axis=1)
    tv = np.abs(d_delta).sum(axis=1)
    duration = tr.n_steps * tr.dt
    rate_max = math.inf if rate_max is None else rate_max
    delta_max, rate_max, time_constant = (_column(v) for v in (delta_max, rate_max, time_constant))
    saturated = np.abs(tr.delta_c) >= delta_max
    at_limit = limit_mask(tr, delta_max, rate_max, time_constant)
    return {
        "rudder_tv_deg": tv,
        "rudder_tv_rate_deg_s": tv / duration,
        "rudder_rate_rms_deg_s": np.sqrt(np.mean((d_delta / tr.dt) ** 2, axis=1)),
        "saturated_fraction": saturated.mean(axis=1),
        "hf_energy_fraction": hf_energy_fraction(delta, tr.dt, s.hf_cutoff_hz),
        "final_rudder_p2p_deg": np.ptp(delta[:, -n_steady:], axis=1),
        "limit_fraction": at_limit.mean(axis=1),
    }


def limit_mask(
    data: Trajectories | Trace, delta_max: Any, rate_max: Any, time_constant: Any
) -> Mask:
    """Steps at the rudder's position or rate limit, shape (B, N).

    Step k counts when the held command is at or beyond the position limit,
    ``|delta_c_k| >= delta_max``, or when the servo's demanded rate at t_k,
    ``(sat(delta_c_k) - delta_k) / T_delta``, is at or beyond the rate limit (the
    rate limiter clips it: the rudder moves at the limit). Limits as (B, 1) columns
    or floats.
    """
    tr = as_trace(data)
    delta_c, delta = tr.delta_c, tr.delta
    mask = np.abs(delta_c) >= delta_max
    if np.all(np.isinf(rate_max)):
        return mask
    demand = (np.clip(delta_c, -delta_max, delta_max) - delta) / time_constant
    return mask | (np.abs(demand) >= rate_max)


def _column(value: Any) -> Any:
    """A per-candidate value (B,) as a column (B, 1); floats and columns unchanged."""
    arr = np.asarray(value, dtype=float)
    return arr[:, None] if arr.ndim == 1 else value


def hf_energy_fraction(delta: Array, dt: float, cutoff_hz: float) -> Array:
    """Share of the (mean-removed) rudder signal's energy above ``cutoff_hz``, shape (B,)."""
    centred = delta - delta.mean(axis=1, keepdims=True)
    power = np.abs(np.fft.rfft(centred, axis=1)) ** 2
    freqs = np.fft.rfftfreq(delta.shape[1], dt)
    total = power.sum(axis=1)
    high = power[:, freqs > cutoff_hz].sum(axis=1)
    return np.divide(high, total, out=np.zeros_like(total), where=total > 0)
