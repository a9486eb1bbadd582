"""The blocking (vectors per block) measured at first build and recorded; instruction-set
targets; rows of one kernel call on their own input groups."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from toolbox.bench.bound import bound_command
from toolbox.bench.simulator import bench_loop, run_benchmark
from toolbox.config import Config
from toolbox.errors import ConfigError
from toolbox.sim.compiled import CompiledSimulator, find_compiler
from toolbox.sim.compiled import blocking as blocking_module
from toolbox.sim.compiled import targets as targets_module
from toolbox.sim.compiled.build import build_kernel
from toolbox.sim.compiled.inputs import initial_states, step_inputs
from toolbox.sim.compiled.kernel import GROUPED_ROWS, INPUT_ROWS
from toolbox.sim.compiled.library import stack_inputs
from toolbox.sim.compiled.plants import case_matrix, resolve_cases
from toolbox.sim.setup import build_closed_loop

needs_compiler = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
GAINS = np.array([[0.5, 0.5, 1.5, 1.0], [1.0, 2.0, 2.0, 0.5], [2.0, 1.0, 3.0, 2.0]])


def _sample(steps: int = 300) -> tuple:
    cl = bench_loop(Config(), steps)
    sig, ms = cl.signals[0], cl.config.metrics
    cases = case_matrix(resolve_cases(cl.law, cl.model, None, 3))
    s0 = initial_states(cl.law, GAINS, np.zeros((3, 4)), sig, ms, cases)
    return cl, (s0, step_inputs(sig, ms), None)


@needs_compiler
def test_first_build_measures_every_blocking_and_records_the_fastest(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv(blocking_module.ENV, raising=False)
    cl, sample = _sample()
    sig = cl.signals[0]
    args = (cl.model, cl.law, sig.dt, sig.hold, sig.n_steps, tmp_path)
    first = build_kernel(*args, sample=sample)
    assert first.choice is not None and set(first.choice.seconds) == set(blocking_module.BLOCKINGS)
    assert first.vectors == min(first.choice.seconds, key=first.choice.seconds.__getitem__)
    assert first.width == first.lanes * first.vectors
    assert [p.name for p in tmp_path.glob("*.so")] == [first.path.name], "losers deleted"
    (record,) = tmp_path.glob("*.blocking.json")
    assert json.loads(record.read_text())["vectors"] == first.vectors
    again = build_kernel(*args)  # no sample: the recorded choice, no measurement
    assert again.cache_hit and again.path == first.path and again.choice == first.choice
    record.write_text("{damaged")  # an unreadable record is measured again
    assert build_kernel(*args, sample=sample).choice is not None


@needs_compiler
def test_a_pinned_blocking_skips_the_measurement(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(blocking_module.ENV, "4")
    cl, sample = _sample()
    sig = cl.signals[0]
    kernel = build_kernel(cl.model, cl.law, sig.dt, sig.hold, sig.n_steps, tmp_path, sample=sample)
    assert kernel.vectors == 4 and kernel.choice is None
    assert not list(tmp_path.glob("*.blocking.json"))
    monkeypatch.setenv(blocking_module.ENV, "3")
    with pytest.raises(ConfigError, match="SOSMC_BLOCKING"):
        blocking_module.pinned_vectors()


def test_choice_is_the_fastest_and_repeats_cover_short_horizons() -> None:
    assert blocking_module.choose({1: 2.0, 2: 1.0, 4: 1.5}) == 2
    assert blocking_module.choose({1: 1.0, 2: 1.0}) == 1, "a tie keeps the fewer vectors"
    assert blocking_module.sample_repeats(10**9) == blocking_module.REPEATS
    assert blocking_module.sample_repeats(1) == blocking_module.MAX_REPEATS


def test_instruction_set_targets(monkeypatch: pytest.MonkeyPatch) -> None:
    avx2 = targets_module.isa_target("avx2")
    assert avx2.lanes == 4 and avx2.march == "-march=x86-64-v3"
    flags = avx2.blocked(2).build_flags(("-O3", "-march=native", "-ffp-contract=off"))
    assert flags[:3] == ("-O3", "-march=x86-64-v3", "-ffp-contract=off")
    assert "-fno-trapping-math" in flags and avx2.blocked(2).width == 8
    wide = targets_module.isa_target("avx512")
    assert wide.lanes == 8 and "-mprefer-vector-width=512" in wide.flags
    with pytest.raises(ConfigError, match="target 'sve'"):
        targets_module.isa_target("sve")
    monkeypatch.setattr(targets_module, "host_flags", lambda: "sse2 avx avx2 fma bmi1 bmi2")
    assert "avx512f" in targets_module.missing_cpu_flags("avx512")
    assert targets_module.missing_cpu_flags("native") == ()
    assert targets_module.host_isa() == "avx2"


def test_bound_is_built_for_the_target(tmp_path: Path) -> None:
    source = tmp_path / "b.c"
    source.write_text("/* gcc -O3 -march=native -mprefer-vector-width=512 b.c -lm */\n")
    assert bound_command(source, "-march=x86-64-v3")[:3] == ["gcc", "-O3", "-march=x86-64-v3"]
    assert bound_command(source)[2] == "-march=native"


@needs_compiler
def test_a_target_this_cpu_lacks_is_compiled_not_run(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("toolbox.bench.simulator.missing_cpu_flags", lambda isa: ("avx512f",))
    rep = run_benchmark(Config(), candidates=3, steps=20, repeats=1, target="avx2")
    assert rep["ran"] is False and "avx512f" in rep["not_run_reason"]
    assert rep["target"] == "avx2" and rep["vector_width"] % 4 == 0 and rep["cpu"]


@needs_compiler
def test_rows_on_their_own_input_groups_match_separate_calls(tmp_path: Path) -> None:
    """One call over G input matrices: each row bit for bit its own group's single call."""
    cl, (s0, _, _) = _sample()
    ms = cl.config.metrics
    names = ("setpoint1", "setpoint4")
    mats = [step_inputs(bench_loop(Config(), 300, n).signals[0], ms) for n in names]
    assert not np.array_equal(mats[0], mats[1]), "the groups differ in reference and noise"
    sig = cl.signals[0]
    kernel = build_kernel(cl.model, cl.law, sig.dt, sig.hold, sig.n_steps, tmp_path, width=8)
    rows = np.vstack([s0, s0])
    groups = np.array([0, 1, 1, 0, 1, 0])
    out = kernel.run(rows, stack_inputs(mats), threads=2, groups=groups)
    for g in (0, 1):
        alone = kernel.run(rows[groups == g], mats[g], threads=1)
        assert np.array_equal(out[groups == g].view(np.int64), alone.view(np.int64))
    assert set(GROUPED_ROWS) < set(INPUT_ROWS)
    with pytest.raises(Exception, match="groups must lie"):
        kernel.run(rows, stack_inputs(mats), groups=np.array([0, 1, 2, 0, 0, 0]))


@needs_compiler
def test_every_scenario_runs_in_one_kernel_call(monkeypatch: pytest.MonkeyPatch) -> None:
    loop = build_closed_loop(Config())
    sim = CompiledSimulator(loop)
    calls = []
    sim.run(GAINS)
    kernel = next(iter(sim.kernels.values()))
    original = type(kernel).run

    def counted(self: object, *args: object, **kwargs: object) -> object:
        calls.append(1)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(type(kernel), "run", counted)
    res = sim.run(GAINS)
    assert len(calls) == 1 and len(res) == len(loop.signals)
