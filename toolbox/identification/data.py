"""Trials as the identification sees them: inputs per step, outputs per sample, noise.

The model is replayed on each trial's own (uniform) time base: step ``k`` goes
from sample ``k`` to ``k + 1`` with the rudder command and surge speed held at
their mean over the step (``hold = "mid"``, right for the ramps of a rate-limited
command) or at the start value (``hold = "start"``, a zero-order hold). The
outputs are the measured ``v, r, psi, delta`` (in the model's state order);
a signal the trial lacks is left out of the fit.

The measured surge speed is an *input*, and its noise would drive the model
(``U v``, ``U r``, ``U^2 delta``) like a process noise the cost does not know:
with the shared trials' 0.01 m/s it moves the replayed yaw rate about as much
as the yaw-rate sensor's own noise, and the intervals come out too narrow. So
``u`` is smoothed first (Savitzky-Golay, quadratic, ``speed_window`` seconds,
default 2 s: a turn's speed loss takes tens of seconds).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toolbox.errors import ConfigError
from toolbox.identification.simulator import NU, NX
from toolbox.plant.params import SPEED_MIN
from toolbox.trials.trial import Trial

#: How the inputs are held over a step: their mean, or the start value.
HOLDS = ("mid", "start")

Array = NDArray[np.float64]
#: Trial columns of the model states, in state order.
STATE_COLUMNS: tuple[str, ...] = ("v", "r", "psi", "delta")
#: Largest relative deviation of a sample spacing from the trial's median.
UNIFORM_TOLERANCE = 1e-6


@dataclass(frozen=True)
class TrialData:
    """One trial prepared for the simulator.

    Attributes
    ----------
    name : str
    t : ndarray, shape (N,)
        Sample times, s.
    inputs : ndarray, shape (N - 1, NU)
        ``(delta_c, U, dt, delta_max)`` of each step.
    outputs : ndarray, shape (N, NX)
        Measured ``(v, r, psi, delta)``; a missing signal's column is NaN.
    measured : tuple of bool
        Which of the four states the trial measures.
    speed : tuple of float
        Lowest and highest measured surge speed, m/s.
    """

    name: str
    t: Array
    inputs: Array
    outputs: Array
    measured: tuple[bool, ...]
    speed: tuple[float, float]

    @property
    def x0(self) -> Array:
        """The trial's first state as measured (0 for an unmeasured sway, the command
        for an unmeasured rudder)."""
        x = np.nan_to_num(self.outputs[0].copy())
        if not self.measured[3]:
            x[3] = self.inputs[0, 0]
        return x


#: Default smoothing window of the measured surge speed, s.
SPEED_WINDOW = 2.0


def smooth_speed(u: Array, dt: float, window: float) -> Array:
    """The surge speed smoothed over ``window`` s (Savitzky-Golay, quadratic); 0 = as is,
    ``inf`` = the trial's mean (a constant-speed trial, e.g. the toolbox's frozen surge)."""
    if math.isinf(window):
        return np.full_like(u, float(np.mean(u)))
    n = int(round(window / dt)) | 1
    if window <= 0.0 or n < 5 or u.size < 5:
        return u
    from scipy.signal import savgol_filter

    return savgol_filter(u, min(n, u.size if u.size % 2 else u.size - 1), 2)


def _check_speed(trial: Trial) -> None:
    """The surge speed within ``plant.speed``'s range throughout: the sway-yaw model (surge
    frozen, every force scaled by ``U``) is only defined moving ahead."""
    u = trial.signal("u")
    k = int(np.argmin(u))
    if not u[k] >= SPEED_MIN:
        raise ConfigError(
            f"trial {trial.name}: surge speed u = {u[k]:.6g} m/s at t = {trial.t[k]:.6g} s, "
            f"below {SPEED_MIN:g} m/s (the model needs the vehicle moving ahead: cut the "
            "trial to its moving part, or check the sign and unit of u)"
        )


def prepare(
    trial: Trial, delta_max: float, hold: str = "mid", speed_window: float = SPEED_WINDOW
) -> TrialData:
    """:class:`TrialData` of ``trial`` (``delta_max`` rad: the servo's position limit;
    ``speed_window`` s: the smoothing of the measured speed)."""
    if hold not in HOLDS:
        raise ConfigError(f"hold = {hold!r:.40} is out of range (allowed: {', '.join(HOLDS)})")
    t = trial.t
    dt = np.diff(t)
    step = float(np.median(dt))
    if np.max(np.abs(dt - step)) > UNIFORM_TOLERANCE * max(step, 1e-300) + 1e-9:
        raise ConfigError(
            f"trial {trial.name}: samples are not evenly spaced "
            f"(spacing {dt.min():.6g} to {dt.max():.6g} s); resample it first"
        )
    _check_speed(trial)
    c, u = trial.signal("delta_cmd"), smooth_speed(trial.signal("u"), step, speed_window)
    if hold == "mid":
        c_step, u_step = 0.5 * (c[1:] + c[:-1]), 0.5 * (u[1:] + u[:-1])
    else:
        c_step, u_step = c[:-1], u[:-1]
    inputs = np.empty((t.size - 1, NU))
    inputs[:, 0], inputs[:, 1], inputs[:, 2], inputs[:, 3] = c_step, u_step, dt, delta_max
    outputs = np.full((t.size, NX), np.nan)
    measured = []
    for i, col in enumerate(STATE_COLUMNS):
        if trial.has(col):
            outputs[:, i] = trial.signal(col)
        measured.append(trial.has(col))
    lo, hi = float(u.min()), float(u.max())
    return TrialData(trial.name, t, inputs, outputs, tuple(measured), (lo, hi))


def noise_sigma(data: Sequence[TrialData]) -> Array:
    """Measurement noise of each state signal, pooled over trials (NaN if never measured).

    For white noise on a smooth signal the second difference has variance
    ``6 sigma^2``; the robust scale (1.4826 x median absolute deviation) of the
    second differences over ``sqrt(6)`` estimates ``sigma`` without being moved
    by the manoeuvres themselves or by a few outliers.
    """
    out = np.full(NX, np.nan)
    for i in range(NX):
        series = [d.outputs[:, i] for d in data if d.measured[i]]
        if series:
            out[i] = white_noise_sigma(series)
    return out


def white_noise_sigma(series: Sequence[Array]) -> float:
    """Standard deviation of white noise on smooth signals (:func:`noise_sigma`'s
    estimator: robust scale of the pooled second differences over ``sqrt(6)``)."""
    x = np.concatenate([np.diff(y, 2) for y in series])
    mad = float(np.median(np.abs(x - np.median(x))))
    return 1.4826 * mad / math.sqrt(6.0)


def speed_sd(trials: Sequence[Trial]) -> list[float]:
    """Per trial, the sd (m/s) of its mean measured speed: ``sigma_u / sqrt(N)``,
    ``sigma_u`` pooled over the trials (the input error of ``speed_window = inf``)."""
    sigma = white_noise_sigma([t.signal("u") for t in trials])
    return [max(sigma, 1e-12) / math.sqrt(t.signal("u").size) for t in trials]
