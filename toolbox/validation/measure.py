"""Metrics, holding need and requirement verdicts of recorded traces (any source).

The one measuring path of :func:`toolbox.validate` and :func:`toolbox.trace_metrics`:
:func:`toolbox.sim.metrics.compute_metrics` on a :class:`~toolbox.sim.trace.Trace`,
the holding need from the model (:func:`toolbox.requirements.holding_p2p`) or from
the data (:func:`toolbox.requirements.need.need_from_trace`), and
:func:`toolbox.requirements.evaluate` over the scenarios, as ``sosmc simulate`` does.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from toolbox.config import Config
from toolbox.errors import ConfigError
from toolbox.requirements import REQUIREMENTS, RequirementReport, evaluate, summary
from toolbox.requirements.need import LOWPASS_HZ, NEED_METHODS, need_from_trace
from toolbox.sim.metrics import compute_metrics
from toolbox.sim.trace import Trace

#: Where the holding need of a validation comes from.
NEED_SOURCES: tuple[str, ...] = ("data", "model")


@dataclass(frozen=True)
class NeedRule:
    """How the holding need of a trace is found.

    ``value`` (deg) when it is known (from a model); else estimated from the
    trace with ``method`` (``harmonic`` at ``omega`` rad/s, or ``lowpass`` at
    ``cutoff_hz``), see :func:`~toolbox.requirements.need.need_from_trace`.
    """

    value: float | None = None
    method: str = "harmonic"
    omega: float | None = None
    cutoff_hz: float = LOWPASS_HZ

    def __post_init__(self) -> None:
        if self.method not in NEED_METHODS:
            raise ConfigError(
                f"holding need: method = {self.method!r} (allowed: {', '.join(NEED_METHODS)})"
            )

    @property
    def source(self) -> str:
        """``model`` when the value is given, else ``data (<method>)``."""
        return "model" if self.value is not None else f"data ({self.method})"


def scenario_row(
    name: str,
    trace: Trace,
    cfg: Config,
    limits: tuple[float, float, float],
    need: NeedRule,
    diverged: bool = False,
) -> dict[str, Any]:
    """The row ``sosmc simulate`` gives a scenario, measured on ``trace`` (batch of one):
    ``name, command_deg, diverged``, every metric, ``holding_rudder_p2p_deg`` and
    ``final_rudder_p2p_excess_deg``."""
    metrics = compute_metrics(trace, cfg.metrics, *limits)
    holding = need.value
    if holding is None:
        omega = cfg.disturbance.omega if need.omega is None else need.omega
        est = need_from_trace(
            trace.t, trace.delta, cfg.metrics.steady_window, need.method, omega, need.cutoff_hz
        )
        holding = float(est.p2p_deg[0])
    row: dict[str, Any] = {"name": name, "command_deg": trace.command_deg, "diverged": diverged}
    row.update({k: float(v[0]) for k, v in metrics.items()})
    row["holding_rudder_p2p_deg"] = holding
    row["final_rudder_p2p_excess_deg"] = row["final_rudder_p2p_deg"] - holding
    return row


def requirement_report(cfg: Config, rows: Sequence[Mapping[str, Any]]) -> RequirementReport:
    """:func:`toolbox.requirements.evaluate` of the rows (one plant), the peak-to-peak
    counted beyond each row's holding need with ``p2p_basis = "excess"`` or
    ``"excess_exact"``."""
    dicts = [{n: np.array([row[n]], dtype=float) for n in REQUIREMENTS} for row in rows]
    needs = None
    if cfg.requirements.p2p_basis.startswith("excess"):
        needs = [_finite_or_zero(row["holding_rudder_p2p_deg"]) for row in rows]
    return evaluate(cfg.requirements, dicts, None, needs)


def requirement_block(cfg: Config, rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """``requirements_mode``, ``requirements``, ``deployable``, ``deployable_reasons``."""
    names = [row["name"] for row in rows]
    return summary(requirement_report(cfg, rows), 0, cfg.metrics.steady_window, names)


def scenario_rows_met(cfg: Config, rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The rows, each with ``requirements_met`` (every requirement met in that scenario)."""
    met = [bool(requirement_report(cfg, [row]).feasible[0]) for row in rows]
    return [{**row, "requirements_met": ok} for row, ok in zip(rows, met, strict=True)]


def _finite_or_zero(value: float) -> float:
    """A need that could not be estimated (a diverged run) counts as 0 (nothing excused)."""
    return value if math.isfinite(value) else 0.0
