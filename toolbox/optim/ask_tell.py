"""Ask/tell: drive any optimizer from your own evaluation loop.

::

    run = SAR(population=20).start(bounds, budget=2000, rng=np.random.default_rng(0))
    while not run.done:
        X = run.ask()              # (B, D) candidates, read-only
        run.tell(my_costs(X))      # (B,) costs; NaN and inf are allowed
    res = run.result()             # OptimizeResult

With constraints, tell the total violation too, ``run.tell(f, cv)`` with ``cv``
of shape (B,), ``>= 0`` (0: feasible; ``inf`` ranks worst; NaN is refused):
candidates are then compared by Deb's feasibility rules
(:mod:`toolbox.optim.feasibility`), and ``res.violation`` is the best point's violation.
Without ``cv`` nothing changes.

:meth:`toolbox.optim.base.Optimizer.minimize` is exactly this loop, so both give
bit-identical results for the same seed. The batch that would overrun the budget
is cut to the remaining FEs; after it, :attr:`AskTell.done` is true.
"""

from __future__ import annotations

from collections.abc import Generator

import numpy as np
from numpy.typing import ArrayLike

from toolbox.arrays import real_array
from toolbox.errors import ConfigError
from toolbox.optim.result import FloatArray, IterationInfo, OptimizeResult, Recorder

#: What an algorithm yields: a phase label and a batch of candidates, shape (B, D).
Proposal = tuple[str, FloatArray]
#: The algorithm's generator: yields proposals, receives costs of shape (B,).
Search = Generator[Proposal, FloatArray, None]


class AskTell:
    """One optimisation run, advanced one batch at a time.

    Built by :meth:`toolbox.optim.base.Optimizer.start` (which validates bounds,
    budget and generator); not meant to be constructed directly.

    Parameters
    ----------
    search : generator
        The algorithm's generator (yields ``(phase, X)``, receives costs).
    recorder : Recorder
        FE counting, best-so-far and history of this run.
    dim : int
        Problem dimension D.
    """

    def __init__(self, search: Search, recorder: Recorder, dim: int) -> None:
        self._search, self._recorder, self._dim = search, recorder, dim
        self._phase = ""
        self._pending: FloatArray | None = None
        self._costs: FloatArray | None = None
        self._last: IterationInfo | None = None

    @property
    def done(self) -> bool:
        """True once the budget is spent."""
        return self._recorder.remaining == 0

    @property
    def n_evaluations(self) -> int:
        """FEs told so far."""
        return self._recorder.n_evaluations

    @property
    def last(self) -> IterationInfo | None:
        """Progress record of the last batch told (None before the first)."""
        return self._last

    def ask(self) -> FloatArray:
        """The next batch of candidates, shape (B, D), read-only.

        Asking again before telling returns the same batch.

        Raises
        ------
        RuntimeError
            When the budget is already spent.
        """
        if self.done:
            raise RuntimeError(f"{self._recorder.optimizer}: the budget is spent; call result()")
        if self._pending is None:
            if self._costs is None:
                self._phase, X = next(self._search)
            else:
                self._phase, X = self._search.send(self._costs)
            self._pending = _take(X, self._recorder.remaining, self._dim, self._recorder.optimizer)
        return self._pending

    def tell(self, costs: ArrayLike, cv: ArrayLike | None = None) -> IterationInfo:
        """Book the costs of the last asked batch, shape (B,); returns its progress record.

        Parameters
        ----------
        costs : array_like, shape (B,)
            Costs; NaN and inf are allowed (replaced by the penalty).
        cv : array_like, shape (B,), optional
            Total constraint violations, ``>= 0`` (0: feasible; ``inf``: not
            measured, ranks worst; NaN is refused); None: unconstrained.

        Raises
        ------
        ConfigError
            When no batch was asked, or ``costs`` or ``cv`` is not one real number
            per candidate, or a violation is NaN or negative (nothing is booked then).
        """
        X = self._pending
        if X is None:
            raise ConfigError(
                f"{self._recorder.optimizer}: tell() without a pending ask() (call ask() first)"
            )
        f = real_array(costs, f"{self._recorder.optimizer}: costs")
        if f.shape != (len(X),):
            raise ConfigError(
                f"objective returned shape {f.shape} for {len(X)} candidates; expected ({len(X)},)"
            )
        info, key = self._recorder.record(self._phase, X, f, cv)
        self._pending, self._costs, self._last = None, np.array(key), info
        if self.done:
            self._search.close()
        return info

    def result(self) -> OptimizeResult:
        """Everything told so far as an :class:`OptimizeResult` (best point, history, ...).

        Raises
        ------
        RuntimeError
            Before the first batch was told.
        """
        if self._last is None:
            raise RuntimeError(f"{self._recorder.optimizer}: no batch was told yet")
        return self._recorder.result()


def _take(X: FloatArray, remaining: int, dim: int, name: str) -> FloatArray:
    """Read-only copy of the first ``remaining`` rows of a proposed batch (the budget cut)."""
    X = np.array(X[:remaining], dtype=float)
    if X.ndim != 2 or X.shape[1] != dim or len(X) == 0:
        raise RuntimeError(f"{name} proposed a batch of shape {X.shape}; expected (B >= 1, {dim})")
    X.setflags(write=False)
    return X
