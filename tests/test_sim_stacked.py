"""Every scenario in one batch gives the traces of one run per scenario, bit for bit: on
numpy, and on the compiled trace kernel (``backend="auto"`` with a C compiler)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from conftest import law_config

from toolbox.config import Config
from toolbox.sim.setup import build_closed_loop
from toolbox.sim.stacked import simulate_scenarios, stackable

#: Three set points, shortened to 4 s (the batch layout, not the horizon, is under test).
SCENARIOS = ("short1", "short3", "short4")
#: Per law: nominal, saturating and overflowing (diverged) gains.
GAINS = {
    "sosmc": [[0.5, 0.5, 1.5, 1.0], [5.0, 50.0, 30.0, 10.0], [1.0, 1e308, 1e308, 1e308]],
    "fosmc": [[0.5, 0.3, 0.05], [2.0, 5.0, 0.2], [1.0, 1e308, 1e-300]],
    "pid": [[1.5, 0.3, 2.0], [30.0, 20.0, 0.1], [1e308, 1e308, 1e308]],
}


def _config(kind: str, switching: str = "sat", rate_hz: float = 100.0, **plant: float) -> Config:
    """A law case (:func:`law_config`) on the short scenarios."""
    cfg = law_config(kind, switching, rate_hz, **plant)
    sim = cfg.simulation
    short = tuple(
        replace(sim.available[f"setpoint{n[-1]}"], name=n, duration=4.0) for n in SCENARIOS
    )
    return replace(cfg, simulation=replace(sim, custom=short, scenarios=SCENARIOS))


CASES = {
    "sosmc": _config("sosmc"),
    "sosmc_hold2_rate_limit_current": _config(
        "sosmc", rate_hz=50.0, rudder_rate_max_deg_s=20.0, current_speed=0.3
    ),
    "fosmc_tanh": _config("fosmc", "tanh"),
    "pid": _config("pid"),
}


@pytest.mark.parametrize("backend", ["numpy", "auto"])
@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("rows", [slice(0, 1), slice(0, 3)])
def test_one_batch_equals_one_run_per_scenario(name: str, rows: slice, backend: str) -> None:
    loop = build_closed_loop(CASES[name], scenarios=SCENARIOS)
    gains = np.array(GAINS[loop.law.name])[rows]
    assert stackable(loop.signals)
    with np.errstate(all="ignore"):
        fast, slow = simulate_scenarios(loop, gains, backend), loop.simulate(gains)
    assert [f.signals.name for f in fast] == list(SCENARIOS)
    for f, s in zip(fast, slow, strict=True):
        assert f.signals is s.signals
        assert f.traces.keys() == s.traces.keys()
        for key in s.traces:
            bits = f.traces[key].view(np.int64) == s.traces[key].view(np.int64)
            assert bits.all(), f"{key}: {np.count_nonzero(~bits)} values differ"
        np.testing.assert_array_equal(f.diverged, s.diverged)
        np.testing.assert_array_equal(f.final_state, s.final_state)
        for mf, ms in zip(loop.metrics([f]), loop.metrics([s]), strict=True):
            for key in ms:
                np.testing.assert_array_equal(mf[key], ms[key], err_msg=key)
    if rows.stop == 3 and loop.law.name == "sosmc":
        assert fast[0].diverged[2], "the overflowing candidate is flagged"


def test_scenarios_on_other_grids_fall_back() -> None:
    cfg = CASES["pid"]
    sim = cfg.simulation
    longer = (*sim.custom[:-1], replace(sim.custom[-1], duration=5.0))
    loop = build_closed_loop(replace(cfg, simulation=replace(sim, custom=longer)))
    assert not stackable(loop.signals)
    gains = np.array(GAINS["pid"][:1])
    fast, slow = simulate_scenarios(loop, gains), loop.simulate(gains)
    assert [f.batch for f in fast] == [1] * len(loop.signals)
    np.testing.assert_array_equal(fast[-1].traces["psi"], slow[-1].traces["psi"])
    assert fast[-1].traces["psi"].shape[1] == slow[0].traces["psi"].shape[1] + 100
