"""Interval evaluation of CasADi expressions with ``mpmath.iv`` (outward-rounded intervals).

:class:`IntervalFunction` runs the instruction list of an SX :class:`casadi.Function`
operation by operation on :mod:`mpmath` intervals, so any expression the toolbox
derives from its model code (the plant, the sliding dynamics, ``a_dot``) can be
enclosed over a box without a second, hand-typed copy of the model::

    F = IntervalFunction(casadi_function)
    out = F([iv.mpf([-0.1, 0.1]), ...])     # intervals containing every value over the box

:data:`IV_OPS` is the interval operation bundle: one entry per CasADi operation
code. Every entry returns an interval that contains the operation's value for
every point of its argument intervals (``mpmath.iv`` rounds outward; ``sign`` and
``fmin``/``fmax`` are monotone and act on the end points exactly). The
non-smooth operations (``fabs``, ``sign``, ``fmin``, ``fmax``) also report when
the box straddles their kink, so that a caller knows whether derivative-based
enclosures (mean-value form, monotonicity) are valid on the box.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
from mpmath import iv

from toolbox.symbolic.sx_replay import Program, replay

Interval = Any  # mpmath.iv.mpf


def _sign(x: Interval) -> Interval:
    """``sign`` is non-decreasing: its range over ``[a, b]`` is ``[sign(a), sign(b)]``."""

    def s(v: Interval) -> int:
        return (v > 0) - (v < 0)

    return iv.mpf([s(x.a), s(x.b)])


def _fmin(x: Interval, y: Interval) -> Interval:
    return iv.mpf([min(x.a, y.a), min(x.b, y.b)])


def _fmax(x: Interval, y: Interval) -> Interval:
    return iv.mpf([max(x.a, y.a), max(x.b, y.b)])


#: CasADi operation code -> interval function.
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
#: Operations with a kink where their argument (or the argument difference) is zero.
KINKED: frozenset[int] = frozenset({ca.OP_FABS, ca.OP_SIGN, ca.OP_FMIN, ca.OP_FMAX})


def _straddles(x: Interval, y: Interval | None = None) -> bool:
    z = x if y is None else x - y
    return bool(z.a < 0 < z.b)


@dataclass(frozen=True)
class IntervalResult:
    """Enclosures of a function's outputs over a box.

    Attributes
    ----------
    values : list of mpmath intervals
        One per output non-zero (column-major, as CasADi stores them).
    smooth : bool
        False when a kinked operation (``fabs``, ``sign``, ``fmin``, ``fmax``) sees
        an argument that straddles its kink inside the box.
    """

    values: list[Interval]
    smooth: bool


class IntervalFunction:
    """A one-input, one-output SX function evaluated on intervals.

    Parameters
    ----------
    fun : casadi.Function
        An SX function of one dense vector input; its one output may be sparse.

    Raises
    ------
    ValueError
        When the function uses an operation :data:`IV_OPS` does not cover.
    """

    def __init__(self, fun: ca.Function) -> None:
        self.program = Program.of(fun, tuple(IV_OPS))
        self.n_in, self.n_out = self.program.n_in, self.program.n_out

    def __call__(self, box: Sequence[Interval]) -> IntervalResult:
        """Enclose the outputs over ``box`` (``n_in`` intervals)."""
        kinked = False

        def apply(op: int, args: list[Interval]) -> Interval:
            nonlocal kinked
            if op in KINKED and not kinked and _straddles(*args):
                kinked = True
            return IV_OPS[op](*args)

        values = replay(self.program, box, apply, iv.mpf, iv.mpf(0))
        return IntervalResult(values, not kinked)


def box_of(lo: Sequence[float], hi: Sequence[float]) -> list[Interval]:
    """The intervals ``[lo_i, hi_i]`` of a box."""
    return [iv.mpf([float(a), float(b)]) for a, b in zip(lo, hi, strict=True)]
