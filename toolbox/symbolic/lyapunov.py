"""Moreno-Osorio quadratic Lyapunov function of the super-twisting loop.

With a constant gain ``gamma`` and ``z = gamma nu + a`` the loop of SPEC 2.1 reads::

    x_dot = -k1 |x|^(1/2) sign(x) + z,   z_dot = -k2 sign(x) + rho,   |rho| <= Phi

with ``k1 = gamma mu2``, ``k2 = gamma mu1``, ``rho = a_dot``. In
``zeta = (|x|^(1/2) sign(x), z)`` it is ``zeta_dot = (A zeta + B rho~) / |zeta_1|`` with
``A = [[-k1/2, 1/2], [-k2, 0]]``, ``B = [0, 1]^T``, ``C = [1, 0]`` and
``rho~ = |zeta_1| rho``, ``rho~^2 <= Phi^2 (C zeta)^2``. For ``V = zeta^T P zeta``::

    V_dot = (zeta^T (A^T P + P A) zeta + 2 zeta^T P B rho~) / |zeta_1|

and the S-procedure gives Moreno & Osorio's sufficient condition (J. A. Moreno and
M. Osorio, "Strict Lyapunov functions for the super-twisting algorithm", IEEE TAC
57(4), 2012, section IV; also CDC 2008): there is ``P = P^T > 0`` with::

    [[A^T P + P A + Phi^2 C^T C, P B], [B^T P, -1]] < 0

By the bounded-real lemma this LMI is feasible iff ``A`` is Hurwitz and
``||C (sI - A)^-1 B||_inf < 1 / Phi``. Here ``C (sI - A)^-1 B = 1 / (2 s^2 + k1 s + k2)``,
so the condition is exactly ``Phi < Phi_max(k1, k2)`` with::

    Phi_max = k2                              if k1^2 >= 4 k2
    Phi_max = (k1 / 4) sqrt(8 k2 - k1^2)      otherwise
"""

from __future__ import annotations

import math

import casadi as ca


def lyapunov_derivative() -> tuple[dict[str, ca.SX], ca.SX, ca.SX]:
    """Symbols, ``V`` and ``V_dot`` (for ``zeta_1 != 0``) of the quadratic Lyapunov function.

    Returns
    -------
    symbols : dict of str to ca.SX
        ``zeta1`` (rad^(1/2)/s^(1/2)), ``zeta2`` (rad/s^2), ``p11``, ``p12``, ``p22``,
        ``k1``, ``k2``, ``rho`` (= a_dot, rad/s^3).
    V, V_dot : ca.SX
        ``zeta^T P zeta`` and its derivative along the loop.
    """
    names = ("zeta1", "zeta2", "p11", "p12", "p22", "k1", "k2", "rho")
    s = {n: ca.SX.sym(n) for n in names}
    zeta = ca.vertcat(s["zeta1"], s["zeta2"])
    P = ca.blockcat([[s["p11"], s["p12"]], [s["p12"], s["p22"]]])
    V = ca.bilin(P, zeta, zeta)
    abs_z1 = ca.fabs(s["zeta1"])
    zeta_dot = ca.vertcat(
        (-s["k1"] * s["zeta1"] + s["zeta2"]) / (2.0 * abs_z1),
        -s["k2"] * ca.sign(s["zeta1"]) + s["rho"],
    )
    V_dot = ca.simplify(ca.jtimes(V, zeta, zeta_dot))
    return s, V, V_dot


def phi_max(k1: float, k2: float) -> float:
    """Largest ``Phi`` for which the Moreno-Osorio LMI is feasible, rad/s^3 (module doc)."""
    if k1 <= 0.0 or k2 <= 0.0:
        return 0.0
    if k1 * k1 >= 4.0 * k2:
        return k2
    return 0.25 * k1 * math.sqrt(8.0 * k2 - k1 * k1)
