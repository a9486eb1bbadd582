"""Requirements checked on metric dicts: worst values, margins, violation, reasons.

::

    from toolbox.requirements import RequirementSettings, evaluate
    report = evaluate(RequirementSettings(), [res.metrics for res in results])
    report.met            # (R, B) bools
    report.violation      # (B,) >= 0, 0 iff every requirement is met
    report.to_list(0)     # [{"name", "value", "limit", "margin", "met"}, ...]

Each metric dict is one scenario x plant, ``{name: (B,) array}`` for B candidates,
as :func:`toolbox.sim.metrics.compute_metrics` (or the compiled kernel) gives it.

NaN, explicitly:

- ``overshoot_pct`` and ``settling_time_s`` are NaN in a scenario without a step
  (the command ends at the start heading, e.g. a sine; ``overshoot_pct`` is then
  NaN): the requirement does not apply to that scenario and the scenario is
  skipped. Where ``overshoot_pct`` is finite, a NaN ``settling_time_s`` means the
  response never settles into the band: the value is ``inf`` (not met).
- Any other NaN metric (a non-finite trace) cannot be measured: ``inf`` (not met).
- A requirement that applies to no scenario has the value NaN and is met, unless
  the report says the cases had to measure it (:func:`unmeasured_not_met`, as
  :func:`toolbox.trace_metrics` does for its one trace): then it is not met, its
  reason ``not measured``, and the violation is ``inf``.

The total violation of candidate b is ``sum over the active requirements (finite
limit) of max(0, value - limit) / limit``: dimensionless, each term the overshoot
of the limit as a share of it, ``inf`` when a value is ``inf``; 0 iff every
requirement is met.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toolbox.plant.model import SwayYawModel
from toolbox.plant.params import DisturbanceSettings
from toolbox.requirements.need import p2p_need
from toolbox.requirements.settings import REQUIREMENTS, RequirementSettings

Array = NDArray[np.float64]
#: Requirements whose metric exists only for a step (NaN without one).
STEP_REQUIREMENTS: tuple[str, ...] = ("overshoot_pct", "settling_time_s")
#: Metric that marks a scenario with a step (finite) or without one (NaN).
STEP_MARKER = "overshoot_pct"
#: Requirement from which ``p2p_basis = "excess"`` takes the plant's need.
P2P = "final_rudder_p2p_deg"


@dataclass(frozen=True)
class RequirementReport:
    """Requirements of B candidates, each the worst over the scenarios x plants.

    Attributes
    ----------
    names : tuple of str
        Requirement names (:data:`~toolbox.requirements.settings.REQUIREMENTS`), R of them.
    limit : ndarray, shape (R,)
        Upper limits (``inf`` = off).
    value : ndarray, shape (R, B)
        Worst (largest) value over the metric dicts; NaN where the requirement
        applies to none, ``inf`` where it could not be measured.
    worst : ndarray of int, shape (R, B)
        Index of the metric dict giving ``value`` (-1 where none applies).
    mode : str
        ``report`` or ``enforce`` (from the settings).
    p2p_basis : str
        What the ``final_rudder_p2p_deg`` value counts (``[requirements] p2p_basis``):
        ``total``, or ``excess`` (beyond the rudder's holding need); written into that
        row of :meth:`to_list` as ``basis``.
    unmeasured_fails : bool
        A requirement with a limit that applied to no case (:attr:`unmeasured`)
        counts as not met (:func:`unmeasured_not_met`); default: it is met.
    """

    names: tuple[str, ...]
    limit: Array
    value: Array
    worst: NDArray[np.int64]
    mode: str
    p2p_basis: str = "total"
    unmeasured_fails: bool = False

    @property
    def unmeasured(self) -> NDArray[np.bool_]:
        """Requirements counted as not met because no case measured them, shape (R, B):
        with :attr:`unmeasured_fails`, those with a limit whose value is NaN."""
        if not self.unmeasured_fails:
            return np.zeros(self.value.shape, dtype=bool)
        return np.isfinite(self.limit)[:, None] & np.isnan(self.value)

    @property
    def margin(self) -> Array:
        """``limit - value``, shape (R, B): positive when met with room (``inf`` for an
        off requirement, NaN where the requirement applies nowhere)."""
        off = np.isinf(self.limit)[:, None]
        with np.errstate(invalid="ignore"):
            gap = self.limit[:, None] - self.value
        return np.where(off & ~np.isnan(self.value), math.inf, gap)

    @property
    def met(self) -> NDArray[np.bool_]:
        """Requirement met, shape (R, B) (a requirement that applies nowhere is met,
        unless it is :attr:`unmeasured`)."""
        nowhere = np.isnan(self.value)
        if self.unmeasured_fails:
            nowhere = nowhere & ~self.unmeasured
        return nowhere | (self.value <= self.limit[:, None])

    @property
    def violation(self) -> Array:
        """Total normalised violation, shape (B,), >= 0 (see the module docstring)."""
        total = _violation(self.value, self.limit)
        if not self.unmeasured_fails:
            return total
        return np.where(self.unmeasured.any(axis=0), math.inf, total)

    @property
    def feasible(self) -> NDArray[np.bool_]:
        """Every requirement met, shape (B,)."""
        return np.asarray(self.met.all(axis=0), dtype=np.bool_)

    def to_list(self, b: int = 0) -> list[dict[str, Any]]:
        """Candidate ``b``: one ``{"name", "value", "limit", "margin", "met"}`` per
        requirement; the ``final_rudder_p2p_deg`` row also says its ``basis``."""
        margin, met = self.margin, self.met
        rows = [
            {
                "name": name,
                "value": float(self.value[r, b]),
                "limit": float(self.limit[r]),
                "margin": float(margin[r, b]),
                "met": bool(met[r, b]),
            }
            for r, name in enumerate(self.names)
        ]
        for row in rows:
            if row["name"] == P2P:
                row["basis"] = self.p2p_basis
        return rows


def evaluate(
    settings: RequirementSettings,
    metrics: Sequence[Mapping[str, NDArray[Any]]],
    plants: Sequence[int] | None = None,
    p2p_need: Sequence[float] | NDArray[Any] | None = None,
) -> RequirementReport:
    """Check the metric dicts (one per scenario x plant, each ``{name: (B,)}``).

    Parameters
    ----------
    settings : RequirementSettings
        Limits, ``plant_share``.
    metrics : sequence of dict
        One dict per case (scenario x plant x noise seed), each ``{name: (B,)}``.
    plants : sequence of int, optional
        The plant of each dict (any labels); default: one plant. With
        ``settings.plant_share < 1`` the report keeps, per candidate, the
        ``ceil(plant_share G)`` of the G plants with the smallest total violation
        (worst over their dicts; ties: the first plant) and takes every value as
        the worst over the kept plants' dicts (:func:`kept_plants`).
    p2p_need : sequence of float, or array of shape (N, B), optional
        Rudder peak-to-peak (deg) per dict that ``final_rudder_p2p_deg`` does not
        count (``p2p_basis = "excess"``, :func:`toolbox.requirements.need.p2p_need`):
        the value is the peak-to-peak minus it; (N, B) gives each dict a need per
        column (a certificate lays its plants along the batch axis). Default 0.

    Raises
    ------
    ValueError
        No metric dict, a requirement's metric missing, or shapes that differ.
    """
    if not metrics:
        raise ValueError("requirements: no metrics to evaluate (one dict per scenario x plant)")
    stacks = {name: _stack(metrics, name) for name in REQUIREMENTS}
    if p2p_need is not None:
        need = np.asarray(p2p_need, dtype=float)
        stacks[P2P] = stacks[P2P] - (need if need.ndim == 2 else need.reshape(-1, 1))
    has_step = ~np.isnan(stacks[STEP_MARKER])
    cases = {name: _applicable(name, stacks[name], has_step) for name in REQUIREMENTS}
    limits = np.array(settings.limits)
    if plants is not None and settings.plant_share < 1.0:
        keep = kept_plants(cases, limits, np.asarray(plants), settings.plant_share)
        cases = {name: (stack, keep & mask) for name, (stack, mask) in cases.items()}
    values, worst = zip(*(_worst(*cases[name]) for name in REQUIREMENTS), strict=True)
    return RequirementReport(
        REQUIREMENTS, limits, np.array(values), np.array(worst), settings.mode, settings.p2p_basis
    )


def evaluate_on_plant(
    settings: RequirementSettings,
    metrics: Sequence[Mapping[str, NDArray[Any]]],
    model: SwayYawModel,
    dist: DisturbanceSettings,
) -> RequirementReport:
    """:func:`evaluate` of metric dicts that all come from one plant ``model`` under
    the disturbance ``dist`` (e.g. the scenarios of ``sosmc simulate``)."""
    need = p2p_need(settings, model, dist)
    return evaluate(settings, metrics, None, [need] * len(metrics) if need else None)


def unmeasured_not_met(report: RequirementReport) -> RequirementReport:
    """``report`` with every requirement that has a limit but applied to no case (its
    value NaN: ``overshoot_pct`` and ``settling_time_s`` without a step) counted as not
    met, with the reason ``not measured``: for one trace, which then shows nothing of
    the step response the limit is about."""
    return replace(report, unmeasured_fails=True)


def kept_plants(
    cases: Mapping[str, tuple[Array, NDArray[np.bool_]]],
    limits: Array,
    plants: NDArray[Any],
    share: float,
) -> NDArray[np.bool_]:
    """Mask (N, B) of the dicts whose plant is among the ``ceil(share G)`` plants of
    smallest total violation, per candidate (``cases``: values and applicability per
    requirement, each (N, B); ``plants``: the plant of each of the N dicts)."""
    labels, group = np.unique(plants, return_inverse=True)
    per_plant = []
    for g in range(len(labels)):
        rows = group == g
        values = [_worst(stack[rows], mask[rows])[0] for stack, mask in cases.values()]
        per_plant.append(_violation(np.array(values), limits))
    order = np.argsort(np.array(per_plant), axis=0, kind="stable")  # (G, B)
    count = max(1, math.ceil(share * len(labels) - 1e-12))
    kept = np.zeros(order.shape, dtype=bool)
    np.put_along_axis(kept, order[:count], True, axis=0)
    return kept[group]


def _violation(value: Array, limit: Array) -> Array:
    """Total normalised violation (B,) of values (R, B) against limits (R,)."""
    active = np.isfinite(limit)
    lim = limit[active, None]
    excess = np.nan_to_num(value[active] - lim, nan=0.0, posinf=math.inf)
    return (np.maximum(excess, 0.0) / lim).sum(axis=0)


def _stack(metrics: Sequence[Mapping[str, NDArray[Any]]], name: str) -> Array:
    """The metric ``name`` of every dict, shape (M, B)."""
    try:
        rows = [np.asarray(m[name], dtype=float).reshape(-1) for m in metrics]
    except KeyError:
        raise ValueError(f"requirements: metric '{name}' missing from a metrics dict") from None
    if len({row.shape for row in rows}) != 1:
        raise ValueError(f"requirements: metric '{name}' has different batch sizes")
    return np.stack(rows)


def _applicable(name: str, stack: Array, has_step: NDArray[np.bool_]) -> tuple[Array, Any]:
    """Values with unmeasurable NaN as ``inf``, and the mask of applicable entries."""
    if name in STEP_REQUIREMENTS:
        return np.where(has_step & np.isnan(stack), math.inf, stack), has_step
    return np.where(np.isnan(stack), math.inf, stack), np.ones(stack.shape, dtype=bool)


def _worst(stack: Array, applicable: NDArray[np.bool_]) -> tuple[Array, NDArray[np.int64]]:
    """Largest applicable value per candidate (NaN where none) and its row (-1)."""
    masked = np.where(applicable, stack, -math.inf)
    index = masked.argmax(axis=0)
    none = ~applicable.any(axis=0)
    value = np.where(none, math.nan, masked.max(axis=0))
    return value, np.where(none, -1, index)


#: Per requirement: what it measures (``{w}``: the steady window, s), unit, display scale.
_WORDING: dict[str, tuple[str, str, float]] = {
    "overshoot_pct": ("overshoot", "%", 1.0),
    "settling_time_s": ("settling time", "s", 1.0),
    "final_max_abs_error_deg": ("max |heading error| in the last {w} s", "deg", 1.0),
    "final_rudder_p2p_deg": ("rudder peak-to-peak in the last {w} s", "deg", 1.0),
    "rudder_rate_rms_deg_s": ("RMS rudder rate", "deg/s", 1.0),
    "limit_fraction": ("time at the rudder's position or rate limit", "%", 100.0),
}


def reasons(
    report: RequirementReport,
    b: int = 0,
    steady_window_s: float = 10.0,
    labels: Sequence[str] | None = None,
) -> list[str]:
    """Plain sentences, one per requirement candidate ``b`` does not meet.

    E.g. ``"rudder peak-to-peak in the last 10 s is 9.8 deg > 2 deg (setpoint2)"``;
    ``labels`` name the metric dicts (scenarios) for the parenthesis.
    """
    out = []
    for r, name in enumerate(report.names):
        if report.met[r, b]:
            continue
        what, unit, scale = _WORDING[name]
        what = what.format(w=f"{steady_window_s:g}")
        if name == P2P and report.p2p_basis != "total":
            what += " beyond the holding need"
        if report.unmeasured_fails and report.unmeasured[r, b]:
            out.append(f"{what}: not measured (no step: the target is the start heading)")
            continue
        value, limit = report.value[r, b] * scale, report.limit[r] * scale
        where = "" if labels is None else f" ({labels[report.worst[r, b]]})"
        if math.isinf(value):
            state = "never settles into the band" if name == "settling_time_s" else "not finite"
            out.append(f"{what}: {state}{where}")
        else:
            out.append(f"{what} is {value:.3g} {unit} > {limit:.3g} {unit}{where}")
    return out


def summary(
    report: RequirementReport,
    b: int = 0,
    steady_window_s: float = 10.0,
    labels: Sequence[str] | None = None,
) -> dict[str, Any]:
    """The JSON block of candidate ``b``: ``requirements_mode``, ``requirements``
    (:meth:`RequirementReport.to_list`), ``deployable`` (every requirement met) and
    ``deployable_reasons`` (:func:`reasons`, empty when deployable)."""
    return {
        "requirements_mode": report.mode,
        "requirements": report.to_list(b),
        "deployable": bool(report.feasible[b]),
        "deployable_reasons": reasons(report, b, steady_window_s, labels),
    }


def rows_violation(rows: Sequence[Mapping[str, Any]]) -> float:
    """Total normalised violation (the module docstring's sum) of one candidate's
    :meth:`RequirementReport.to_list` rows, e.g. the ``requirements`` of a tuning
    result; a value of None (NaN written to JSON: applies nowhere) adds nothing."""
    value = np.array([[math.nan if r["value"] is None else float(r["value"])] for r in rows])
    limit = np.array([float(r["limit"]) for r in rows])
    return float(_violation(value, limit)[0])
