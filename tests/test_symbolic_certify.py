"""Interval enclosures and the certified bound of sup |a_dot| (branch and bound)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from mpmath import iv

from toolbox.config import Config
from toolbox.symbolic.certify import certify_sup_abs
from toolbox.symbolic.envelope import Envelope
from toolbox.symbolic.interval import MPMATH, IntervalFunction
from toolbox.symbolic.report import derivation_for


@pytest.fixture(scope="module")
def a_dot() -> tuple[ca.SX, ca.SX, np.ndarray, np.ndarray]:
    _, der = derivation_for(Config())
    lo, hi = Envelope().bounds()
    return ca.substitute(der.exprs["a_dot"], der.symbols["lam"], 0.5), der.w, lo, hi


def test_interval_function_encloses_every_sampled_value(a_dot: tuple) -> None:
    expr, w, lo, hi = a_dot
    F = IntervalFunction(ca.Function("a", [w], [expr]))
    f = ca.Function("a", [w], [expr])
    rng = np.random.default_rng(1)
    for _ in range(20):
        a, b = np.sort(lo + (hi - lo) * rng.random((2, lo.size)), axis=0)
        out = F(MPMATH.box(a, b)).values[0]
        pts = a + (b - a) * rng.random((200, lo.size))
        vals = np.asarray(f.map(200)(pts.T)).ravel()
        assert out.a <= vals.min() and vals.max() <= out.b


def test_kinks_are_reported() -> None:
    x = ca.SX.sym("x")
    F = IntervalFunction(ca.Function("f", [x], [ca.fabs(x) * x]))
    assert not F([iv.mpf([-1, 1])]).smooth
    assert F([iv.mpf([0.5, 1])]).smooth
    with pytest.raises(ValueError, match="no rule for OP_ATAN2"):
        IntervalFunction(ca.Function("g", [x], [ca.atan2(x, 1.0 + x)]))


def test_monotone_case_is_exact() -> None:
    x = ca.SX.sym("x", 2)
    expr = 2.0 * x[0] - 3.0 * x[1] + 0.25
    res = certify_sup_abs(expr, x, np.array([0.0, -2.0]), np.array([1.0, 0.5]))
    # increasing in x0, decreasing in x1: sup |f| = 2 + 6 + 0.25 at (1, -2)
    assert res.lower == res.upper == 8.25
    assert res.certified
    np.testing.assert_array_equal(res.argmax, [1.0, -2.0])


@pytest.mark.parametrize("split", ["widest", "contribution"])
@pytest.mark.parametrize("optimal_centre", [False, True])
def test_signed_bounds_of_a_product(split: str, optimal_centre: bool) -> None:
    """sup f and inf f alone (``signs``), with either bisection rule and centre."""
    x = ca.SX.sym("x", 2)
    expr = x[0] * x[1] + 0.1 * x[0] ** 2
    lo, hi = np.array([-1.0, 1.0]), np.array([2.0, 3.0])
    kw = {"tol": 1e-6, "split": split, "optimal_centre": optimal_centre}
    top = certify_sup_abs(expr, x, lo, hi, signs=(1.0,), **kw)
    bottom = certify_sup_abs(expr, x, lo, hi, signs=(-1.0,), **kw)
    assert top.certified and top.lower <= 6.4 <= top.upper <= 6.4 * (1 + 1e-6)
    # inf f = -2.9 at (-1, 3): the search bounds -f, so -upper is a certified lower bound
    assert bottom.certified and -bottom.upper <= -2.9 <= -bottom.lower
    assert -bottom.upper >= -2.9 * (1 + 1e-6)


def test_phi_upper_bounds_every_sample_and_is_certified(a_dot: tuple) -> None:
    expr, w, lo, hi = a_dot
    res = certify_sup_abs(expr, w, lo, hi, tol=0.01)
    assert res.certified and res.upper <= 1.01 * res.lower
    f = ca.Function("a", [w], [expr])
    pts = lo + (hi - lo) * np.random.default_rng(2).random((20000, lo.size))
    sampled = np.abs(np.asarray(f.map(pts.shape[0])(pts.T))).ravel()
    assert sampled.max() <= res.upper
    assert res.lower >= sampled.max() * 0.99  # the search finds the supremum region


def test_shrinking_the_box_never_increases_the_bound(a_dot: tuple) -> None:
    expr, w, lo, hi = a_dot
    full = certify_sup_abs(expr, w, lo, hi)
    inner = certify_sup_abs(expr, w, 0.5 * lo, 0.5 * hi)
    assert inner.upper <= full.upper
    assert inner.lower <= full.upper


def test_conditions_report_uses_the_certified_bound() -> None:
    from toolbox.symbolic.report import check_conditions

    rep = check_conditions(gains=[0.5, 20.0, 30.0, 1.0])
    assert rep.certified and rep.Phi_lower <= rep.Phi_upper <= 1.01 * rep.Phi_lower
    assert rep.Phi == rep.Phi_upper
    assert rep.levant["mu1_required"] == pytest.approx(rep.Phi_upper / rep.Gamma_m, rel=1e-15)
    assert rep.Phi_lower >= rep.Phi_sampled
    assert rep.discretisation == "explicit"
