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
fixed there (the monotonicity test). A box whose kinked operations straddle
their kink (``|v|``, ``sign(r)``) is split at zero first.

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

from toolbox.symbolic.interval import IntervalFunction, box_of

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


class _Problem:
    """``f``, its gradient and their interval forms, for boxes given as (lo, hi) arrays."""

    def __init__(self, expr: ca.SX, x: ca.SX) -> None:
        self.f = ca.Function("f", [x], [expr])
        grad = ca.densify(ca.jacobian(expr, x))
        self.F = IntervalFunction(self.f)
        self.G = IntervalFunction(ca.Function("g", [x], [grad]))

    def value(self, point: Array) -> float:
        return float(self.f(point))

    def enclose(self, lo: Array, hi: Array, sign: float) -> tuple[float, Array, Array]:
        """Upper bound of ``sign * f`` on the box, after the monotonicity reduction.

        Returns the bound and the (possibly reduced) box.
        """
        X = box_of(lo, hi)
        natural = self.F(X)
        if not natural.smooth:
            return _upper(natural.values[0], sign), lo, hi
        grad = self.G(X).values
        lo, hi = lo.copy(), hi.copy()
        for j, g in enumerate(grad):
            if lo[j] < hi[j] and sign * g.a > 0:
                lo[j] = hi[j]
            elif lo[j] < hi[j] and sign * g.b < 0:
                hi[j] = lo[j]
        X = box_of(lo, hi)
        c = 0.5 * (lo + hi)
        mean_value = self.F(box_of(c, c)).values[0]
        for j, g in enumerate(grad):
            if lo[j] < hi[j]:
                mean_value = mean_value + g * (X[j] - float(c[j]))
        bound = min(_upper(self.F(X).values[0], sign), _upper(mean_value, sign))
        return bound, lo, hi


def _upper(x: object, sign: float) -> float:
    """Upper end of ``sign * x`` as a float, rounded up."""
    end = x.b if sign > 0 else -x.a  # type: ignore[attr-defined]
    return float(end) if float(end) >= end else float(np.nextafter(float(end), np.inf))


def _split(lo: Array, hi: Array, scale: Array, smooth: bool) -> tuple[int, float]:
    """Coordinate and cut: at zero for a kinked box that straddles it, else the widest half."""
    width = (hi - lo) / scale
    if not smooth:
        crossing = np.flatnonzero((lo < 0) & (hi > 0))
        if crossing.size:
            j = int(crossing[np.argmax(width[crossing])])
            return j, 0.0
    j = int(np.argmax(width))
    return j, 0.5 * (lo[j] + hi[j])


def certify_sup_abs(
    expr: ca.SX,
    x: ca.SX,
    lo: Array,
    hi: Array,
    lower: float = 0.0,
    argmax: Array | None = None,
    tol: float = 0.01,
    max_boxes: int = 20000,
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
    """
    t0 = time.perf_counter()
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    prob = _Problem(expr, x)
    best_x = 0.5 * (lo + hi) if argmax is None else np.asarray(argmax, dtype=float)
    best = max(lower, abs(prob.value(best_x)))
    scale = np.where(hi > lo, hi - lo, 1.0)
    queue: list[tuple[float, int, float, Array, Array]] = []
    count, pruned = 0, 0.0  # pruned: the largest bound of a discarded box
    for sign in (1.0, -1.0):
        bound, l_, h_ = prob.enclose(lo, hi, sign)
        queue.append((-bound, count, sign, l_, h_))
        count += 1
    heapq.heapify(queue)
    while queue and -queue[0][0] > (1.0 + tol) * best and count < max_boxes:
        _, _, sign, l_, h_ = heapq.heappop(queue)
        smooth = prob.F(box_of(l_, h_)).smooth
        j, cut = _split(l_, h_, scale, smooth)
        for part_lo, part_hi in ((l_[j], cut), (cut, h_[j])):
            a, b = l_.copy(), h_.copy()
            a[j], b[j] = part_lo, part_hi
            bound, a, b = prob.enclose(a, b, sign)
            count += 1
            centre = 0.5 * (a + b)
            value = abs(prob.value(centre))
            if value > best:
                best, best_x = value, centre
            if bound > (1.0 + tol) * best:
                heapq.heappush(queue, (-bound, count, sign, a, b))
            else:
                pruned = max(pruned, bound)
    upper = max(-queue[0][0] if queue else 0.0, pruned, best)
    certified = upper <= (1.0 + tol) * best
    return SupBound(best, upper, certified, best_x, count, time.perf_counter() - t0)
