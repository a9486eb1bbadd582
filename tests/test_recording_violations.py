"""``/optimizer/evaluations`` of a constrained tuning run: violation and feasible flag,
read back from the MCAP file and the Rerun recording; unconstrained runs unchanged."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

from toolbox.cli import main
from toolbox.control.sosmc import SuperTwisting
from toolbox.optim import make_optimizer
from toolbox.optim.feasibility import Scored
from toolbox.optim.result import OptimizeResult
from toolbox.recording import RunRecorder, load_topic
from toolbox.recording.topics import TOPICS
from toolbox.tuning.record import TuningLogger
from toolbox.tuning.settings import TuningSettings
from toolbox.tuning.space import make_space

TOPIC = "/optimizer/evaluations"
GAINS = ["lam", "mu1", "mu2", "wt"]


def recorded_tuning(logs: Path, constrained: bool) -> tuple[RunRecorder, OptimizeResult]:
    """A 60-FE GA run over the full space, logged as ``sosmc tune`` logs it.

    The constraint ``lam <= 2`` is violated by about half the box.
    """
    space = make_space(SuperTwisting, TuningSettings(), np.ones(4), "full")

    def fun(X: np.ndarray) -> np.ndarray | Scored:
        cost = np.sum(X**2, axis=1)
        return Scored(cost, np.maximum(0.0, X[:, 0] - 2.0)) if constrained else cost

    with RunRecorder.create(logs, "tuning", {}, seed=0) as rec:
        logger = TuningLogger(rec, SuperTwisting, space)
        opt = make_optimizer("ga", population=10)
        res = opt.minimize(fun, space.bounds, 60, np.random.default_rng(0), callback=logger)
    return rec, res


def rrd_series(rec: RunRecorder) -> tuple[list[str], np.ndarray]:
    """Legend names and values (N, K) of the evaluations entity of the Rerun recording."""
    path = "/signals/tuning/optimizer/evaluations"
    chunks = [c for c in RrdReader(rec.rrd_path).stream().to_chunks() if c.entity_path == path]
    names: list[str] = []
    rows: list[np.ndarray] = []
    for chunk in chunks:
        batch = chunk.to_record_batch()
        for col in batch.schema.names:
            cells = batch.column(col).to_pylist()
            if col.endswith("SeriesLines:names"):
                names = [n for cell in cells if cell for n in cell]
            elif col.endswith("Scalars:scalars"):
                rows += [np.asarray(cell) for cell in cells if cell is not None]
    return names, np.vstack(rows)


def test_constrained_run_records_violation_and_feasibility(tmp_path: Path) -> None:
    rec, res = recorded_tuning(tmp_path, constrained=True)
    frame = load_topic(rec.run_dir, TOPIC)
    assert list(frame.columns[4:]) == ["fe", *GAINS, "cost", "violation", "feasible"]
    assert res.violations is not None
    assert frame["violation"].to_numpy().tobytes() == res.violations.tobytes()
    assert frame["feasible"].tolist() == (res.violations == 0.0).tolist()
    assert frame["feasible"].dtype == bool
    assert 0 < frame["feasible"].sum() < len(frame) == 60  # both kinds were proposed
    lam = frame["lam"].to_numpy()
    np.testing.assert_array_equal(frame["violation"], np.maximum(0.0, lam - 2.0))
    names, values = rrd_series(rec)
    assert names[-2:] == ["violation [1]", "feasible [1]"]
    np.testing.assert_array_equal(values[:, -2], res.violations)
    np.testing.assert_array_equal(values[:, -1], (res.violations == 0.0).astype(float))


def test_unconstrained_run_records_no_violation_fields(tmp_path: Path) -> None:
    rec, res = recorded_tuning(tmp_path, constrained=False)
    frame = load_topic(rec.run_dir, TOPIC)
    assert list(frame.columns[4:]) == ["fe", *GAINS, "cost"]
    assert frame["cost"].to_numpy().tobytes() == res.costs.tobytes()
    names, values = rrd_series(rec)
    # fe and cost: the catalogue's units; the gains': the law's, given by the tuning recorder
    units = {n: TOPICS[TOPIC][n][0] for n in ("fe", "cost")}
    units |= {s.name: s.unit for s in SuperTwisting.gain_specs}
    assert names == [f"{n} [{units[n]}]" for n in ["fe", *GAINS, "cost"]]
    assert not set(GAINS) & set(TOPICS[TOPIC]), "the catalogue knows no law's gains"
    assert values.shape == (60, 6)


def test_sosmc_tune_engineering_records_the_winners_violation(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plain = tmp_path / "plain.toml"  # one run (no screened restarts), no certificate
    plain.write_text("[robust]\nscreen_members = 0\n[certificate]\nafter_tune = false\n")
    argv = ["tune", "--profile", "engineering", "--config", str(plain), "--budget", "20"]
    argv += ["--population", "10"]
    assert main([*argv, "--seed", "0", "--json", "--logs", str(tmp_path)]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["requirements_mode"] == "enforce"
    frame = load_topic(rep["run_dir"], TOPIC)
    assert len(frame) == 20 and {"violation", "feasible"} <= set(frame.columns)
    best = frame.sort_values(["violation", "cost"]).iloc[0]  # the feasibility rules' winner
    assert best["violation"] == pytest.approx(rep["in_sample"]["violation"])
    assert best["cost"] == pytest.approx(rep["cost"])
