"""The rudder holding the nonlinear plant on its heading against the disturbance."""

from __future__ import annotations

from dataclasses import replace

import pytest

from toolbox.config import Config
from toolbox.plant.model import SwayYawModel
from toolbox.profiles import load_profile
from toolbox.requirements import RequirementSettings
from toolbox.requirements.need import holding_p2p, holding_p2p_exact, p2p_need, p2p_needs
from toolbox.tuning.ensemble import HELD_OUT_STREAM, TUNING_STREAM, draw_members
from toolbox.tuning.scores import RequirementConstraint, known_needs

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
    # the same doubles: the certificate computes the nominal plant's need in its batch
    assert batch.tolist() == alone
    exact = RequirementSettings(p2p_basis="excess_exact")
    assert p2p_needs(exact, models, DIST, scales) == batch.tolist()
    linear = RequirementSettings(p2p_basis="excess")
    assert p2p_need(linear, models[0], DIST, 1.5) == holding_p2p(models[0], DIST, 1.5)
    assert p2p_needs(RequirementSettings(), models, DIST, scales) == [0.0, 0.0, 0.0]
    assert holding_p2p_exact(models, replace(DIST, omega=0.0), scales).tolist() == [0.0] * 3


def test_needs_a_constraint_holds_are_reused_only_for_the_same_plants() -> None:
    """The held-out and in-sample scores reuse the constraint's needs when its plants are
    theirs (drawn for any law: the need does not involve it), never for other plants."""
    cfg = load_profile("engineering")
    members = draw_members(cfg, "sosmc", 3, TUNING_STREAM)
    constraint = RequirementConstraint(cfg, members)
    same = known_needs(constraint, cfg, draw_members(cfg, "pid", 3, TUNING_STREAM))
    assert same is constraint.needs
    assert same == p2p_needs(cfg.requirements, [c.model for c in members], cfg.disturbance,
                             [c.disturbance_scale for c in members])  # fmt: skip
    other = draw_members(cfg, "sosmc", 3, HELD_OUT_STREAM)
    assert known_needs(constraint, cfg, other) is None
    assert known_needs(constraint, cfg, ()) is None
    linear = replace(cfg, requirements=replace(cfg.requirements, p2p_basis="excess"))
    assert known_needs(constraint, linear, members) is None
