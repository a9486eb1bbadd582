"""End-to-end times of the commands a user runs, against their speed goals, in one run.

Usage::

    python experiments/bench_commands.py [--repeats 3] [--json] [--skip-engineering]

Measured side by side (the machine may be shared: the load average is printed
with every figure, and the goals are ratios to compute measured in the same run):

* ``sosmc simulate --json`` (defaults, PNG included): wall time, goal <= 1.5 s;
* ``sosmc tune --json`` (paper profile, SAR, 2000 FEs): wall time against its own
  ``elapsed_s`` (the optimisation), goal wall <= 1.3 x elapsed + 0.5 s;
* ``sosmc tune --profile engineering --json``: wall time against its compute
  floor, ``candidate_steps`` divided by the two-thread speed of the same kernel
  on a batch of the tune's shape (20 candidates x 16 cases x 4 scenarios, one
  call) timed just before, goal wall <= 1.3 x floor + 1 s.

Every command runs as a fresh process from a temporary folder (its run folders
land there), with the kernel cache of the environment (a warm cache: the
kernels are built once, by a first untimed run).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from typing import Any

import numpy as np

from toolbox.profiles import load_profile
from toolbox.tuning.run import make_objective


def command(args: list[str], cwd: str) -> tuple[float, dict[str, Any]]:
    """Wall time of ``sosmc <args>`` in a fresh process and its JSON output."""
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "toolbox", *args], capture_output=True, text=True, cwd=cwd
    )
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"sosmc {' '.join(args)} failed: {proc.stderr.strip()[-300:]}")
    return wall, json.loads(proc.stdout)


def tune_kernel_speed(repeats: int) -> float:
    """Two-thread candidate-steps/s of the engineering tune's kernel on one batch of its
    shape (20 candidates on every case and scenario: one kernel call)."""
    objective = make_objective(load_profile("engineering"))
    gains = objective.space.to_gains(
        objective.space.bounds[:, 0]
        + np.random.default_rng(0).random((20, objective.space.bounds.shape[0]))
        * np.ptp(objective.space.bounds, axis=1)
    )
    objective.results(gains)  # build or load, warm up
    work = 20 * objective.steps_per_evaluation
    best = min(_timed(lambda: objective.results(gains)) for _ in range(max(3, repeats)))
    return work / best


def _timed(fn: Any) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--skip-engineering", action="store_true")
    args = parser.parse_args()
    out: dict[str, Any] = {"load_before": list(os.getloadavg())}
    with tempfile.TemporaryDirectory() as tmp:
        command(["simulate", "--json"], tmp)  # warm the kernel cache
        sims = [command(["simulate", "--json"], tmp)[0] for _ in range(args.repeats)]
        out["simulate_s"] = sims
        tunes = [command(["tune", "--json"], tmp) for _ in range(args.repeats)]
        out["tune_paper"] = [
            {"wall_s": w, "elapsed_s": r["elapsed_s"], "limit_s": 1.3 * r["elapsed_s"] + 0.5}
            for w, r in tunes
        ]
        if not args.skip_engineering:
            speed = tune_kernel_speed(args.repeats)
            wall, rep = command(["tune", "--profile", "engineering", "--json"], tmp)
            floor = rep["candidate_steps"] / speed
            out["tune_engineering"] = {
                "wall_s": wall,
                "elapsed_s": rep["elapsed_s"],
                "candidate_steps": rep["candidate_steps"],
                "kernel_two_thread_candidate_steps_per_s": speed,
                "floor_s": floor,
                "limit_s": 1.3 * floor + 1.0,
            }
    out["load_after"] = list(os.getloadavg())
    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    print(f"load average before {out['load_before'][0]:.2f}, after {out['load_after'][0]:.2f}")
    print(f"simulate: best {min(sims):.2f} s, median {statistics.median(sims):.2f} s (goal 1.5 s)")
    for row in out["tune_paper"]:
        print(
            f"tune (paper): wall {row['wall_s']:.2f} s for {row['elapsed_s']:.2f} s of "
            f"optimisation (goal {row['limit_s']:.2f} s)"
        )
    if "tune_engineering" in out:
        e = out["tune_engineering"]
        print(
            f"tune (engineering): wall {e['wall_s']:.2f} s, {e['candidate_steps'] / 1e6:.0f} M "
            f"candidate-steps at {e['kernel_two_thread_candidate_steps_per_s'] / 1e6:.1f} M/s "
            f"= floor {e['floor_s']:.2f} s (goal {e['limit_s']:.2f} s)"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
