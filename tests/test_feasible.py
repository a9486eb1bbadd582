"""What a vehicle can do, and requirements no controller can meet on it."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from toolbox.config import Config
from toolbox.plant.model import SwayYawModel
from toolbox.plant.params import DisturbanceSettings
from toolbox.profiles import load_profile
from toolbox.requirements.capability import holding, min_turn_time, steady_turn
from toolbox.requirements.need import holding_p2p
from toolbox.sim.feasible import InfeasibleError, check_feasible, infeasibilities


def slow_vehicle(cfg: Config, rudder: float = 0.4) -> SwayYawModel:
    """The stable Nomoto set with a weaker rudder: about 4.5 deg/s at 15 deg."""
    m = SwayYawModel.from_settings(replace(cfg.plant, coefficients="nomoto_stable"))
    c = m.coefficients
    weak = replace(c, Yuu_delta=rudder * c.Yuu_delta, Nuu_delta=rudder * c.Nuu_delta)
    return replace(m, coefficients=weak)


def test_the_turn_rate_of_the_toolbox_plant_is_the_known_one() -> None:
    model = SwayYawModel.from_settings(Config().plant)
    turn = steady_turn(model, model.delta_max, duration=20.0)
    assert math.degrees(turn.turn_rate) == pytest.approx(14.8, abs=0.05) and turn.settled
    assert 0 < turn.turn_accel < 1.0 and 0.3 < turn.rise_time < 1.0


def test_the_least_turn_time_is_the_trapezoid_or_the_triangle() -> None:
    assert min_turn_time(math.radians(90), math.radians(4), math.radians(2)) == pytest.approx(24.5)
    assert min_turn_time(math.radians(2), math.radians(4), math.radians(2)) == pytest.approx(2.0)
    assert min_turn_time(0.0, 0.1, 0.1) == 0.0 and math.isinf(min_turn_time(1.0, 0.0, 1.0))


def test_the_holding_rudder_is_the_needs_sine() -> None:
    model, dist = SwayYawModel.from_settings(Config().plant), DisturbanceSettings()
    hold = holding(model, dist)
    assert math.degrees(2 * hold.amplitude) == pytest.approx(holding_p2p(model, dist))
    assert hold.rate == pytest.approx(hold.amplitude * dist.omega)


def test_the_shipped_profiles_are_feasible_on_the_toolbox_plant() -> None:
    for name in ("paper", "engineering"):
        assert infeasibilities(load_profile(name)) == []


def test_a_long_turn_on_a_slow_vehicle_is_infeasible_in_one_line() -> None:
    cfg = load_profile("engineering")
    slow = slow_vehicle(cfg)
    found = infeasibilities(cfg, slow)
    assert [(f.requirement, f.scenario) for f in found] == [
        ("final_max_abs_error_deg", "setpoint4")
    ]
    with pytest.raises(InfeasibleError, match=r"^requirements infeasible on the nominal plant"):
        check_feasible(cfg, slow)
    longer = replace(cfg.simulation.available["setpoint4"], name="long90", duration=40.0)
    names = ("setpoint1", "setpoint2", "setpoint3", "long90")
    cfg = replace(cfg, simulation=replace(cfg.simulation, custom=(longer,), scenarios=names))
    assert infeasibilities(cfg, slow) == [], "a run long enough for the turn is feasible"


def test_a_disturbance_beyond_the_rudder_or_a_total_p2p_limit_is_infeasible() -> None:
    cfg = load_profile("paper")
    strong = replace(
        cfg,
        disturbance=replace(cfg.disturbance, bias=0.3, amplitude=0.8),
        uncertainty=replace(cfg.uncertainty, disturbance_scale=(0.0, 1.25)),  # within 1 rad/s^2
        campaign=replace(
            cfg.campaign,
            uncertainty=replace(cfg.campaign.uncertainty, disturbance_scale=(0.0, 1.25)),
        ),
    )
    reasons = [f.requirement for f in infeasibilities(strong)]
    assert reasons[:2] == ["all", "final_rudder_p2p_deg"]
    tight = replace(cfg, requirements=replace(cfg.requirements, final_rudder_p2p_deg=1.0))
    assert [f.requirement for f in infeasibilities(tight)] == ["final_rudder_p2p_deg"]
    excess = replace(tight, requirements=replace(tight.requirements, p2p_basis="excess"))
    assert infeasibilities(excess) == []
