"""Throughput of the compiled kernel, the numpy path and a python-control loop.

All three simulate the same scenario (a heading step with the default
disturbance and noise) with the same super-twisting law and gains drawn from the
``full`` tuning box. Throughput is in candidate-steps per second (candidates x
integration steps / wall time; best of ``repeats``); the compiled path is also
given per CPU-second, which other processes on the machine do not distort.
python-control is timed on a few candidates and a shorter horizon and scaled per
candidate-step. The compiled path is timed twice, interleaved: every candidate
on the nominal plant, and every candidate on its own plant drawn like the
robustness draws (:func:`toolbox.campaign.robustness.ensemble_plants`); both
use one kernel.

With a bound (a C file such as a hand-vectorised closed loop that prints JSON
with ``candidate_steps_per_s``, built with the ``gcc`` line of its header
comment and run with ``B N`` as arguments), the one-thread kernel and the bound
are timed in turn, ``repeats`` times each, so both see the same load.
"""

from __future__ import annotations

import math
import os
import tempfile
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from toolbox.bench.bound import build_bound, one_thread_and_bound
from toolbox.campaign.robustness import ensemble_plants
from toolbox.config import Config
from toolbox.control.base import Measurement, Reference
from toolbox.plant.model import rk4
from toolbox.sim.closed_loop import simulate
from toolbox.sim.compiled.backend import CompiledSimulator
from toolbox.sim.compiled.build import DEFAULT_FLAGS, build_kernel, compile_flags, find_compiler
from toolbox.sim.compiled.targets import (
    cpu_name,
    host_isa,
    isa_target,
    missing_cpu_flags,
)
from toolbox.sim.setup import ClosedLoop, build_closed_loop, scenario_rng
from toolbox.sim.signals import make_signals

Array = np.ndarray


def bench_loop(cfg: Config, n_steps: int, scenario: str = "setpoint3") -> ClosedLoop:
    """The default closed loop on ``scenario`` stretched or cut to ``n_steps`` steps."""
    base = build_closed_loop(cfg, scenarios=(scenario,))
    sim = cfg.simulation
    sc = replace(sim.available[scenario], duration=n_steps * sim.dt)
    sig = make_signals(
        sc, sim.dt, cfg.hold, sim.prefilter, cfg.disturbance, cfg.sensors,
        base.model.speed, scenario_rng(sim.seed, scenario),
    )  # fmt: skip
    return replace(base, signals=(sig,))


def bench_gains(batch: int, seed: int = 0) -> Array:
    """Super-twisting gains (lam, mu1, mu2, wt), shape (batch, 4), uniform in a wide box."""
    rng = np.random.default_rng(seed)
    return rng.uniform([0.1, 0.05, 0.1, 0.1], [3.0, 5.0, 5.0, 3.0], (batch, 4))


def interleaved_best_times(fns: list[Callable[[], Any]], repeats: int) -> list[float]:
    """Smallest wall time of each of ``fns``, s, timed in turn ``repeats`` times.

    Alternating the calls exposes them to the same load from other processes.
    """
    best = [math.inf] * len(fns)
    for _ in range(max(1, repeats)):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            fn()
            best[i] = min(best[i], time.perf_counter() - t0)
    return best


def best_time(fn: Callable[[], Any], repeats: int) -> float:
    """Smallest wall time of ``repeats`` calls of ``fn``, s."""
    times = []
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def cpu_seconds(fn: Callable[[], Any], repeats: int) -> float:
    """Smallest process CPU time (all threads) of ``repeats`` calls of ``fn``, s.

    Unlike wall time it does not grow when other processes share the cores.
    """
    times = []
    for _ in range(max(1, repeats)):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return max(min(times), 1e-9)


def compile_times(
    cl: ClosedLoop, flags: tuple[str, ...] = DEFAULT_FLAGS, target: str = "native"
) -> dict[str, float]:
    """First compile (empty cache, one blocking) and cached load, s, in a throw-away
    cache directory."""
    sig = cl.signals[0]
    with tempfile.TemporaryDirectory() as cache:
        args = (cl.model, cl.law, sig.dt, sig.hold, sig.n_steps, cache, flags)
        t0 = time.perf_counter()
        build_kernel(*args, isa=target)
        t1 = time.perf_counter()
        hit = build_kernel(*args, isa=target)
        t2 = time.perf_counter()
    assert hit.cache_hit
    return {"first_compile_s": t1 - t0, "cached_load_s": t2 - t1}


def _python_control_system(cl: ClosedLoop, gains: Array) -> Any:
    """One discrete-time ``control.nlsys``: plant RK4 step and controller with ZOH inside.

    The plant step is :func:`toolbox.plant.model.rk4`, the integrator of the other paths.

    Inputs per step: psi_d, psi_d_dot, psi_d_ddot, d(t), d(t+dt/2), d(t+dt) and the
    three noise channels; states v, r, psi, delta, controller state, held command.
    """
    import control

    model, law, sig = cl.model, cl.law, cl.signals[0]
    g, nz = gains[None, :], law.n_states

    def update(t: float, x: Array, u: Array, params: Any) -> Array:
        k = int(round(t / sig.dt))
        plant, z, delta_c = x[:4, None], x[None, 4 : 4 + nz], x[4 + nz : 5 + nz]
        if k % sig.hold == 0:
            beta = plant[0] / model.speed + u[8]
            meas = Measurement(plant[2] + u[6], plant[1] + u[7], beta)
            delta_c, z, _ = law.step(g, z, meas, Reference(u[0], u[1], u[2]))
        nxt = rk4(model, tuple(plant), delta_c, (u[3], u[4], u[5]), sig.dt)
        return np.concatenate([*nxt, z[0], delta_c])

    return control.nlsys(update, None, inputs=9, states=5 + nz, dt=sig.dt)


def python_control_rate(cl: ClosedLoop, gains: Array) -> float:
    """Candidate-steps per second of ``control.input_output_response``, one candidate at a time."""
    import control

    sig = cl.signals[0]
    noise = sig.noise[np.arange(sig.n_steps) // sig.hold].T
    inputs = np.vstack([sig.ref, sig.dist, noise])
    t0 = time.perf_counter()
    for row in gains:
        sys = _python_control_system(cl, row)
        x0 = np.zeros(sys.nstates)
        control.input_output_response(sys, sig.t, inputs, x0)
    return gains.shape[0] * sig.n_steps / (time.perf_counter() - t0)


def run_benchmark(
    cfg: Config,
    candidates: int = 256,
    steps: int = 3000,
    repeats: int = 3,
    pc_candidates: int = 2,
    pc_steps: int = 500,
    flags: tuple[str, ...] = DEFAULT_FLAGS,
    bound: Path | None = None,
    target: str = "native",
) -> dict[str, Any]:
    """Throughputs, ratios and compile times measured in this process (see module docstring).

    ``bound``: a C file timed beside the one-thread kernel (see the module docstring);
    ``target``: the instruction set the kernel and the bound are built for
    (:data:`~toolbox.sim.compiled.targets.ISAS`). When this CPU cannot run it, both
    are compiled and nothing is timed (``ran`` false, ``not_run_reason``).
    """
    cfg = replace(cfg, controller=replace(cfg.controller, kind="sosmc"))
    cl = bench_loop(cfg, steps)
    gains = bench_gains(candidates)
    isa = isa_target(target)
    head = {
        "candidates": candidates,
        "steps": steps,
        "cpu": cpu_name(),
        "cpu_isa": host_isa(),
        "target": target,
        "march": isa.march or "-march=native",
    }
    missing = missing_cpu_flags(target)
    if missing:
        return {**head, **_compile_only(cl, flags, target, bound, missing)}
    times = compile_times(cl, flags, target)
    plants = ensemble_plants(cfg, candidates)
    with tempfile.TemporaryDirectory() as cache:
        fast = CompiledSimulator(cl, cache, flags=flags, isa=target)
        t0 = time.perf_counter()
        fast.run(gains)  # build (every blocking measured) and warm up
        first_build = time.perf_counter() - t0
        fast.run(gains, plants=plants)
        kernel = next(iter(fast.kernels.values()))
        n_kernels = len(list(Path(cache).glob("*.so")))
        t_fast, t_ensemble = interleaved_best_times(
            [lambda: fast.run(gains), lambda: fast.run(gains, plants=plants)], repeats
        )
        single = replace(fast, threads=1)
        single.kernels.update(fast.kernels)
        singles, bounds = one_thread_and_bound(
            lambda: single.run(gains), bound, candidates, steps, repeats, isa.march
        )
        cpu = cpu_seconds(lambda: fast.run(gains), repeats)
    with np.errstate(all="ignore"):
        t_np = best_time(lambda: simulate(cl.model, cl.law, gains, cl.signals[0]), 1)
    pc_rate = python_control_rate(bench_loop(cfg, pc_steps), gains[:pc_candidates])
    work = candidates * steps
    compiled_rate, numpy_rate, one_thread = work / t_fast, work / t_np, work / min(singles)
    return {
        **head,
        "ran": True,
        "python_control_candidates": pc_candidates,
        "python_control_steps": pc_steps,
        "flags": " ".join(
            compile_flags(isa.blocked(kernel.vectors), flags, find_compiler() or "cc")
        ),
        "vector_width": kernel.width,
        "vector_lanes": kernel.lanes,
        "vectors_per_block": kernel.vectors,
        "blocking_seconds": {} if kernel.choice is None else kernel.choice.to_dict()["seconds"],
        "first_build_s": first_build,
        "compiled_candidate_steps_per_s": compiled_rate,
        "compiled_ensemble_candidate_steps_per_s": work / t_ensemble,
        "ensemble_over_nominal": t_fast / t_ensemble,
        "compiled_kernels": n_kernels,
        "compiled_one_thread_candidate_steps_per_s": one_thread,
        "compiled_one_thread_median_candidate_steps_per_s": work / float(np.median(singles)),
        "compiled_candidate_steps_per_cpu_s": work / cpu,
        "numpy_candidate_steps_per_s": numpy_rate,
        "python_control_steps_per_s": pc_rate,
        "compiled_over_numpy": compiled_rate / numpy_rate,
        "compiled_over_python_control": compiled_rate / pc_rate,
        "numpy_over_python_control": numpy_rate / pc_rate,
        **_bound_keys(bound, singles, bounds, work),
        **times,
        "load_average": list(os.getloadavg()),
    }


def _bound_keys(
    bound: Path | None, singles: list[float], bounds: list[float], work: int
) -> dict[str, Any]:
    """The bound's rate and the one-thread ratio: best over best, and the median of the
    ratios of the runs taken in turn."""
    if bound is None:
        return {}
    paired = [work / t / r for t, r in zip(singles, bounds, strict=True)]
    return {
        "bound_source": bound.name,
        "bound_candidate_steps_per_s": max(bounds),
        "bound_median_candidate_steps_per_s": float(np.median(bounds)),
        "one_thread_over_bound": work / min(singles) / max(bounds),
        "one_thread_over_bound_median": float(np.median(paired)),
    }


def _compile_only(
    cl: ClosedLoop,
    flags: tuple[str, ...],
    target: str,
    bound: Path | None,
    missing: tuple[str, ...],
) -> dict[str, Any]:
    """Build the kernel and the bound for ``target`` without running them (this CPU lacks
    the ``missing`` flags)."""
    isa = isa_target(target)
    sig = cl.signals[0]
    with tempfile.TemporaryDirectory() as cache:
        t0 = time.perf_counter()
        kernel = build_kernel(cl.model, cl.law, sig.dt, sig.hold, sig.n_steps, cache, flags,
                              isa=target)  # fmt: skip
        seconds = time.perf_counter() - t0
        if bound is not None:
            build_bound(bound, Path(cache), isa.march)
    reason = f"this CPU ({cpu_name()}) lacks {', '.join(missing)}"
    return {
        "ran": False,
        "not_run_reason": reason,
        "flags": " ".join(
            compile_flags(isa.blocked(kernel.vectors), flags, find_compiler() or "cc")
        ),
        "vector_width": kernel.width,
        "vector_lanes": kernel.lanes,
        "vectors_per_block": kernel.vectors,
        "first_compile_s": seconds,
        "bound_compiled": bound is not None,
        **({"bound_source": bound.name} if bound is not None else {}),
    }


def format_rate(value: float) -> str:
    """``12.3 M/s`` style, for tables."""
    if not math.isfinite(value):
        return "n/a"
    for scale, unit in ((1e6, "M"), (1e3, "k")):
        if value >= scale:
            return f"{value / scale:.3g} {unit}/s"
    return f"{value:.3g} /s"
