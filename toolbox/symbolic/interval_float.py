"""The interval-array backend: ``crival`` intervals over numpy arrays.

An interval is a ``crival`` interval whose end points are float64 arrays of one
shape (or scalars, which broadcast): one replay of an instruction list encloses a function
over a whole batch of boxes, one box per element, so the cost of the replay is
shared by the batch (:mod:`toolbox.symbolic.enclosure`).

The arithmetic is `crival <https://pypi.org/project/crival/>`_ (module ``ival``):
IEEE 1788.1 interval arithmetic over numpy arrays on the C library libival, each
result the tightest interval of doubles around the exact one, with correctly
rounded ``sin``, ``cos``, ``exp`` (CORE-MATH). This module only maps the CasADi
operation codes onto it and adds the toolbox's rules for points where the real
function is undefined (CasADi would return NaN or inf there, so no bound may
claim to hold): a division by an interval that contains zero, a square root of
an interval with negative points, and anything multiplied by such a whole-line
result give the whole line ``(-inf, inf)``. (IEEE 1788.1 is set-based: it
drops the undefined points, e.g. ``[1, 2] / [0, 1] = [1, inf]`` and
``0 * [-inf, inf] = 0``.)

It is the bundle of :data:`~toolbox.symbolic.interval.MPMATH`, entry for entry,
and each of its results contains mpmath's (tests check it operation by
operation). The operations assume numpy's floating-point warnings silenced, as
:class:`~toolbox.symbolic.interval.IntervalFunction` does around a replay.
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import ival
import numpy as np
from numpy.typing import ArrayLike, NDArray

from toolbox.symbolic.interval import MPMATH, IntervalBackend

Pair = tuple[NDArray[np.float64], NDArray[np.float64]]
_INF = np.inf


def _interval(a: ArrayLike, b: ArrayLike) -> ival.Interval:
    """The ``crival`` interval ``[a, b]`` (float64 end points, arrays or scalars)."""
    return ival.Interval(np.asarray(a, dtype=float), np.asarray(b, dtype=float))


def _entire_where(bad: NDArray[np.bool_], r: ival.Interval) -> ival.Interval:
    """``r``, the whole line where ``bad`` (rebuilt only when some element is bad)."""
    if not np.any(bad):
        return r
    return _interval(np.where(bad, -_INF, r.lo), np.where(bad, _INF, r.hi))


def _unbounded(x: ival.Interval) -> NDArray[np.bool_]:
    return np.isinf(x.lo) | np.isinf(x.hi)


def _has_zero(x: ival.Interval) -> NDArray[np.bool_]:
    return (x.lo <= 0.0) & (x.hi >= 0.0)


def _mul(x: ival.Interval, y: ival.Interval) -> ival.Interval:
    bad = (_unbounded(x) & _has_zero(y)) | (_unbounded(y) & _has_zero(x))
    return _entire_where(bad, x * y)


def _div(x: ival.Interval, y: ival.Interval) -> ival.Interval:
    return _entire_where(_has_zero(y) | (_unbounded(x) & _unbounded(y)), x / y)


def _sqrt(x: ival.Interval) -> ival.Interval:
    return _entire_where(np.logical_not(np.asarray(x.lo) >= 0.0), ival.sqrt(x))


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


_ONE = ival.Interval(1.0)
#: CasADi operation code -> ``crival`` interval function.
FLOAT_OPS: dict[int, Callable[..., ival.Interval]] = {
    ca.OP_ADD: lambda x, y: x + y,
    ca.OP_SUB: lambda x, y: x - y,
    ca.OP_MUL: _mul,
    ca.OP_DIV: _div,
    ca.OP_NEG: lambda x: -x,
    ca.OP_TWICE: lambda x: 2.0 * x,
    ca.OP_SQ: ival.sqr,
    ca.OP_INV: lambda x: _div(_ONE, x),
    ca.OP_SQRT: _sqrt,
    ca.OP_FABS: abs,
    ca.OP_SIGN: ival.sign,
    ca.OP_FMIN: ival.min,
    ca.OP_FMAX: ival.max,
    ca.OP_SIN: ival.sin,
    ca.OP_COS: ival.cos,
    ca.OP_EXP: ival.exp,
}
#: The interval-array backend (``crival``).
FLOAT = IntervalBackend(
    name="crival",
    ops=FLOAT_OPS,
    interval=_interval,
    ends=lambda x: (x.lo, x.hi),
    straddles=lambda x: (x.lo < 0.0) & (x.hi > 0.0),
)
#: The reference backend: end-point array pairs, every operation by ``mpmath.iv``
#: element by element (slow; for checking :data:`FLOAT` against a second library).
MPMATH_ARRAYS = IntervalBackend(
    name="mpmath-arrays",
    ops={op: _via_mpmath(op) for op in MPMATH.ops},
    interval=lambda a, b: (np.asarray(a, dtype=float), np.asarray(b, dtype=float)),
    ends=lambda x: (x[0], x[1]),
    straddles=lambda x: (x[0] < 0.0) & (x[1] > 0.0),
)
