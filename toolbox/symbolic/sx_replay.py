"""Replay the instruction list of a CasADi SX function with another arithmetic.

CasADi stores an SX function as a flat list of instructions (constant, input,
operation, output) over a work vector. :func:`replay` runs that list with any
value type: :mod:`toolbox.symbolic.interval` replays it on intervals (certified
bounds: ``mpmath.iv`` intervals, or end-point arrays that hold a batch of boxes),
:mod:`toolbox.symbolic.latex` on ``sympy`` symbols (readable formulas). The
expressions themselves come from the model and law code, so neither needs a copy
of the model.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca

#: Number of arguments of the CasADi operations the replays support.
ARITY: dict[int, int] = {
    ca.OP_ADD: 2, ca.OP_SUB: 2, ca.OP_MUL: 2, ca.OP_DIV: 2, ca.OP_FMIN: 2, ca.OP_FMAX: 2,
    ca.OP_POW: 2, ca.OP_NEG: 1, ca.OP_TWICE: 1, ca.OP_SQ: 1, ca.OP_INV: 1, ca.OP_SQRT: 1,
    ca.OP_FABS: 1, ca.OP_SIGN: 1, ca.OP_SIN: 1, ca.OP_COS: 1, ca.OP_EXP: 1, ca.OP_TANH: 1,
}  # fmt: skip


def op_name(op: int) -> str:
    """``OP_MUL`` etc. for an operation code."""
    names = {getattr(ca, n): n for n in dir(ca) if n.startswith("OP_")}
    return names.get(op, str(op))


@dataclass(frozen=True)
class Program:
    """The instructions of a one-input, one-output SX function.

    Attributes
    ----------
    name : str
        Function name.
    n_in, n_out, n_work : int
        Input non-zeros, output non-zeros, work-vector length.
    steps : tuple of tuple
        ``("const", out, value)``, ``("input", out, index)``,
        ``("op", out, code, args)`` or ``("output", work, index)``.
    """

    name: str
    n_in: int
    n_out: int
    n_work: int
    steps: tuple[tuple[Any, ...], ...]

    @classmethod
    def of(cls, fun: ca.Function, supported: Sequence[int] | None = None) -> Program:
        """The program of ``fun``; ``supported`` limits the operation codes (ValueError)."""
        if fun.n_in() != 1 or fun.n_out() != 1:
            raise ValueError(f"{fun.name()}: expected one input and one output")
        allowed = set(ARITY if supported is None else supported)
        steps: list[tuple[Any, ...]] = []
        for k in range(fun.n_instructions()):
            op, ins, out = (
                fun.instruction_id(k),
                fun.instruction_input(k),
                fun.instruction_output(k),
            )
            if op == ca.OP_CONST:
                steps.append(("const", out[0], float(fun.instruction_constant(k))))
            elif op == ca.OP_INPUT:
                steps.append(("input", out[0], ins[1]))
            elif op == ca.OP_OUTPUT:
                steps.append(("output", ins[0], out[1]))
            elif op in allowed and op in ARITY:
                steps.append(("op", out[0], op, tuple(ins[: ARITY[op]])))
            else:
                raise ValueError(f"{fun.name()}: no rule for {op_name(op)}")
        return cls(fun.name(), fun.nnz_in(0), fun.nnz_out(0), fun.sz_w(), tuple(steps))


def replay(
    program: Program,
    inputs: Sequence[Any],
    apply: Callable[[int, list[Any]], Any],
    constant: Callable[[float], Any],
    zero: Any = 0,
) -> list[Any]:
    """Run ``program`` on ``inputs``; the output non-zeros.

    ``apply(code, args)`` computes one operation, ``constant(value)`` turns a
    numeric constant into the value type, ``zero`` fills structural zeros.
    """
    if len(inputs) != program.n_in:
        raise ValueError(f"{program.name}: expected {program.n_in} inputs, got {len(inputs)}")
    w: list[Any] = [None] * program.n_work
    out: list[Any] = [zero] * program.n_out
    for step in program.steps:
        kind = step[0]
        if kind == "op":
            w[step[1]] = apply(step[2], [w[i] for i in step[3]])
        elif kind == "const":
            w[step[1]] = constant(step[2])
        elif kind == "input":
            w[step[1]] = inputs[step[2]]
        else:
            out[step[2]] = w[step[1]]
    return out
