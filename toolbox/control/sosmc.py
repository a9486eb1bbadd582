"""Super-twisting (second-order sliding-mode) heading controller, eqs. 11-16.

::

    e       = ssa(psi - psi_d),  e_dot = r - psi_d_dot                (eqs. 9-10)
    x       = lam e + e_dot                                           (eq. 16)
    U_eq    = (psi_d_ddot - lam e_dot - C1h r - C2h beta) / C3h
    U_st    = -mu2 |x|^(1/2) sign(x) + nu,   nu_dot = -mu1 sign(x)    (eq. 12)
    delta_c = U_eq + wt U_st                                          (eq. 14)

``nu`` is integrated with the controller period (forward Euler) and frozen while
the command saturates and integration would push it deeper (conditional
integration anti-windup).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from numpy.typing import ArrayLike

from toolbox.config_io import require
from toolbox.control.base import (
    Array,
    Measurement,
    NominalModel,
    Reference,
    batch_step,
    check_gain_matrix,
    conditional_integration,
    equivalent_control,
    tracking_errors,
)
from toolbox.control.gains import GainSpec, names_of
from toolbox.ops.numeric import NUMPY, Ops

#: Discretisations of the twisting term (``[controller.sosmc] discretisation``).
DISCRETISATIONS: tuple[str, ...] = ("explicit", "implicit")


def check_discretisation(value: object, key: str = "controller.sosmc.discretisation") -> None:
    """A one-line error unless ``value`` is one of :data:`DISCRETISATIONS`."""
    require(value in DISCRETISATIONS, key, value, ", ".join(DISCRETISATIONS))


#: The gains of the super-twisting law, in column order (eqs. 12-16).
SOSMC_GAINS = (
    GainSpec("lam", "1/s", 0.5, (0.05, 3.0), True, "sliding-surface slope"),
    GainSpec("mu1", "rad/s", 0.5, (0.01, 5.0), True, "super-twisting integral gain mu1"),
    GainSpec("mu2", "rad^0.5 s^0.5", 1.5, (0.01, 5.0), True, "super-twisting root gain mu2"),
    GainSpec("wt", "1", 1.0, (0.05, 5.0), True, "weight wt of the twisting term"),
)


@dataclass(frozen=True)
class SuperTwisting:
    """Super-twisting SoSMC law; gains ``(lam, mu1, mu2, wt)``.

    Parameters
    ----------
    nominal : NominalModel
        C1h, C2h, C3h used in the equivalent control.
    delta_max : float
        Rudder saturation, rad (for anti-windup).
    dt : float
        Controller sample period, s.
    use_beta : bool
        Use the measured sideslip in U_eq; if False the ``C2 beta`` term joins the
        lumped uncertainty.
    anti_windup : bool
        Conditional integration of ``nu`` while saturated.
    discretisation : {"explicit", "implicit"}
        ``explicit``: eq. 12 with ``sign(x_k)`` and forward-Euler ``nu`` (the paper's
        reading). ``implicit``: the set-valued twisting term solved at the predicted
        ``x_{k+1}`` (:func:`implicit_twisting`), which removes discretisation chattering.
    """

    nominal: NominalModel
    delta_max: float
    dt: float = 0.01
    use_beta: bool = True
    anti_windup: bool = True
    discretisation: str = "explicit"

    name = "sosmc"
    gain_specs = SOSMC_GAINS
    gain_names = names_of(SOSMC_GAINS)
    n_states = 1

    def __post_init__(self) -> None:
        check_discretisation(self.discretisation)

    def check_gains(self, gains: ArrayLike) -> Array:
        """Gains as (B, 4); all must be finite and > 0."""
        return check_gain_matrix(gains, self.gain_specs, self.name)

    def control(
        self, g: Sequence[Any], z0: Any, meas: Measurement, ref: Reference, ops: Ops = NUMPY
    ) -> tuple[Any, Any, dict[str, Any]]:
        """The law for gain columns ``g = (lam, mu1, mu2, wt)`` and state ``z0 = nu``.

        Written once for any :class:`~toolbox.ops.numeric.Ops` backend (numpy
        arrays of shape (B,), or CasADi symbols); returns ``(delta_c, nu_next, aux)``.
        """
        lam, mu1, mu2, wt = g[0], g[1], g[2], g[3]
        e, e_dot = tracking_errors(meas, ref, ops)
        x = lam * e + e_dot
        u_eq = equivalent_control(self.nominal, lam, e_dot, meas, ref, self.use_beta)
        if self.discretisation == "implicit":
            gamma = wt * self.nominal.C3h
            sgn, u_st = implicit_twisting(x, z0, mu1, mu2, gamma, self.dt, ops)
        else:
            sgn = ops.sign(x)
            u_st = -mu2 * ops.sqrt(ops.fabs(x)) * sgn + z0
        delta_c = u_eq + wt * u_st
        nu_next = conditional_integration(
            z0, -mu1 * sgn, wt, delta_c, self.delta_max, self.dt, self.anti_windup, ops
        )
        aux = {"e": e, "e_dot": e_dot, "x": x, "nu": z0, "u_eq": u_eq, "u_st": u_st}
        return delta_c, nu_next, aux

    def step(
        self, gains: Array, z: Array, meas: Measurement, ref: Reference
    ) -> tuple[Array, Array, dict[str, Array]]:
        """One controller sample for a batch (shapes in :mod:`toolbox.control.base`)."""
        return batch_step(self, gains, z, meas, ref)


def implicit_twisting(
    x: Any, nu: Any, mu1: Any, mu2: Any, gamma: Any, h: float, ops: Ops = NUMPY
) -> tuple[Any, Any]:
    """Implicitly discretised super-twisting term: ``(sigma, U_st)``.

    With the nominal sliding dynamics ``x_dot = gamma U_st`` (``gamma = wt C3h``,
    the equivalent control cancels the rest) the implicit Euler scheme of eq. 12::

        x~ = x_k + h gamma U_st,   U_st = -mu2 |x~|^(1/2) sigma + nu_k - h mu1 sigma,
        sigma in Sgn(x~)   (the set-valued sign: [-1, 1] at 0)

    is a generalised equation in the predicted ``x~ = x_{k+1}``. With
    ``s = x_k + h gamma nu_k`` and ``t = h^2 gamma mu1`` its unique solution is

    * ``|s| <= t``: ``x~ = 0`` and ``sigma = s / t`` (the sliding variable is
      predicted to reach zero within the step; no switching);
    * otherwise ``sigma = sign(s)`` and ``|x~|^(1/2) = y`` with
      ``y^2 + h gamma mu2 y + t - |s| = 0``, ``y = (-b + sqrt(b^2 + 4 (|s| - t))) / 2``,
      ``b = h gamma mu2``.

    Then ``U_st = nu_k - (mu2 y + h mu1) sigma`` and ``nu_{k+1} = nu_k - h mu1 sigma``
    (Acary and Brogliato 2010; Brogliato, Polyakov and Efimov 2020). Written for
    any :class:`~toolbox.ops.numeric.Ops` backend, branch-free.

    Parameters
    ----------
    x, nu : array or SX
        Sliding variable ``x_k`` (rad/s) and integral state ``nu_k`` (rad).
    mu1, mu2 : array or SX
        Super-twisting gains.
    gamma : array or SX
        ``wt C3h``, 1/s^2 (> 0).
    h : float
        Controller period, s.
    """
    s = x + h * gamma * nu
    t = h * h * gamma * mu1
    abs_s = ops.fabs(s)
    inside = abs_s <= t
    sigma = ops.where(inside, s / t, ops.sign(s))
    b = h * gamma * mu2
    root = ops.sqrt(ops.clip(b * b + 4.0 * (abs_s - t), b * b, float("inf")))
    y = ops.where(inside, 0.0, 0.5 * (root - b))
    return sigma, nu - (mu2 * y + h * mu1) * sigma
