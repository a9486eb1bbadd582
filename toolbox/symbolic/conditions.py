"""Eq. 15 stability conditions of the super-twisting heading loop (SPEC section 2.1).

``Phi = sup |a_dot|`` over an :class:`~toolbox.symbolic.envelope.Envelope`, maximised
with CasADi's ipopt from several deterministic starts; ``[Gamma_m, Gamma_M] =
wt C3 [kappa_min, kappa_max]``; then two sufficient conditions, each with margins:

* Levant (the project's reading of eq. 15)::

      mu1 > Phi / Gamma_m
      mu2^2 >= (4 Phi / Gamma_m^2) (Gamma_M mu1 + Phi) / (Gamma_m mu1 - Phi)

* Moreno & Osorio (quadratic Lyapunov function, :mod:`toolbox.symbolic.lyapunov`):
  ``Phi < Phi_max(gamma mu2, gamma mu1)`` for every constant ``gamma`` in
  ``[Gamma_m, Gamma_M]`` (checked on a grid that includes both ends).

Both are sufficient only: designs that fail them may well converge (Seeber & Horn 2017).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from toolbox.symbolic.envelope import Envelope, uniform_points
from toolbox.symbolic.lyapunov import phi_max
from toolbox.symbolic.model import SlidingDerivation

#: Points of the gamma grid of the Moreno-Osorio check.
GAMMA_GRID = 201

IPOPT_OPTIONS: dict[str, Any] = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": 0}


@dataclass(frozen=True)
class PhiBound:
    """Result of the ``sup |a_dot|`` search.

    Attributes
    ----------
    Phi : float
        Largest ``|a_dot|`` found, rad/s^3.
    argmax : dict of str to float
        The envelope point (SI units) where it is attained.
    sampled_max : float
        Largest ``|a_dot|`` over the random samples alone, rad/s^3.
    seconds : float
        Wall time of the search, s.
    """

    Phi: float
    argmax: dict[str, float]
    sampled_max: float
    seconds: float


def sup_a_dot(
    der: SlidingDerivation,
    env: Envelope,
    lam: float,
    bounds: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
) -> PhiBound:
    """``Phi = sup |a_dot|`` over ``env`` for the sliding gain ``lam`` (1/s).

    The ``env.n_starts`` best of ``env.n_samples`` random points (numpy Generator
    seeded with ``env.seed``) start ipopt on ``max a_dot^2``; the result is the best
    point found, never less than the best sample. ``bounds`` (shape (n,) each, in
    ``der.variables`` order) replaces the envelope's box, e.g. with the plant
    parameters of an uncertainty box.
    """
    t0 = time.perf_counter()
    f = der.a_dot_function()
    lo, hi = env.bounds() if bounds is None else bounds
    samples = uniform_points(lo, hi, env.n_samples, np.random.default_rng(env.seed))
    values = np.abs(np.asarray(f.map(samples.shape[0])(samples.T, lam))).ravel()
    order = np.argsort(values)[::-1][: env.n_starts]
    w = der.w
    a_dot = ca.substitute(der.exprs["a_dot"], der.symbols["lam"], lam)
    solver = ca.nlpsol("phi", "ipopt", {"x": w, "f": -(a_dot**2)}, IPOPT_OPTIONS)
    best_w, best = samples[order[0]], float(values[order[0]])
    for i in order:
        sol = solver(x0=samples[i], lbx=lo, ubx=hi)
        w_opt = np.clip(np.asarray(sol["x"]).ravel(), lo, hi)
        value = abs(float(f(w_opt, lam)))
        if value > best:
            best_w, best = w_opt, value
    argmax = dict(zip(der.variables, map(float, best_w), strict=True))
    return PhiBound(best, argmax, float(values.max()), time.perf_counter() - t0)


def gamma_range(C3: float, wt: float, env: Envelope) -> tuple[float, float]:
    """``(Gamma_m, Gamma_M) = wt C3 (kappa_min, kappa_max)``, 1/s^2."""
    return wt * C3 * env.kappa_min, wt * C3 * env.kappa_max


def _ratio_margin(value: float, required: float) -> float:
    """``value / required - 1`` (``inf`` when nothing is required, -1 when unreachable)."""
    if math.isinf(required):
        return -1.0
    return math.inf if required <= 0.0 else value / required - 1.0


def levant_required(Phi: float, Gamma_m: float, Gamma_M: float, mu1: float) -> tuple[float, float]:
    """``(mu1_required, mu2^2_required(mu1))`` of Levant's condition (eq. 15).

    ``mu2^2_required`` is ``inf`` when ``mu1 <= Phi / Gamma_m``.
    """
    mu1_req = Phi / Gamma_m
    if mu1 <= mu1_req:
        return mu1_req, math.inf
    mu2sq_req = 4.0 * Phi / Gamma_m**2 * (Gamma_M * mu1 + Phi) / (Gamma_m * mu1 - Phi)
    return mu1_req, mu2sq_req


def levant_check(
    Phi: float, Gamma_m: float, Gamma_M: float, mu1: float, mu2: float
) -> dict[str, float | bool]:
    """Levant's sufficient condition (eq. 15) with margins.

    Returns ``holds``, ``mu1_required``, ``mu2_required`` and the margins
    ``mu1_margin = mu1 / mu1_required - 1``, ``mu2sq_margin = mu2^2 / mu2^2_required - 1``.
    """
    mu1_req, mu2sq_req = levant_required(Phi, Gamma_m, Gamma_M, mu1)
    holds = mu1 > mu1_req and mu2 * mu2 >= mu2sq_req
    return {
        "holds": bool(holds),
        "mu1_required": mu1_req,
        "mu2_required": math.sqrt(mu2sq_req),
        "mu1_margin": _ratio_margin(mu1, mu1_req),
        "mu2sq_margin": _ratio_margin(mu2 * mu2, mu2sq_req),
    }


def moreno_osorio_check(
    Phi: float, Gamma_m: float, Gamma_M: float, mu1: float, mu2: float
) -> dict[str, float | bool]:
    """Moreno & Osorio's LMI condition for every constant gamma in ``[Gamma_m, Gamma_M]``.

    Returns ``holds`` (``Phi < Phi_max``), ``Phi_max`` (the worst case over the gamma
    grid, rad/s^3), ``gamma_worst`` and ``Phi_margin = Phi_max / Phi - 1``.
    """
    gammas = np.linspace(Gamma_m, Gamma_M, GAMMA_GRID)
    tolerable = np.array([phi_max(g * mu2, g * mu1) for g in gammas])
    i = int(np.argmin(tolerable))
    worst = float(tolerable[i])
    return {
        "holds": bool(Phi < worst),
        "Phi_max": worst,
        "gamma_worst": float(gammas[i]),
        "Phi_margin": _ratio_margin(worst, Phi),
    }


def synthesise(
    Phi: float, Gamma_m: float, Gamma_M: float, safety_factor: float
) -> tuple[float, float]:
    """Smallest ``(mu1, mu2)`` meeting Levant's condition, each with a safety factor.

    ``mu1 = s Phi / Gamma_m`` and ``mu2 = sqrt(s mu2^2_required(mu1))``, ``s > 1``.
    Such gains also satisfy the Moreno-Osorio condition (``k1^2 >= 4 k2`` and
    ``k2 > Phi`` for every gamma in the range).
    """
    mu1 = safety_factor * Phi / Gamma_m
    _, mu2sq = levant_required(Phi, Gamma_m, Gamma_M, mu1)
    return mu1, math.sqrt(safety_factor * mu2sq)
