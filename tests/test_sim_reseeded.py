"""``reseeded``: another noise realisation of a closed loop, bit for bit what
``build_closed_loop`` gives for the reseeded config."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from toolbox.config import Config
from toolbox.profiles import load_profile
from toolbox.sim.setup import build_closed_loop, reseeded


def _seeded(cfg: Config, seed: int) -> Config:
    return replace(cfg, simulation=replace(cfg.simulation, seed=seed))


def _same_loop(a, b) -> None:
    assert a.config == b.config
    assert a.law.name == b.law.name
    assert a.model.parameters == b.model.parameters
    assert len(a.signals) == len(b.signals)
    for x, y in zip(a.signals, b.signals, strict=True):
        assert x.name == y.name and x.hold == y.hold and x.dt == y.dt
        for field in ("t", "ref", "dist", "noise"):
            assert np.array_equal(getattr(x, field), getattr(y, field)), field


@pytest.mark.parametrize("profile", ["paper", "engineering"])
@pytest.mark.parametrize("controller", ["sosmc", "pid"])
def test_reseeded_is_the_fresh_build(profile: str, controller: str) -> None:
    cfg = load_profile(profile)
    cfg = replace(cfg, sensors=replace(cfg.sensors, sway_noise=0.01))  # every noise column
    loop = build_closed_loop(cfg, controller)
    for seed in (1, 7, 2000003):
        other = reseeded(loop, _seeded(cfg, seed), controller)
        _same_loop(other, build_closed_loop(_seeded(cfg, seed), controller))
        assert not np.array_equal(other.signals[0].noise, loop.signals[0].noise)
        assert other.signals[0].ref is loop.signals[0].ref  # shared, not rebuilt


def test_reseeded_rebuilds_on_any_other_difference() -> None:
    cfg = Config()
    loop = build_closed_loop(cfg)
    faster = replace(cfg, plant=replace(cfg.plant, speed=1.8))
    _same_loop(reseeded(loop, faster), build_closed_loop(faster))
    fewer = replace(cfg, simulation=replace(cfg.simulation, scenarios=("setpoint2",), seed=3))
    _same_loop(reseeded(loop, fewer), build_closed_loop(fewer))
    _same_loop(reseeded(loop, _seeded(cfg, 4), "pid"), build_closed_loop(_seeded(cfg, 4), "pid"))
