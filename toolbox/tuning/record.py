"""Record a tuning run: convergence, every evaluation, the winner's traces."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from toolbox.control.gains import HasGains, gain_columns
from toolbox.optim.result import IterationInfo
from toolbox.recording.recorder import RunRecorder
from toolbox.sim.record import record_trajectories
from toolbox.sim.stacked import simulate_scenarios
from toolbox.tuning.result import TuningResult
from toolbox.tuning.space import SearchSpace

#: Scenario label of the optimizer topics.
TUNING_SCENARIO = "tuning"


#: Longest time, in seconds, batches stay buffered before they are written.
FLUSH_SECONDS = 1.0


class TuningLogger:
    """Callback that records ``/optimizer/iteration`` and ``/optimizer/evaluations``.

    Batches are buffered and written together, at most :data:`FLUSH_SECONDS`
    after they were evaluated (a write per batch cost about 10 ms, as much as a
    batch's evaluation on the paper profile), and when the run is closed however
    it ends (:meth:`~toolbox.recording.recorder.RunRecorder.before_close`), so an
    interrupted run keeps its history. ``/optimizer/evaluations`` has one field
    per gain of ``law``, named as the law names it (``lam``, ``mu1`` ..., ``kp``
    ...); a constrained run (enforced requirements) adds each candidate's total
    ``violation`` and its ``feasible`` flag. Times are wall-clock seconds since
    the logger was created, taken when each batch was evaluated.
    """

    def __init__(self, rec: RunRecorder, law: HasGains, space: SearchSpace) -> None:
        self.rec, self.law, self.space = rec, law, space
        self._start = time.perf_counter()
        self._last = self._start
        self._iterations: list[dict[str, Any]] = []
        self._evaluations: list[dict[str, Any]] = []
        rec.before_close(self.flush)

    def __call__(self, info: IterationInfo) -> None:
        now = time.perf_counter()
        t = now - self._start
        self._iterations.append(
            {
                "t": [t],
                "iteration": [info.iteration],
                "best": [info.best_cost],
                "mean": [info.batch_mean],
                "fes": [info.n_evaluations],
            }
        )
        gains = self.space.to_gains(np.asarray(info.candidates))
        b = gains.shape[0]
        first = info.n_evaluations - b
        self._evaluations.append(
            {
                "t": np.full(b, t),
                "fe": np.arange(first, first + b),
                **gain_columns(self.law, gains),
                "cost": np.asarray(info.costs),
                **violation_columns(info.violations),
            }
        )
        if now - self._last >= FLUSH_SECONDS:
            self.flush()

    def flush(self) -> None:
        """Write the buffered batches (one write per topic)."""
        self._last = time.perf_counter()
        for topic, batches in (
            ("/optimizer/iteration", self._iterations),
            ("/optimizer/evaluations", self._evaluations),
        ):
            if not batches:
                continue
            columns = {k: np.concatenate([np.asarray(b[k]) for b in batches]) for k in batches[0]}
            batches.clear()
            t = columns.pop("t")
            units = {s.name: s.unit for s in self.law.gain_specs}
            self.rec.write_signals(topic, TUNING_SCENARIO, t, columns, units)


def violation_columns(violations: np.ndarray | None) -> dict[str, np.ndarray]:
    """``violation`` (B,) and ``feasible`` (B,) of a constrained batch; none unconstrained."""
    if violations is None:
        return {}
    cv = np.asarray(violations, dtype=float)
    return {"violation": cv, "feasible": cv == 0.0}


def winner_metrics(res: TuningResult) -> dict[str, Any]:
    """Run metrics of a tuning run: ``cost``, ``mean_rmse_deg`` and ``gain_<name>`` per gain."""
    return {
        "cost": res.cost,
        "mean_rmse_deg": float(res.rmse_deg.mean()),
        **{f"gain_{k}": v for k, v in res.best.items()},
    }


def record_winner(rec: RunRecorder, res: TuningResult) -> list[Any]:
    """Re-simulate the best gains with full traces, record them and the headline metrics."""
    trajs = simulate_scenarios(res.loop, res.best_gains[None, :])
    record_trajectories(rec, trajs)
    rec.set_metrics(winner_metrics(res))
    return trajs
