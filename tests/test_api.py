"""The front door: ``import toolbox`` is cheap, names load lazily, results are objects."""

from __future__ import annotations

import subprocess
import sys

import pandas as pd
import pytest

import toolbox

IMPORT_EVERY_MODULE = """
import importlib, pkgutil, sys
import matplotlib
matplotlib.use("svg")
import toolbox
for info in pkgutil.walk_packages(toolbox.__path__, "toolbox."):
    if info.name != "toolbox.__main__":
        importlib.import_module(info.name)
print(matplotlib.get_backend())
"""


def test_importing_every_module_leaves_the_matplotlib_backend_alone() -> None:
    out = subprocess.run(
        [sys.executable, "-c", IMPORT_EVERY_MODULE], capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "svg"


def test_import_toolbox_loads_nothing_heavy() -> None:
    code = "import sys, toolbox; print(sorted(m for m in ('numpy', 'pandas') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_every_public_name_resolves() -> None:
    for name in toolbox.__all__:
        assert getattr(toolbox, name) is not None
    assert set(toolbox.__all__) <= set(dir(toolbox))
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = toolbox.nope  # type: ignore[attr-defined]


def test_simulate_returns_a_result_with_dict_and_frame() -> None:
    res = toolbox.simulate(controller="pid", scenarios="setpoint1")
    d = res.to_dict()
    assert d["controller"] == "pid" and list(d["gains"]) == ["kp", "ki", "kd"]
    frame = res.to_frame()
    assert isinstance(frame, pd.DataFrame) and list(frame.index) == ["setpoint1"]
    assert frame.loc["setpoint1", "rmse_deg"] == d["scenarios"][0]["rmse_deg"] > 0
    assert d["mean_rmse_deg"] == res.mean_rmse_deg


def test_simulate_rejects_bad_requests_in_one_line() -> None:
    with pytest.raises(toolbox.errors.ConfigError, match="unknown controller 'lqr'"):
        toolbox.simulate(controller="lqr")
    with pytest.raises(toolbox.errors.ConfigError, match="unknown scenario 'nope'"):
        toolbox.simulate(scenarios="nope")
    with pytest.raises(toolbox.errors.ConfigError, match="seed = -1"):
        toolbox.simulate(seed=-1)


def test_trajectories_to_frame_has_the_traces_by_time() -> None:
    res = toolbox.simulate(scenarios="setpoint1")
    tr = res.trajectories[0]
    frame = tr.to_frame()
    assert frame.index.name == "t" and len(frame) == tr.signals.n_steps
    assert {"psi", "r", "delta", "x", "delta_c", "psi_d", "d"} <= set(frame.columns)
    assert frame["psi"].to_numpy().tolist() == tr.traces["psi"][0].tolist()


def test_tune_linearise_and_conditions_through_the_front_door() -> None:
    res = toolbox.tune(toolbox.Config(), optimizer="gwo", budget=60, seed=3)
    frame = res.to_frame()
    assert len(frame) == 4 and frame["cost"].iloc[0] == res.cost == res.to_dict()["cost"]
    assert set(res.best) == {"lam", "mu1", "mu2", "wt"}
    lin = toolbox.linearise(toolbox.Config())
    assert lin.nomoto.T2 < 0  # REMUS 100 is open-loop unstable straight ahead
    rep = toolbox.check_conditions(gains=res.best_gains)
    assert rep.to_dict()["gains"] == res.best
    assert list(rep.to_frame().index) == ["levant", "moreno_osorio"]


def test_the_step_api_is_on_the_front_door() -> None:
    ctrl = toolbox.HeadingController.from_nominal(
        "fosmc", {"lam": 0.5, "k": 0.3, "phi": 0.05}, dt=0.1, C1=-0.5, C2=-6.8, C3=1.6,
        actuator=toolbox.Actuator(0.26, command_rate_max=0.35),
    )  # fmt: skip
    delta = ctrl.step(0.0, 0.0, 0.0, 0.5, t=0.0)
    assert ctrl.command.raw > delta == 0.35 * 0.1  # the rate limit caps the first sample
    assert toolbox.ReferenceModel(dt=0.1, psi0=0.2).step(0.5).psi_d == 0.2
    assert isinstance(ctrl.get_state(), toolbox.ControllerState)
