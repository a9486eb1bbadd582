"""The CasADi SX operation bundle (:class:`~toolbox.ops.numeric.Ops`).

With :data:`CASADI` the plant, the divergence rule and the control laws build
symbolic expressions from the very code that runs numpy batches: the compiled
kernel (:mod:`toolbox.sim.compiled.kernel`), the symbolic plant and sliding
derivation (:mod:`toolbox.symbolic.model`) and the exact linearisation
(:mod:`toolbox.plant.nomoto`) all use it. Each operation rounds like its numpy
counterpart (``tanh`` aside, see :func:`toolbox.sim.compiled.laws.matches_numpy_bitwise`).
"""

from __future__ import annotations

import math
import sys

import casadi as ca

from toolbox.ops.numeric import Ops

SX = ca.SX
#: Largest finite double; ``|x| <= _BIG`` fails for infinities and NaN.
_BIG = sys.float_info.max


def ssa_sx(angle: SX) -> SX:
    """Smallest signed angle in [-pi, pi), rad, with numpy's floored ``mod``."""
    two_pi = 2.0 * math.pi
    m = ca.fmod(angle + math.pi, two_pi)  # C fmod, then floor to [0, 2 pi) like np.mod
    return ca.if_else(m < 0, m + two_pi, m) - math.pi


def clip_sx(x: SX, low: float, high: float) -> SX:
    """``np.clip`` for SX: ``min(max(x, low), high)``."""
    return ca.fmin(ca.fmax(x, low), high)


def isfinite_sx(x: SX) -> SX:
    """1 where ``x`` is finite: NaN fails every comparison, infinities exceed ``_BIG``."""
    return ca.fabs(x) <= _BIG


#: The CasADi operation bundle.
CASADI = Ops(
    sign=ca.sign,
    sqrt=ca.sqrt,
    fabs=ca.fabs,
    tanh=ca.tanh,
    sin=ca.sin,
    clip=clip_sx,
    where=ca.if_else,
    logic_and=ca.logic_and,
    logic_or=ca.logic_or,
    logic_not=ca.logic_not,
    isfinite=isfinite_sx,
    ssa=ssa_sx,
)
