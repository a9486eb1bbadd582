"""Shared base of the optimizers: bounds, validation and the ask/tell driver.

An algorithm is a frozen dataclass whose fields are its settings (scikit-learn
style: the constructor stores and validates them, nothing else). It implements
one generator, :meth:`Optimizer._search`, that *yields* ``(phase, X)`` with a
whole batch ``X`` of shape (B, D) and *receives* the batch's costs, shape (B,),
already made finite. Everything else (FE counting, the budget cut, best-so-far,
history, penalty for non-finite costs, callback) lives in :meth:`Optimizer.minimize`
and :class:`toolbox.optim.result.Recorder`, so each algorithm file only holds its
update rules.

Budget rule: the initial population and every restart count. When a batch would
exceed the budget, only its first ``remaining`` candidates are evaluated and the
run stops, so ``n_evaluations == budget`` always.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toolbox.config_io import require_int, require_real
from toolbox.errors import ConfigError
from toolbox.optim.ask_tell import AskTell, Proposal, Search
from toolbox.optim.feasibility import Scored
from toolbox.optim.result import (
    FloatArray,
    IterationInfo,
    OptimizeResult,
    Recorder,
    history_bytes,
)
from toolbox.resources import check_memory

__all__ = [
    "AskTell", "Objective", "Optimizer", "Proposal", "Scored", "Search", "check_bounds",
    "require_int", "require_real",
]  # fmt: skip


#: Batch objective: candidates (B, D) -> costs (B,), or a :class:`Scored` with violations.
Objective = Callable[[FloatArray], "ArrayLike | Scored"]


def check_bounds(bounds: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Validate box bounds.

    Parameters
    ----------
    bounds : array_like, shape (D, 2)
        Row ``i`` is ``(low_i, high_i)``.

    Returns
    -------
    low, high : ndarray of float, shape (D,)

    Raises
    ------
    ConfigError
        Wrong shape, a non-finite value, or ``low_i >= high_i`` (the message names ``i``).
    """
    try:
        b = np.array(bounds, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"bounds: expected numbers of shape (D, 2), got {bounds!r}") from None
    if b.ndim != 2 or b.shape[1] != 2 or b.shape[0] < 1:
        raise ConfigError(f"bounds: expected shape (D, 2) with D >= 1, got {b.shape}")
    with np.errstate(over="ignore"):
        span_finite = np.isfinite(b[:, 1] - b[:, 0])
    for i, (low, high) in enumerate(b):
        if not (np.isfinite(low) and np.isfinite(high) and span_finite[i]):
            raise ConfigError(f"bounds[{i}] = ({low}, {high}): both and their span must be finite")
        if low >= high:
            raise ConfigError(f"bounds[{i}]: low {low} >= high {high}")
    return b[:, 0].copy(), b[:, 1].copy()


class SearchContext:
    """What an algorithm's generator may use: the box, the generator and the budget.

    Parameters
    ----------
    low, high : ndarray of float, shape (D,)
        Validated bounds.
    rng : numpy.random.Generator
        The run's only source of randomness.
    recorder : Recorder
        Read for :attr:`n_evaluations` (e.g. GWO's schedule of ``a``).
    initial : ndarray of float, shape (K, D), optional
        Points that take the place of the first ``K`` rows of the first
        :meth:`uniform` batch (the initial population); None: none.
    """

    def __init__(
        self,
        low: FloatArray,
        high: FloatArray,
        rng: np.random.Generator,
        recorder: Recorder,
        initial: FloatArray | None = None,
    ) -> None:
        self.low, self.high, self.rng = low, high, rng
        self.span = high - low
        self.dim = len(low)
        self.budget = recorder.budget
        self._recorder = recorder
        self._initial = initial

    @property
    def n_evaluations(self) -> int:
        """FEs spent before the batch being prepared."""
        return self._recorder.n_evaluations

    def uniform(self, n: int) -> FloatArray:
        """``n`` points drawn uniformly in the box, shape (n, D).

        The first call is the initial population: its first rows are the
        ``initial`` points, if any. The random block is drawn in full either
        way, so the generator's stream does not depend on them.
        """
        X = self.low + self.rng.random((n, self.dim)) * self.span
        if self._initial is not None:
            k = min(n, len(self._initial))
            X[:k], self._initial = self._initial[:k], None
        return X

    def clip(self, X: FloatArray) -> FloatArray:
        """Project onto the box (element-wise), same shape as ``X``."""
        return np.clip(X, self.low, self.high)


def check_initial(initial: ArrayLike, low: FloatArray, high: FloatArray) -> FloatArray:
    """Warm-start points as a (K, D) float array projected onto the box.

    Raises
    ------
    ConfigError
        Not of shape (K, D) or a non-finite value.
    """
    x0 = np.array(initial, dtype=float)
    if x0.ndim != 2 or x0.shape[1] != len(low) or not np.isfinite(x0).all():
        raise ConfigError(
            f"initial: expected finite points of shape (K, {len(low)}), got {x0.shape}"
        )
    return np.clip(x0, low, high)


def draw_other(rng: np.random.Generator, exclude: NDArray[np.intp], n: int) -> NDArray[np.intp]:
    """One uniform index in ``range(n)`` per entry of ``exclude``, never equal to it.

    Parameters
    ----------
    rng : numpy.random.Generator
    exclude : ndarray of int, shape (M,)
        Index to avoid, one per draw; each must lie in ``range(n)``.
    n : int
        Size of the index range (``n >= 2``).

    Returns
    -------
    ndarray of int, shape (M,)
    """
    r = rng.integers(0, n - 1, size=len(exclude))
    return r + (r >= exclude)


@dataclass(frozen=True)
class Optimizer:
    """Base of every optimizer. Subclasses declare their settings as dataclass fields.

    Attributes
    ----------
    name : str
        Registry / CLI name.
    min_population : int
        Smallest ``population`` the update rules work with.
    fe_accounting : str
        One sentence on how FEs are spent (copied into the generated docs).
    readings : tuple of str
        Where the source paper is ambiguous and which reading the code takes.

    All four are class attributes (``ClassVar``), not settings.
    """

    name: ClassVar[str] = "base"
    min_population: ClassVar[int] = 1
    fe_accounting: ClassVar[str] = ""
    readings: ClassVar[tuple[str, ...]] = ()

    def __post_init__(self) -> None:
        require_int(self.name, "population", getattr(self, "population", None), self.min_population)
        self._check()

    def _check(self) -> None:
        """Validate the algorithm's own settings (override; raise ConfigError)."""

    def params(self) -> dict[str, Any]:
        """The settings as a plain dict (field name -> value)."""
        return dataclasses.asdict(self)

    def initial_size(self, dim: int) -> int:
        """Size of the initial batch for dimension ``dim``; the budget must cover it."""
        return int(getattr(self, "population", 1))

    def _search(self, ctx: SearchContext) -> Search:
        """The algorithm: yield ``(phase, X)`` batches, receive their costs."""
        raise NotImplementedError

    def check_budget(self, budget: int, dim: int) -> None:
        """Raise a one-line ConfigError unless ``budget`` covers the initial batch in ``dim``."""
        require_int(self.name, "budget", budget, 1)
        init = self.initial_size(dim)
        if budget < init:
            raise ConfigError(
                f"{self.name}: budget = {budget} is below the initial population ({init})"
            )

    def check_run(self, budget: int, dim: int, history_limit: int = 0) -> None:
        """What :meth:`start` checks of a run before it begins: the budget covers the
        initial batch in ``dim`` dimensions and the history it keeps fits in memory
        (a one-line :class:`ConfigError` otherwise)."""
        require_int(self.name, "history_limit", history_limit, 0)
        self.check_budget(budget, dim)
        check_memory(
            history_bytes(budget, dim, history_limit, self.initial_size(dim)),
            f"{self.name}: budget = {budget} FEs (history_limit = {history_limit})",
        )

    def start(
        self,
        bounds: ArrayLike,
        budget: int,
        rng: np.random.Generator,
        history_limit: int = 0,
        initial: ArrayLike | None = None,
    ) -> AskTell:
        """Begin a run to drive with ``ask()``/``tell()`` (see :mod:`toolbox.optim.ask_tell`).

        Parameters are those of :meth:`minimize`; they are validated here.
        """
        low, high = check_bounds(bounds)
        if not isinstance(rng, np.random.Generator):
            raise ConfigError(
                f"{self.name}: rng = {type(rng).__name__} must be a numpy.random.Generator "
                "(numpy.random.default_rng(seed))"
            )
        self.check_run(budget, len(low), history_limit)
        x0 = None if initial is None else check_initial(initial, low, high)
        recorder = Recorder(self.name, int(budget), len(low), int(history_limit))
        ctx = SearchContext(low, high, rng, recorder, x0)
        return AskTell(self._search(ctx), recorder, len(low))

    def minimize(
        self,
        fun: Objective,
        bounds: ArrayLike,
        budget: int,
        rng: np.random.Generator,
        callback: Callable[[IterationInfo], Any] | None = None,
        history_limit: int = 0,
        initial: ArrayLike | None = None,
    ) -> OptimizeResult:
        """Minimise ``fun`` over the box with exactly ``budget`` function evaluations.

        Parameters
        ----------
        fun : callable
            Batch objective ``fun(X) -> f`` with ``X`` of shape (B, D) (read-only) and
            ``f`` of shape (B,). NaN and +-inf are allowed and replaced by the penalty.
            A constrained objective returns ``Scored(f, cv)`` with the total
            violations ``cv >= 0``, shape (B,): candidates are then compared by the
            feasibility rules (:mod:`toolbox.optim.feasibility`).
        bounds : array_like, shape (D, 2)
            ``(low, high)`` per dimension, ``low < high``.
        budget : int
            Total FEs, initial population and restarts included.
        rng : numpy.random.Generator
            Sole source of randomness; the same seed gives a bit-identical result.
        callback : callable, optional
            Called with an :class:`IterationInfo` after every batch.
        history_limit : int
            Evaluated candidates kept in the result (the first ones); 0 keeps all
            (see :class:`~toolbox.optim.result.Recorder`). The run is the same either way.
        initial : array_like, shape (K, D), optional
            Warm start: these points (projected onto the box) replace the first
            ``K`` random points of the initial population (rows beyond its size
            are ignored); they are evaluated and counted like the others. None
            (default): a plain run.

        Returns
        -------
        OptimizeResult
        """
        if not callable(fun):
            raise ConfigError(f"{self.name}: fun = {fun!r:.40} must be a callable objective")
        if callback is not None and not callable(callback):
            raise ConfigError(f"{self.name}: callback = {callback!r:.40} must be callable")
        run = self.start(bounds, budget, rng, history_limit, initial)
        while not run.done:
            out = fun(run.ask())
            info = run.tell(*out) if isinstance(out, Scored) else run.tell(out)
            if callback is not None:
                callback(info)
        return run.result()
