"""``compare_model``: a vehicle file against trials it may never have seen.

Each trial's recorded rudder command and surge speed drive the vehicle's model
(its coefficients through ``M^-1`` exactly as the simulator uses them, and its
servo) from the trial's first measured state; per trial and signal (``psi``,
``r``, ``v``, and the rudder angle when measured) the result holds the fit
``100 (1 - ||y - y_hat|| / ||y - mean(y)||)`` and the RMS error, and a PNG per
trial shows measured against predicted. A trial outside the vehicle's speed
range is compared too, with a warning (the model is extrapolated there).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toolbox.errors import ConfigError
from toolbox.identification.data import SPEED_WINDOW, TrialData, prepare
from toolbox.identification.family import NO_RATE_LIMIT, normalised_from_coefficients
from toolbox.identification.replay import replay, signal_fits
from toolbox.identification.vehicle import VehicleModel
from toolbox.trials.trial import Trial, check_trials

Array = NDArray[np.float64]
#: Most points per line of a comparison PNG (the trial is decimated for drawing only).
PLOT_POINTS = 800


def model_values(vehicle: VehicleModel) -> dict[str, float]:
    """Replay parameters of a vehicle: normalised terms from its coefficients, its servo."""
    rate = vehicle.rudder_rate_max if math.isfinite(vehicle.rudder_rate_max) else NO_RATE_LIMIT
    return normalised_from_coefficients(vehicle.coefficients) | {
        "T_delta": vehicle.rudder_time_constant,
        "rate_max": rate,
    }


@dataclass(frozen=True)
class Comparison:
    """Model against trials.

    Attributes
    ----------
    vehicle : str
        The vehicle file.
    fits : dict
        ``{trial: {signal: {"fit_percent", "rms", "unit"}}}``.
    speed_ranges : dict
        Each trial's measured speed range, m/s, and whether it lies inside the
        vehicle's identified range.
    plots : dict
        ``{trial: PNG path}`` (empty without plots).
    warnings : tuple of str
        One line per trial whose speeds leave the vehicle's identified range (the
        model is extrapolated there; the comparison is made all the same).
    """

    vehicle: str
    fits: dict[str, Any]
    speed_ranges: dict[str, Any]
    plots: dict[str, str] = field(default_factory=dict)
    data: tuple[TrialData, ...] = ()
    states: tuple[Array, ...] = ()
    warnings: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """What ``sosmc compare-model --json`` prints."""
        worst = {
            s: min((f[s]["fit_percent"] for f in self.fits.values() if s in f), default=None)
            for s in ("psi", "r", "v")
        }
        return {
            "vehicle": self.vehicle,
            "fits": self.fits,
            "worst_fit_percent": worst,
            "speed_ranges": self.speed_ranges,
            "plots": self.plots,
            "warnings": list(self.warnings),
        }


def compare_model(
    vehicle: VehicleModel,
    trials: Sequence[Trial],
    hold: str = "mid",
    speed_window: float = SPEED_WINDOW,
) -> Comparison:
    """Replay ``trials`` through ``vehicle`` (no plots; see :func:`draw_comparison`).

    ``hold``, ``speed_window``: the inputs over a step and the smoothing of the
    measured speed, as in :func:`~toolbox.identification.data.prepare`.
    """
    if not isinstance(vehicle, VehicleModel):
        raise ConfigError(f"compare_model: vehicle = {vehicle!r:.40} must be a VehicleModel")
    trials = check_trials(trials, "compare_model")
    data = tuple(prepare(t, vehicle.rudder_max, hold, speed_window) for t in trials)
    states = tuple(replay(data, model_values(vehicle)))
    fits = {d.name: signal_fits(d, m) for d, m in zip(data, states, strict=True)}
    lo, hi = vehicle.speed_range
    ranges = {
        d.name: {
            "speed_range_m_s": list(d.speed),
            "inside": bool(lo <= d.speed[0] and d.speed[1] <= hi),
        }
        for d in data
    }
    warnings = tuple(_outside(d, lo, hi) for d in data if not ranges[d.name]["inside"])
    return Comparison(vehicle.path, fits, ranges, {}, data, states, warnings)


def _speed(x: float) -> str:
    """A speed to 4 digits, as a float reads (``2.0``, ``1.503``)."""
    return repr(float(f"{x:.4g}"))


def _outside(d: TrialData, lo: float, hi: float) -> str:
    """The warning of a trial whose measured speeds leave the range ``[lo, hi]``."""
    a, b = (_speed(u) for u in d.speed)
    at = a if a == b else f"{a} to {b}"
    part = "" if d.speed[0] > hi or d.speed[1] < lo else "partly "
    return (
        f"trial {d.name} at {at} m/s is {part}outside the vehicle's speed range "
        f"[{_speed(lo)}, {_speed(hi)}] m/s: the model is extrapolated"
    )


def plot_path(folder: Path, name: str) -> Path:
    """The PNG of trial ``name`` in ``folder``."""
    from toolbox.recording.run_folder import sanitize_name

    return folder / f"{sanitize_name(name.replace('/', '_'))}.png"


def draw_comparison(
    cmp: Comparison, folder: Path, which: Sequence[int] | None = None
) -> dict[str, str]:
    """One PNG per trial (heading, yaw rate, sway speed, rudder: measured and predicted);
    ``which``: the trials' indices (default all)."""
    from matplotlib.figure import Figure

    folder.mkdir(parents=True, exist_ok=True)
    out = {}
    deg = 180 / math.pi
    rows = (
        ("psi", 2, "heading [deg]", deg),
        ("r", 1, "yaw rate [deg/s]", deg),
        ("v", 0, "sway speed [m/s]", 1.0),
        ("delta", 3, "rudder [deg]", deg),
    )
    chosen = range(len(cmp.data)) if which is None else which
    for d, m in ((cmp.data[i], cmp.states[i]) for i in chosen):
        shown = [r for r in rows if d.measured[r[1]]]
        fig = Figure(figsize=(8, 1.9 * len(shown)))
        fig.subplots_adjust(left=0.1, right=0.98, top=0.93, bottom=0.08, hspace=0.35)
        axes = fig.subplots(len(shown), 1, sharex=True, squeeze=False)[:, 0]
        every = max(1, d.t.size // PLOT_POINTS)  # a line of a few hundred points per panel
        for ax, (name, i, label, k) in zip(axes, shown, strict=True):
            ax.plot(d.t[::every], k * d.outputs[::every, i], lw=0.6, color="0.55", label="measured")
            ax.plot(d.t[::every], k * m[::every, i], lw=1.1, color="C0", label="predicted")
            fit = cmp.fits[d.name][name]["fit_percent"]
            ax.set_ylabel(label)
            ax.set_title(f"{name}: fit {fit:.1f} %", fontsize=8, loc="left")
        axes[0].legend(loc="upper right", fontsize=7)
        axes[-1].set_xlabel("t [s]")
        fig.suptitle(f"{d.name}: measured and predicted", fontsize=9)
        path = plot_path(folder, d.name)
        fig.savefig(path, dpi=80)
        out[d.name] = str(path)
    return out
