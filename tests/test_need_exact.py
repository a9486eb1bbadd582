"""The rudder holding the nonlinear plant on its heading against the disturbance."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from toolbox.config import Config
from toolbox.plant.model import SwayYawModel
from toolbox.requirements import RequirementSettings
from toolbox.requirements.need import holding_p2p, holding_p2p_exact, p2p_need, p2p_needs

DIST = Config().disturbance


def model(speed: float) -> SwayYawModel:
    return SwayYawModel.from_settings(replace(Config().plant, speed=speed))


def test_small_disturbances_give_the_linear_need() -> None:
    small = replace(DIST, amplitude=1e-4, bias=0.0)
    for speed in (1.0, 1.5, 2.0):
        exact = holding_p2p_exact([model(speed)], small, [1.0])[0]
        assert exact == pytest.approx(holding_p2p(model(speed), small), rel=1e-3)


def test_the_cross_flow_terms_raise_the_need_of_slow_disturbed_plants() -> None:
    """The quadratic sway damping makes a slow plant under a strong disturbance need
    more rudder than the linear model says; at speed the two agree closely."""
    slow = holding_p2p_exact([model(1.0)], DIST, [2.0])[0]
    assert slow > holding_p2p(model(1.0), DIST, 2.0) + 0.3
    fast = holding_p2p_exact([model(2.0)], DIST, [0.5])[0]
    assert fast == pytest.approx(holding_p2p(model(2.0), DIST, 0.5), rel=0.03)


def test_vectorised_over_plants_and_by_basis() -> None:
    models, scales = [model(1.0), model(1.7), model(1.3)], [1.5, 0.2, 1.0]
    batch = holding_p2p_exact(models, DIST, scales)
    alone = [holding_p2p_exact([m], DIST, [s])[0] for m, s in zip(models, scales, strict=True)]
    assert np.allclose(batch, alone, rtol=1e-12, atol=0)
    exact = RequirementSettings(p2p_basis="excess_exact")
    assert p2p_needs(exact, models, DIST, scales) == pytest.approx(batch.tolist(), rel=1e-12)
    linear = RequirementSettings(p2p_basis="excess")
    assert p2p_need(linear, models[0], DIST, 1.5) == holding_p2p(models[0], DIST, 1.5)
    assert p2p_needs(RequirementSettings(), models, DIST, scales) == [0.0, 0.0, 0.0]
    assert holding_p2p_exact(models, replace(DIST, omega=0.0), scales).tolist() == [0.0] * 3
