"""The compiled kernel reproduces the numpy reference path's metrics to 1e-9."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import law_config

from toolbox.sim.compiled import CompiledSimulator, find_compiler, numpy_results
from toolbox.sim.compiled.inputs import TRACE_ONLY_METRICS
from toolbox.sim.metrics import METRIC_NAMES
from toolbox.sim.setup import ClosedLoop, build_closed_loop

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")

#: Two set points (10 and 90 deg) keep the numpy reference runs short.
SCENARIOS = ("setpoint1", "setpoint4")
#: Per law: nominal, aggressive (saturating) and extreme gains (sosmc and pid overflow
#: to a non-finite command and are flagged as diverged; fosmc's command stays finite).
GAINS = {
    "sosmc": [[0.5, 0.5, 1.5, 1.0], [5.0, 50.0, 30.0, 10.0], [1.0, 1e308, 1e308, 1e308]],
    "fosmc": [[0.5, 0.3, 0.05], [4.0, 5.0, 0.01], [1.0, 1e308, 1e-300]],
    "pid": [[1.5, 0.3, 2.0], [30.0, 20.0, 0.1], [1e308, 1e308, 1e308]],
}
#: numpy's own tanh differs from the C library's by an ulp; only smooth (not
#: chattering) candidates agree to 1e-9, see ``matches_numpy_bitwise``.
TANH_GAINS = [[0.5, 0.3, 0.05], [2.0, 5.0, 0.2], [1.0, 1e308, 1e-300]]


CASES = {
    "sosmc": law_config("sosmc"),
    "sosmc_implicit": law_config("sosmc", discretisation="implicit"),
    "sosmc_hold2_rate_limit_current": law_config(
        "sosmc", rate_hz=50.0, rudder_rate_max_deg_s=20.0, current_speed=0.3
    ),
    "fosmc_sat": law_config("fosmc", "sat"),
    "fosmc_sign": law_config("fosmc", "sign"),
    "fosmc_tanh": law_config("fosmc", "tanh"),
    "pid": law_config("pid"),
    # Speed-scheduled laws away from the design speed (sigma = (1.5 / 1.8)^2), model and
    # reference feed-forward (a prefiltered reference, so psi_d_ddot is not zero).
    "fosmc_sat_speed": law_config("fosmc", "sat", schedule="speed", speed=1.8),
    "pid_speed_model": law_config("pid", schedule="speed", feedforward="model", speed=1.8),
    "pid_speed_reference_prefilter": law_config(
        "pid", schedule="speed", feedforward="reference", prefilter=True, speed=1.2
    ),
    "pid_model_hold2_rate_limit": law_config(
        "pid", rate_hz=50.0, feedforward="model", rudder_rate_max_deg_s=20.0
    ),
}


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One kernel cache for the module."""
    return tmp_path_factory.mktemp("kernels")


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request: pytest.FixtureRequest, cache: Path) -> tuple[ClosedLoop, np.ndarray, list]:
    """A closed loop, its gains and the compiled results."""
    cl = build_closed_loop(CASES[request.param], scenarios=SCENARIOS)
    tanh = request.param.endswith("tanh")
    gains = np.array(TANH_GAINS if tanh else GAINS[cl.law.name])
    return cl, gains, CompiledSimulator(cl, cache).run(gains)


def test_metrics_agree_to_1e9(case: tuple[ClosedLoop, np.ndarray, list]) -> None:
    cl, gains, compiled = case
    with np.errstate(over="ignore", invalid="ignore"):
        reference = numpy_results(cl, gains)
    for fast, ref in zip(compiled, reference, strict=True):
        np.testing.assert_array_equal(fast.diverged, ref.diverged)
        np.testing.assert_allclose(fast.final_state, ref.final_state, rtol=1e-9, atol=1e-9)
        for name in METRIC_NAMES:
            if name in TRACE_ONLY_METRICS:
                assert np.isnan(fast.metrics[name]).all()
                continue
            np.testing.assert_allclose(
                fast.metrics[name], ref.metrics[name], rtol=1e-9, atol=1e-9, err_msg=name
            )


def test_cases_cover_divergence_and_saturation(case: tuple[ClosedLoop, np.ndarray, list]) -> None:
    cl, _, compiled = case
    assert not any(res.diverged[0] for res in compiled)
    if cl.law.name == "sosmc" and cl.law.discretisation == "explicit":
        assert all(res.diverged[2] for res in compiled)
    if cl.law.name == "sosmc" and cl.law.discretisation == "implicit":
        # the implicit term stays finite for any gains: U_st -> nu - s / (h gamma)
        assert not any(res.diverged[2] for res in compiled)
    assert max(res.metrics["saturated_fraction"][1] for res in compiled) > 0.1
    assert math.isfinite(float(compiled[0].metrics["rmse_deg"][0]))


def test_requirement_metrics_on_both_paths(case: tuple[ClosedLoop, np.ndarray, list]) -> None:
    """The rudder's steady peak-to-peak and the time at a limit are accumulated by
    the kernel (not trace-only) and mean what they say: at most 1, at least the
    saturated share, above it where the rate limit binds."""
    cl, _, compiled = case
    assert "final_rudder_p2p_deg" not in TRACE_ONLY_METRICS
    for res in compiled:
        m = res.metrics
        assert np.isfinite(m["final_rudder_p2p_deg"]).all()
        assert (m["final_rudder_p2p_deg"] >= 0).all()
        assert (m["limit_fraction"] >= m["saturated_fraction"]).all()
        assert (m["limit_fraction"] <= 1.0).all()
    if cl.model.rate_max < math.inf:
        assert any(
            (r.metrics["limit_fraction"] > r.metrics["saturated_fraction"]).any() for r in compiled
        )
    else:
        for res in compiled:
            np.testing.assert_array_equal(
                res.metrics["limit_fraction"], res.metrics["saturated_fraction"]
            )
