"""The binary64 interval backend: arrays of end points, rounded outward by one ulp.

An interval is a pair ``(lo, hi)`` of numpy float64 arrays of one shape (or
scalars, which broadcast): one replay of an instruction list encloses a function
over a whole batch of boxes, one box per element, so the cost of the replay is
shared by the batch (:mod:`toolbox.symbolic.enclosure`).

IEEE 754 rounds ``+ - * /`` and ``sqrt`` of binary64 numbers correctly (to the
nearest float); the exact result of one such operation therefore lies between
the neighbours of the rounded one, and :func:`numpy.nextafter` one step outward
on each end gives an enclosure (the classic emulation of directed rounding; also
valid on overflow, where a rounded ``inf`` end stays ``inf`` and the other end
moves to the largest finite float). The other operations of the bundle act on the
end points exactly (``-x``, ``2 x``, ``|x|``, ``sign``, ``fmin``, ``fmax``).
``sin``, ``cos`` and ``exp``, which the C library does not round correctly, are
delegated element by element to ``mpmath.iv``
(:data:`~toolbox.symbolic.interval.MPMATH`). A division by an interval that
contains zero, a square root of one with negative points and an undefined product
(``0 * inf``) give the whole line ``(-inf, inf)``.

It is the bundle of :data:`~toolbox.symbolic.interval.MPMATH`, entry for entry,
and each of its results contains mpmath's (tests check it operation by
operation): at most one ulp wider per operation, which is ``1e-16`` of the
enclosures a 1 % tolerance compares. The operations assume numpy's floating-point
warnings silenced (``0 * inf``, ``x / 0`` are handled), as
:class:`~toolbox.symbolic.interval.IntervalFunction` does around a replay.
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from toolbox.symbolic.interval import MPMATH, IntervalBackend

Pair = tuple[NDArray[np.float64], NDArray[np.float64]]
_INF = np.inf


def _entire_where(bad: NDArray[np.bool_], lo: NDArray, hi: NDArray) -> Pair:
    """``(lo, hi)`` with the whole line where ``bad``."""
    return np.where(bad, -_INF, lo), np.where(bad, _INF, hi)


def _out(lo: NDArray, hi: NDArray) -> Pair:
    """``(lo, hi)`` one ulp outward; the whole line where either end is NaN."""
    lo, hi = np.nextafter(lo, -_INF), np.nextafter(hi, _INF)
    bad = np.isnan(lo + hi)  # an end is NaN (or the pair is already the whole line)
    return _entire_where(bad, lo, hi) if bad.any() else (lo, hi)


def _add(x: Pair, y: Pair) -> Pair:
    return _out(x[0] + y[0], x[1] + y[1])


def _sub(x: Pair, y: Pair) -> Pair:
    return _out(x[0] - y[1], x[1] - y[0])


def _hull(p: tuple[NDArray, ...]) -> Pair:
    """The smallest and largest of the candidates, NaN where any is NaN, one ulp outward."""
    return _out(np.minimum(np.minimum(p[0], p[1]), np.minimum(p[2], p[3])),
                np.maximum(np.maximum(p[0], p[1]), np.maximum(p[2], p[3])))  # fmt: skip


def _mul(x: Pair, y: Pair) -> Pair:
    (a, b), (c, d) = x, y
    return _hull((a * c, a * d, b * c, b * d))


def _div(x: Pair, y: Pair) -> Pair:
    (a, b), (c, d) = x, (np.asarray(y[0], dtype=float), np.asarray(y[1], dtype=float))
    zero = (c <= 0.0) & (d >= 0.0)
    lo, hi = _hull((a / c, a / d, b / c, b / d))
    return _entire_where(zero, lo, hi)


def _sq(x: Pair) -> Pair:
    a, b = x
    aa, bb = a * a, b * b
    lo, hi = _out(np.where(a >= 0.0, aa, np.where(b <= 0.0, bb, 0.0)), np.maximum(aa, bb))
    return np.maximum(lo, 0.0), hi


def _sqrt(x: Pair) -> Pair:
    a, b = x
    negative = ~(a >= 0.0)
    lo, hi = _out(np.sqrt(a), np.sqrt(b))
    return _entire_where(negative, np.maximum(lo, 0.0), hi)


def _abs(x: Pair) -> Pair:
    a, b = x
    return np.where(a >= 0.0, a, np.where(b <= 0.0, -b, 0.0)), np.maximum(-a, b)


def _via_mpmath(op: int) -> Callable[..., Pair]:
    """The ``mpmath.iv`` operation ``op``, element by element, end points rounded outward."""
    fun = MPMATH.ops[op]

    def apply(*args: Pair) -> Pair:
        ends = np.broadcast_arrays(*(e for x in args for e in x))
        shape = ends[0].shape
        out = [
            MPMATH.ends(
                fun(*(MPMATH.interval(u, v) for u, v in zip(row[::2], row[1::2], strict=True)))
            )
            for row in zip(*(e.flat for e in ends), strict=True)
        ]
        lo, hi = np.array(out, dtype=float).reshape(-1, 2).T
        return lo.reshape(shape), hi.reshape(shape)

    return apply


#: CasADi operation code -> interval function on end-point arrays.
FLOAT_OPS: dict[int, Callable[..., Pair]] = {
    ca.OP_ADD: _add,
    ca.OP_SUB: _sub,
    ca.OP_MUL: _mul,
    ca.OP_DIV: _div,
    ca.OP_NEG: lambda x: (-x[1], -x[0]),
    ca.OP_TWICE: lambda x: (2.0 * x[0], 2.0 * x[1]),
    ca.OP_SQ: _sq,
    ca.OP_INV: lambda x: _div((1.0, 1.0), x),
    ca.OP_SQRT: _sqrt,
    ca.OP_FABS: _abs,
    ca.OP_SIGN: lambda x: (np.sign(x[0]), np.sign(x[1])),
    ca.OP_FMIN: lambda x, y: (np.minimum(x[0], y[0]), np.minimum(x[1], y[1])),
    ca.OP_FMAX: lambda x, y: (np.maximum(x[0], y[0]), np.maximum(x[1], y[1])),
    ca.OP_SIN: _via_mpmath(ca.OP_SIN),
    ca.OP_COS: _via_mpmath(ca.OP_COS),
    ca.OP_EXP: _via_mpmath(ca.OP_EXP),
}
#: The binary64 end-point-array backend.
FLOAT = IntervalBackend(
    name="float",
    ops=FLOAT_OPS,
    interval=lambda a, b: (np.asarray(a, dtype=float), np.asarray(b, dtype=float)),
    ends=lambda x: (x[0], x[1]),
    straddles=lambda x: (x[0] < 0.0) & (x[1] > 0.0),
)
#: The reference backend: the same end-point arrays, every operation by ``mpmath.iv``
#: element by element (slow; for checking :data:`FLOAT` against the library).
MPMATH_ARRAYS = IntervalBackend(
    name="mpmath-arrays",
    ops={op: _via_mpmath(op) for op in MPMATH.ops},
    interval=FLOAT.interval,
    ends=FLOAT.ends,
    straddles=FLOAT.straddles,
)
