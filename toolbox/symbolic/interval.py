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


#: CasADi operation code -> (interval function, number of arguments).
IV_OPS: dict[int, tuple[Callable[..., Interval], int]] = {
    ca.OP_ADD: (lambda x, y: x + y, 2),
    ca.OP_SUB: (lambda x, y: x - y, 2),
    ca.OP_MUL: (lambda x, y: x * y, 2),
    ca.OP_DIV: (lambda x, y: x / y, 2),
    ca.OP_NEG: (lambda x: -x, 1),
    ca.OP_TWICE: (lambda x: 2 * x, 1),
    ca.OP_SQ: (lambda x: x**2, 1),
    ca.OP_INV: (lambda x: 1 / x, 1),
    ca.OP_SQRT: (iv.sqrt, 1),
    ca.OP_FABS: (abs, 1),
    ca.OP_SIGN: (_sign, 1),
    ca.OP_FMIN: (_fmin, 2),
    ca.OP_FMAX: (_fmax, 2),
    ca.OP_SIN: (iv.sin, 1),
    ca.OP_COS: (iv.cos, 1),
    ca.OP_EXP: (iv.exp, 1),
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
    """A single-input, single-output SX function evaluated on intervals.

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
        if fun.n_in() != 1 or fun.n_out() != 1:
            raise ValueError(f"{fun.name()}: expected one input and one output")
        self.name = fun.name()
        self.n_in = fun.nnz_in(0)
        self.n_out = fun.nnz_out(0)
        self._n_work = fun.sz_w()
        self._program = [self._instruction(fun, k) for k in range(fun.n_instructions())]

    @staticmethod
    def _instruction(fun: ca.Function, k: int) -> tuple[Any, ...]:
        op, ins, out = fun.instruction_id(k), fun.instruction_input(k), fun.instruction_output(k)
        if op == ca.OP_CONST:
            return ("const", out[0], iv.mpf(fun.instruction_constant(k)))
        if op == ca.OP_INPUT:
            return ("input", out[0], ins[1])
        if op == ca.OP_OUTPUT:
            return ("output", ins[0], out[1])
        if op not in IV_OPS:
            names = {getattr(ca, n): n for n in dir(ca) if n.startswith("OP_")}
            raise ValueError(f"{fun.name()}: no interval rule for {names.get(op, op)}")
        rule, arity = IV_OPS[op]
        return ("op", out[0], rule, tuple(ins[:arity]), op in KINKED)

    def __call__(self, box: Sequence[Interval]) -> IntervalResult:
        """Enclose the outputs over ``box`` (``n_in`` intervals)."""
        if len(box) != self.n_in:
            raise ValueError(f"{self.name}: expected {self.n_in} intervals, got {len(box)}")
        w: list[Interval] = [None] * self._n_work
        out: list[Interval] = [iv.mpf(0)] * self.n_out
        smooth = True
        for ins in self._program:
            kind = ins[0]
            if kind == "op":
                args = [w[i] for i in ins[3]]
                if ins[4] and smooth and _straddles(*args):
                    smooth = False
                w[ins[1]] = ins[2](*args)
            elif kind == "const":
                w[ins[1]] = ins[2]
            elif kind == "input":
                w[ins[1]] = box[ins[2]]
            else:
                out[ins[2]] = w[ins[1]]
        return IntervalResult(out, smooth)


def box_of(lo: Sequence[float], hi: Sequence[float]) -> list[Interval]:
    """The intervals ``[lo_i, hi_i]`` of a box."""
    return [iv.mpf([float(a), float(b)]) for a, b in zip(lo, hi, strict=True)]
