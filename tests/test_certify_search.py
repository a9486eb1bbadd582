"""The branch and bound's reductions and batches keep the bound an upper bound."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from toolbox.config import Config
from toolbox.symbolic.certify import certify_sup_abs
from toolbox.symbolic.envelope import Envelope
from toolbox.symbolic.interval_float import MPMATH_ARRAYS
from toolbox.symbolic.report import derivation_for


def test_the_minimum_side_fixes_only_monotone_coordinates() -> None:
    """sup (1 - x^2) on [-1, 2] is 1 at x = 0, where df/dx = 2x changes sign.

    Bounding ``-f`` must not fix ``x`` on a face when the slope straddles zero
    (fixing it at ``x = 2`` would "certify" 0.75, the value at the first centre).
    """
    x = ca.SX.sym("x", 1)
    res = certify_sup_abs(x[0] ** 2 - 1.0, x, np.array([-1.0]), np.array([2.0]), signs=(-1.0,))
    assert res.certified and res.lower <= 1.0 <= res.upper <= 1.01 * res.lower
    both = certify_sup_abs(x[0] ** 2 - 1.0, x, np.array([-1.0]), np.array([2.0]))
    assert both.upper >= 3.0  # |f| peaks at x = 2 (f = 3)


@pytest.mark.parametrize("batch", [1, 7, 64])
def test_any_batch_size_bounds_every_sample(batch: int) -> None:
    _, der = derivation_for(Config())
    lo, hi = Envelope().bounds()
    expr = ca.substitute(der.exprs["a_dot"], der.symbols["lam"], 0.5)
    res = certify_sup_abs(expr, der.w, lo, hi, batch=batch)
    assert res.certified and res.upper <= 1.01 * res.lower
    f = ca.Function("a", [der.w], [expr])
    pts = lo + (hi - lo) * np.random.default_rng(batch).random((5000, lo.size))
    assert np.abs(np.asarray(f.map(pts.shape[0])(pts.T))).max() <= res.upper


def test_the_work_limit_leaves_a_valid_uncertified_bound() -> None:
    x = ca.SX.sym("x", 2)
    expr = ca.sin(3.0 * x[0]) * x[1] + 0.1 * x[0]  # its maximum is inside the box
    lo, hi = np.array([-2.0, -1.0]), np.array([2.0, 1.5])
    res = certify_sup_abs(expr, x, lo, hi, tol=1e-9, max_boxes=40)
    assert not res.certified and res.boxes <= 40 + 2
    grid = np.stack(np.meshgrid(*(np.linspace(a, b, 201) for a, b in zip(lo, hi, strict=True))))
    vals = np.abs(np.sin(3.0 * grid[0]) * grid[1] + 0.1 * grid[0])
    assert vals.max() <= res.upper


def test_the_binary64_search_is_the_mpmath_one() -> None:
    """Every operation by mpmath.iv instead (the reference backend): the same search."""
    _, der = derivation_for(Config())
    lo, hi = Envelope().bounds()
    expr = ca.substitute(der.exprs["a_dot"], der.symbols["lam"], 0.5)
    kw = {"tol": 0.05, "optimal_centre": True}
    fast = certify_sup_abs(expr, der.w, 0.3 * lo, 0.3 * hi, **kw)
    ref = certify_sup_abs(expr, der.w, 0.3 * lo, 0.3 * hi, backend=MPMATH_ARRAYS, **kw)
    assert fast.certified and ref.certified and fast.boxes == ref.boxes
    assert fast.lower == ref.lower
    assert fast.upper == pytest.approx(ref.upper, rel=1e-12)
