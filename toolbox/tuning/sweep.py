"""One run of the trade-off sweep: its objective, and the archive of evaluated designs.

Every run of :func:`toolbox.tuning.pareto.pareto` optimises a
:class:`SweepObjective`: the tuning cost ``J`` or the rudder effort ``E``,
subject to the enforced ``[requirements]`` and an effort limit ``E <= eps``.
Each evaluation is logged as a :class:`Logged` batch; the logs of all runs form
the sweep's archive. Because ``J``, ``E`` and the requirement violation of a
design do not depend on the run, the archive can be re-ranked for any run's
settings (:meth:`Logged.scored`, the very scores that run's optimizer sees) to
warm-start the next run (:func:`warm_start`) and to read the feasible effort
range (:func:`effort_span`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toolbox.optim.feasibility import Scored, selection_key
from toolbox.optim.result import NONFINITE_PENALTY
from toolbox.tuning.objective import ScenarioCosts, TuningObjective
from toolbox.tuning.pareto_result import EFFORT
from toolbox.tuning.space import Array


def eps_violation(effort: Array, eps: float) -> Array:
    """``max(0, E - eps) / eps`` (``max(0, E)`` for ``eps = 0``, 0 for ``eps = inf``, ``inf``
    where ``E`` is not finite), shape (B,)."""
    if math.isinf(eps):
        return np.zeros(len(effort))
    with np.errstate(invalid="ignore"):
        excess = np.maximum(effort - eps, 0.0) / (eps if eps > 0.0 else 1.0)
    return np.where(np.isfinite(effort), excess, math.inf)


@dataclass(frozen=True)
class Logged:
    """Evaluated designs: search points ``x`` (N, D), gains (N, G), ``J``, effort,
    mean RMSE and the violation of the enforced requirements alone (each (N,)).

    ``constrained`` tells whether requirements are enforced (else
    ``req_violation`` is all zero and a run without effort limit is unconstrained).
    """

    x: Array
    gains: Array
    cost: Array
    effort: Array
    rmse: Array
    req_violation: Array
    constrained: bool

    @staticmethod
    def row_bytes(dim: int, n_gains: int) -> float:
        """Memory of one evaluated design in an archive, bytes (twice its floats: the
        archive is concatenated anew before every run)."""
        return 2 * 8.0 * (dim + n_gains + 4)

    @classmethod
    def concat(cls, logs: Sequence[Logged], dim: int, n_gains: int) -> Logged:
        """The batches ``logs`` as one archive (empty arrays of width ``dim``, ``n_gains``
        when there is none)."""
        e = np.empty(0)  # one array for the four (N,) fields
        empty = cls(np.empty((0, dim)), np.empty((0, n_gains)), e, e, e, e, constrained=False)
        parts = [empty, *logs]
        arrays = {
            f.name: np.concatenate([getattr(p, f.name) for p in parts])
            for f in fields(cls)
            if f.name != "constrained"
        }
        return cls(**arrays, constrained=any(p.constrained for p in logs))

    def real(self, penalty: float) -> NDArray[np.bool_]:
        """Designs simulated to a real cost and a finite effort, (N,) bool."""
        return (self.cost < penalty) & np.isfinite(self.effort)

    def scored(self, eps: float, minimise_effort: bool, penalty: float) -> Scored:
        """What a run with effort limit ``eps`` minimising ``J`` (or ``E``) sees.

        Returns ``Scored(cost, violation)`` with ``violation`` None when that run
        is unconstrained (no enforced requirement, no effort limit), so such a run
        is exactly a plain tuning run.
        """
        cv = None
        if self.constrained or not math.isinf(eps):
            cv = self.req_violation + eps_violation(self.effort, eps)
        if not minimise_effort:
            return Scored(self.cost, cv)
        return Scored(np.where(self.real(penalty), self.effort, penalty), cv)


@dataclass(frozen=True)
class SweepObjective(TuningObjective):
    """The tuning objective of one sweep run: cost ``J`` or the effort, the effort limit
    ``eps`` added to the requirement constraint, every evaluation appended to ``log``."""

    eps: float = math.inf
    minimise_effort: bool = False
    log: list[Logged] = field(default_factory=list, compare=False)

    def effort(self, c: ScenarioCosts) -> Array:
        """Worst RMS rudder rate over the scenarios x plants (B,), deg/s."""
        return np.max([m[EFFORT] for m in self.case_metrics(c)], axis=0)

    def measure(self, X: Array) -> Logged:
        """``J``, effort, mean RMSE and requirement violation of search points (B, D)."""
        gains = self.space.to_gains(X)
        c = self.scenario_costs(gains)
        base = self.violation(c)
        req = np.zeros(len(gains)) if base is None else base
        rmse = self.scenario_rmse(c).mean(axis=0)
        x = np.array(X, dtype=float)
        effort = self.effort(c)
        return Logged(
            x, np.array(gains, dtype=float), self.combine(c), effort, rmse, req, base is not None
        )

    def evaluate(self, X: Array) -> Scored:
        """Costs and violations of candidates ``X`` (B, D), logged."""
        m = self.measure(X)
        self.log.append(m)
        return m.scored(self.eps, self.minimise_effort, self.settings.penalty)


def sweep_objective(base: TuningObjective, log: list[Logged], **options: Any) -> SweepObjective:
    """``base`` as a :class:`SweepObjective` logging into ``log``, with ``options``
    (``eps``, ``minimise_effort``)."""
    own = {f.name: getattr(base, f.name) for f in fields(TuningObjective)}
    return SweepObjective(**own, log=log, **options)


def ranking(archive: Logged, eps: float, minimise_effort: bool, penalty: float) -> NDArray[np.intp]:
    """Indices of ``archive`` from best to worst by the feasibility rules of a run with
    these settings (feasible by cost, then infeasible by violation; ties keep the
    evaluation order), shape (N,)."""
    f, cv = archive.scored(eps, minimise_effort, penalty)
    assert cv is None or isinstance(cv, np.ndarray)  # Logged.scored's violations: an array
    raw = np.asarray(f, dtype=float)
    bad = ~np.isfinite(raw)
    key = selection_key(np.where(bad, NONFINITE_PENALTY, raw), cv, bad)
    return np.argsort(key, kind="stable")


def warm_start(
    archive: Logged, size: int, eps: float, minimise_effort: bool, penalty: float
) -> Array:
    """The ``size`` best distinct search points of ``archive`` for a run with these
    settings (:func:`ranking`), shape (<= size, D); fewer when the archive is smaller."""
    chosen: list[int] = []
    seen: set[bytes] = set()
    for i in ranking(archive, eps, minimise_effort, penalty):
        key = archive.x[i].tobytes()
        if key not in seen:
            seen.add(key)
            chosen.append(int(i))
        if len(chosen) == size:
            break
    return archive.x[chosen]


def feasible_range(archive: Logged, penalty: float) -> tuple[float, float] | None:
    """``(E_lo, E_hi)``: the least effort of a feasible design and the effort of the
    feasible design of least ``J`` (the first such in evaluation order); None when
    no design meets the enforced requirements."""
    ok = np.flatnonzero(archive.real(penalty) & (archive.req_violation == 0.0))
    if not ok.size:
        return None
    best = ok[np.argmin(archive.cost[ok])]
    return float(archive.effort[ok].min()), float(archive.effort[best])


def effort_span(
    archive: Logged, penalty: float, cost_end: float
) -> tuple[tuple[float, float], str]:
    """The effort range the next limit is taken in, and its basis.

    :func:`feasible_range` (basis ``"feasible"``) when a design of ``archive``
    meets the enforced requirements; else ``(cost_end, cost_end)``, the effort of
    the ``min_cost`` run's winner (basis ``"min_cost"``: while looking for the
    feasible region the limit stays at the cost end; ``inf`` if not finite).
    """
    span = feasible_range(archive, penalty)
    if span is not None:
        return span, "feasible"
    e = cost_end if math.isfinite(cost_end) else math.inf
    return (e, e), "min_cost"
