"""C99 from a CasADi SX function: one ``static void`` function, straight-line code.

:func:`c_function` walks the SX algorithm (CasADi's ``n_instructions`` /
``instruction_*``) and writes each operation as one C statement on ``double``
values, in CasADi's order, with the C spelling the batch kernel's emitter uses
(:mod:`toolbox.sim.compiled.simd`: the same IEEE operation CasADi's own code
generator emits for each, so results are bit-identical to it and to numpy for
every operation but the C library's transcendental functions). What it writes
is plain C99: no allocation, no global state, only ``<math.h>`` functions
(``sqrt``, ``fabs``, ``fmin``, ``fmax``, ``fmod``, ``tanh``, ...), every
conversion explicit, and constants as literals that parse back to the same
double (``HUGE_VAL`` for an infinity), so it compiles without a warning under
``-Wall -Wextra -Wpedantic -Wconversion -Wdouble-promotion``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import casadi as ca

from toolbox.errors import ToolboxError
from toolbox.sim.compiled.simd import _BINARY, _LIBM, _UNARY


def literal(value: float) -> str:
    """A C ``double`` literal that parses back to exactly ``value``."""
    if math.isnan(value):
        raise ToolboxError("C export: the expression holds a NaN constant")
    if math.isinf(value):
        return "HUGE_VAL" if value > 0 else "(-HUGE_VAL)"
    text = repr(float(value))
    text = text if any(c in text for c in ".eE") else f"{text}.0"
    return f"({text})" if text.startswith("-") else text


def _expression(op: int, args: Sequence[str]) -> str:
    """The C of one operation on the operand expressions ``args``."""
    if op in _UNARY:
        return _UNARY[op].format(x=args[0])
    if op in _BINARY:
        return _BINARY[op].format(x=args[0], y=args[1])
    if op in _LIBM:
        return f"{_LIBM[op]}({', '.join(args)})"
    raise ToolboxError(f"C export: CasADi operation {op} is not supported")


def c_function(fn: ca.Function, name: str, args: Sequence[str], result: str) -> str:
    """``static void name(const double *args..., double *result)`` computing ``fn``.

    Parameters
    ----------
    fn : casadi.Function
        An SX function of dense column-vector inputs and one dense column-vector output.
    name : str
        The C function's name.
    args : sequence of str
        C names of the inputs, one per input of ``fn``.
    result : str
        C name of the output array (``fn``'s output, in order).
    """
    if not fn.is_a("SXFunction") or fn.n_out() != 1 or fn.n_in() != len(args):
        raise ToolboxError(f"C export: {name} must be an SX function with one output")
    params = [f"const double *{a}" for a in args] + [f"double *{result}"]
    lines = [f"static void {name}({', '.join(params)})", "{"]
    lines += [f"  (void){a};" for a in args]
    slots: dict[int, str] = {}
    for k in range(fn.n_instructions()):
        op, ins, outs = fn.instruction_id(k), fn.instruction_input(k), fn.instruction_output(k)
        if op == ca.OP_INPUT:
            slots[outs[0]] = f"{args[ins[0]]}[{ins[1]}]"
        elif op == ca.OP_CONST:
            slots[outs[0]] = literal(fn.instruction_constant(k))
        elif op == ca.OP_OUTPUT:
            lines.append(f"  {result}[{outs[1]}] = {slots[ins[0]]};")
        else:
            lines.append(f"  const double v{k} = {_expression(op, [slots[i] for i in ins])};")
            slots[outs[0]] = f"v{k}"
    return "\n".join([*lines, "}"])


#: C library functions that are exact in IEEE arithmetic (the same last bit everywhere).
EXACT_CALLS = frozenset({"fmin", "fmax", "fmod", "sqrt", "fabs", "floor", "ceil", "copysign"})


def library_calls(fn: ca.Function) -> set[str]:
    """The C library functions :func:`c_function` calls for ``fn`` whose last bit may
    depend on the library (``tanh``, ``sin``, ...; not the exact ones of :data:`EXACT_CALLS`)."""
    ops = {fn.instruction_id(k) for k in range(fn.n_instructions())}
    return {_LIBM[op] for op in ops if op in _LIBM} - EXACT_CALLS
