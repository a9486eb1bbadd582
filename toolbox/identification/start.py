"""Start values for the output-error fit: equation-error least squares.

The derivatives of the measured sway speed and yaw rate (Savitzky-Golay,
``window`` seconds, quadratic) are regressed on the structure's regressors
built from the smoothed measurements (linear least squares, each row on its
own), and the servo's time constant on ``delta_dot = (delta_c - delta) / T``.
The estimates are biased by noise and by the smoothing, but close enough for
the output-error fit to start from; without a measured sway speed the sway row
starts at a stable, uncoupled guess.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.signal import savgol_filter

from toolbox.identification.data import TrialData
from toolbox.identification.family import Structure

Array = NDArray[np.float64]
#: Smoothing window of the derivatives, s.
WINDOW = 0.5
#: Servo time constant assumed when the rudder angle is not measured, s.
DEFAULT_T_DELTA = 0.1


def regressors(terms: Sequence[str], v: Array, r: Array, U: Array, delta: Array) -> Array:
    """The regressors ``phi_k`` of ``terms`` (:mod:`~toolbox.identification.family`), (N, K)."""
    table = {
        "Uv": U * v, "Ur": U * r, "v": v, "r": r, "vv": v * np.abs(v), "rr": r * np.abs(r),
        "vr": np.abs(v) * r, "rv": np.abs(r) * v, "Ud": U**2 * delta,
    }  # fmt: skip
    return np.column_stack([table[t] for t in terms])


def _smooth(x: Array, dt: float, deriv: int = 0) -> Array:
    n = max(5, int(round(WINDOW / dt)) | 1)  # odd, at least 5 samples
    n = min(n, x.size if x.size % 2 else x.size - 1)
    return savgol_filter(x, n, 2, deriv=deriv, delta=dt)


def servo_start(data: Sequence[TrialData]) -> float:
    """Time constant T (s) from ``delta_dot (delta_c - delta)`` regression."""
    num = den = 0.0
    for d in data:
        if not d.measured[3]:
            continue
        dt = float(d.inputs[0, 2])
        delta = d.outputs[:, 3]
        rate = _smooth(delta, dt, 1)[:-1]
        gap = d.inputs[:, 0] - _smooth(delta, dt)[:-1]
        num += float(gap @ rate)
        den += float(rate @ rate)
    if num <= 0.0 or den <= 0.0:
        return DEFAULT_T_DELTA
    return float(np.clip(num / den, 0.005, 2.0))


def hull_start(data: Sequence[TrialData], structure: Structure) -> dict[str, float]:
    """Equation-error estimates of the structure's ``y_k`` and ``n_k``."""
    rows: dict[str, list[Array]] = {"phi": [], "vdot": [], "rdot": []}
    have_v = all(d.measured[0] for d in data)
    for d in data:
        dt = float(d.inputs[0, 2])
        r = _smooth(d.outputs[:, 1], dt)
        v = _smooth(d.outputs[:, 0], dt) if d.measured[0] else np.zeros_like(r)
        delta = (
            _smooth(d.outputs[:, 3], dt)
            if d.measured[3]
            else np.append(d.inputs[:, 0], d.inputs[-1, 0])
        )
        U = np.append(d.inputs[:, 1], d.inputs[-1, 1])
        rows["phi"].append(regressors(structure.terms, v, r, U, delta))
        rows["rdot"].append(_smooth(d.outputs[:, 1], dt, 1))
        rows["vdot"].append(_smooth(d.outputs[:, 0], dt, 1) if d.measured[0] else np.zeros_like(r))
    phi = np.vstack(rows["phi"])
    out: dict[str, float] = {}
    n_hat = np.linalg.lstsq(phi, np.concatenate(rows["rdot"]), rcond=None)[0]
    if have_v:
        y_hat = np.linalg.lstsq(phi, np.concatenate(rows["vdot"]), rcond=None)[0]
    else:
        y_hat = np.array([-1.0 if t == "Uv" else 0.0 for t in structure.terms])
    for k, term in enumerate(structure.terms):
        out[f"y{term}"], out[f"n{term}"] = float(y_hat[k]), float(n_hat[k])
    return out
