"""The uncertainty box as interval dimensions of the sliding analysis (SPEC section 2.1).

The ``[uncertainty]`` section (:class:`~toolbox.plant.uncertainty.PlantUncertainty`)
names a set of true plants. To certify the eq. 15 conditions for every plant of
that set at once, its uncertain numbers become symbols of the derivation
(:func:`toolbox.symbolic.model.derive_sliding`, the same model and law code as the
nominal analysis) and extra dimensions of the interval branch and bound:

==========================  ==========================================================
dimension                   range
==========================  ==========================================================
``U``                       ``speed_range``, m/s
each of :data:`HYDRO`       :meth:`PlantUncertainty.coefficient_ranges` (added mass,
                            linear and quadratic damping; ``m``, ``Izz`` are exact)
``kappa``                   ``rudder_scale``: the rudder force and moment of the true
                            plant relative to the coefficient set (it replaces the
                            envelope's ``kappa_min..kappa_max``)
``d``, ``d_dot``            the envelope's ranges times ``disturbance_scale``
==========================  ==========================================================

The true plant's :class:`~toolbox.plant.parameters.PlantParameters` are formed
from the coefficient symbols with the products of
:attr:`SwayYawModel.parameters <toolbox.plant.model.SwayYawModel.parameters>` and
the 2x2 inverse of the mass matrix in closed form.

The controller keeps its nominal model (the coefficient set, times
``[controller] nominal_scale``) but the surge speed is measured, so the nominal
model follows ``U``: ``C1h, C2h, C3h`` are the linearisation of the nominal
coefficients at the speed ``U`` (``C1h ~ U``, ``C2h, C3h ~ U^2``), and the
sideslip fed to ``U_eq`` is ``beta = v / U``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from toolbox.control.base import NominalModel
from toolbox.plant.model import SwayYawModel
from toolbox.plant.parameters import PlantParameters, hull_products
from toolbox.plant.uncertainty import HYDRO, PlantUncertainty
from toolbox.symbolic.envelope import Envelope, uniform_points
from toolbox.symbolic.model import ENVELOPE_VARIABLES, SlidingDerivation, derive_sliding

Array = NDArray[np.float64]
#: The plant-parameter dimensions of the box, after the envelope variables.
BOX_PARAMETERS: tuple[str, ...] = ("U", *HYDRO)


def plant_parameters(model: SwayYawModel, values: Mapping[str, Any], speed: Any) -> PlantParameters:
    """The :class:`PlantParameters` of ``model`` with some coefficients and the speed replaced.

    Parameters
    ----------
    model : SwayYawModel
        Supplies the coefficients not in ``values`` and the servo settings.
    values : mapping of str to float or ca.SX
        Coefficient values by field name of :class:`Coefficients` (e.g. symbols).
    speed : float or ca.SX
        Surge speed U, m/s.
    """
    coef = model.coefficients
    c = {f.name: getattr(coef, f.name) for f in fields(coef)} | dict(values)
    U = speed
    M00, M01, M10, M11 = c["m"] - c["Yvdot"], -c["Yrdot"], -c["Nvdot"], c["Izz"] - c["Nrdot"]
    det = M00 * M11 - M01 * M10
    return replace(
        model.parameters, **hull_products(c, U), Izz_Nrdot=M11,
        m00=M11 / det, m01=-M01 / det, m10=-M10 / det, m11=M00 / det, speed=U,
        current_speed=None,
    )  # fmt: skip


def paper_coefficients(p: PlantParameters) -> tuple[Any, Any, Any]:
    """``(C1, C2, C3)`` of the yaw channel (eq. 6) from plant parameters, any backend.

    ``C1 = [M^-1 A0]_11``, ``C2 = U [M^-1 A0]_10``, ``C3 = [M^-1 B0]_1`` (as
    :attr:`SwayYawModel.paper_form <toolbox.plant.model.SwayYawModel.paper_form>`).
    """
    C1 = p.m10 * p.Yur_m_U + p.m11 * p.Nur_U
    C2 = p.speed * (p.m10 * p.Yuv_U + p.m11 * p.Nuv_U)
    C3 = -(p.m10 * p.Yuu_delta_U2 + p.m11 * p.Nuu_delta_U2)
    return C1, C2, C3


def nominal_at_speed(
    model: SwayYawModel, speed: Any, scale: tuple[float, ...] = (1.0, 1.0, 1.0)
) -> NominalModel:
    """The controller's nominal model at the measured speed ``speed`` (m/s or a symbol)."""
    C1, C2, C3 = paper_coefficients(plant_parameters(model, {}, speed))
    return NominalModel(C1 * scale[0], C2 * scale[1], C3 * scale[2])


def derive_box(
    model: SwayYawModel, scale: tuple[float, ...] = (1.0, 1.0, 1.0), use_beta: bool = True
) -> SlidingDerivation:
    """The sliding derivation with the :data:`BOX_PARAMETERS` as symbols.

    ``model`` is the nominal plant (coefficient set, servo, rudder limit); ``scale``
    the controller's ``nominal_scale``.
    """
    sym = {n: ca.SX.sym(n) for n in BOX_PARAMETERS}
    true = plant_parameters(model, {n: sym[n] for n in HYDRO}, sym["U"])
    nominal = nominal_at_speed(model, sym["U"], scale)
    return derive_sliding(true, nominal, use_beta, parameters=sym)


@dataclass(frozen=True)
class BoxRanges:
    """The box of every free variable of the box derivation.

    Attributes
    ----------
    names : tuple of str
        ``ENVELOPE_VARIABLES`` then :data:`BOX_PARAMETERS`.
    lo, hi : ndarray, shape (n,)
        Bounds, SI units.
    """

    names: tuple[str, ...]
    lo: Array
    hi: Array

    def to_dict(self) -> dict[str, list[float]]:
        """``{name: [low, high]}``."""
        return {
            n: [float(a), float(b)] for n, a, b in zip(self.names, self.lo, self.hi, strict=True)
        }

    def sample(self, n: int, rng: np.random.Generator) -> Array:
        """``n`` uniform points, shape (n, len(names))."""
        return uniform_points(self.lo, self.hi, n, rng)


def box_ranges(env: Envelope, unc: PlantUncertainty, model: SwayYawModel) -> BoxRanges:
    """The envelope's states and reference bounds with the plant box of ``unc``."""
    lo, hi = env.bounds()
    names = list(ENVELOPE_VARIABLES)
    s_lo, s_hi = unc.disturbance_scale
    for name in ("d", "d_dot"):
        j = names.index(name)
        ends = (lo[j] * s_lo, lo[j] * s_hi, hi[j] * s_lo, hi[j] * s_hi)
        lo[j], hi[j] = min(ends), max(ends)
    k = names.index("kappa")
    lo[k], hi[k] = unc.rudder_scale
    coef = unc.coefficient_ranges(model.coefficients)
    extra = [tuple(unc.speed_range), *(coef[n] for n in HYDRO)]
    lo = np.concatenate([lo, [e[0] for e in extra]])
    hi = np.concatenate([hi, [e[1] for e in extra]])
    return BoxRanges((*ENVELOPE_VARIABLES, *BOX_PARAMETERS), lo, hi)
