"""Result, progress record and the bookkeeping shared by every optimizer.

The :class:`Recorder` is the single place where function evaluations (FEs) are
counted, non-finite costs are replaced by :data:`NONFINITE_PENALTY`, the best
point so far is tracked and the history is kept. The algorithms never see it;
:meth:`toolbox.optim.base.Optimizer.minimize` drives both.

One *iteration* in this module is one batch, i.e. one call of the objective.
An algorithm whose paper iteration holds several batches (SAR: social and
individual phase) therefore produces several history rows per paper iteration;
the ``phase`` label of each row tells them apart.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toolbox.optim.feasibility import check_violation, selection_key

#: Cost the optimizers see in place of a NaN or infinite cost. It is finite and
#: larger than any cost the project's objectives produce (the tuning objective is
#: an RMSE in degrees, the benchmark functions stay below 1e12 on their bounds).
#: Best-so-far tracking additionally never prefers a replaced cost over a finite
#: one, so a non-finite evaluation can only be "best" when every evaluation was
#: non-finite; the reported cost is then this penalty.
NONFINITE_PENALTY: float = 1.0e30

FloatArray = NDArray[np.float64]


def _frozen(a: NDArray) -> NDArray:
    """Return ``a`` marked read-only (results and callback data are not to be edited)."""
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class History:
    """Per-batch trace of a run; every array has one entry per batch, shape (n_batches,).

    Attributes
    ----------
    best : ndarray of float, shape (n_batches,)
        Best-so-far cost after the batch.
    mean : ndarray of float, shape (n_batches,)
        Mean cost of the batch (non-finite costs counted as the penalty).
    n_evaluations : ndarray of int, shape (n_batches,)
        Cumulative FEs after the batch.
    phase : tuple of str, length n_batches
        Which step of the algorithm proposed the batch (``"init"``, ``"social"``, ...).
    best_violation : ndarray of float, shape (n_batches,)
        Constraint violation of the best-so-far point after the batch (all 0 without
        constraints): under the feasibility rules the best-so-far cost of an
        infeasible point is not yet a cost of the constrained problem.
    """

    best: FloatArray
    mean: FloatArray
    n_evaluations: NDArray[np.int64]
    phase: tuple[str, ...]
    best_violation: FloatArray


@dataclass(frozen=True)
class OptimizeResult:
    """Outcome of :meth:`toolbox.optim.base.Optimizer.minimize`.

    Attributes
    ----------
    x : ndarray of float, shape (D,)
        Best point evaluated.
    cost : float
        Its cost; always finite (:data:`NONFINITE_PENALTY` only when no evaluation was finite).
    n_evaluations : int
        FEs used; equals the budget.
    optimizer : str
        Registry name of the optimizer (``"sar"``, ``"ga"``, ...).
    history : History
        One row per batch.
    candidates : ndarray of float, shape (n_kept, D)
        Every evaluated point, in evaluation order; a bounded run
        (``history_limit`` > 0, see :class:`Recorder`) keeps the first
        ``n_kept = min(n_evaluations, history_limit)``.
    costs : ndarray of float, shape (n_kept,)
        Their costs as the optimizer saw them (non-finite replaced by the penalty).
    nonfinite : ndarray of bool, shape (n_kept,)
        True where the objective returned NaN or +-inf.
    violation : float
        Total constraint violation of ``x`` (0: feasible; always 0 without constraints).
    violations : ndarray of float, shape (n_kept,), or None
        Violation of every evaluated point (zeros without constraints).
    """

    x: FloatArray
    cost: float
    n_evaluations: int
    optimizer: str
    history: History
    candidates: FloatArray
    costs: FloatArray
    nonfinite: NDArray[np.bool_]
    violation: float = 0.0
    violations: FloatArray | None = None

    @property
    def feasible(self) -> bool:
        """True when the best point meets every constraint (``violation == 0``)."""
        return self.violation == 0.0


@dataclass(frozen=True)
class IterationInfo:
    """What the optional ``callback`` receives after every batch.

    Attributes
    ----------
    optimizer : str
        Registry name of the optimizer.
    iteration : int
        Index of the batch, 0 for the initial population.
    phase : str
        Step of the algorithm that proposed the batch.
    n_evaluations : int
        Cumulative FEs after the batch.
    budget : int
        Total FE budget of the run.
    best_cost : float
        Best-so-far cost.
    best_x : ndarray of float, shape (D,)
        Best-so-far point.
    batch_mean : float
        Mean cost of the batch (penalty for non-finite costs).
    batch_best : float
        Lowest cost in the batch.
    n_nonfinite : int
        Number of non-finite costs in the batch.
    candidates : ndarray of float, shape (B, D)
        The batch (read-only).
    costs : ndarray of float, shape (B,)
        Its costs (non-finite replaced by the penalty; read-only).
    best_violation : float
        Constraint violation of the best-so-far point (0: feasible or unconstrained).
    violations : ndarray of float, shape (B,), or None
        Violations of the batch (None without constraints).
    """

    optimizer: str
    iteration: int
    phase: str
    n_evaluations: int
    budget: int
    best_cost: float
    best_x: FloatArray
    batch_mean: float
    batch_best: float
    n_nonfinite: int
    candidates: FloatArray
    costs: FloatArray
    best_violation: float = 0.0
    violations: FloatArray | None = None


#: Bytes a run keeps per kept candidate (point, cost, violation, flag; twice, as the
#: result concatenates them) and per batch (one row of the best-so-far curve).
CANDIDATE_BYTES, BATCH_BYTES = 2 * 8 * 2 + 2, 200


def history_bytes(budget: int, dim: int, history_limit: int, batch: int) -> float:
    """Memory a run of ``budget`` FEs in ``dim`` dimensions keeps, bytes (an estimate,
    with batches of ``batch`` candidates; ``history_limit`` 0 keeps every candidate)."""
    kept = budget if history_limit == 0 else min(budget, history_limit)
    return kept * (CANDIDATE_BYTES + 16.0 * dim) + BATCH_BYTES * budget / max(1, batch)


class Recorder:
    """Counts FEs, replaces non-finite costs, tracks the best point and keeps the history.

    Parameters
    ----------
    optimizer : str
        Registry name, copied into the result and the callback info.
    budget : int
        FE budget of the run.
    dim : int
        Problem dimension D.
    history_limit : int
        Candidate rows kept (points, costs, non-finite flags): the first
        ``history_limit`` evaluations; 0 keeps every one. The best point, the
        FE count and the per-batch :class:`History` (best-so-far curve) are always
        complete, and the search itself never depends on the limit.
    """

    def __init__(self, optimizer: str, budget: int, dim: int, history_limit: int = 0) -> None:
        self.optimizer = optimizer
        self.budget = budget
        self.history_limit = history_limit
        self.n_evaluations = 0
        self._kept = 0
        self._best_x = np.zeros(dim)
        self._best_cost = NONFINITE_PENALTY
        self._best_key = NONFINITE_PENALTY
        self._best_cv = 0.0
        self._best_finite = False
        self._X: list[FloatArray] = []
        self._f: list[FloatArray] = []
        self._bad: list[NDArray[np.bool_]] = []
        self._cv: list[FloatArray] = []
        self._rows: list[tuple[float, float, int, str, float]] = []

    @property
    def remaining(self) -> int:
        """FEs still available."""
        return self.budget - self.n_evaluations

    def record(
        self, phase: str, X: FloatArray, raw: FloatArray, cv: ArrayLike | None = None
    ) -> tuple[IterationInfo, FloatArray]:
        """Book one evaluated batch; its progress record and the algorithm's selection keys.

        Parameters
        ----------
        phase : str
            Label of the algorithm step.
        X : ndarray of float, shape (B, D)
            Evaluated candidates (already copied and read-only).
        raw : ndarray of float, shape (B,)
            Costs as returned by the objective, possibly non-finite.
        cv : array_like, shape (B,), optional
            Total constraint violations, >= 0 (None: unconstrained); see
            :mod:`toolbox.optim.feasibility`.

        Returns
        -------
        info : IterationInfo
            The record passed to the callback; its ``costs`` are the penalised costs.
        key : ndarray of float, shape (B,)
            What the algorithm compares (:func:`~toolbox.optim.feasibility.selection_key`;
            the penalised costs themselves without constraints).
        """
        bad = ~np.isfinite(raw)
        f = _frozen(np.where(bad, NONFINITE_PENALTY, raw))
        v = check_violation(cv, len(f))
        key = _frozen(selection_key(f, v, bad))
        self._update_best(X, f, key, bad if v is None else bad | ~np.isfinite(v), v)
        self.n_evaluations += len(f)
        self._keep(X, f, bad, np.zeros(len(f)) if v is None else v)
        mean = float(np.mean(f))
        self._rows.append((self._best_cost, mean, self.n_evaluations, phase, self._best_cv))
        return IterationInfo(
            optimizer=self.optimizer,
            iteration=len(self._rows) - 1,
            phase=phase,
            n_evaluations=self.n_evaluations,
            budget=self.budget,
            best_cost=self._best_cost,
            best_x=self._best_x.copy(),
            batch_mean=mean,
            batch_best=float(f.min()),
            n_nonfinite=int(bad.sum()),
            candidates=X,
            costs=f,
            best_violation=self._best_cv,
            violations=None if v is None else _frozen(v),
        ), key

    def _keep(self, X: FloatArray, f: FloatArray, bad: NDArray[np.bool_], cv: FloatArray) -> None:
        """Append the batch's candidate rows, up to ``history_limit`` in all."""
        room = len(f) if self.history_limit == 0 else self.history_limit - self._kept
        n = max(0, min(room, len(f)))
        if n:
            self._X.append(X[:n])
            self._f.append(f[:n])
            self._bad.append(bad[:n])
            self._cv.append(cv[:n])
            self._kept += n

    def _update_best(
        self,
        X: FloatArray,
        f: FloatArray,
        key: FloatArray,
        bad: NDArray[np.bool_],
        cv: FloatArray | None,
    ) -> None:
        """Strict improvement of the key; a finite evaluation always beats a non-finite one."""
        good = np.flatnonzero(~bad)
        if good.size:
            i = good[np.argmin(key[good])]
            if not self._best_finite or key[i] < self._best_key:
                self._best_x, self._best_cost, self._best_finite = X[i].copy(), float(f[i]), True
                self._best_key = float(key[i])
                self._best_cv = 0.0 if cv is None else float(cv[i])
        elif self.n_evaluations == 0:
            self._best_x = X[0].copy()
            self._best_cv = 0.0 if cv is None else float(cv[0])

    def result(self) -> OptimizeResult:
        """Freeze everything recorded so far into an :class:`OptimizeResult`."""
        best, mean, n_fe, phase, best_cv = zip(*self._rows, strict=True)
        dim = self._best_x.size
        history = History(
            best=_frozen(np.array(best)),
            mean=_frozen(np.array(mean)),
            n_evaluations=_frozen(np.array(n_fe, dtype=np.int64)),
            phase=tuple(phase),
            best_violation=_frozen(np.array(best_cv, dtype=float)),
        )
        return OptimizeResult(
            x=_frozen(self._best_x.copy()),
            cost=self._best_cost,
            n_evaluations=self.n_evaluations,
            optimizer=self.optimizer,
            history=history,
            candidates=_frozen(np.concatenate([np.empty((0, dim)), *self._X])),
            costs=_frozen(np.concatenate([np.empty(0), *self._f])),
            nonfinite=_frozen(np.concatenate([np.empty(0, dtype=bool), *self._bad])),
            violation=self._best_cv,
            violations=_frozen(np.concatenate([np.empty(0), *self._cv])),
        )
