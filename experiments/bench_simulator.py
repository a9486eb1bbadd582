"""Benchmark the compiled batch simulator (issue 4): compiled vs numpy vs python-control.

Usage::

    python experiments/bench_simulator.py [--candidates 256] [--steps 3000] [--json]
        [--bound FILE.c]

Prints a Markdown table of candidate-steps per second (all measured in this run on
the same scenario), the speed-ups, first-compile and cached-load times, and the
throughput of the compiled path for each set of compiler flags in ``FLAG_SETS``.
``--bound`` times a C bound beside the one-thread kernel, as ``sosmc bench --bound``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
from pathlib import Path

import numpy as np

from toolbox.bench.simulator import (
    bench_gains,
    bench_loop,
    best_time,
    format_rate,
    run_benchmark,
)
from toolbox.config import Config
from toolbox.sim.compiled.backend import CompiledSimulator

FLAG_SETS: tuple[tuple[str, ...], ...] = (
    ("-O2", "-march=native", "-ffp-contract=off"),
    ("-O3", "-march=native", "-ffp-contract=off"),
)


def flag_rates(candidates: int, steps: int, repeats: int) -> dict[str, float]:
    """Compiled candidate-steps per second (2 threads) per flag set."""
    cl, gains = bench_loop(Config(), steps), bench_gains(candidates)
    out = {}
    for flags in FLAG_SETS:
        with tempfile.TemporaryDirectory() as cache:
            sim = CompiledSimulator(cl, cache, flags=flags)
            sim.run(gains)
            seconds = best_time(lambda s=sim: s.run(gains), repeats)
            out[" ".join(flags)] = candidates * steps / seconds
    return out


def markdown(rep: dict, flags: dict[str, float], load: float) -> str:
    """The report as Markdown tables; ``load`` is the 1-minute load average before timing."""
    pc = rep["python_control_steps_per_s"]
    grid = f"{rep['candidates']} x {rep['steps']}"
    pc_grid = f"{rep['python_control_candidates']} x {rep['python_control_steps']}"
    rows = [
        ("compiled, 2 threads", grid, rep["compiled_candidate_steps_per_s"]),
        (
            "compiled, 2 threads, a plant per candidate",
            grid,
            rep["compiled_ensemble_candidate_steps_per_s"],
        ),
        ("compiled, 1 thread", grid, rep["compiled_one_thread_candidate_steps_per_s"]),
        *(
            [(f"bound `{rep['bound_source']}`, 1 thread", grid, rep["bound_candidate_steps_per_s"])]
            if "bound_source" in rep
            else []
        ),
        ("numpy batch (reference)", grid, rep["numpy_candidate_steps_per_s"]),
        ("python-control loop", pc_grid, pc),
    ]
    lines = [
        f"Machine: {platform.machine()}, {os.cpu_count()} logical CPUs, "
        f"1-minute load average {load:.2f} before the timing.",
        "",
        "| path | candidates x steps | candidate-steps/s | vs python-control |",
        "|---|---|---|---|",
        *[f"| {n} | {g} | {format_rate(v)} | {v / pc:,.0f}x |" for n, g, v in rows],
        "",
        f"Vector width {rep['vector_width']}, flags `{rep['flags']}`. "
        + (
            f"One thread / bound: {rep['one_thread_over_bound']:.2f}. "
            if "bound_source" in rep
            else ""
        )
        + f"Compiled / numpy: {rep['compiled_over_numpy']:.1f}x. A plant per candidate / "
        f"nominal plant: {rep['ensemble_over_nominal']:.2f}x, "
        f"{rep['compiled_kernels']} kernel compiled for both. First compile "
        f"{rep['first_compile_s']:.2f} s, cached load {rep['cached_load_s'] * 1e3:.2f} ms. "
        f"Compiled per CPU-second (one core's worth): "
        f"{format_rate(rep['compiled_candidate_steps_per_cpu_s'])}.",
        "",
        "| compiler flags | compiled candidate-steps/s (2 threads) |",
        "|---|---|",
        *[f"| `{f}` | {format_rate(v)} |" for f, v in flags.items()],
    ]
    return "\n".join(lines)


def main() -> None:
    """Parse the options, measure, print."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--candidates", type=int, default=256)
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--bound", type=Path, help="C bound timed beside the one-thread kernel")
    parser.add_argument("--json", action="store_true", help="print JSON instead of Markdown")
    args = parser.parse_args()
    load = os.getloadavg()[0]
    with np.errstate(all="ignore"):
        rep = run_benchmark(Config(), args.candidates, args.steps, args.repeats, bound=args.bound)
    flags = flag_rates(args.candidates, args.steps, args.repeats)
    if args.json:
        print(json.dumps({**rep, "flag_sets": flags}, indent=2))
    else:
        print(markdown(rep, flags, load))


if __name__ == "__main__":
    main()
