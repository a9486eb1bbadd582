"""A manoeuvring trial: one tidy frame of time series in the toolbox's convention.

Columns (SI units; NED heading, FRD body axes, positive rudder gives positive
yaw rate):

=============  ========  ==================================================
column         unit      meaning
=============  ========  ==================================================
``t``          s         time from the first sample
``u``          m/s       surge speed (body x, over ground)
``v``          m/s       sway speed (body y, starboard) -- optional
``r``          rad/s     yaw rate (body z, down)
``psi``        rad       heading from north, clockwise, unwrapped
``delta_cmd``  rad       commanded rudder (what the servo was sent)
``delta``      rad       measured rudder angle -- optional
=============  ========  ==================================================

Further columns (``phi``, ``theta``, ``north``, ``east``, or a toolbox run's
true states ``*_true``) are kept when the source has them. :func:`check_frame`
is the one set of checks every reader passes its frame through: empty or
constant trials and NaN are one-line errors naming the source and the field.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from toolbox.errors import ConfigError

#: Columns every trial has, in order.
REQUIRED: tuple[str, ...] = ("t", "u", "r", "psi", "delta_cmd")
#: Columns a trial may lack (a reader says so in ``metadata["missing"]``).
OPTIONAL: tuple[str, ...] = ("v", "delta")
#: Fewest samples a trial may have.
MIN_SAMPLES = 10
#: Signals that must change over a trial (the speed may be constant).
MUST_VARY: tuple[str, ...] = ("r", "psi", "delta_cmd")


@dataclass(frozen=True)
class Trial:
    """One trial.

    Attributes
    ----------
    name : str
        Trial name (file stem, or ``<run id>/<scenario>``).
    frame : pandas.DataFrame
        The columns of the module table, one row per sample.
    metadata : dict
        ``source`` (path), ``format`` (``ros2``, ``csv``, ``toolbox``),
        ``frames`` (how the source's frames were read), ``origin``
        (column -> where it came from), ``missing`` (optional columns absent),
        ``dt`` (median sample spacing, s) and whatever the source adds.
    """

    name: str
    frame: pd.DataFrame
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def t(self) -> np.ndarray:
        """Sample times, s, shape (N,)."""
        return self.frame["t"].to_numpy()

    @property
    def duration(self) -> float:
        """Length of the trial, s."""
        return float(self.t[-1] - self.t[0])

    @property
    def dt(self) -> float:
        """Median sample spacing, s."""
        return float(np.median(np.diff(self.t)))

    def has(self, column: str) -> bool:
        """True when the trial has ``column``."""
        return column in self.frame.columns

    def signal(self, column: str) -> np.ndarray:
        """One column as a float array, shape (N,)."""
        return self.frame[column].to_numpy(dtype=float)

    def speed_range(self) -> tuple[float, float]:
        """Lowest and highest measured surge speed, m/s."""
        u = self.signal("u")
        return float(u.min()), float(u.max())

    def window(self, start: float, end: float) -> Trial:
        """The samples with ``start <= t < end`` (s), times kept."""
        keep = (self.frame["t"] >= start) & (self.frame["t"] < end)
        return Trial(self.name, self.frame.loc[keep].reset_index(drop=True), dict(self.metadata))

    def summary(self) -> dict[str, Any]:
        """Name, source, samples, duration, rate, speed range, columns."""
        lo, hi = self.speed_range()
        return {
            "name": self.name,
            "source": self.metadata.get("source"),
            "format": self.metadata.get("format"),
            "samples": len(self.frame),
            "duration_s": self.duration,
            "dt_s": self.dt,
            "speed_range_m_s": [lo, hi],
            "columns": list(self.frame.columns),
        }


def check_trials(trials: Any, owner: str) -> list[Trial]:
    """``trials`` as a list of at least one :class:`Trial` (what
    :func:`~toolbox.trials.load_trials` returns); a one-line :class:`ConfigError`
    naming ``owner`` otherwise (a file name, a frame, nothing).

    A trial built by hand (``Trial(name, frame)``) passes the checks of a loaded one
    (:func:`check_frame`, increasing time stamps) here, so that a NaN, a missing
    column or stamps out of order are named before any fit.
    """
    items = list(trials) if isinstance(trials, (list, tuple)) else None
    if not items or not all(isinstance(t, Trial) for t in items):
        raise ConfigError(
            f"{owner}: trials = {trials!r:.40} must be a list of at least one Trial "
            "(toolbox.trials.load_trials(paths))"
        )
    for trial in items:
        where = f"{owner}: trial {trial.name}"
        if not isinstance(trial.frame, pd.DataFrame):
            raise ConfigError(f"{where}: frame = {trial.frame!r:.40} must be a pandas DataFrame")
        check_frame(trial.frame, where, trial.metadata.get("origin", {}))
        check_stamps(trial.signal("t"), f"{where}: column t", math.inf)
    return items


def check_stamps(t: np.ndarray, where: str, gap_factor: float) -> None:
    """Time stamps ``t`` (s) strictly increasing and without gaps.

    A gap is a spacing above ``gap_factor`` x the median spacing. Errors name
    ``where`` (file and topic or column), the sample and its time.
    """
    if t.size < 2:
        raise ConfigError(f"{where}: {t.size} sample(s); a trial needs at least {MIN_SAMPLES}")
    if not np.all(np.isfinite(t)):
        i = int(np.flatnonzero(~np.isfinite(t))[0])
        raise ConfigError(f"{where}: time stamp {i} is not finite")
    step = np.diff(t)
    bad = np.flatnonzero(step <= 0.0)
    if bad.size:
        i = int(bad[0]) + 1
        raise ConfigError(
            f"{where}: time stamps not increasing at sample {i} "
            f"(t = {t[i] - t[0]:.6g} s after {t[i - 1] - t[0]:.6g} s)"
        )
    median = float(np.median(step))
    gaps = np.flatnonzero(step > gap_factor * median)
    if gaps.size:
        i = int(gaps[0])
        raise ConfigError(
            f"{where}: gap of {step[i]:.6g} s at t = {t[i] - t[0]:.6g} s "
            f"(median spacing {median:.6g} s; gap_factor {gap_factor:g})"
        )


def check_frame(frame: pd.DataFrame, where: str, origin: Mapping[str, str]) -> None:
    """The checks of every trial frame (required columns, length, NaN, constant signals).

    ``origin`` names each column's source (``/nav/odometry twist.twist.angular.z``
    or ``column r_rad_s``) for the messages.
    """
    missing = [c for c in REQUIRED if c not in frame.columns]
    if missing:
        raise ConfigError(f"{where}: no {missing[0]} signal")
    if len(frame) < MIN_SAMPLES:
        raise ConfigError(
            f"{where}: empty trial ({len(frame)} samples; at least {MIN_SAMPLES} needed)"
        )
    for col in frame.columns:
        try:
            values = frame[col].to_numpy(dtype=float)
        except (TypeError, ValueError):
            raise ConfigError(f"{where}: {origin.get(col, col)} ({col}) is not numeric") from None
        bad = ~np.isfinite(values)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ConfigError(
                f"{where}: {origin.get(col, col)} ({col}) has {int(bad.sum())} NaN or "
                f"infinite value(s), the first at t = {frame['t'].iloc[i]:.6g} s"
            )
    for col in MUST_VARY:
        values = frame[col].to_numpy(dtype=float)
        if np.ptp(values) == 0.0:
            raise ConfigError(
                f"{where}: {origin.get(col, col)} ({col}) is constant at {float(values[0]):g} "
                "over the whole trial (no excitation, or a dead sensor)"
            )


def check_range(values: np.ndarray, limit: float, where: str, hint: str) -> None:
    """Plausibility of a converted signal: ``|values| <= limit`` (SI), else a unit hint.

    Non-finite values are left to :func:`check_frame`, which names them as such (an
    infinite sample is a bad sample, not a unit).
    """
    finite = values[np.isfinite(values)]
    peak = float(np.max(np.abs(finite))) if finite.size else 0.0
    if peak > limit:
        raise ConfigError(f"{where}: |value| reaches {peak:.6g}, above {limit:g} ({hint})")


#: Heading change (rad) below which the heading and yaw rate are not compared.
MIN_TURN = np.radians(5.0)


def check_heading_rate(frame: pd.DataFrame, where: str, origin: Mapping[str, str]) -> None:
    """Heading and yaw rate agree: ``psi - psi(0)`` against the integral of ``r``.

    The least-squares slope ``k`` of one on the other is near 1 for a consistent
    log; near -1 the frames are mixed (ENU heading with FRD rates, or the
    reverse), near 57 or 1/57 one of them is in degrees. Skipped when the
    vehicle turns less than :data:`MIN_TURN`.
    """
    t, r, psi = (frame[c].to_numpy(dtype=float) for c in ("t", "r", "psi"))
    turned = np.concatenate([[0.0], np.cumsum(0.5 * (r[1:] + r[:-1]) * np.diff(t))])
    if np.ptp(turned) < MIN_TURN and np.ptp(psi) < MIN_TURN:
        return
    change = psi - psi[0]
    k = float(turned @ change / max(turned @ turned, 1e-300))
    if 0.75 <= k <= 1.33:
        return
    what = (
        "they turn in opposite senses: check world_frame and body_frame"
        if -1.33 <= k <= -0.75
        else f"or is the time {origin.get('t', 't')} in ms (median spacing "
        f"{float(np.median(np.diff(t))):.6g} s)?"
        if 0.75e-3 <= abs(k) <= 1.33e-3
        else "is one of them in degrees?"
        if abs(k) > 20.0 or abs(k) < 0.05
        else "check their units, signs and frames"
    )
    raise ConfigError(
        f"{where}: heading {origin.get('psi', 'psi')} and yaw rate {origin.get('r', 'r')} "
        f"disagree (heading change = {k:.3g} x integrated yaw rate; {what})"
    )


#: Plausible peaks of each signal in SI units, and what a larger one suggests.
PLAUSIBLE: dict[str, tuple[float, str]] = {
    "u": (15.0, "m/s expected: is the unit cm/s or knot?"),
    "v": (15.0, "m/s expected: is the unit cm/s or knot?"),
    "r": (5.0, "rad/s expected: is the unit deg/s?"),
    "delta_cmd": (1.6, "rad expected: is the unit deg?"),
    "delta": (1.6, "rad expected: is the unit deg?"),
}


def finish_frame(
    columns: Mapping[str, np.ndarray],
    name: str,
    where: str,
    origin: Mapping[str, str],
    metadata: Mapping[str, Any],
) -> Trial:
    """The :class:`Trial` of converted SI columns: unit plausibility, unwrap, checks.

    ``columns`` holds ``t`` (s, any origin) and the signals; ``psi`` is unwrapped
    here and ``t`` shifted to start at 0.
    """
    data = dict(columns)
    for col, (limit, hint) in PLAUSIBLE.items():
        if col in data:
            check_range(np.asarray(data[col]), limit, f"{where}: {origin.get(col, col)}", hint)
    if "psi" in data:
        psi = np.asarray(data["psi"], dtype=float)
        if np.all(np.isfinite(psi)):
            data["psi"] = np.unwrap(psi)
    t = np.asarray(data["t"], dtype=float)
    data["t"] = t - t[0] if t.size else t
    order = [c for c in (*REQUIRED[:2], "v", *REQUIRED[2:], "delta") if c in data]
    order += [c for c in data if c not in order]
    frame = pd.DataFrame({c: np.asarray(data[c], dtype=float) for c in order})
    check_frame(frame, where, origin)
    check_heading_rate(frame, where, origin)
    meta = dict(metadata)
    meta.setdefault("missing", [c for c in OPTIONAL if c not in frame.columns])
    meta["origin"] = dict(origin)
    meta["dt"] = float(np.median(np.diff(frame["t"].to_numpy())))
    return Trial(name, frame, meta)
