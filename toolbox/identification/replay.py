"""Replay trials through a fitted model from their first sample; fit figures per signal.

``fit = 100 (1 - ||y - y_hat|| / ||y - mean(y)||)`` (percent; 100 is perfect,
0 no better than the mean, negative worse) and the RMS error, per trial and
signal, with the model driven only by the recorded rudder command and surge
speed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toolbox.identification.data import STATE_COLUMNS, TrialData
from toolbox.identification.fit import parameter_vector
from toolbox.identification.simulator import Batch, simulate

Array = NDArray[np.float64]
#: Signals reported, with their state index and display unit factor.
REPORTED: tuple[tuple[str, int], ...] = (("psi", 2), ("r", 1), ("v", 0), ("delta", 3))


def replay(data: Sequence[TrialData], values: Mapping[str, float]) -> list[Array]:
    """Model states ``(N, 4)`` of each trial, from its first sample, for ``values``."""
    if not data:
        return []
    batch = Batch.of([d.inputs for d in data])
    X, _, _ = simulate(batch, parameter_vector(values), np.array([d.x0 for d in data]))
    return [np.vstack([d.x0, X[i, : d.outputs.shape[0] - 1]]) for i, d in enumerate(data)]


def fit_percent(y: Array, y_hat: Array) -> float:
    """``100 (1 - ||y - y_hat|| / ||y - mean(y)||)``; ``-inf`` for a constant ``y`` or a
    diverged ``y_hat``."""
    spread = float(np.linalg.norm(y - y.mean()))
    err = float(np.linalg.norm(y - y_hat))
    if not np.isfinite(err) or spread == 0.0:
        return -np.inf
    return 100.0 * (1.0 - err / spread)


def signal_fits(d: TrialData, model: Array) -> dict[str, dict[str, Any]]:
    """``{signal: {"fit_percent", "rms", "unit"}}`` of one trial (measured signals only)."""
    out: dict[str, dict[str, Any]] = {}
    units = {"psi": "rad", "r": "rad/s", "v": "m/s", "delta": "rad"}
    for name, i in REPORTED:
        if not d.measured[i]:
            continue
        y, y_hat = d.outputs[:, i], model[:, i]
        rms = float(np.sqrt(np.mean((y - y_hat) ** 2)))
        out[name] = {
            "fit_percent": fit_percent(y, y_hat),
            "rms": rms if np.isfinite(rms) else np.inf,
            "unit": units[name],
        }
    return out


def trial_fits(data: Sequence[TrialData], values: Mapping[str, float]) -> dict[str, Any]:
    """:func:`signal_fits` of every trial, by name."""
    return {d.name: signal_fits(d, m) for d, m in zip(data, replay(data, values), strict=True)}


__all__ = ["STATE_COLUMNS", "fit_percent", "replay", "signal_fits", "trial_fits"]
