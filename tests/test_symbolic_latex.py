"""Readable formulas: the sympy replay of a CasADi expression is the same function."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from toolbox.config import Config
from toolbox.control.base import NominalModel
from toolbox.symbolic.latex import LATEX_NAMES, PRINCIPAL, latex, to_sympy
from toolbox.symbolic.model import derive_sliding
from toolbox.symbolic.report import derivation_for


def test_sympy_replay_equals_casadi_at_random_points() -> None:
    """The rendered (principal-range) expressions equal the full ones for |e| < pi."""
    model, full = derivation_for(Config())
    der = derive_sliding(model, NominalModel.from_paper_form(model.paper_form), ops=PRINCIPAL)
    names = list(der.symbols)
    x = ca.vertcat(*full.symbols.values())
    rng = np.random.default_rng(0)
    for key in ("U_eq", "a", "a_dot", "x_dot"):
        f = ca.Function(key, [x], [full.exprs[key]])
        e = to_sympy(der.exprs[key], der.symbols)
        syms = sorted(e.free_symbols, key=str)
        by_name = {s.name: s for s in syms}
        for _ in range(5):
            point = rng.uniform(-0.5, 0.5, len(names))
            subs = {by_name[LATEX_NAMES.get(n, n)]: v for n, v in zip(names, point, strict=True)
                    if LATEX_NAMES.get(n, n) in by_name}  # fmt: skip
            assert float(e.evalf(subs=subs)) == pytest.approx(float(f(point)), rel=1e-12, abs=1e-12)


def test_latex_rounds_numbers_and_names_symbols() -> None:
    x, lam = ca.SX.sym("x"), ca.SX.sym("lam")
    text = latex(0.123456789 * lam * x + 0.99999999 * ca.fabs(x), {"x": x, "lam": lam})
    assert r"\lambda" in text and "0.1235" in text and r"\left|{x}\right|" in text
    assert "0.9999" not in text and "1.0" not in text
    assert isinstance(to_sympy(lam * x, {"x": x, "lam": lam}), sp.Expr)
