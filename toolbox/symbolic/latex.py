"""Readable formulas of the derived expressions: CasADi SX -> sympy -> LaTeX.

The derivations (``x_dot``, ``U_eq``, ``a``, ``a_dot``, ``V_dot``) are CasADi
expressions built from the model and law code; :func:`to_sympy` replays them
on sympy symbols (:mod:`toolbox.symbolic.sx_replay`), and :func:`latex` prints
them with the coefficients rounded for reading (the numbers the toolbox computes
with stay the exact ones)::

    latex(der.exprs["U_eq"], der.symbols)   # '0.6266 \\ddot{\\psi}_d + ...'

The angle wrap ``ssa`` (a floored ``fmod``) has no readable form; derive with
:data:`PRINCIPAL` (``ssa(e) = e``, exact for ``|e| < pi``) to render ``x`` and
``x_dot``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import casadi as ca
import sympy as sp

from toolbox.ops.symbolic import CASADI
from toolbox.symbolic.sx_replay import Program, replay

#: The CasADi bundle with ``ssa`` the identity: the expressions on ``|e| < pi``.
PRINCIPAL = replace(CASADI, ssa=lambda angle: angle)

#: CasADi operation code -> sympy function.
SYMPY_OPS = {
    ca.OP_ADD: lambda x, y: x + y,
    ca.OP_SUB: lambda x, y: x - y,
    ca.OP_MUL: lambda x, y: x * y,
    ca.OP_DIV: lambda x, y: x / y,
    ca.OP_POW: lambda x, y: x**y,
    ca.OP_NEG: lambda x: -x,
    ca.OP_TWICE: lambda x: 2 * x,
    ca.OP_SQ: lambda x: x**2,
    ca.OP_INV: lambda x: 1 / x,
    ca.OP_SQRT: sp.sqrt,
    ca.OP_FABS: sp.Abs,
    ca.OP_SIGN: sp.sign,
    ca.OP_FMIN: sp.Min,
    ca.OP_FMAX: sp.Max,
    ca.OP_SIN: sp.sin,
    ca.OP_COS: sp.cos,
    ca.OP_EXP: sp.exp,
    ca.OP_TANH: sp.tanh,
}

#: LaTeX spelling of the toolbox's ASCII names (docs/symbols.md).
LATEX_NAMES: dict[str, str] = {
    "delta": r"\delta", "delta_c": r"\delta_c", "d_dot": r"\dot{d}", "kappa": r"\kappa",
    "psi": r"\psi", "psi_d_dot": r"\dot{\psi}_d", "psi_d_ddot": r"\ddot{\psi}_d",
    "psi_d_dddot": r"\dddot{\psi}_d", "lam": r"\lambda", "mu1": r"\mu_1", "mu2": r"\mu_2",
    "nu": r"\nu", "wt": r"w_t", "beta": r"\beta", "e_dot": r"\dot{e}",
}  # fmt: skip


def to_sympy(expr: ca.SX, symbols: Mapping[str, ca.SX]) -> sp.Expr:
    """``expr`` as a sympy expression of symbols named like ``symbols`` (scalar SX each)."""
    names = list(symbols)
    x = ca.vertcat(*(symbols[n] for n in names))
    program = Program.of(ca.Function("expr", [x], [expr]), tuple(SYMPY_OPS))
    syms = [sp.Symbol(LATEX_NAMES.get(n, n), real=True) for n in names]
    out = replay(program, syms, lambda op, args: SYMPY_OPS[op](*args), sp.Float, sp.S.Zero)
    return out[0]


def latex(expr: ca.SX, symbols: Mapping[str, ca.SX], digits: int = 4) -> str:
    """LaTeX of ``expr`` with its numbers rounded to ``digits`` significant digits."""
    e = _fold_signs(sp.expand(to_sympy(expr, symbols)))
    return sp.latex(e.xreplace({n: _rounded(float(n), digits) for n in e.atoms(sp.Float)}))


def _fold_signs(e: sp.Expr) -> sp.Expr:
    """``|s| sign(s) = s`` and ``s sign(s) = |s|`` for every symbol (exact identities)."""
    for s in sorted(e.free_symbols, key=str):
        e = sp.expand(e.subs(sp.Abs(s) * sp.sign(s), s))
        e = sp.expand(e.subs(s * sp.sign(s), sp.Abs(s)))
    return e


def _rounded(value: float, digits: int) -> sp.Number:
    """``value`` to ``digits`` significant digits; a whole number as an integer."""
    v = float(f"{value:.{digits}g}")
    return sp.Integer(int(v)) if v.is_integer() else sp.Float(v, digits)
