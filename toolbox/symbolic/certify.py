"""A certified upper bound of ``sup |f|`` over a box: interval branch and bound.

``Phi = sup |a_dot|`` over the operating envelope enters the eq. 15 conditions;
a sampled or locally optimised value is only a *lower* bound of the supremum.
:func:`certify_sup_abs` encloses ``f`` over sub-boxes with interval arithmetic
(:mod:`toolbox.symbolic.interval`) and bisects until the largest enclosure is
within ``tol`` of the best value found at a point::

    Phi_lower <= sup |f| <= Phi_upper,   certified when Phi_upper <= (1 + tol) Phi_lower

On each box the enclosure of ``f`` is the intersection of the natural interval
extension and, where ``f`` is smooth on the box, the mean-value form
``f(c) + sum_j G_j (X_j - c_j)`` with ``G`` the interval gradient. Where the
gradient of ``s f`` (s = +1 for the maximum of f, -1 for its minimum) has one
sign in a coordinate, the maximum lies on that face and the coordinate is
fixed there (the monotonicity test; :mod:`toolbox.symbolic.enclosure`). A box
whose kinked operations straddle their kink (``|v|``, ``sign(r)``) is split at
zero first. Otherwise a box is bisected along its widest side (relative to the
initial box) or, for boxes with many dimensions of unequal influence (the
uncertainty box of :mod:`toolbox.symbolic.box_report`), along the coordinate with
the largest contribution ``max |G_j| width_j`` to the mean-value form's width.
The same search bounds ``sup f`` or ``sup (-f) = -inf f`` alone (``signs``).

The search is best first, in batches: the ``batch`` boxes with the largest
bounds are bisected together and their halves enclosed in one replay of the
instruction lists on interval arrays
(:data:`~toolbox.symbolic.interval_float.FLOAT`, ``crival``).

Every box ever discarded has an enclosure below the incumbent, so the largest
enclosure left in the queue is a valid upper bound whenever the search stops,
also when it stops on ``max_boxes`` (then ``certified`` is False).
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from toolbox.symbolic.enclosure import Encloser, Enclosure
from toolbox.symbolic.interval import IntervalBackend
from toolbox.symbolic.interval_float import FLOAT

Array = NDArray[np.float64]


@dataclass(frozen=True)
class SupBound:
    """Result of :func:`certify_sup_abs`.

    Attributes
    ----------
    lower : float
        Largest ``|f|`` found at a point (a lower bound of the supremum).
    upper : float
        Certified upper bound of the supremum.
    certified : bool
        ``upper <= (1 + tol) * lower``.
    argmax : ndarray, shape (n,)
        The point where ``lower`` is attained.
    boxes : int
        Boxes enclosed.
    seconds : float
        Wall time, s.
    """

    lower: float
    upper: float
    certified: bool
    argmax: Array
    boxes: int
    seconds: float

    @property
    def gap(self) -> float:
        """Relative gap ``upper / lower - 1``."""
        return self.upper / self.lower - 1.0 if self.lower > 0 else float("inf")


#: Rules for the coordinate a box is bisected along (:func:`certify_sup_abs`).
SPLIT_RULES: tuple[str, ...] = ("widest", "contribution")


def _split(
    lo: Array, hi: Array, scale: Array, smooth: bool, contribution: Array | None
) -> tuple[int, float]:
    """Coordinate and cut: at zero for a kinked box that straddles it, else a half.

    The half is along the widest side relative to ``scale`` or, with
    ``contribution`` (finite entries), along the largest contribution to the
    enclosure's width.
    """
    width = (hi - lo) / scale
    if not smooth:
        crossing = np.flatnonzero((lo < 0) & (hi > 0))
        if crossing.size:
            j = int(crossing[np.argmax(width[crossing])])
            return j, 0.0
    if contribution is not None and np.all(np.isfinite(contribution)) and contribution.max() > 0:
        j = int(np.argmax(contribution))
    else:
        j = int(np.argmax(width))
    return j, 0.5 * (lo[j] + hi[j])


def _threshold(best: float, tol: float) -> float:
    """Bound below which a box cannot improve on ``best`` by more than ``tol`` (relative)."""
    return (1.0 + tol) * best if best >= 0.0 else (1.0 - tol) * best


def certify_sup_abs(
    expr: ca.SX,
    x: ca.SX,
    lo: Array,
    hi: Array,
    lower: float = -np.inf,
    argmax: Array | None = None,
    tol: float = 0.01,
    max_boxes: int = 20000,
    signs: tuple[float, ...] = (1.0, -1.0),
    split: str = "widest",
    optimal_centre: bool = False,
    batch: int = 512,
    backend: IntervalBackend = FLOAT,
) -> SupBound:
    """Certified bounds of ``sup |expr|`` for ``x`` in the box ``[lo, hi]``.

    Parameters
    ----------
    expr : casadi.SX
        Scalar expression of the symbols ``x``.
    x : casadi.SX
        Column of the ``n`` variables.
    lo, hi : ndarray, shape (n,)
        The box (``lo_i == hi_i`` fixes a variable).
    lower, argmax : float and ndarray, optional
        A known value ``|expr(argmax)| = lower`` (e.g. from a local optimiser), the
        starting incumbent.
    tol : float
        Relative gap at which the bound counts as certified.
    max_boxes : int
        Work limit; the bound stays valid but may be uncertified when it is hit.
    signs : tuple of float
        ``(1, -1)``: the supremum of ``|expr|``; ``(1,)``: of ``expr``; ``(-1,)``:
        of ``-expr`` (minus the infimum of ``expr``; the tolerance is then relative
        to ``|lower|``).
    split : {"widest", "contribution"}
        Bisect the widest side (relative to the box) or the coordinate with the
        largest contribution ``max |dexpr/dx_j| width_j`` to the enclosure's width
        (for boxes with many dimensions of unequal influence).
    optimal_centre : bool
        Centre the mean-value form at Baumann's optimal point instead of the
        box's midpoint (:func:`~toolbox.symbolic.enclosure.centre`).
    batch : int
        Boxes bisected per step: their ``2 batch`` halves are enclosed in one
        replay (the work of a box is shared by the batch; a larger batch may
        bisect a few boxes a one-at-a-time search would have discarded).
    backend : IntervalBackend
        :data:`~toolbox.symbolic.interval_float.FLOAT` (``crival`` interval arrays)
        or the slow reference :data:`~toolbox.symbolic.interval_float.MPMATH_ARRAYS`
        (every operation by ``mpmath.iv``).
    """
    if split not in SPLIT_RULES:
        raise ValueError(f"split = {split!r}: expected one of {SPLIT_RULES}")
    t0 = time.perf_counter()
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    enc = Encloser(expr, x, optimal_centre, backend)
    sign_of = np.array(signs, dtype=float)
    best_x = 0.5 * (lo + hi) if argmax is None else np.asarray(argmax, dtype=float)
    best = max(lower, float(np.max(sign_of * enc.values(best_x[None, :]))))
    scale = np.where(hi > lo, hi - lo, 1.0)
    by_contribution = split == "contribution"
    queue: list[tuple[float, int, float, Enclosure]] = []
    roots = enc.enclose(np.tile(lo, (len(signs), 1)), np.tile(hi, (len(signs), 1)), sign_of)
    for count, (sign, box) in enumerate(zip(signs, roots, strict=True)):
        queue.append((-box.bound, count, sign, box))
    count, pruned = len(signs), -np.inf  # pruned: the largest bound of a discarded box
    heapq.heapify(queue)
    while queue and -queue[0][0] > _threshold(best, tol) and count < max_boxes:
        room = max(1, min(batch, (max_boxes - count) // 2))
        taken: list[tuple[float, int, float, Enclosure]] = []
        while queue and -queue[0][0] > _threshold(best, tol) and len(taken) < room:
            taken.append(heapq.heappop(queue))
        signs_of_halves, enclosed = _bisect(enc, taken, scale, by_contribution)
        centres = np.array([0.5 * (part.lo + part.hi) for part in enclosed])
        values = np.max(np.outer(enc.values(centres), sign_of), axis=1)
        for s, part, centre, value in zip(signs_of_halves, enclosed, centres, values, strict=True):
            count += 1
            if value > best:
                best, best_x = float(value), centre
            if part.bound > _threshold(best, tol):
                heapq.heappush(queue, (-part.bound, count, float(s), part))
            else:
                pruned = max(pruned, part.bound)
    upper = max(-queue[0][0] if queue else -np.inf, pruned, best)
    certified = upper <= _threshold(best, tol)
    return SupBound(best, upper, certified, best_x, count, time.perf_counter() - t0)


def _bisect(
    enc: Encloser,
    taken: list[tuple[float, int, float, Enclosure]],
    scale: Array,
    by_contribution: bool,
) -> tuple[Array, list[Enclosure]]:
    """Both halves of every box taken from the queue (:func:`_split`), enclosed in one batch.

    Returns the sign of each half, shape (2 len(taken),), and their enclosures.
    """
    lows, highs = [], []
    for _, _, _, box in taken:
        l_, h_ = box.lo, box.hi
        j, cut = _split(l_, h_, scale, box.smooth, box.contribution if by_contribution else None)
        a1, b1, a2, b2 = l_.copy(), h_.copy(), l_.copy(), h_.copy()
        b1[j], a2[j] = cut, cut
        lows += [a1, a2]
        highs += [b1, b2]
    sign = np.repeat([t[2] for t in taken], 2)
    return sign, enc.enclose(np.array(lows), np.array(highs), sign)
