"""The heading-control laws, built with CasADi SX operations.

The laws of :mod:`toolbox.control` are written once against an
:class:`~toolbox.ops.numeric.Ops` bundle; :data:`toolbox.ops.symbolic.CASADI` is the
CasADi one, so the compiled kernel evaluates the very same law, operation by
operation, and reproduces the numpy reference path to rounding. ``meas`` is ``(psi, r, beta)``
and ``ref`` is ``(psi_d, psi_d_dot, psi_d_ddot)``, radians and seconds.
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca

from toolbox.control.base import HeadingLaw, Measurement, Reference
from toolbox.control.settings import CONTROLLERS
from toolbox.errors import ConfigError
from toolbox.ops.symbolic import CASADI

SX = ca.SX
#: Laws the compiled kernel implements (``law.name``): every registered law, as the
#: kernel runs each law's own ``control()`` on the CasADi bundle (one state at most).
COMPILED_LAWS: tuple[str, ...] = CONTROLLERS


def matches_numpy_bitwise(law: HeadingLaw) -> bool:
    """True when every operation of the compiled law rounds exactly like numpy's.

    ``tanh`` is the exception: numpy ships its own vectorised ``tanh``, which differs
    from the C library's by an ulp for about a third of the arguments. Smooth runs
    still agree to rounding, but a chattering (chaotic) candidate can drift apart.
    """
    return law.name in COMPILED_LAWS and getattr(law, "switching", "") != "tanh"


def law_step_sx(
    law: HeadingLaw, g: SX, z: SX, meas: Sequence[SX], ref: Sequence[SX]
) -> tuple[SX, SX]:
    """One controller sample: ``(delta_c, z_next)`` for the gains ``g`` and state ``z``.

    Parameters
    ----------
    law : HeadingLaw
        A super-twisting, first-order SMC or PID law.
    g : SX, shape (G,)
        Gains in ``law.gain_names`` order.
    z : SX, shape (max(1, S),)
        Controller state (a dummy entry for stateless laws, passed through).
    meas, ref : sequence of 3 SX
        Measurement and reference (see the module docstring).

    Raises
    ------
    ConfigError
        For a law the compiled kernel does not implement.
    """
    if law.name not in COMPILED_LAWS:
        raise ConfigError(
            f"law {law.name!r} has no compiled kernel (have {', '.join(COMPILED_LAWS)})"
        )
    gains = [g[i] for i in range(len(law.gain_names))]
    delta_c, z_next, _ = law.control(gains, z[0], Measurement(*meas), Reference(*ref), CASADI)
    return delta_c, (z if law.n_states == 0 else z_next)
