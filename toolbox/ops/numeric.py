"""The few non-arithmetic operations the plant and the control laws need, per backend.

The plant (:func:`toolbox.plant.model.rhs`, :func:`toolbox.plant.model.rk4`), the
divergence rule (:func:`toolbox.sim.closed_loop.divergence_flag`) and the laws in
:mod:`toolbox.control` are written once against an :class:`Ops` bundle:
:data:`NUMPY` runs them on batches of candidates (arrays of shape (B,)) or on
scalars, and :data:`toolbox.ops.symbolic.CASADI` builds the same code on CasADi SX
symbols, operation for operation, for the compiled kernel and the symbolic analysis.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

Fn = Callable[..., Any]


def ssa_numpy(angle: Any) -> Any:
    """Smallest signed angle, rad, in [-pi, pi)."""
    return np.mod(np.asarray(angle) + np.pi, 2.0 * np.pi) - np.pi


@dataclass(frozen=True)
class Ops:
    """Element-wise operations of one array backend.

    Attributes
    ----------
    sign, sqrt, fabs, tanh, sin : callable
        The usual one-argument functions.
    clip : callable
        ``clip(x, lo, hi) = min(max(x, lo), hi)`` with float bounds.
    where : callable
        ``where(cond, a, b)``: ``a`` where ``cond`` holds, else ``b``.
    logic_and, logic_or : callable
        Element-wise ``and`` and ``or`` of two conditions.
    logic_not : callable
        Element-wise negation of a condition.
    isfinite : callable
        True where the value is neither infinite nor NaN.
    ssa : callable
        Smallest signed angle, rad, in [-pi, pi) (numpy's floored ``mod``).
    """

    sign: Fn
    sqrt: Fn
    fabs: Fn
    tanh: Fn
    sin: Fn
    clip: Fn
    where: Fn
    logic_and: Fn
    logic_or: Fn
    logic_not: Fn
    isfinite: Fn
    ssa: Fn


#: The numpy bundle (batches of shape (B,) or scalars).
NUMPY = Ops(
    sign=np.sign,
    sqrt=np.sqrt,
    fabs=np.abs,
    tanh=np.tanh,
    sin=np.sin,
    clip=np.clip,
    where=np.where,
    logic_and=np.logical_and,
    logic_or=np.logical_or,
    logic_not=np.logical_not,
    isfinite=np.isfinite,
    ssa=ssa_numpy,
)


def _sign(x: float) -> float:
    """``sign`` as numpy and C round it: -1, 1, or ``x`` itself (a zero or NaN)."""
    return -1.0 if x < 0.0 else (1.0 if x > 0.0 else x)


def _sqrt(x: float) -> float:
    """``sqrt`` with NaN (not an exception) below zero."""
    return math.sqrt(x) if x >= 0.0 else math.nan


def _ssa(angle: float) -> float:
    """Smallest signed angle, rad: Python's floored ``%`` is numpy's ``mod``."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


#: The bundle of one sample on Python floats (the single-vehicle controller): the
#: same IEEE operations as :data:`NUMPY` and C, with the C library's ``tanh``
#: (numpy's differs from it by an ulp for about a quarter of the arguments), so
#: the step API and C compiled from the same law (:mod:`toolbox.export`) agree
#: bit for bit. Python raises on a division by zero where numpy returns inf: the
#: caller treats that as a failed sample.
SCALAR = Ops(
    sign=_sign,
    sqrt=_sqrt,
    fabs=math.fabs,
    tanh=math.tanh,
    sin=math.sin,
    clip=lambda x, lo, hi: min(max(x, lo), hi),
    where=lambda cond, a, b: a if cond else b,
    logic_and=lambda a, b: bool(a) and bool(b),
    logic_or=lambda a, b: bool(a) or bool(b),
    logic_not=lambda a: not a,
    isfinite=math.isfinite,
    ssa=_ssa,
)
