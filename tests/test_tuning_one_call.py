"""A tuning batch is one kernel call for every plant, noise realisation and scenario, and
a tuning run reports the closed-loop steps it simulated."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from toolbox.config import Config
from toolbox.sim.compiled import find_compiler
from toolbox.sim.compiled.library import Kernel
from toolbox.sim.settings import SimulationSettings
from toolbox.tuning.run import make_objective, tune

needs_compiler = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
SHORT = Config(simulation=SimulationSettings(scenarios=("setpoint1", "setpoint3")))
GAINS = np.array([[0.5, 0.5, 1.5, 1.0], [2.0, 3.0, 1.0, 0.7], [1.0, 1.0, 1.0, 1.0]])


def robust(cfg: Config, **kw: object) -> Config:
    return replace(cfg, robust=replace(cfg.robust, **kw))


@needs_compiler
@pytest.mark.parametrize("pairing", ["cycle", "all"])
def test_every_case_of_a_batch_runs_in_one_kernel_call(
    pairing: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    objective = make_objective(robust(SHORT, members=3, noise_seeds=2, noise_pairing=pairing))
    assert objective.backend == "compiled" and len(objective.noise_evaluators) == 1
    objective(GAINS)  # kernels built
    calls: list[int] = []
    original = Kernel.run

    def counted(self: Kernel, s0: np.ndarray, *args: object, **kwargs: object) -> np.ndarray:
        calls.append(len(s0))
        return original(self, s0, *args, **kwargs)

    monkeypatch.setattr(Kernel, "run", counted)
    objective(GAINS)
    cases = objective.members
    assert calls == [len(GAINS) * cases * len(SHORT.simulation.scenarios)]


@needs_compiler
def test_tune_reports_the_candidate_steps_it_simulated() -> None:
    cfg = robust(SHORT, members=2, noise_seeds=2, oos_noise_seeds=0)
    res = tune(cfg, budget=20, population=10)
    steps = sum(sig.n_steps for sig in res.loop.signals)
    assert res.candidate_steps == 20 * (2 * 2) * steps, "2 plants on each of 2 realisations"
    assert res.to_dict()["candidate_steps"] == res.candidate_steps
