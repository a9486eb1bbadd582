"""The certified gamma range of the default uncertainty box holds at its vertices."""

from __future__ import annotations

import casadi as ca
import numpy as np

from toolbox.config import Config
from toolbox.plant.model import SwayYawModel
from toolbox.symbolic.box import box_ranges, derive_box
from toolbox.symbolic.box_report import gamma_bounds
from toolbox.symbolic.envelope import Envelope


def test_gamma_range_of_the_default_box_contains_every_vertex() -> None:
    """gamma = wt kappa C3(U, coefficients) is smallest at a vertex of the plant box.

    Its minimum (about 0.2935 1/s^2 at the slowest speed and weakest rudder) sits
    where the slope in some coefficients changes sign over the box: the bound of
    the minimum must not fix those coefficients on a face.
    """
    cfg = Config()
    model = SwayYawModel.from_settings(cfg.plant)
    der, box = derive_box(model), box_ranges(Envelope(), cfg.uncertainty, model)
    Gamma_m, Gamma_M = gamma_bounds(der, box, 1.0)
    gamma = ca.Function("g", [der.w], [ca.substitute(der.exprs["gamma"], der.symbols["wt"], 1.0)])
    rng = np.random.default_rng(0)
    vertices = np.where(rng.random((50000, box.lo.size)) < 0.5, box.lo, box.hi)
    values = np.asarray(gamma.map(vertices.shape[0])(vertices.T)).ravel()
    assert Gamma_m <= values.min() and values.max() <= Gamma_M
    assert values.min() <= Gamma_m * (1 + 1e-9) and Gamma_M * (1 - 1e-9) <= values.max()
