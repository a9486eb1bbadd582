"""Metrics, holding need and requirements of a recorded trace, whatever made it."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import toolbox
from toolbox.errors import ConfigError
from toolbox.profiles import load_profile
from toolbox.requirements import holding_p2p
from toolbox.requirements.need import holding_rudder, need_from_trace
from toolbox.sim.metrics import compute_metrics, rudder_limits
from toolbox.sim.trace import Trace

DESIGN = [0.328, 0.439, 1.962, 0.221]


@pytest.fixture(scope="module")
def sim() -> toolbox.SimulationResult:
    """The engineering design on the first two set points (30 s each), the rudder
    peak-to-peak counted beyond the linear model's need (the one the data estimates
    are compared with)."""
    cfg = load_profile("engineering")
    cfg = replace(
        cfg,
        simulation=replace(cfg.simulation, scenarios=("setpoint1", "setpoint2")),
        requirements=replace(cfg.requirements, p2p_basis="excess"),
    )
    return toolbox.simulate(cfg, gains=DESIGN)


def test_a_plain_trace_gives_the_simulators_metrics_bit_for_bit(
    sim: toolbox.SimulationResult,
) -> None:
    limits = rudder_limits(sim.loop.model)
    for tr, row in zip(sim.trajectories, sim.rows, strict=True):
        sig = tr.signals
        plain = Trace.from_arrays(
            sig.t.tolist(), tr.traces["psi"][0], sig.ref[0], tr.traces["delta"][0],
            tr.traces["delta_c"][0], sig.command_deg,
        )  # fmt: skip
        got = compute_metrics(plain, sim.config.metrics, *limits)
        for name, value in got.items():
            assert value[0] == row[name] or (math.isnan(value[0]) and math.isnan(row[name])), name


def test_a_frame_with_a_wrapped_heading_gives_the_same_metrics(
    sim: toolbox.SimulationResult,
) -> None:
    tr, row = sim.trajectories[1], sim.rows[1]
    frame = tr.to_frame().reset_index()
    offset = math.radians(170.0)  # the turn crosses +-180 deg: a compass wraps it
    frame["psi"] = np.angle(np.exp(1j * (frame["psi"] + offset)))
    frame["psi_d"] = frame["psi_d"] + offset
    frame = frame.rename(columns={"t": "t_s", "delta": "delta_rad", "delta_c": "delta_cmd_rad"})
    rep = toolbox.trace_metrics(frame, sim.config, need_method="harmonic", omega=0.5)
    for name in ("rmse_deg", "overshoot_pct", "final_rudder_p2p_deg", "rudder_rate_rms_deg_s"):
        assert rep.metrics[name] == pytest.approx(row[name], rel=1e-9), name
    assert rep.deployable == sim.to_dict()["scenarios"][1]["requirements_met"]
    assert rep.to_dict()["requirements"][3]["basis"] == sim.config.requirements.p2p_basis
    assert rep.to_dict()["requirements"][3]["value"] == pytest.approx(
        row["final_rudder_p2p_deg"] - rep.row["holding_rudder_p2p_deg"]
    ), "counted beyond the need estimated from the data"
    assert list(rep.to_frame().index) == ["trace"]


def test_the_holding_need_from_data_is_the_models_within_ten_percent(
    sim: toolbox.SimulationResult,
) -> None:
    model = holding_p2p(sim.loop.model, sim.config.disturbance)
    window = sim.config.metrics.steady_window
    for tr in sim.trajectories:
        t, delta = tr.signals.t, tr.traces["delta"]
        for method in ("harmonic", "lowpass"):
            est = need_from_trace(t, delta, window, method, omega=0.5)
            assert est.p2p_deg[0] == pytest.approx(model, rel=0.1), method
            assert est.p2p_deg[0] < 0.8 * np.degrees(np.ptp(delta[0, -1000:])), "not the total"
    bias = need_from_trace(t, delta, window, "harmonic", omega=0.5).bias_deg[0]
    D0, _ = holding_rudder(sim.loop.model, sim.config.disturbance.bias, 0.0)
    assert bias == pytest.approx(math.degrees(D0.real), abs=0.1)


def test_a_pure_sine_gives_its_peak_to_peak_whatever_the_window_covers() -> None:
    t = np.arange(0, 30, 0.01)
    delta = np.radians(0.3 + 0.9 * np.sin(0.5 * t + 1.0))
    est = need_from_trace(t, delta, 4.0, "harmonic", omega=0.5)  # a third of a period
    assert est.p2p_deg[0] == pytest.approx(1.8, rel=1e-9)
    assert est.bias_deg[0] == pytest.approx(0.3, rel=1e-9)
    assert need_from_trace(t, delta, 4.0, "harmonic", omega=0.0).p2p_deg[0] == 0.0


def test_bad_traces_are_one_line() -> None:
    t = np.arange(100) * 0.1
    z = np.zeros(100)
    with pytest.raises(ConfigError, match="not a uniform, increasing grid"):
        Trace.from_arrays(np.r_[t[:50], t[50:] + 0.05], z, z, z)
    with pytest.raises(ConfigError, match=r"delta has shape \(99,\), expected \(100,\)"):
        Trace.from_arrays(t, z, z, z[:99])
    with pytest.raises(ConfigError, match="no psi_d column"):
        toolbox.trace_metrics({"t": t, "psi": z, "delta": z})
    with pytest.raises(ConfigError, match=r"column 'yaw' \(psi\) not found"):
        toolbox.trace_metrics({"t": t, "psi": z, "delta": z}, columns={"psi": "yaw"}, psi_d=0.0)
    with pytest.raises(ConfigError, match=r"harmonic needs the disturbance's omega"):
        toolbox.trace_metrics({"t": t, "psi": z, "delta": z}, psi_d=0.0, need_method="harmonic")
    with pytest.raises(ConfigError, match=r"cutoff_hz = 9\.0 is out of range"):
        toolbox.trace_metrics({"t": t, "psi": z, "delta": z}, psi_d=0.0, cutoff_hz=9.0)
    with pytest.raises(ConfigError, match="expected a pandas frame"):
        toolbox.trace_metrics([1, 2, 3])


def test_a_trial_log_is_measured_like_its_frame(
    sim: toolbox.SimulationResult, tmp_path: Path
) -> None:
    import pandas as pd

    tr = sim.trajectories[1]
    frame = tr.to_frame().reset_index()
    log = pd.DataFrame({
        "t_s": frame["t"], "u_m_s": sim.loop.model.speed, "v_m_s": frame["v"],
        "r_rad_s": frame["r"], "psi_rad": frame["psi"], "delta_cmd_rad": frame["delta_c_sat"],
        "delta_rad": frame["delta"],
    })  # fmt: skip
    path = tmp_path / "step30.csv"
    log.to_csv(path, index=False)
    psi_d = math.radians(30.0)
    from_file = toolbox.trace_metrics(path, sim.config, psi_d=psi_d)
    from_frame = toolbox.trace_metrics(log, sim.config, psi_d=psi_d)
    assert from_file.metrics == pytest.approx(from_frame.metrics, rel=1e-12, nan_ok=True)
    assert from_file.metrics["rmse_deg"] == pytest.approx(sim.rows[1]["rmse_deg"], rel=1e-9)
    with pytest.raises(ConfigError, match="no psi_d column"):
        toolbox.trace_metrics(path, sim.config)
