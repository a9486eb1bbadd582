"""Speed-scheduled PID and first-order SMC with model feed-forward (control/schedule.py).

At the design speed with the feed-forward off the scheduled laws are the plain ones,
bit for bit; away from it the schedule is the nominal model's rudder effectiveness
ratio, (U_design / U)^2; the scheduled PID with model feed-forward keeps its step response
across speeds where the plain PID does not; bad settings are one-line errors.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from toolbox.cli import main
from toolbox.config import Config, load_config
from toolbox.control.base import NominalModel
from toolbox.control.factory import build_law
from toolbox.control.needs import law_needs, needs_text
from toolbox.control.pid import PID
from toolbox.errors import ConfigError
from toolbox.plant.params import DisturbanceSettings
from toolbox.profiles import load_profile
from toolbox.sim.compiled import CompiledSimulator, find_compiler
from toolbox.sim.scenarios import Prefilter
from toolbox.sim.setup import ClosedLoop, build_closed_loop
from toolbox.sim.signals import SensorSettings
from toolbox.tuning.ensemble import TUNING_STREAM, draw_members

QUIET = SensorSettings(0.0, 0.0, 0.0)
CALM = DisturbanceSettings(bias=0.0, amplitude=0.0)


def loop(
    kind: str,
    speed: float = 1.5,
    schedule: str = "none",
    feedforward: str = "none",
    scenarios: tuple[str, ...] = ("setpoint2",),
    **cfg_fields: object,
) -> ClosedLoop:
    """The default problem with law ``kind``, its schedule and feed-forward, at ``speed``."""
    cfg = replace(Config(), **cfg_fields)  # type: ignore[arg-type]
    c = cfg.controller
    ctrl = replace(
        c,
        kind=kind,
        pid=replace(c.pid, schedule=schedule, feedforward=feedforward),
        fosmc=replace(c.fosmc, schedule=schedule),
    )
    cfg = replace(cfg, controller=ctrl, plant=replace(cfg.plant, speed=speed))
    return build_closed_loop(cfg, scenarios=scenarios)


@pytest.mark.parametrize("kind", ["pid", "fosmc"])
def test_at_the_design_speed_the_scheduled_law_is_the_plain_one_bit_for_bit(kind: str) -> None:
    plain, sched = loop(kind), loop(kind, schedule="speed")
    assert sched.law.schedule == "speed" and sched.law.design_C3h == sched.law.nominal.C3h
    gains = np.array([plain.default_gains, 2.5 * plain.default_gains])  # linear and saturating
    for a, b in zip(plain.simulate(gains), sched.simulate(gains), strict=True):
        for name, trace in a.traces.items():
            np.testing.assert_array_equal(trace, b.traces[name], err_msg=name)


@pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
@pytest.mark.parametrize("kind", ["pid", "fosmc"])
def test_the_compiled_kernel_reduces_bit_for_bit_too(kind: str, tmp_path: Path) -> None:
    """``C3h_design`` is a constant of the kernel, ``C3h`` a run-time input: their ratio is
    exactly 1 at the design speed, so every metric is the plain kernel's."""
    plain, sched = loop(kind), loop(kind, schedule="speed")
    gains = np.array([plain.default_gains, 2.5 * plain.default_gains])
    a = CompiledSimulator(plain, tmp_path).run(gains)
    b = CompiledSimulator(sched, tmp_path).run(gains)
    for x, y in zip(a, b, strict=True):
        for name, value in x.metrics.items():
            np.testing.assert_array_equal(value, y.metrics[name], err_msg=name)


@pytest.mark.parametrize("kind", ["pid", "fosmc"])
def test_away_from_it_the_schedule_is_the_models_rudder_ratio(kind: str) -> None:
    """On the speed-scaled nominal model ``C3h_design / C3h(U) = (U_design / U)^2``, and
    the scheduled command is the plain one's scheduled term times it."""
    for speed in (1.0, 2.0):
        sched = loop(kind, speed, "speed")
        ratio = sched.law.design_C3h / sched.law.nominal.C3h
        assert ratio == pytest.approx((1.5 / speed) ** 2, rel=1e-12)
        plain = loop(kind, speed)
        g = plain.default_gains[None, :]
        a, b = plain.simulate(g)[0], sched.simulate(g)[0]
        assert np.abs(a.traces["delta_c"] - b.traces["delta_c"]).max() > 0.05, "it schedules"
    # The ensemble's members get their own speed's model and the C3h_design.
    eng = load_profile("engineering")
    for case in draw_members(eng, "pid", 3, TUNING_STREAM):
        law = case.law
        assert law.design_C3h == pytest.approx(1.5958140719212808, rel=1e-12)
        assert law.design_C3h / law.nominal.C3h == pytest.approx((1.5 / case.model.speed) ** 2)


def test_model_feedforward_is_the_equivalent_control_without_its_lam_term() -> None:
    pid = loop("pid", 1.8, "none", "model", sensors=QUIET)
    tr = pid.simulate(pid.default_gains[None, :])[0].traces
    # U_eq = (psi_d_ddot - lam e_dot - C1h r - C2h beta) / C3h with lam = 0, psi_d_ddot = 0
    # (a step), on the run's own measurements and the model at 1.8 m/s.
    n = pid.law.nominal
    assert n.C3h == pytest.approx(1.5958140719212808 * (1.8 / 1.5) ** 2, rel=1e-12)
    expected = (-n.C1h * tr["r_meas"][0] - n.C2h * tr["beta"][0]) / n.C3h
    np.testing.assert_allclose(tr["u_eq"][0], expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(tr["delta_c"][0], tr["u_eq"][0] + tr["u_st"][0])
    # The reference feed-forward reads the reference alone: psi_d_ddot / C3h.
    sim = replace(Config().simulation, prefilter=Prefilter(enabled=True, omega=1.0))
    ref = loop("pid", 1.8, "none", "reference", sensors=QUIET, simulation=sim)
    got = ref.simulate(ref.default_gains[None, :])[0].traces["u_eq"][0]
    sig = ref.signals[0]
    np.testing.assert_array_equal(got, sig.ref[2] / n.C3h)
    assert np.abs(got).max() > 0.01, "the prefiltered reference accelerates"


def _step_shape(kind: str, speed: float, schedule: str, feedforward: str) -> tuple[float, float]:
    """Overshoot (%) and settling time (s) of a 10 deg step, noise and disturbance off."""
    cl = loop(kind, speed, schedule, feedforward, ("setpoint1",), sensors=QUIET, disturbance=CALM)
    gains = np.array([[0.5, 0.05, 1.5]])  # moderate: the rudder never saturates
    m = cl.metrics(cl.simulate(gains))[0]
    assert m["saturated_fraction"][0] == 0.0
    return float(m["overshoot_pct"][0]), float(m["settling_time_s"][0])


def test_the_scheduled_pid_keeps_its_step_response_across_speeds() -> None:
    """Speeds 1-2 m/s on the nominal model: with the schedule and the model feed-forward
    (the engineering profile's PID) overshoot and settling stay put; the plain PID's
    overshoot more than doubles from 2 m/s to 1 m/s; the schedule alone is not enough
    (the hull's damping C1 ~ U and Munk term C2 ~ U^2 do not follow C3h_design / C3h)."""
    speeds = (1.0, 1.5, 2.0)
    shapes = {
        form: np.array([_step_shape("pid", u, *form) for u in speeds])
        for form in (("speed", "model"), ("none", "none"), ("speed", "none"))
    }
    over, settle = shapes[("speed", "model")].T
    assert np.ptp(over) < 1.0 and np.ptp(settle) < 0.5
    plain = shapes[("none", "none")][:, 0]
    assert plain[0] > 2.0 * plain[-1] and np.ptp(plain) > 20.0
    assert np.ptp(shapes[("speed", "none")][:, 0]) > 5.0


@pytest.mark.parametrize(
    ("text", "culprit"),
    [
        ("[controller.pid]\nschedule = 'gain'\n", "controller.pid.schedule = 'gain'"),
        ("[controller.pid]\nfeedforward = true\n", "controller.pid.feedforward"),
        ("[controller.pid]\nfeedforward = 'psi'\n", "allowed: none, reference, model"),
        ("[controller.fosmc]\nschedule = 'Speed'\n", "controller.fosmc.schedule"),
        ("[controller.fosmc]\nfeedforward = 'model'\n", "unknown key 'feedforward'"),
        ("[controller]\ndesign_speed = 0.0\n", "controller.design_speed = 0.0"),
        ("[controller]\ndesign_speed = 'cruise'\n", "controller.design_speed"),
    ],
)
def test_bad_schedule_settings_name_the_file_and_key(
    tmp_path: Path, text: str, culprit: str
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        load_config(path)
    assert culprit in str(err.value) and "\n" not in str(err.value)


def test_a_scheduled_law_without_its_model_is_refused_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(ConfigError, match="pid: the speed schedule and the feed-forward need"):
        build_law("pid", None, 0.26, 0.01, feedforward="model")
    with pytest.raises(
        ConfigError,
        match=r"controller.pid: schedule = 'speed' needs C3h_design, the model's C3h at the",
    ):
        PID(0.26, 0.01, nominal=NominalModel(-0.5, -6.8, 1.6), schedule="speed")
    with pytest.raises(ConfigError, match=r"C3h_design = -1.0 must be > 0"):
        PID(0.26, schedule="speed", design_C3h=-1.0)
    bad = tmp_path / "bad.toml"
    bad.write_text("[controller.pid]\nschedule = 'fast'\n")
    code = main(["simulate", "--controller", "pid", "--config", str(bad), "--json"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "controller.pid.schedule = 'fast'" in err and "\n" not in err


def test_what_each_law_needs_is_read_off_the_law() -> None:
    eng, paper = load_profile("engineering"), Config()
    plain = law_needs(build_closed_loop(paper, "pid", ("setpoint1",)).law)
    assert plain["model"] == [] and plain["measured"] == ["psi", "r"]
    assert needs_text(plain).startswith("measured psi, r; reference psi_d, psi_d_dot; no model")
    pid = law_needs(build_closed_loop(eng, "pid", ("setpoint1",)).law)
    assert pid["measured"] == ["psi", "r", "beta"] and pid["reference"][-1] == "psi_d_ddot"
    assert pid["model"] == ["C1h", "C2h", "C3h at the measured speed U", "C3h at the design speed"]
    assert pid["settings"] == {"schedule": "speed", "feedforward": "model"}
    fo = law_needs(build_closed_loop(eng, "fosmc", ("setpoint1",)).law)
    assert fo["model"][-1] == "C3h at the design speed" and fo["settings"]["switching"] == "sat"
    st = law_needs(build_closed_loop(eng, "sosmc", ("setpoint1",)).law)
    assert st["model"] == ["C1h", "C2h", "C3h at the measured speed U"]
    assert st["settings"] == {"discretisation": "implicit"}
    sched_only = replace(eng.controller, pid=replace(eng.controller.pid, feedforward="none"))
    law = build_closed_loop(replace(eng, controller=sched_only), "pid", ("setpoint1",)).law
    assert law_needs(law)["model"] == ["C3h at the measured speed U", "C3h at the design speed"]


def test_the_scheduled_first_order_smc_has_no_limit_cycle_at_high_speed() -> None:
    """At 2 m/s with the 20 deg/s rudder (default noise and disturbance) the plain
    law's boundary layer, a rudder amplitude, is too steep: the rudder limit-cycles.
    Scheduled, the layer keeps the design speed's slope in yaw acceleration."""
    gains = np.array([[0.29, 0.875, 0.047]])
    p2p = {}
    for schedule in ("none", "speed"):
        plant = replace(Config().plant, speed=2.0, rudder_rate_max_deg_s=20.0)
        cl = loop("fosmc", 2.0, schedule, scenarios=("setpoint1",), plant=plant)
        p2p[schedule] = float(cl.metrics(cl.simulate(gains))[0]["final_rudder_p2p_deg"][0])
    assert p2p["none"] > 10.0 and p2p["speed"] < 3.0
