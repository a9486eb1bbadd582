"""Upper bounds of ``s f`` on a batch of boxes: natural, monotone and mean-value forms.

For the branch and bound of :mod:`toolbox.symbolic.certify`. On each box
``[lo, hi]`` and sign ``s`` (+1 for the maximum of ``f``, -1 for its minimum)
:meth:`Encloser.enclose` returns an upper bound of ``s f``:

1. one replay of the program ``[f, grad f]`` (the gradient's instructions reuse
   those of ``f``) gives the natural enclosure ``F(X)`` and the interval gradient
   ``G(X)``; a box whose kinked operations straddle their kink stops here;
2. the monotonicity test: where ``s G_j`` has one sign, the maximum of ``s f``
   lies on one face and ``x_j`` is fixed there (the reduced box ``X'``);
3. the bound is the smaller of ``s F(X')`` and the mean-value form
   ``s (f(c) + sum_j G_j (X'_j - c_j))``, centred at the midpoint or at
   Baumann's optimal centre (:func:`centre`).

All boxes of a batch go through one replay of each program on the
:data:`~toolbox.symbolic.interval_float.FLOAT` backend (``crival`` interval arrays, one box
per element). A box reduced to a point is enclosed with ``mpmath.iv`` (directed
rounding, exact where the arithmetic is).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from toolbox.symbolic.interval import MPMATH, IntervalBackend, IntervalFunction
from toolbox.symbolic.interval_float import FLOAT

Array = NDArray[np.float64]


class Enclosure(NamedTuple):
    """An upper bound of ``sign * f`` on a box, with what the bisection needs.

    Attributes
    ----------
    bound : float
        Upper bound of ``sign * f`` on the box.
    lo, hi : ndarray, shape (n,)
        The box after the monotonicity reduction.
    contribution : ndarray, shape (n,)
        Each coordinate's share of the mean-value form's width,
        ``max |G_j| (hi_j - lo_j)`` (``inf`` where ``f`` is not smooth on the box).
    smooth : bool
        Whether ``f`` is smooth on the reduced box.
    """

    bound: float
    lo: Array
    hi: Array
    contribution: Array
    smooth: bool


def centre(lo: Array, hi: Array, g_lo: Array, g_hi: Array, sign: Array) -> Array:
    """Baumann's centre of the mean-value form for the upper bound of ``sign * f``.

    Per coordinate, ``c_j`` balances ``g+ (hi_j - c_j) = g- (c_j - lo_j)`` with
    ``[-g-, g+]`` the enclosure of ``sign * df/dx_j`` (``[g_lo, g_hi]`` that of
    ``df/dx_j``): the smallest upper bound of ``sign G_j (X_j - c_j)`` (Baumann
    1988, optimal centred forms). Any centre in the box gives a valid enclosure;
    this one is the tightest. Shapes (m, n), ``sign`` (m, 1); call with numpy's
    warnings silenced (boxes with unbounded slopes keep the midpoint).
    """
    up = np.where(sign > 0, g_hi, -g_lo)
    down = np.where(sign > 0, -g_lo, g_hi)
    ok = (lo < hi) & (up > 0) & (down > 0) & np.isfinite(up + down)
    balanced = np.clip((up * hi + down * lo) / (up + down), lo, hi)
    return np.where(ok, balanced, 0.5 * (lo + hi))


def _columns(backend: IntervalBackend, lo: Array, hi: Array) -> list[Any]:
    """The boxes ``[lo, hi]`` (m, n) as ``n`` intervals of ``m`` elements."""
    return [backend.interval(lo[:, j], hi[:, j]) for j in range(lo.shape[1])]


def _ends(backend: IntervalBackend, x: Any, m: int) -> tuple[Array, Array]:
    """The end points of an interval broadcast to ``m`` elements."""
    lo, hi = np.broadcast_arrays(*backend.ends(x), np.empty(m))[:2]
    return lo, hi


class Encloser:
    """Batch enclosures of a scalar SX expression over boxes.

    Parameters
    ----------
    expr : casadi.SX
        Scalar expression of the symbols ``x``.
    x : casadi.SX
        Column of the ``n`` variables.
    optimal_centre : bool
        Centre the mean-value form at :func:`centre` instead of the midpoint.
    backend : IntervalBackend
        An end-point-array backend: :data:`~toolbox.symbolic.interval_float.FLOAT`
        or its reference :data:`~toolbox.symbolic.interval_float.MPMATH_ARRAYS`.
    """

    def __init__(
        self, expr: ca.SX, x: ca.SX, optimal_centre: bool = False, backend: IntervalBackend = FLOAT
    ) -> None:
        self.optimal_centre = optimal_centre
        self.backend = backend
        self.f = ca.Function("f", [x], [expr])
        grad = ca.densify(ca.jacobian(expr, x))
        self.F = IntervalFunction(self.f, backend)
        self.F_point = IntervalFunction(self.f, MPMATH)
        self.FG = IntervalFunction(ca.Function("fg", [x], [ca.vertcat(expr, grad.T)]), backend)

    def values(self, points: Array) -> Array:
        """``f`` at points (m, n), floating point; shape (m,)."""
        return np.asarray(self.f(points.T), dtype=float).reshape(-1)

    def _natural(self, lo: Array, hi: Array) -> tuple[Array, Array]:
        """End points of ``F`` on boxes (m, n); a point box in directed rounding."""
        m = lo.shape[0]
        f_lo, f_hi = _ends(self.backend, self.F(_columns(self.backend, lo, hi)).values[0], m)
        f_lo, f_hi = f_lo.copy(), f_hi.copy()
        for i in np.flatnonzero(np.all(lo == hi, axis=1)):
            f_lo[i], f_hi[i] = MPMATH.ends(self.F_point(MPMATH.box(lo[i], hi[i])).values[0])
        return f_lo, f_hi

    def enclose(self, lo: Array, hi: Array, sign: Array) -> list[Enclosure]:
        """Upper bounds of ``sign_i * f`` on the boxes ``[lo_i, hi_i]``.

        Parameters
        ----------
        lo, hi : ndarray, shape (m, n)
            The boxes.
        sign : ndarray, shape (m,)
            +1 (bound ``f``) or -1 (bound ``-f``) per box.
        """
        with np.errstate(all="ignore"):  # 0 * inf, x / 0: handled by the interval operations
            return self._enclose(lo, hi, sign)

    def _mean_value(self, grad: list[Any], lo: Array, hi: Array, c: Array) -> tuple[Array, Array]:
        """End points of ``F(c) + sum_j G_j ([lo_j, hi_j] - c_j)`` on boxes (m, n)."""
        b = self.backend
        add, sub, mul = (b.ops[op] for op in (ca.OP_ADD, ca.OP_SUB, ca.OP_MUL))
        mv = self.F(_columns(b, c, c)).values[0]
        for j in np.flatnonzero(np.any(lo < hi, axis=0)):  # a fixed x_j adds nothing
            offset = sub(b.interval(lo[:, j], hi[:, j]), b.interval(c[:, j], c[:, j]))
            mv = add(mv, mul(grad[j], offset))
        return _ends(b, mv, lo.shape[0])

    def _enclose(self, lo: Array, hi: Array, sign: Array) -> list[Enclosure]:
        m, n = lo.shape
        s = sign[:, None]
        both = self.FG(_columns(self.backend, lo, hi))
        smooth = np.broadcast_to(both.smooth, (m,))
        f_lo, f_hi = _ends(self.backend, both.values[0], m)
        natural = np.where(sign > 0, f_hi, -f_lo)
        g_ends = [_ends(self.backend, g, m) for g in both.values[1:]]
        g_lo, g_hi = (np.stack([e[k] for e in g_ends], axis=1) for k in (0, 1))
        free = lo < hi
        rising = free & np.where(s > 0, g_lo > 0, g_hi < 0)
        falling = free & np.where(s > 0, g_hi < 0, g_lo > 0)
        r_lo, r_hi = np.where(rising, hi, lo), np.where(falling, lo, hi)
        # boxes reduced by the test, and point boxes (exact there), are enclosed again
        changed = np.any(rising | falling, axis=1) | np.all(r_lo == r_hi, axis=1)
        bound = natural.copy()
        if changed.any():
            red_lo, red_hi = self._natural(r_lo[changed], r_hi[changed])
            reduced = np.where(sign[changed] > 0, red_hi, -red_lo)
            bound[changed] = np.minimum(natural[changed], reduced)
        c = centre(r_lo, r_hi, g_lo, g_hi, s) if self.optimal_centre else 0.5 * (r_lo + r_hi)
        mv_lo, mv_hi = self._mean_value(both.values[1:], r_lo, r_hi, c)
        bound = np.minimum(bound, np.where(sign > 0, mv_hi, -mv_lo))
        contribution = np.maximum(np.abs(g_lo), np.abs(g_hi)) * (r_hi - r_lo)
        out = []
        for i in range(m):
            if smooth[i]:
                out.append(Enclosure(float(bound[i]), r_lo[i], r_hi[i], contribution[i], True))
            else:
                out.append(Enclosure(float(natural[i]), lo[i], hi[i], np.full(n, np.inf), False))
        return out
