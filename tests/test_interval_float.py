"""The crival interval-array backend encloses what mpmath.iv encloses, operation by operation."""

from __future__ import annotations

import math
from fractions import Fraction

import casadi as ca
import numpy as np
import pytest
from mpmath import iv

from toolbox.symbolic.interval import MPMATH, IntervalFunction
from toolbox.symbolic.interval_float import FLOAT

#: The operations run with numpy's warnings silenced, as a replay runs them.
pytestmark = pytest.mark.filterwarnings("ignore:.*encountered in:RuntimeWarning")
BINARY = (ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_DIV, ca.OP_FMIN, ca.OP_FMAX)
UNARY = (ca.OP_NEG, ca.OP_TWICE, ca.OP_SQ, ca.OP_INV, ca.OP_SQRT, ca.OP_FABS, ca.OP_SIGN,
         ca.OP_SIN, ca.OP_COS, ca.OP_EXP)  # fmt: skip


def _intervals(rng: np.random.Generator, m: int) -> tuple[np.ndarray, np.ndarray]:
    """``m`` intervals: wide, narrow, points, around zero, with ends of many magnitudes."""
    ends = np.sort(rng.choice([-1.0, 1.0], (m, 2)) * 10.0 ** rng.uniform(-3, 3, (m, 2)), axis=1)
    ends[: m // 8, 1] = ends[: m // 8, 0]  # points
    ends[m // 8 : m // 4] = np.sort(rng.uniform(-1e-3, 1e-3, (m // 8, 2)), axis=1)
    ends[m // 4 : m // 4 + 4] = [[0.0, 0.0], [0.0, 2.0], [-3.0, 0.0], [0.1, 0.1]]
    return ends[:, 0], ends[:, 1]


def _op(op: int, *args: tuple) -> tuple[np.ndarray, np.ndarray]:
    """The end points of ``FLOAT``'s operation ``op`` on intervals given by their ends."""
    return FLOAT.ends(FLOAT.ops[op](*(FLOAT.interval(*x) for x in args)))


def _contains(lo: np.ndarray, hi: np.ndarray, ref: list) -> None:
    ref_lo, ref_hi = np.array([MPMATH.ends(r) for r in ref]).T
    assert np.all(lo <= ref_lo) and np.all(ref_hi <= hi)


@pytest.mark.parametrize("op", BINARY)
def test_binary_operations_contain_mpmath(op: int) -> None:
    rng = np.random.default_rng(op)
    (a, b), (c, d) = _intervals(rng, 400), _intervals(rng, 400)
    lo, hi = _op(op, (a, b), (c, d))
    ref = []
    for i in range(a.size):
        x, y = iv.mpf([a[i], b[i]]), iv.mpf([c[i], d[i]])
        ref.append(iv.mpf([-math.inf, math.inf]) if op == ca.OP_DIV and c[i] <= 0 <= d[i]
                   else MPMATH.ops[op](x, y))  # fmt: skip
    _contains(lo, hi, ref)


@pytest.mark.parametrize("op", UNARY)
def test_unary_operations_contain_mpmath(op: int) -> None:
    a, b = _intervals(np.random.default_rng(op), 400)
    if op in (ca.OP_SQRT, ca.OP_EXP):
        a, b = np.abs(a), np.abs(a) + (b - a)  # non-negative (exp: keep it finite)
        a, b = np.minimum(a, 300.0), np.minimum(b, 300.0)
    lo, hi = _op(op, (a, b))
    entire = (op == ca.OP_INV) & (a <= 0) & (b >= 0)  # 1 / [.., 0, ..]: the whole line
    ref = [iv.mpf([-math.inf, math.inf]) if entire[i]
           else MPMATH.ops[op](iv.mpf([a[i], b[i]])) for i in range(a.size)]  # fmt: skip
    _contains(lo, hi, ref)


def test_undefined_results_are_the_whole_line() -> None:
    whole = (-math.inf, math.inf)
    assert tuple(_op(ca.OP_DIV, (1.0, 2.0), (-1.0, 1.0))) == whole
    assert tuple(_op(ca.OP_INV, (0.0, 1.0))) == whole
    assert tuple(_op(ca.OP_SQRT, (-1e-300, 4.0))) == whole
    assert tuple(_op(ca.OP_MUL, (0.0, 0.0), whole)) == whole  # 0 * inf: unknown
    lo, hi = _op(ca.OP_MUL, (1e300, 1e300), (1e300, 1e300))  # overflow stays valid
    assert lo == np.finfo(float).max and hi == math.inf


def test_rounding_is_outward_and_tight() -> None:
    lo, hi = _op(ca.OP_ADD, (0.1, 0.1), (0.2, 0.2))
    exact = Fraction(0.1) + Fraction(0.2)  # not a double
    assert Fraction(float(lo)) < exact < Fraction(float(hi))
    assert float(hi) == math.nextafter(float(lo), 1.0)  # the two doubles around it
    assert _op(ca.OP_FABS, (-2.0, 1.0)) == (0.0, 2.0)  # exact on the ends


def test_a_batch_replay_is_the_boxes_one_at_a_time() -> None:
    x = ca.SX.sym("x", 2)
    fun = ca.Function("f", [x], [ca.fabs(x[0]) * x[1] / (2.0 + x[0] * x[0]) - ca.sqrt(x[1])])
    F = IntervalFunction(fun, FLOAT)
    rng = np.random.default_rng(4)
    lo = np.column_stack([rng.uniform(-1, 0.5, 50), rng.uniform(0.1, 1, 50)])
    hi = lo + rng.uniform(0, 0.5, lo.shape)
    res = F([FLOAT.interval(lo[:, j], hi[:, j]) for j in range(2)])
    out_lo, out_hi = FLOAT.ends(res.values[0])
    for i in range(50):
        one = F([FLOAT.interval(lo[i, j], hi[i, j]) for j in range(2)])
        assert tuple(map(float, FLOAT.ends(one.values[0]))) == (out_lo[i], out_hi[i])
        assert bool(one.smooth) == bool(res.smooth[i]) == bool(lo[i, 0] >= 0 or hi[i, 0] <= 0)
        pts = lo[i] + (hi[i] - lo[i]) * rng.random((100, 2))
        vals = np.asarray(fun.map(100)(pts.T)).ravel()
        assert out_lo[i] <= vals.min() and vals.max() <= out_hi[i]
