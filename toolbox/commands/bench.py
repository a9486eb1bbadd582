"""``sosmc bench``: throughput of the compiled simulator vs numpy and python-control."""

from __future__ import annotations

import argparse
from typing import Any

HELP = "benchmark the compiled batch simulator against numpy and python-control"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sosmc bench``."""
    from toolbox.commands.options import add_config_argument

    add_config_argument(parser)
    parser.add_argument("--candidates", type=int, default=256, help="batch size B (256)")
    parser.add_argument("--steps", type=int, default=3000, help="horizon N, steps (3000)")
    parser.add_argument("--repeats", type=int, default=3, help="timed repeats, best kept (3)")
    parser.add_argument(
        "--pc-candidates", type=int, default=2, help="candidates for python-control (2)"
    )
    parser.add_argument(
        "--pc-steps", type=int, default=500, help="horizon for python-control, steps (500)"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _check(args: argparse.Namespace) -> None:
    from toolbox.errors import ConfigError

    for name, low in (("candidates", 1), ("steps", 2), ("repeats", 1)):
        value = getattr(args, name)
        if value < low:
            raise ConfigError(f"--{name} = {value}: must be >= {low}")
    for name in ("pc_candidates", "pc_steps"):
        if getattr(args, name) < 1:
            raise ConfigError(f"--{name.replace('_', '-')} must be >= 1")


def rows(rep: dict[str, Any]) -> list[list[str]]:
    """Table rows: path, candidates x steps, throughput, speed-up over python-control."""
    from toolbox.sim.compiled.benchmark import format_rate

    pc = rep["python_control_steps_per_s"]
    grid = f"{rep['candidates']} x {rep['steps']}"
    pc_grid = f"{rep['python_control_candidates']} x {rep['python_control_steps']}"
    entries = (
        ("compiled (2 threads)", grid, rep["compiled_candidate_steps_per_s"]),
        ("compiled, a plant per candidate", grid, rep["compiled_ensemble_candidate_steps_per_s"]),
        ("compiled (1 thread)", grid, rep["compiled_one_thread_candidate_steps_per_s"]),
        ("numpy batch", grid, rep["numpy_candidate_steps_per_s"]),
        ("python-control loop", pc_grid, pc),
    )
    return [[name, g, format_rate(v), f"{v / pc:,.0f}x"] for name, g, v in entries]


def run(args: argparse.Namespace) -> int:
    """Measure and print the benchmark as a table or JSON."""
    from toolbox.commands.common import config_from_args, format_table, print_json
    from toolbox.sim.compiled.benchmark import run_benchmark

    _check(args)
    rep = run_benchmark(
        config_from_args(args),
        args.candidates,
        args.steps,
        args.repeats,
        args.pc_candidates,
        args.pc_steps,
    )
    if args.json:
        print_json(rep)
        return 0
    header = ["path", "candidates x steps", "candidate-steps/s", "vs python-control"]
    print(format_table(header, rows(rep)))
    print(
        f"\nfirst compile {rep['first_compile_s']:.2f} s, cached load "
        f"{rep['cached_load_s'] * 1e3:.2f} ms; flags {rep['flags']}; "
        f"{rep['compiled_kernels']} kernel for both plant settings"
    )
    per_cpu = rep["compiled_candidate_steps_per_cpu_s"]
    print(f"compiled per CPU-second (one core's worth): {per_cpu / 1e6:.3g} M")
    return 0
