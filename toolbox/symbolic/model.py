"""CasADi (SX) expressions of the plant and of the super-twisting sliding dynamics.

The expressions are built by calling the simulator's own code on SX symbols with
the CasADi operation bundle (:data:`toolbox.ops.symbolic.CASADI`): the plant is
:func:`toolbox.plant.model.rhs`, and ``x``, ``U_eq`` and ``U_st`` come from
:meth:`toolbox.control.sosmc.SuperTwisting.control` (one source of truth).

Sliding analysis (SPEC section 2.1), with the rudder taken equal to its command
(``delta = delta_c``, the servo lag outside the model) and the ocean current
neglected::

    e_dot = r - psi_d_dot,   x = lam e + e_dot                                   (eq. 16)
    U_eq  = (psi_d_ddot - lam e_dot - C1h r - C2h beta) / C3h,   beta = v / U
    x_dot = lam e_dot + r_dot(v, r, kappa delta_c, d) - psi_d_ddot = a + gamma U_st  (eq. 14)
    a     = x_dot at delta = U_eq,   gamma = kappa C3 wt
    a_dot = da/dt along the plant, at the actual rudder delta (a free envelope variable)
    x_ddot = a_dot + gamma U_st_dot,  U_st_dot = -mu2 x_dot / (2 |x|^(1/2)) - mu1 sign(x)

The heading error ``e`` is a symbol; the law sees it as the heading ``psi = e`` with
``psi_d = 0``, so its ``x`` reads ``lam ssa(e) + e_dot`` (``ssa`` is the identity on
[-pi, pi)).

``kappa`` is the rudder effectiveness of the true plant relative to the model (it
scales the rudder force and moment, hence the true ``C3``); ``a`` collects the
mismatch between the nominal ``C1h, C2h, C3h`` and the true model, the quadratic
cross-flow terms ``f`` and the disturbance ``d``.

The rudder servo (``T_delta``) makes the real ``delta`` lag ``delta_c``: the relative
degree of ``x`` seen by the super-twisting term is then two, not one, which is a
source of chattering that these conditions do not capture.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

import casadi as ca

from toolbox.control.base import Measurement, NominalModel, Reference
from toolbox.control.sosmc import SuperTwisting
from toolbox.ops.numeric import Ops
from toolbox.ops.symbolic import CASADI
from toolbox.plant.model import SwayYawModel, rhs
from toolbox.plant.parameters import PlantParameters

#: Names (in order) of the envelope variables of :attr:`SlidingDerivation.w`.
ENVELOPE_VARIABLES: tuple[str, ...] = (
    "v",
    "r",
    "delta",
    "d",
    "d_dot",
    "psi_d_dot",
    "psi_d_ddot",
    "psi_d_dddot",
    "kappa",
)


@dataclass(frozen=True)
class SlidingDerivation:
    """Symbolic sliding dynamics of the super-twisting loop (see the module docstring).

    Attributes
    ----------
    symbols : dict of str to ca.SX
        Every scalar symbol by name: the envelope variables (``ENVELOPE_VARIABLES``),
        ``e`` (rad), ``nu`` (rad), the gains ``lam``, ``mu1``, ``mu2``, ``wt``, then
        the plant-parameter symbols (``parameters``).
    exprs : dict of str to ca.SX
        ``x``, ``x_dot``, ``x_ddot``, ``a``, ``a_dot``, ``gamma``, ``U_eq``, ``U_st``.
    parameters : tuple of str
        Names of the plant parameters that are symbols (empty for one numeric
        plant; the uncertainty box of :mod:`toolbox.symbolic.box` otherwise).
    """

    symbols: dict[str, ca.SX]
    exprs: dict[str, ca.SX]
    parameters: tuple[str, ...] = ()

    @property
    def variables(self) -> tuple[str, ...]:
        """The free variables of ``a_dot``: ``ENVELOPE_VARIABLES``, then ``parameters``."""
        return (*ENVELOPE_VARIABLES, *self.parameters)

    @property
    def w(self) -> ca.SX:
        """The free variables stacked in :attr:`variables` order."""
        return ca.vertcat(*(self.symbols[n] for n in self.variables))

    def a_dot_function(self) -> ca.Function:
        """``a_dot(w, lam)`` in rad/s^3 as a CasADi function."""
        return ca.Function("a_dot", [self.w, self.symbols["lam"]], [self.exprs["a_dot"]])

    def function(self, name: str) -> ca.Function:
        """Expression ``name`` as a function of all symbols (in ``symbols`` order)."""
        return ca.Function(name, list(self.symbols.values()), [self.exprs[name]])


def derive_sliding(
    model: SwayYawModel | PlantParameters,
    nominal: NominalModel,
    use_beta: bool = True,
    ops: Ops = CASADI,
    parameters: Mapping[str, ca.SX] | None = None,
) -> SlidingDerivation:
    """Derive ``x_dot``, ``a``, ``a_dot``, ``x_ddot`` and ``U_eq`` (SPEC 2.1, eqs. 12-16).

    ``x``, ``U_eq``, ``U_st`` and the command ``delta_c`` come from the
    super-twisting law's own ``control`` evaluated on SX symbols.

    Parameters
    ----------
    model : SwayYawModel or PlantParameters
        True plant (its :func:`~toolbox.plant.model.rhs`, without current); its
        parameters may be expressions of the symbols ``parameters``.
    nominal : NominalModel
        The controller's ``C1h`` (1/s), ``C2h`` (1/s^2), ``C3h`` (1/s^2): numbers,
        or expressions of ``parameters`` (a nominal model that follows the speed).
    use_beta : bool
        Whether ``U_eq`` uses the measured sideslip ``beta = v / U``.
    ops : Ops
        The CasADi operation bundle; a variant whose ``ssa`` is the identity gives
        the same expressions on the principal range ``|e| < pi`` without the angle
        wrap (what :mod:`toolbox.symbolic.latex` renders).
    parameters : mapping of str to ca.SX, optional
        The plant-parameter symbols ``model`` and ``nominal`` depend on (they are
        constant in time: ``a_dot`` does not differentiate them).
    """
    names = (*ENVELOPE_VARIABLES, "e", "nu", "lam", "mu1", "mu2", "wt")
    s = {n: ca.SX.sym(n) for n in names} | dict(parameters or {})
    p = model.parameters if isinstance(model, SwayYawModel) else model
    v, r, delta, d, kappa, lam = (s[n] for n in ("v", "r", "delta", "d", "kappa", "lam"))
    pd1, pd2, pd3 = s["psi_d_dot"], s["psi_d_ddot"], s["psi_d_dddot"]
    law = SuperTwisting(nominal, p.delta_max, use_beta=use_beta)
    meas = Measurement(s["e"], r, v / p.speed)
    gains = (lam, s["mu1"], s["mu2"], s["wt"])
    delta_c, _, aux = law.control(gains, s["nu"], meas, Reference(0.0, pd1, pd2), ops)
    x, u_eq, u_st = aux["x"], aux["u_eq"], aux["u_st"]
    hull = replace(p, current_speed=None)
    v_dot, r_dot, _, _ = rhs(hull, (v, r, 0.0, kappa * delta), delta, d, ops)
    x_dot_open = lam * aux["e_dot"] + r_dot - pd2
    a = ca.substitute(x_dot_open, delta, u_eq)
    gamma = ca.jacobian(x_dot_open, delta) * s["wt"]
    rates = ca.vertcat(v_dot, r_dot, s["d_dot"], pd2, pd3)
    a_dot = ca.jtimes(a, ca.vertcat(v, r, d, pd1, pd2), rates)
    x_dot = ca.substitute(x_dot_open, delta, delta_c)
    u_st_dot = -s["mu2"] * x_dot / (2.0 * ca.sqrt(ca.fabs(x))) - s["mu1"] * ca.sign(x)
    exprs = {
        "x": x,
        "x_dot": x_dot,
        "x_ddot": a_dot + gamma * u_st_dot,
        "a": ca.simplify(a),
        "a_dot": ca.simplify(a_dot),
        "gamma": ca.simplify(gamma),
        "U_eq": u_eq,
        "U_st": u_st,
    }
    return SlidingDerivation(s, exprs, tuple(parameters or ()))
