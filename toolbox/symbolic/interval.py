"""Interval evaluation of CasADi expressions, on an interval operation bundle.

:class:`IntervalFunction` runs the instruction list of an SX :class:`casadi.Function`
operation by operation on the intervals of an :class:`IntervalBackend`, so any
expression the toolbox derives from its model code (the plant, the sliding
dynamics, ``a_dot``) can be enclosed over a box without a second, hand-typed copy
of the model::

    F = IntervalFunction(casadi_function)            # or backend=FLOAT
    out = F(F.backend.box(lo, hi))                   # intervals containing every value

Backends implement the same operation bundle (one entry per CasADi operation code;
every entry returns an interval that contains the operation's value for every
point of its arguments):

* :data:`MPMATH` (this module): ``mpmath.iv`` intervals, rounded outward at 53
  bits; pure Python, about 10 us per operation.
* :data:`~toolbox.symbolic.interval_float.FLOAT`: ``crival`` interval arrays
  (IEEE 1788.1, tightest doubles, in C), one box per element; what the branch and
  bound uses, on batches of boxes.
* :data:`~toolbox.symbolic.interval_float.MPMATH_ARRAYS`: pairs of end-point
  arrays with every operation by ``mpmath.iv`` (the reference for ``FLOAT``).

``sign`` and ``fmin``/``fmax`` are monotone and act on the end points exactly. The
non-smooth operations (``fabs``, ``sign``, ``fmin``, ``fmax``) also report when
the box straddles their kink, so that a caller knows whether derivative-based
enclosures (mean-value form, monotonicity) are valid on the box.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from mpmath import iv

from toolbox.symbolic.sx_replay import Program, replay

Interval = Any  # one backend's interval type (mpmath.iv.mpf, a pair of float arrays)
#: Operations with a kink where their argument (or the argument difference) is zero.
KINKED: frozenset[int] = frozenset({ca.OP_FABS, ca.OP_SIGN, ca.OP_FMIN, ca.OP_FMAX})


@dataclass(frozen=True)
class IntervalBackend:
    """An interval type with the operation bundle the replay needs.

    Attributes
    ----------
    name : str
        ``"mpmath"``, ``"float"`` or ``"mpmath-arrays"``.
    ops : mapping of int to callable
        CasADi operation code -> interval function.
    interval : callable
        ``interval(a, b)``: an interval containing ``[a, b]`` (floats).
    ends : callable
        ``ends(x)``: floats ``(lo, hi)`` with ``lo <= x <= hi`` (rounded outward;
        ``(-inf, inf)`` for an unbounded or undefined result).
    straddles : callable
        ``straddles(x)``: whether ``x`` has points on both sides of zero.
    """

    name: str
    ops: Mapping[int, Callable[..., Interval]]
    interval: Callable[[Any, Any], Interval]
    ends: Callable[[Interval], tuple[float, float]]
    straddles: Callable[[Interval], bool]

    def box(self, lo: Sequence[float], hi: Sequence[float]) -> list[Interval]:
        """The intervals ``[lo_i, hi_i]`` of a box."""
        return [self.interval(float(a), float(b)) for a, b in zip(lo, hi, strict=True)]


def _sign(x: Interval) -> Interval:
    """``sign`` is non-decreasing: its range over ``[a, b]`` is ``[sign(a), sign(b)]``."""

    def s(v: Interval) -> int:
        return (v > 0) - (v < 0)

    return iv.mpf([s(x.a), s(x.b)])


def _fmin(x: Interval, y: Interval) -> Interval:
    return iv.mpf([min(x.a, y.a), min(x.b, y.b)])


def _fmax(x: Interval, y: Interval) -> Interval:
    return iv.mpf([max(x.a, y.a), max(x.b, y.b)])


def _mp_down(v: Any) -> float:
    f = float(v)
    return f if f <= v else math.nextafter(f, -math.inf)


def _mp_up(v: Any) -> float:
    f = float(v)
    return f if f >= v else math.nextafter(f, math.inf)


def _mp_ends(x: Interval) -> tuple[float, float]:
    return _mp_down(x.a), _mp_up(x.b)


#: CasADi operation code -> ``mpmath.iv`` interval function.
IV_OPS: dict[int, Callable[..., Interval]] = {
    ca.OP_ADD: lambda x, y: x + y,
    ca.OP_SUB: lambda x, y: x - y,
    ca.OP_MUL: lambda x, y: x * y,
    ca.OP_DIV: lambda x, y: x / y,
    ca.OP_NEG: lambda x: -x,
    ca.OP_TWICE: lambda x: 2 * x,
    ca.OP_SQ: lambda x: x**2,
    ca.OP_INV: lambda x: 1 / x,
    ca.OP_SQRT: iv.sqrt,
    ca.OP_FABS: abs,
    ca.OP_SIGN: _sign,
    ca.OP_FMIN: _fmin,
    ca.OP_FMAX: _fmax,
    ca.OP_SIN: iv.sin,
    ca.OP_COS: iv.cos,
    ca.OP_EXP: iv.exp,
}
#: The ``mpmath.iv`` backend.
MPMATH = IntervalBackend(
    name="mpmath",
    ops=IV_OPS,
    interval=lambda a, b: iv.mpf([a, b]),
    ends=_mp_ends,
    straddles=lambda x: bool(x.a < 0 < x.b),
)


@dataclass(frozen=True)
class IntervalResult:
    """Enclosures of a function's outputs over a box.

    Attributes
    ----------
    values : list of intervals
        One per output non-zero (column-major, as CasADi stores them).
    smooth : bool or ndarray of bool
        False when a kinked operation (``fabs``, ``sign``, ``fmin``, ``fmax``) sees
        an argument that straddles its kink inside the box.
    """

    values: list[Interval]
    smooth: Any


class IntervalFunction:
    """A one-input, one-output SX function evaluated on intervals.

    Parameters
    ----------
    fun : casadi.Function
        An SX function of one dense vector input; its one output may be sparse.
    backend : IntervalBackend
        The interval arithmetic (:data:`MPMATH`, or an end-point-array backend of
        :mod:`toolbox.symbolic.interval_float`).

    Raises
    ------
    ValueError
        When the function uses an operation the backend does not cover.
    """

    def __init__(self, fun: ca.Function, backend: IntervalBackend = MPMATH) -> None:
        self.backend = backend
        self.program = Program.of(fun, tuple(backend.ops))
        self.n_in, self.n_out = self.program.n_in, self.program.n_out
        self._constants = {
            s[2]: backend.interval(s[2], s[2]) for s in self.program.steps if s[0] == "const"
        }
        self._zero = backend.interval(0.0, 0.0)

    def __call__(self, box: Sequence[Interval]) -> IntervalResult:
        """Enclose the outputs over ``box`` (``n_in`` intervals of the backend).

        With the array backend (:data:`~toolbox.symbolic.interval_float.FLOAT`)
        each interval holds a batch of boxes and ``smooth`` is an array.
        """
        kinked: Any = False
        ops, straddles = self.backend.ops, self.backend.straddles
        sub = ops[ca.OP_SUB]

        def apply(op: int, args: list[Interval]) -> Interval:
            nonlocal kinked
            if op in KINKED:
                kinked = kinked | straddles(args[0] if len(args) == 1 else sub(*args))
            return ops[op](*args)

        with np.errstate(all="ignore"):  # the array backend's 0 * inf, x / 0 are handled
            values = replay(self.program, box, apply, self._constants.__getitem__, self._zero)
        return IntervalResult(values, ~kinked if hasattr(kinked, "shape") else not kinked)
