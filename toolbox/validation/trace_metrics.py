"""``toolbox.trace_metrics``: the metrics and requirement verdicts of any recorded trace.

::

    import pandas as pd, toolbox
    frame = pd.read_csv("run.csv")                  # t, psi, psi_d, delta (, delta_c)
    rep = toolbox.trace_metrics(frame, profile="engineering")
    rep.metrics["overshoot_pct"], rep.deployable
    rep.to_dict()                                   # row, need, requirements block

The input is a pandas frame or a mapping of arrays (columns found by the names
of :data:`ALIASES`, e.g. a trial log's ``t_s, psi_rad, delta_rad,
delta_cmd_rad``; ``columns=`` maps others), a trial (a
:class:`toolbox.trials.Trial`, or the path of a ROS 2 bag, CSV file or run that
:func:`toolbox.trials.load_trial` reads), a :class:`~toolbox.sim.trace.Trace`,
or one run of the simulators' :class:`~toolbox.sim.closed_loop.Trajectories`.
Headings are unwrapped (``numpy.unwrap``) before they are measured. The
metrics are :func:`toolbox.sim.metrics.compute_metrics` (times from the first
sample), the holding need is estimated from the rudder
(:func:`toolbox.requirements.need.need_from_trace`; default ``lowpass``: nothing
is known of the disturbance), the verdicts are :func:`toolbox.requirements.evaluate`
with the profile's ``[requirements]``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from toolbox.arrays import real_array
from toolbox.config import Config
from toolbox.config_io import require_finite
from toolbox.errors import ConfigError
from toolbox.profiles import load_profile
from toolbox.requirements import RequirementReport, summary
from toolbox.requirements.evaluate import unmeasured_not_met
from toolbox.requirements.need import LOWPASS_HZ
from toolbox.sim.closed_loop import Trajectories
from toolbox.sim.trace import Trace
from toolbox.validation.measure import (
    NeedRule,
    requirement_report,
    scenario_row,
)

if TYPE_CHECKING:
    import pandas as pd

#: Column names accepted for each signal, in the order they are looked for.
ALIASES: dict[str, tuple[str, ...]] = {
    "t": ("t", "t_s", "time", "time_s"),
    "psi": ("psi", "psi_rad", "heading"),
    "psi_d": ("psi_d", "psi_d_rad", "psi_ref"),
    "delta": ("delta", "delta_rad", "rudder"),
    "delta_c": ("delta_c", "delta_cmd", "delta_cmd_rad", "rudder_cmd"),
}


@dataclass(frozen=True)
class TraceReport:
    """Metrics and verdicts of one recorded trace.

    ``row``: the row ``sosmc simulate`` gives a scenario (every metric, the holding
    need and the excess peak-to-peak); ``holding_need``: where the need comes from;
    ``config``: the settings it was measured with.
    """

    row: dict[str, Any]
    holding_need: str
    config: Config

    @property
    def metrics(self) -> dict[str, Any]:
        """The row without its name (metric name -> value)."""
        return {k: v for k, v in self.row.items() if k != "name"}

    @property
    def requirements(self) -> RequirementReport:
        """The ``[requirements]`` of the trace (batch of one). A requirement with a
        limit that the trace cannot measure (``overshoot_pct``, ``settling_time_s`` of a
        trace without a step) is not met, its reason ``not measured``
        (:func:`toolbox.requirements.evaluate.unmeasured_not_met`)."""
        return unmeasured_not_met(requirement_report(self.config, [self.row]))

    @property
    def deployable(self) -> bool:
        """Every requirement met (measured and within its limit)."""
        return bool(self.requirements.feasible[0])

    def to_dict(self) -> dict[str, Any]:
        """``name``, ``metrics``, ``holding_need`` and the requirements block."""
        return {
            "name": self.row["name"],
            "metrics": self.metrics,
            "holding_need": self.holding_need,
            **summary(self.requirements, 0, self.config.metrics.steady_window, [self.row["name"]]),
        }

    def to_frame(self) -> pd.DataFrame:
        """One row (index ``name``), the metrics as columns."""
        import pandas as pd

        return pd.DataFrame([self.row]).set_index("name")


def trace_metrics(
    data: Any,
    profile: str | Config | None = None,
    *,
    config: str | None = None,
    columns: Mapping[str, str] | None = None,
    psi_d: Any = None,
    command_deg: float | None = None,
    need_method: str = "lowpass",
    omega: float | None = None,
    cutoff_hz: float = LOWPASS_HZ,
    name: str = "trace",
) -> TraceReport:
    """Measure one recorded trace (module docstring).

    Parameters
    ----------
    data : DataFrame, mapping, trial, path, Trace or Trajectories
        The trace: time (s, or the frame's index), heading, reference, rudder angle
        and, optionally, the rudder command (rad); a trial (or a trial file) has
        no reference: give ``psi_d``.
    profile, config : optional
        Where the metric settings, rudder limits and requirements come from
        (a profile name or file and a config laid over it, or a Config; default paper).
    columns : mapping, optional
        Signal -> column name, for names :data:`ALIASES` does not know.
    psi_d : array_like or float, optional
        The reference heading (rad) when the data has none (e.g. a trial log): one
        number, or one per sample. Refused when the data has a reference column or
        is a Trace.
    command_deg : float, optional
        The step's target, deg, finite (default: the last reference). A trace whose
        target is its start heading has no step: a step requirement with a limit is
        then not measured and not met (:attr:`TraceReport.requirements`).
    need_method, omega, cutoff_hz
        The holding-need estimate (:func:`toolbox.requirements.need.need_from_trace`);
        ``harmonic`` needs the disturbance's ``omega`` (rad/s).
    name : str
        The trace's label in reports.

    Raises
    ------
    ConfigError
        One line naming the culprit: a column or ``psi_d`` that is not real numbers,
        a signal whose length is not that of ``t``, a NaN or infinite sample, a
        ``command_deg`` that is not finite, ``psi_d`` given twice (argument and
        column), and the errors of :meth:`Trace.from_arrays` (the time grid).
    """
    if need_method == "harmonic" and omega is None:
        raise ConfigError("trace_metrics: need_method harmonic needs the disturbance's omega")
    rule = NeedRule(method=need_method, omega=omega, cutoff_hz=cutoff_hz)
    cfg = profile if isinstance(profile, Config) else load_profile(profile, config)
    trace = as_trace(data, columns, psi_d, command_deg)
    p = cfg.plant
    limits = (p.delta_max, p.rate_max, p.rudder_time_constant)
    return TraceReport(scenario_row(name, trace, cfg, limits, rule), rule.source, cfg)


def as_trace(
    data: Any,
    columns: Mapping[str, str] | None = None,
    psi_d: Any = None,
    command_deg: float | None = None,
) -> Trace:
    """A checked :class:`Trace` of one run from any of the inputs of :func:`trace_metrics`."""
    if isinstance(data, (str, os.PathLike)):
        from toolbox.trials import load_trial

        data = load_trial(data)
    if hasattr(data, "frame") and hasattr(data, "metadata"):  # a trial
        data = data.frame
    if isinstance(data, Trajectories):
        data = Trace.from_trajectories(data)
    if isinstance(data, Trace):
        given = [k for k, v in (("psi_d", psi_d), ("command_deg", command_deg)) if v is not None]
        if given:
            raise ConfigError(
                f"trace_metrics: {given[0]} given, but a Trace (or Trajectories) has its own "
                "reference and target; leave it out"
            )
        if data.psi.shape[0] != 1:
            raise ConfigError(
                f"trace_metrics: one run at a time, got a batch of {data.psi.shape[0]}"
            )
        return data
    if command_deg is not None:
        require_finite("trace_metrics", "command_deg", command_deg)
    signals = _signals(data, dict(columns or {}), psi_d)
    _check_lengths(signals)
    _check_finite(signals)
    psi = np.unwrap(np.asarray(signals["psi"], dtype=float))
    ref = np.asarray(signals["psi_d"], dtype=float)
    ref = np.unwrap(np.broadcast_to(ref, psi.shape)) if ref.ndim else np.full(psi.shape, ref)
    return Trace.from_arrays(
        signals["t"], psi, ref, signals["delta"], signals.get("delta_c"), command_deg
    )


def _check_lengths(signals: Mapping[str, Any]) -> None:
    """One sample of every signal per time sample (``psi_d`` may be one number): numpy
    would otherwise fail with a broadcast error (one line naming the signal and both
    lengths)."""
    t = np.asarray(signals["t"])
    if t.ndim != 1:
        raise ConfigError(f"trace_metrics: t has shape {t.shape}, expected one time per sample")
    for name, values in signals.items():
        x = np.asarray(values)
        if name == "psi_d" and x.ndim == 0:
            continue
        if x.shape != t.shape:
            got = f"{x.size} samples" if x.ndim == 1 else f"shape {x.shape}"
            one = " (or one number)" if name == "psi_d" else ""
            raise ConfigError(
                f"trace_metrics: {name} has {got}, t has {t.size}: give one value per time "
                f"sample{one}"
            )


def _real_column(values: Any, found: str, signal: str) -> Any:
    """A column as a float array (:func:`toolbox.arrays.real_array`): a string, bool or
    complex column is a one-line error naming it, not a numpy warning or cast."""
    what = f"trace_metrics: column {found!r} ({signal})"
    try:
        raw = np.asarray(values)
    except (TypeError, ValueError):
        raise ConfigError(f"{what} is not numeric") from None
    if raw.dtype.kind == "c":
        raise ConfigError(f"{what} holds complex numbers; the signals are real (s, rad)")
    try:
        return real_array(raw, what)
    except ConfigError:
        raise ConfigError(f"{what} is not numeric") from None


def _check_finite(signals: Mapping[str, Any]) -> None:
    """Every sample of a frame's signals finite: metrics of a NaN are NaN, and a
    requirement on them would read as met (one line naming the signal and its time)."""
    t = np.asarray(signals["t"], dtype=float)
    for name, values in signals.items():
        x = np.asarray(values, dtype=float)
        bad = ~np.isfinite(x)
        if bad.any():
            i = int(np.flatnonzero(bad.ravel())[0])
            when = f", the first at t = {t[i]:.6g} s" if x.shape == t.shape and i < t.size else ""
            raise ConfigError(
                f"trace_metrics: {name} has {int(bad.sum())} NaN or infinite value(s){when} "
                "(drop or fill them; a diverged run is measured from its Trajectories)"
            )


def _signals(data: Any, columns: dict[str, str], psi_d: Any) -> dict[str, Any]:
    """The signals of a frame or mapping, by :data:`ALIASES` or ``columns``."""
    index = getattr(data, "index", None)
    if not isinstance(data, Mapping) and not hasattr(data, "columns"):
        raise ConfigError(
            f"trace_metrics: expected a pandas frame, a mapping, a Trace or Trajectories, "
            f"got {type(data).__name__}"
        )
    keys = list(data.columns) if hasattr(data, "columns") else list(data)
    unknown = [k for k in columns if k not in ALIASES]
    if unknown:
        raise ConfigError(f"trace_metrics: columns: unknown signal {unknown[0]!r}")
    out: dict[str, Any] = {}
    for signal, names in ALIASES.items():
        wanted = (columns[signal],) if signal in columns else names
        found = next((n for n in wanted if n in keys), None)
        if found is not None:
            out[signal] = _real_column(data[found], found, signal)
        elif signal in columns:
            raise ConfigError(f"trace_metrics: column {columns[signal]!r} ({signal}) not found")
    if "t" not in out and index is not None and getattr(index, "name", None) in ALIASES["t"]:
        out["t"] = np.asarray(index, dtype=float)
    if psi_d is not None:
        if "psi_d" in out:
            own = columns.get("psi_d") or next(n for n in ALIASES["psi_d"] if n in keys)
            raise ConfigError(
                f"trace_metrics: psi_d given and the data has its own reference column "
                f"{own!r}; give one of them (drop the column, or leave psi_d out)"
            )
        out["psi_d"] = real_array(psi_d, "trace_metrics: psi_d")  # one, or one per sample
    for signal in ("t", "psi", "psi_d", "delta"):
        if signal not in out:
            raise ConfigError(
                f"trace_metrics: no {signal} column (looked for {', '.join(ALIASES[signal])}"
                f"{'; or give psi_d=' if signal == 'psi_d' else ''})"
            )
    return out
