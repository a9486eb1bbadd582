"""Constraint handling by feasibility rules (Deb 2000), shared by every optimizer.

A constrained objective returns, per candidate, a cost ``f`` and a total
constraint violation ``cv >= 0`` (``cv == 0``: feasible). Deb's three rules
order two candidates ``a`` and ``b``:

1. a feasible candidate beats an infeasible one;
2. of two infeasible candidates, the one with the smaller ``cv`` wins;
3. of two feasible candidates, the one with the smaller ``f`` wins.

The algorithms never see ``cv``. What they receive in place of the costs is a
*selection key* (:func:`selection_key`), a float whose order is Deb's order:

``key = min(f, F_CAP)`` if ``cv == 0``, else ``key = K * max(cv, CV_FLOOR)``

with ``F_CAP`` = :data:`~toolbox.optim.result.NONFINITE_PENALTY` (``1e30``),
``K = 1e181`` and ``CV_FLOOR = 1e-150``, so every infeasible key is above
``K * CV_FLOOR = 1e31 > F_CAP``. Multiplying by a constant keeps the order of
the violations and their relative resolution (violations from 1e-150 to 1e127
stay apart; a violation below ``CV_FLOOR`` ranks with ``CV_FLOOR``; an infinite
violation, and with a constraint a non-finite cost, get the largest finite float;
a NaN violation is refused by :func:`check_violation`). Every comparison an algorithm makes
(``<``, ``argmin``, stable ``argsort``, tournaments, greedy acceptance, leader
choice) is therefore a comparison by the feasibility rules, and with no
constraint (``cv is None``) the key *is* the cost, so an unconstrained run is
unchanged bit for bit. Feasible costs above ``F_CAP`` tie at ``F_CAP``.

Two algorithms use the values, not only their order:

- ABC's onlooker roulette weighs a source by ``fit = 1 / (1 + key)``. A feasible
  source keeps Karaboga's fitness; an infeasible one weighs ``~1 / (K cv) < 1e-31``
  (a feasible source of cost 12 weighs 0.08), so onlookers visit infeasible
  sources in practice only while none is feasible, and then in proportion to
  ``1 / cv`` (the less violated, the more visited).
- The firefly's brightness enters only through the order (who attracts whom;
  attraction depends on distance alone), so it follows the rules exactly.

References
----------
K. Deb, "An efficient constraint handling method for genetic algorithms",
Computer Methods in Applied Mechanics and Engineering 186 (2000) 311-338.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toolbox.arrays import real_array
from toolbox.errors import ConfigError

FloatArray = NDArray[np.float64]

#: Feasible costs above this tie with it; equal to the cost the optimizers see for a
#: non-finite evaluation (:data:`toolbox.optim.result.NONFINITE_PENALTY`).
F_CAP: float = 1.0e30
#: Scale of the infeasible keys: ``K * CV_FLOOR > F_CAP``.
K: float = 1.0e181
#: Smallest violation told apart from a smaller positive one.
CV_FLOOR: float = 1.0e-150
#: Key of a non-finite violation (worse than every finite one).
CV_WORST: float = float(np.finfo(float).max)


class Scored(NamedTuple):
    """What a constrained batch objective returns: costs and total violations, each (B,).

    ``violation`` is ``>= 0`` (0: feasible) or None (unconstrained).
    """

    cost: ArrayLike
    violation: ArrayLike | None = None


def check_violation(cv: ArrayLike | None, batch: int) -> FloatArray | None:
    """Validated violations (B,), or None; ``+inf`` (a requirement that could not be
    measured, e.g. a response that never settles) is kept and ranks worst.

    Raises
    ------
    ConfigError
        Not real numbers, the wrong shape, a NaN (no order can place it: the
        constraint failed) or a negative violation.
    """
    if cv is None:
        return None
    v = np.array(real_array(cv, "constraint violations"))  # a copy: the recorder freezes it
    if v.shape != (batch,):
        raise ConfigError(
            f"constraint returned shape {v.shape} for {batch} candidates; expected ({batch},)"
        )
    if np.isnan(v).any():  # v < 0 is False for NaN: a NaN would pass as a violation
        raise ConfigError(
            f"constraint violation must be a number >= 0 (0 = feasible, inf = not measured), "
            f"got NaN for candidate {int(np.flatnonzero(np.isnan(v))[0])}"
        )
    if np.any(v < 0.0):
        raise ConfigError(f"constraint violation must be >= 0 (0 = feasible), got min {v.min()}")
    return v


def selection_key(
    f: FloatArray, cv: FloatArray | None, bad: NDArray[np.bool_] | None = None
) -> FloatArray:
    """The key the algorithms compare: ``f`` itself without constraints, else Deb's order.

    Parameters
    ----------
    f : ndarray of float, shape (B,)
        Finite costs (non-finite ones already replaced by the penalty).
    cv : ndarray of float, shape (B,), or None
        Total violations, >= 0 (NaN and inf rank worst).
    bad : ndarray of bool, shape (B,), optional
        Where the objective's cost was non-finite; with a constraint such a
        candidate ranks with a non-finite violation (worst).

    Returns
    -------
    ndarray of float, shape (B,)
    """
    if cv is None:
        return f
    finite = np.isfinite(cv) if bad is None else np.isfinite(cv) & ~bad
    infeasible = np.where(finite, K * np.maximum(np.where(finite, cv, 0.0), CV_FLOOR), CV_WORST)
    return np.where(finite & (cv == 0.0), np.minimum(f, F_CAP), infeasible)
