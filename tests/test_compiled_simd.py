"""The vectorised kernel gives bit for bit the scalar CasADi kernel's results.

Every output (the final carried vectors) is compared as raw float64 bits between
``width=1`` (CasADi's generated C, the reference) and the vectorised kernel,
for every law, both controller rates, a rate limit and a current, plants per
candidate, diverging candidates and batches that are not a multiple of the width;
then operation by operation on IEEE special values; then the choice of the width
from the CPU and its place in the cache key.
"""

from __future__ import annotations

import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from conftest import law_config

from toolbox.bench.simulator import bench_loop
from toolbox.campaign.robustness import ensemble_plants
from toolbox.errors import ConfigError
from toolbox.sim.compiled import build as build_module
from toolbox.sim.compiled import find_compiler
from toolbox.sim.compiled import source as source_module
from toolbox.sim.compiled import targets as targets_module
from toolbox.sim.compiled.inputs import initial_states, step_inputs
from toolbox.sim.compiled.plants import PlantStructure, case_matrix, resolve_cases
from toolbox.sim.setup import ClosedLoop

needs_compiler = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
#: Candidates per batch: not a multiple of any vector width.
BATCH = 13
#: Horizon of the closed-loop cases, steps (a 60 deg step takes about 400).
STEPS = 400
#: Extreme gains: sosmc and pid overflow to a non-finite command (diverged).
EXTREME = {"sosmc": [1.0, 1e308, 1e308, 1e308], "fosmc": [1.0, 1e308, 1e-300],
           "pid": [1e308, 1e308, 1e308]}  # fmt: skip
HIGH = {"sosmc": [5.0, 50.0, 30.0, 10.0], "fosmc": [4.0, 5.0, 0.2], "pid": [30.0, 20.0, 2.0]}


CASES = {
    "sosmc": law_config("sosmc"),
    "sosmc_implicit": law_config("sosmc", discretisation="implicit"),
    "sosmc_hold2_rate_limit_current": law_config(
        "sosmc", rate_hz=50.0, rudder_rate_max_deg_s=20.0, current_speed=0.3
    ),
    "fosmc_sign": law_config("fosmc", "sign"),
    "fosmc_sat_hold2": law_config("fosmc", "sat", rate_hz=50.0),
    "fosmc_tanh": law_config("fosmc", "tanh"),
    "pid": law_config("pid"),
    "pid_rate_limit": law_config("pid", rudder_rate_max_deg_s=20.0),
}
#: Cases whose extreme candidate diverges (elsewhere its command stays finite).
DIVERGING = {"sosmc", "sosmc_hold2_rate_limit_current"}


def _inputs(cl: ClosedLoop, ensemble: bool) -> tuple[np.ndarray, np.ndarray, PlantStructure]:
    """Initial carried vectors (BATCH, n_s) with random, saturating and extreme gains."""
    law, sig, ms = cl.law, cl.signals[0], cl.config.metrics
    rng = np.random.default_rng(7)
    low, high = np.zeros(len(law.gain_names)) + 0.05, np.array(HIGH[law.name])
    gains = rng.uniform(low, high, (BATCH, len(high)))
    gains[-1], gains[-2] = EXTREME[law.name], high
    plants = ensemble_plants(cl.config, BATCH) if ensemble else None
    cases = resolve_cases(law, cl.model, plants, BATCH)
    x0 = np.zeros((BATCH, 4))
    x0[:, 2] = rng.uniform(-0.5, 0.5, BATCH)
    s0 = initial_states(law, law.check_gains(gains), x0, sig, ms, case_matrix(cases))
    return s0, step_inputs(sig, ms), PlantStructure.of(*(c.model for c in cases))


def _final(cl: ClosedLoop, structure: PlantStructure, width: int | None, cache: Path) -> object:
    sig = cl.signals[0]
    return build_module.build_kernel(
        structure, cl.law, sig.dt, sig.hold, sig.n_steps, cache, width=width
    )


def _assert_same_bits(a: np.ndarray, b: np.ndarray) -> None:
    assert a.shape == b.shape
    diff = np.argwhere(a.view(np.int64) != b.view(np.int64))
    assert diff.size == 0, f"{len(diff)} entries differ, first (candidate, entry) {diff[0]}"


@needs_compiler
@pytest.mark.parametrize("name", sorted(CASES))
def test_closed_loop_bit_identical_to_the_scalar_kernel(name: str, tmp_path: Path) -> None:
    cl = bench_loop(CASES[name], STEPS, "setpoint4")
    s0, u, structure = _inputs(cl, ensemble=name.startswith("sosmc_hold2"))
    ref = _final(cl, structure, 1, tmp_path).run(s0, u, threads=1)
    fast = _final(cl, structure, None, tmp_path)
    assert fast.width % targets_module.host_target().lanes == 0 and fast.width > 1
    _assert_same_bits(ref, fast.run(s0, u, threads=2))
    diverged = ref[:, 4 + max(1, cl.law.n_states) + 1]
    assert diverged[0] == 0.0 and diverged[-1] == (1.0 if name in DIVERGING else 0.0)


@needs_compiler
@pytest.mark.parametrize("width", [targets_module.PORTABLE_WIDTH, 4, 16])
def test_other_widths_and_thread_splits(width: int, tmp_path: Path) -> None:
    cl = bench_loop(CASES["sosmc"], STEPS, "setpoint4")
    s0, u, structure = _inputs(cl, ensemble=True)
    ref = _final(cl, structure, 1, tmp_path).run(s0, u, threads=1)
    kernel = _final(cl, structure, width, tmp_path)
    for batch in (1, width + 1, BATCH):
        for threads in (1, 2):
            _assert_same_bits(ref[:batch], kernel.run(s0[:batch], u, threads=threads))


#: IEEE special and ordinary values: signed zeros, subnormal, huge, infinities, NaN,
#: and multiples of 2 pi around the fast range of ``fmod``.
SPECIAL = [0.0, -0.0, 1.0, -1.5, 3 * math.pi, -7.0, 5e-324, 1e300, -1e300, math.inf,
           -math.inf, math.nan, 2 * math.pi, -4 * math.pi, 0.25]  # fmt: skip


def _operations(x: ca.SX, y: ca.SX) -> list[ca.SX]:
    """Every supported operation applied to ``x`` and ``y``."""
    return [
        x + y, x - y, x * y, x / y, x < y, x <= y, x == y, x != y, -x, 2 * x, 1 / x, x**2,
        ca.logic_and(x, y), ca.logic_or(x, y), ca.logic_not(x), ca.if_else(x, y, 0.5),
        ca.if_else(x > y, x, y), ca.fabs(x), ca.sign(x), ca.sqrt(x), ca.floor(x), ca.ceil(x),
        ca.fmin(x, y), ca.fmax(x, y), ca.fmod(x, y), ca.copysign(x, y), ca.sin(x),
        ca.tanh(x), ca.exp(x), ca.atan2(x, y), x**3.5, x**y,
    ]  # fmt: skip


def _op_step() -> ca.Function:
    """A step on ``s = (a, b, a, b, ...)``: entries 0, 1 pass through (computed once per
    block), entries 2, 3 are rewritten every step (computed every step), and the rest
    are every operation on those pairs, on a lane and ``u``, and on ``u`` alone."""
    n_ops = len(_operations(ca.SX.sym("a"), ca.SX.sym("b")))
    s, u = ca.SX.sym("s", 4 + 4 * n_ops), ca.SX.sym("u", 2)
    outs = [
        *_operations(s[0], s[1]), *_operations(s[2], s[3]), *_operations(s[2], u[0]),
        *_operations(u[0], u[1]),
    ]  # fmt: skip
    return ca.Function("op_step", [s, u], [ca.vertcat(s[0], s[1], s[0], s[1], *outs)])


@needs_compiler
def test_every_operation_bit_identical_on_special_values(tmp_path: Path) -> None:
    step = _op_step()
    n_s = step.nnz_in(0)
    pairs = np.array([(a, b) for a in SPECIAL for b in SPECIAL])
    s0 = np.zeros((len(pairs), n_s))
    s0[:, :4] = np.hstack([pairs, pairs])
    u = np.array([[SPECIAL[4], SPECIAL[6]], [-0.0, math.nan]]).T  # two steps
    target = targets_module.host_target().blocked(2)
    kernels = [
        build_module.load_source(
            source_module.step_source(step, 2, t.width, grouped), "ops", n_s, tmp_path, target=t
        )
        for t, grouped in (
            (targets_module.target_for(1), frozenset()),
            (target, frozenset()),
            (target, frozenset({0, 1})),  # u gathered per lane from each row's group
        )
    ]
    with np.errstate(all="ignore"):
        ref, fast, gathered = (k.run(s0, u, threads=1) for k in kernels)
    _assert_same_bits(ref, fast)
    _assert_same_bits(ref, gathered)


def test_width_follows_the_cpu_flags(monkeypatch: pytest.MonkeyPatch) -> None:
    wide = targets_module.simd_target("fpu sse2 avx2 avx512f avx512dq")
    assert wide.width == 8 and "-mprefer-vector-width=512" in wide.flags
    assert targets_module.simd_target("fpu sse2 avx avx2 fma").width == 4
    portable = targets_module.simd_target("fpu sse2")
    assert portable.width == targets_module.PORTABLE_WIDTH
    assert "-fno-math-errno" in portable.flags and "-ffast-math" not in portable.flags
    monkeypatch.setattr(targets_module, "cpu_fingerprint", lambda: "aarch64\nFeatures=fp asimd")
    assert targets_module.host_target() == portable
    assert targets_module.target_for(1).width == 1 and targets_module.target_for(1).flags == ()
    with pytest.raises(ConfigError, match="vector width 0"):
        targets_module.target_for(0)


def test_cache_key_follows_the_width() -> None:
    cl = bench_loop(CASES["sosmc"], STEPS, "setpoint4")
    sig = cl.signals[0]
    keys = set()
    for width in (1, 2, 4, 8):
        target = targets_module.target_for(width)
        src = source_module.kernel_source(cl.model, cl.law, sig.dt, sig.hold, STEPS, width)
        assert f"#define W {width}\n" in src or width == 1
        keys.add(source_module.kernel_key(src, "cc", ("-O3", *target.flags)))
    assert len(keys) == 4
    src = source_module.kernel_source(cl.model, cl.law, sig.dt, sig.hold, STEPS, 8)
    assert source_module.kernel_key(src, "cc", ("-O3",)) != source_module.kernel_key(
        src, "cc", ("-O3", "-mprefer-vector-width=512")
    )
