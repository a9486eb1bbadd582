"""Tuning: spaces, objective, CLI, determinism, records; every law (sosmc, fosmc, pid)."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from toolbox.cli import main
from toolbox.config import Config, load_config
from toolbox.control.sosmc import SuperTwisting
from toolbox.errors import ConfigError
from toolbox.optim.registry import OPTIMIZERS
from toolbox.recording.query import load_topic
from toolbox.sim.settings import SimulationSettings
from toolbox.tuning.run import make_objective, tune
from toolbox.tuning.settings import TuningSettings
from toolbox.tuning.space import make_space

SHORT = Config(simulation=SimulationSettings(scenarios=("setpoint1", "setpoint4")))


def run_json(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, dict, str]:
    try:
        code = main(list(argv))
    except SystemExit as exc:
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, (json.loads(out) if code == 0 else {}), err


def test_paper_space_moves_wt_only() -> None:
    cfg = Config()
    law = SuperTwisting
    space = make_space(law, cfg.tuning, cfg.controller.gain_vector("sosmc"), "paper")
    gains = space.to_gains(np.array([[0.3], [2.0]]))
    assert space.dim == 1
    assert np.array_equal(gains[:, :3], np.tile([0.5, 0.5, 1.5], (2, 1)))
    assert np.array_equal(gains[:, 3], [0.3, 2.0])


def test_objective_uses_common_random_numbers_and_penalises_divergence() -> None:
    obj = make_objective(SHORT)
    X = np.array([[0.5, 0.5, 1.5, 1.0], [1.0, 1.0, 1.0, 1.0], [1.0, 1e308, 1e308, 5.0]])
    batch = obj(X)
    alone = obj(X[1:2])
    assert batch[1] == alone[0], "a candidate's cost must not depend on its batch"
    assert batch[2] == SHORT.objective.penalty
    assert np.isfinite(batch).all() and batch[0] < batch[2]


def test_backends_agree() -> None:
    compiled = make_objective(SHORT, backend="auto")
    if compiled.backend != "compiled":
        pytest.skip("no C compiler")
    reference = make_objective(SHORT, backend="numpy")
    X = np.array([[0.5, 0.5, 1.5, 1.0], [2.0, 3.0, 1.0, 0.7]])
    assert np.allclose(compiled(X), reference(X), rtol=0, atol=1e-9)


def test_tuned_controller_beats_the_default_gains() -> None:
    res = tune(Config())  # SAR, full space, default budget
    default = make_objective(Config())(np.array([[0.5, 0.5, 1.5, 1.0]]))[0]
    assert res.result.n_evaluations == Config().tuning.budget
    assert res.cost < default
    assert res.rmse_deg.mean() == pytest.approx(res.cost)


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
def test_tune_cli_every_optimizer(
    name: str, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    code, rep, _ = run_json(
        capsys,
        "tune",
        "--optimizer",
        name,
        "--budget",
        "400",
        "--seed",
        "1",
        "--json",
        "--logs",
        str(tmp_path),
    )
    assert code == 0
    for key in ("optimizer", "seed", "space", "best", "cost", "rmse_deg", "evaluations", "run_dir"):
        assert key in rep
    assert set(rep["best"]) == {"lam", "mu1", "mu2", "wt"}
    assert len(rep["rmse_deg"]) == 4 and rep["evaluations"] == 400
    evals = load_topic(rep["run_dir"], "/optimizer/evaluations")
    assert len(evals) == 400 and evals["cost"].min() == pytest.approx(rep["cost"])
    assert "levant" in rep["conditions"]


def test_same_seed_same_numbers(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    argv = (
        "tune",
        "--optimizer",
        "gso",
        "--budget",
        "120",
        "--seed",
        "3",
        "--json",
        "--logs",
        str(tmp_path),
    )
    _, a, _ = run_json(capsys, *argv)
    _, b, _ = run_json(capsys, *argv)
    _, c, _ = run_json(capsys, *argv[:-4], "4", "--json", "--logs", str(tmp_path))
    assert a["best"] == b["best"] and a["cost"] == b["cost"] and a["run_dir"] != b["run_dir"]
    assert a["best"] != c["best"]


@pytest.mark.parametrize(
    ("argv", "culprit"),
    [
        (["--optimizer", "pso"], "pso"),
        (["--budget", "10", "--population", "20"], "budget = 10"),
        (["--population", "1"], "population"),
        (["--space", "half"], "tuning.space"),
    ],
)
def test_tune_bad_input(
    argv: list[str], culprit: str, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    code, _, err = run_json(capsys, "tune", "--logs", str(tmp_path), *argv)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and culprit in err


def test_bounds_low_above_high_in_config(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[tuning]\nwt_bounds = [3.0, 1.0]\n")
    code, _, err = run_json(capsys, "tune", "--config", str(cfg), "--logs", str(tmp_path))
    assert code == 2 and "tuning.wt_bounds" in err and len(err.strip().splitlines()) == 1


def test_tuning_settings_validate() -> None:
    with pytest.raises(ConfigError, match=r"tuning\.budget"):
        replace(TuningSettings(), budget=0)


@pytest.mark.parametrize(
    ("law", "names"), [("fosmc", {"lam", "k", "phi"}), ("pid", {"kp", "ki", "kd"})]
)
def test_tune_cli_baseline_laws(
    law: str, names: set[str], capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    argv = ("tune", "--controller", law, "--budget", "400", "--seed", "1", "--json")
    _, a, _ = run_json(capsys, *argv, "--logs", str(tmp_path / "a"))
    _, b, _ = run_json(capsys, *argv, "--logs", str(tmp_path / "b"))
    assert a["controller"] == law and set(a["best"]) == names
    assert a["evaluations"] == 400 and a["budget"] == 400
    assert a["best"] == b["best"] and a["cost"] == b["cost"] and a["rmse_deg"] == b["rmse_deg"]
    assert a["cost"] <= a["default_cost"] and "conditions" not in a
    evals = load_topic(a["run_dir"], "/optimizer/evaluations")
    assert len(evals) == 400 and names <= set(evals.columns)
    assert not {"lam", "mu1", "wt"} & set(evals.columns) - names


def test_paper_space_is_for_the_super_twisting_law_only(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    argv = ("tune", "--controller", "pid", "--space", "paper", "--logs", str(tmp_path))
    code, _, err = run_json(capsys, *argv)
    assert code == 2 and "paper space" in err and len(err.strip().splitlines()) == 1


def test_tuning_result_to_dict_and_frame() -> None:
    res = tune(SHORT, "pid", budget=40, population=10)  # numpy tuning: test_backend_costs.py
    rep = res.to_dict()
    assert rep["controller"] == "pid" and list(rep["best"]) == ["kp", "ki", "kd"]
    assert rep["evaluations"] == 40 and rep["scenarios"] == ["setpoint1", "setpoint4"]
    assert rep["best"] == dict(zip(("kp", "ki", "kd"), res.best_gains.tolist(), strict=True))
    frame = res.to_frame()
    assert list(frame["scenario"]) == ["setpoint1", "setpoint4"]
    assert np.array_equal(frame["rmse_deg"].to_numpy(), res.rmse_deg)
    assert frame["gain_kp"].iloc[0] == rep["best"]["kp"]
    assert res.history()["fes"][-1] == 40


def test_bounds_of_a_baseline_law_come_from_the_config(tmp_path: Path) -> None:
    path = tmp_path / "b.toml"
    path.write_text("[tuning.pid]\nkp_bounds = [0.5, 2.0]\n")
    cfg = load_config(path)
    obj = make_objective(cfg, "pid")
    assert obj.space.names == ("kp", "ki", "kd")
    assert obj.space.bounds[0].tolist() == [0.5, 2.0]
    assert obj.space.bounds[1].tolist() == list(cfg.tuning.pid.ki_bounds)


@pytest.mark.parametrize("law", ["fosmc", "pid"])
@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
def test_every_optimizer_tunes_the_baselines(law: str, name: str) -> None:
    a = tune(SHORT, law, optimizer=name, budget=60, population=10, seed=2)
    b = tune(SHORT, law, optimizer=name, budget=60, population=10, seed=2)
    assert a.result.n_evaluations == 60 and list(a.best) == list(a.loop.law.gain_names)
    assert a.to_dict()["best"] == b.to_dict()["best"] and a.cost == b.cost
    box = SHORT.tuning.bounds(law)
    assert all(box[k][0] <= v <= box[k][1] for k, v in a.best.items())


def test_default_gains_are_the_configured_ones_in_every_space() -> None:
    """The reduced space fixes wt at 1 while searching; the "default gains" row of
    the result is still the configured controller (here wt = 2)."""
    cfg = replace(
        SHORT, controller=replace(SHORT.controller, sosmc=replace(SHORT.controller.sosmc, wt=2.0))
    )
    configured = make_objective(cfg)(np.array([[0.5, 0.5, 1.5, 2.0]]))[0]
    for space in ("full", "reduced"):
        res = tune(cfg, space=space, budget=40, population=20)
        assert res.default_cost == configured, space
