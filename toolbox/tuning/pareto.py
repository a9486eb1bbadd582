"""Trade-off curve of tracking against rudder effort by an epsilon-constraint sweep.

What ``sosmc pareto`` does, for notebooks and scripts::

    from toolbox.profiles import load_profile
    from toolbox.tuning.pareto import pareto
    res = pareto(load_profile("engineering"), points=6, budget=400, seed=0)
    res.to_dict()["non_dominated"], res.front()    # indices, the front's points
    res.plot("pareto.png")

The two objectives, both minimised, of a design (gains) are

- the tuning cost ``J`` (:mod:`toolbox.tuning.objective`: mean RMSE over the set
  points plus ``rho`` TV rate, aggregated over the ``[robust]`` members by the
  profile's rule), deg;
- the rudder effort ``E`` = the RMS rudder rate ``rudder_rate_rms_deg_s``, deg/s,
  the **worst** over every scenario x plant (as the requirements take it: a
  design must hold on each set point and each plant).

The sweep runs ``points + 2`` tunings of ``budget`` FEs each (``budget`` is per
run; the sweep spends ``budget (points + 2)`` FEs and no other simulation), run
``k`` with its own seed ``SeedSequence(seed).generate_state(points + 2)[k]``:

- run 0, ``min_cost``: minimise ``J`` (effort free), from scratch: exactly
  ``sosmc tune`` with that seed;
- runs 1 .. ``points``, ``eps``: minimise ``J`` subject to ``E <= eps``, the limit
  tightened from run to run (continuation), each set just before its run from
  the archive: ``eps = E_lo + (E_hi - E_lo) level / points``, level =
  ``points - 1`` .. 0, with ``E_lo`` the least effort of a design meeting the
  enforced requirements and ``E_hi`` the effort of the one of least ``J``
  (without such a design yet: the effort of run 0's winner);
- run ``points + 1``, ``min_effort``: minimise ``E``, the low-effort end.

Every run subject to the enforced ``[requirements]``: the effort limit adds
``max(0, E - eps) / eps`` (the normalised excess the requirements use) to their
total violation, and the optimizer compares candidates by the feasibility rules
(:mod:`toolbox.optim.feasibility`); with the requirements only reported, the
effort limit is the only constraint.

**Warm start.** Every run but the first starts from the archive of all designs the
runs before it evaluated (:mod:`toolbox.tuning.sweep`): its initial population
is the archive's best distinct designs by that run's own rules (feasible by its
objective, then the least violating), topped up at random while the archive is
smaller. A sweep therefore keeps what it learnt: a run that did not reach the
feasible region hands its least violating designs on to the next, and an
``eps`` run starts from the best designs already under its limit.

**The front.** A point is ``feasible`` when it meets its run's constraint. The
non-dominated set is taken over the feasible winners and, with ``candidates``
(the default), over every evaluated design that meets the enforced requirements
(whatever run found it: any such design is a valid point of the trade-off).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from toolbox.config import Config
from toolbox.config_io import require_int
from toolbox.control.gains import gains_to_dict
from toolbox.errors import ConfigError
from toolbox.optim.registry import make_optimizer
from toolbox.resources import check_memory
from toolbox.tuning.objective import TuningObjective
from toolbox.tuning.pareto_result import EFFORT, ParetoPoint, ParetoResult, non_dominated, select
from toolbox.tuning.run import check_tuning, resolve
from toolbox.tuning.size import check_size
from toolbox.tuning.sweep import Logged, effort_span, eps_violation, sweep_objective, warm_start

__all__ = ["ParetoPoint", "ParetoResult", "eps_violation", "pareto"]

#: Fewest points of a sweep.
MIN_POINTS = 2


def run_seeds(seed: int, runs: int) -> list[int]:
    """The optimizer seed of each run of a sweep, derived from ``seed``."""
    return [int(s) for s in np.random.SeedSequence(seed).generate_state(runs)]


def effort_grid(lo: float, hi: float, points: int) -> list[float]:
    """``eps_k = lo + (hi - lo) k / points``, k = 0 .. points - 1 (the top is run 0's);
    ``points`` times ``lo`` when ``hi == lo`` (also for ``inf``)."""
    if hi == lo:
        return [lo] * points
    return [lo + (hi - lo) * k / points for k in range(points)]


def check_sweep(cfg: Config, points: int) -> None:
    """Refuse a sweep of fewer than :data:`MIN_POINTS` points or runs below one population."""
    require_int("pareto", "points", points, MIN_POINTS)
    t = cfg.tuning
    if t.budget < t.population:
        raise ConfigError(
            f"budget = {t.budget} is too small: each run needs at least one population "
            f"({t.population} FEs)"
        )


def check_sweep_size(cfg: Config, base: TuningObjective, points: int) -> None:
    """Refuse up front a sweep that could not finish: its ``points + 2`` runs
    (:func:`~toolbox.tuning.size.check_size`) and its archive of every evaluated
    design (:class:`~toolbox.tuning.sweep.Logged`) in memory."""
    t, dim = cfg.tuning, len(base.space.bounds)
    optimizer = make_optimizer(t.optimizer, population=t.population)
    check_size(cfg, optimizer, dim, runs=points + 2)
    rows = float(points + 2) * t.budget
    what = f"the sweep's archive ({points + 2} runs x {t.budget} FEs)"
    check_memory(rows * Logged.row_bytes(dim, len(base.space.fixed)), what)


@dataclass(frozen=True)
class Run:
    """One run of the sweep: its index, kind, seed, effort limit and what it evaluated."""

    index: int
    kind: str
    seed: int
    eps: float
    log: Logged
    winner: int  # row of ``log`` the optimizer returned


class Sweep:
    """The runs of one sweep and their shared archive (mutable while it runs).

    Parameters
    ----------
    cfg : Config
        The resolved problem; ``[tuning]`` gives optimizer, budget, population.
    base : TuningObjective
        What :func:`~toolbox.tuning.run.check_tuning` built for it.
    seeds : list of int
        The optimizer seed of each run.
    """

    def __init__(self, cfg: Config, base: TuningObjective, seeds: list[int]) -> None:
        self.cfg, self.base, self.seeds = cfg, base, seeds
        self.optimizer = make_optimizer(cfg.tuning.optimizer, population=cfg.tuning.population)
        dim = len(base.space.bounds)
        self.warm = self.optimizer.initial_size(dim)
        self.runs: list[Run] = []
        self._dims = dim, len(base.space.fixed)

    def archive(self) -> Logged:
        """Every design evaluated so far, in evaluation order."""
        return Logged.concat([r.log for r in self.runs], *self._dims)

    def run(self, kind: str, eps: float = math.inf) -> Run:
        """Tune once with effort limit ``eps`` (``min_effort``: minimise the effort),
        warm-started from the archive; the run is appended to :attr:`runs`."""
        k, t, penalty = len(self.runs), self.cfg.tuning, self.base.settings.penalty
        minimise_effort = kind == "min_effort"
        x0 = warm_start(self.archive(), self.warm, eps, minimise_effort, penalty)
        log: list[Logged] = []
        obj = sweep_objective(self.base, log, eps=eps, minimise_effort=minimise_effort)
        res = self.optimizer.minimize(
            obj.evaluate,
            obj.space.bounds,
            t.budget,
            np.random.default_rng(self.seeds[k]),
            history_limit=t.history_limit,
            initial=x0 if len(x0) else None,
        )
        mine = Logged.concat(log, *self._dims)
        winner = int(np.flatnonzero((mine.x == res.x).all(axis=1))[0])
        self.runs.append(Run(k, kind, self.seeds[k], eps, mine, winner))
        return self.runs[-1]

    def point(self, run: Run, i: int, source: str) -> ParetoPoint:
        """Row ``i`` of ``run``'s log as a point; a winner is judged by its run's limit,
        a candidate by the enforced requirements alone."""
        s = run.log
        eps = run.eps if source == "winner" else math.inf
        violation = s.req_violation[i] + eps_violation(s.effort[i : i + 1], eps)[0]
        return ParetoPoint(
            run=run.index,
            kind=run.kind,
            source=source,
            seed=run.seed,
            eps=None if math.isinf(eps) else eps,
            cost=float(s.cost[i]),
            mean_rmse_deg=float(s.rmse[i]),
            effort=float(s.effort[i]),
            violation=float(violation),
            gains=gains_to_dict(self.base.loop.law, s.gains[i]),
        )

    def candidates(self) -> list[ParetoPoint]:
        """The evaluated designs meeting the enforced requirements (real cost, finite
        effort) that no other such design dominates, in evaluation order."""
        rows = [(r, i) for r in self.runs for i in range(len(r.log.cost))]
        a, penalty = self.archive(), self.base.settings.penalty
        ok = np.flatnonzero(a.real(penalty) & (a.req_violation == 0.0))
        front = ok[non_dominated(np.column_stack([a.effort[ok], a.cost[ok]]))]
        return [self.point(*rows[int(j)], "candidate") for j in front]


def pareto(
    cfg: Config,
    controller: str = "sosmc",
    optimizer: str | None = None,
    points: int = 6,
    budget: int | None = None,
    population: int | None = None,
    seed: int | None = None,
    candidates: bool = True,
    backend: str = "auto",
    threads: int | None = None,
) -> ParetoResult:
    """Trace ``J`` against the rudder effort by an epsilon-constraint sweep (module docstring).

    Parameters
    ----------
    cfg : Config
        The problem (a profile); ``[tuning]`` gives what the arguments leave None.
    controller : str
        The law to tune.
    optimizer, budget, population, seed
        Overrides of ``[tuning]``; ``budget`` is per run (``points + 2`` runs).
    points : int
        Effort limits of the sweep, >= 2.
    candidates : bool
        Offer every evaluated design that meets the enforced requirements to the
        non-dominated set (those on it are added to ``points``); False: the run
        winners alone.
    backend, threads
        As for :func:`~toolbox.tuning.run.tune`.

    Raises
    ------
    ConfigError
        Fewer than 2 points, a budget below one population, or a setting
        :func:`~toolbox.tuning.run.check_tuning` refuses; before anything runs.
    """
    cfg = resolve(cfg, optimizer=optimizer, budget=budget, population=population, seed=seed)
    check_sweep(cfg, points)
    if not isinstance(candidates, bool):
        raise ConfigError(f"pareto: candidates = {candidates!r:.40} must be True or False")
    base = check_tuning(cfg, controller, backend, threads)
    check_sweep_size(cfg, base, points)
    t, start = cfg.tuning, time.perf_counter()
    sweep = Sweep(cfg, base, run_seeds(t.seed, points + 2))
    first = sweep.run("min_cost")
    cost_end = float(first.log.effort[first.winner])
    grid: list[float] = []
    basis: list[str] = []
    for level in reversed(range(points)):
        span, why = effort_span(sweep.archive(), base.settings.penalty, cost_end)
        grid.append(effort_grid(*span, points)[level])
        basis.append(why)
        sweep.run("eps", grid[-1])
    sweep.run("min_effort")
    pts = [sweep.point(r, r.winner, "winner") for r in sweep.runs]
    pts, nd_idx = select(pts + sweep.candidates() if candidates else pts)
    r = cfg.robust
    settings = {
        "points": points,
        "runs": points + 2,
        "effort_metric": EFFORT,
        "effort_rule": "worst",
        "aggregate": r.aggregate if r.members else "nominal",
        "members": r.members,
        "requirements_mode": cfg.requirements.mode,
        "candidates": candidates,
        "warm_start": sweep.warm,
        "eps_basis": basis,
        "budget_rule": "per run",
        "run_seeds": sweep.seeds,
    }
    return ParetoResult(
        controller=base.loop.law.name,
        optimizer=t.optimizer,
        space=t.space,
        seed=t.seed,
        budget=t.budget,
        population=t.population,
        backend=base.backend,
        settings=settings,
        eps=tuple(grid),
        points=tuple(pts),
        non_dominated=nd_idx,
        evaluations=sum(len(r.log.cost) for r in sweep.runs),
        elapsed_s=time.perf_counter() - start,
    )
