"""``sosmc bench``: throughput of the compiled simulator vs numpy and python-control.

With ``--logging``: write and read speed of the run recordings instead.
"""

from __future__ import annotations

import argparse
from pathlib import Path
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
    parser.add_argument(
        "--bound",
        metavar="FILE.c",
        help="a C bound to time beside the one-thread kernel: built with the gcc line of "
        "its header comment, run as 'bound B N', printing JSON with candidate_steps_per_s",
    )
    parser.add_argument(
        "--target",
        choices=("native", "avx2", "avx512"),
        default="native",
        help="instruction set the kernel and the bound are built for: this CPU's own "
        "(native), x86-64-v3 (avx2) or x86-64-v4 (avx512); a target this CPU lacks is "
        "compiled but not run",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--logging",
        action="store_true",
        help="benchmark writing and reading run recordings (MCAP + RRD) instead",
    )
    parser.add_argument(
        "--samples", type=int, default=1_000_000, help="--logging: samples of 8 fields (1000000)"
    )


#: More timed repeats than this only lengthens the run: the best of N settles early.
MAX_REPEATS = 100


def _check(args: argparse.Namespace) -> None:
    """Ranges of the counts and, up front, the memory the request would take."""
    from toolbox.commands.checks import check_memory
    from toolbox.errors import ConfigError

    for name, low in (("candidates", 1), ("steps", 2), ("repeats", 1), ("samples", 4)):
        value = getattr(args, name)
        if value < low:
            raise ConfigError(f"--{name} = {value}: must be >= {low}")
    if args.repeats > MAX_REPEATS:
        raise ConfigError(f"--repeats = {args.repeats}: must be <= {MAX_REPEATS} (best of N)")
    for name in ("pc_candidates", "pc_steps"):
        if getattr(args, name) < 1:
            raise ConfigError(f"--{name.replace('_', '-')} must be >= 1")
    if args.bound is not None:
        from toolbox.bench.bound import bound_command

        bound_command(Path(args.bound))  # readable, with a gcc line, before any timing
    if args.logging:
        # The samples, their encoded MCAP and Rerun copies and the read-back frames.
        check_memory(8.0 * 8 * args.samples * 6, f"--samples {args.samples}")


def rows(rep: dict[str, Any]) -> list[list[str]]:
    """Table rows: path, candidates x steps, throughput, speed-up over python-control."""
    from toolbox.bench.simulator import format_rate

    pc = rep["python_control_steps_per_s"]
    grid = f"{rep['candidates']} x {rep['steps']}"
    pc_grid = f"{rep['python_control_candidates']} x {rep['python_control_steps']}"
    entries = (
        ("compiled (2 threads)", grid, rep["compiled_candidate_steps_per_s"]),
        ("compiled, a plant per candidate", grid, rep["compiled_ensemble_candidate_steps_per_s"]),
        ("compiled (1 thread)", grid, rep["compiled_one_thread_candidate_steps_per_s"]),
        *(
            [(f"bound {rep['bound_source']} (1 thread)", grid, rep["bound_candidate_steps_per_s"])]
            if "bound_source" in rep
            else []
        ),
        ("numpy batch", grid, rep["numpy_candidate_steps_per_s"]),
        ("python-control loop", pc_grid, pc),
    )
    return [[name, g, format_rate(v), f"{v / pc:,.0f}x"] for name, g, v in entries]


def logging_rows(rep: dict[str, Any]) -> list[list[str]]:
    """Table rows of ``--logging``: step, seconds, samples/s, exact."""
    n = rep["samples"]
    exact = rep["exact"]
    entries = (
        ("write: RunRecorder (MCAP + RRD)", rep["log_write_s"], None),
        ("write: MCAP part alone", rep["log_write_mcap_s"], None),
        ("write: Rerun part alone", rep["log_write_rrd_s"], None),
        ("read: load_topic", rep["log_read_s"], exact["load_topic"]),
        ("read: rerun-sdk McapReader alone", rep["log_read_rerun_s"], exact["rerun"]),
        ("read: mcap + mcap_protobuf (pure Python)", rep["log_read_python_s"], exact.get("python")),
    )
    return [
        [name, f"{s:.2f}", f"{n / s:,.0f}", "" if ok is None else ("yes" if ok else "NO")]
        for name, s, ok in entries
        if s is not None
    ]


def _not_run_line(rep: dict[str, Any]) -> str:
    """What a target this CPU cannot run did: compiled, not timed."""
    bound = f" and the bound {rep['bound_source']}" if rep.get("bound_compiled") else ""
    return (
        f"target {rep['target']} ({rep['march']}): the kernel ({rep['vector_width']} "
        f"candidates per block){bound} compiled in {rep['first_compile_s']:.2f} s; not run: "
        f"{rep['not_run_reason']}"
    )


def _run_logging(args: argparse.Namespace) -> int:
    """``sosmc bench --logging``."""
    from toolbox.bench.recording import run_benchmark
    from toolbox.commands.common import format_table, print_json

    rep = run_benchmark(args.samples, args.repeats)
    if args.json:
        print_json(rep)
        return 0
    print(format_table(["step", "seconds", "samples/s", "exact"], logging_rows(rep)))
    print(
        f"\n{rep['samples']:,} samples x {rep['fields']} float64 fields, median of "
        f"{rep['repeats']}; run.mcap {rep['mcap_bytes'] / 1e6:.1f} MB, "
        f"run.rrd {rep['rrd_bytes'] / 1e6:.1f} MB"
    )
    return 0


def run(args: argparse.Namespace) -> int:
    """Measure and print the benchmark as a table or JSON."""
    from toolbox.bench.simulator import run_benchmark
    from toolbox.commands.common import (
        check_trace_memory,
        config_from_args,
        format_table,
        print_json,
    )

    _check(args)
    if args.logging:
        return _run_logging(args)
    cfg = config_from_args(args)
    check_trace_memory(cfg, args.candidates, args.steps)
    check_trace_memory(cfg, args.pc_candidates, args.pc_steps)
    rep = run_benchmark(
        cfg,
        args.candidates,
        args.steps,
        args.repeats,
        args.pc_candidates,
        args.pc_steps,
        bound=Path(args.bound) if args.bound is not None else None,
        target=args.target,
    )
    if args.json:
        print_json(rep)
        return 0
    if not rep["ran"]:
        print(_not_run_line(rep))
        return 0
    header = ["path", "candidates x steps", "candidate-steps/s", "vs python-control"]
    print(format_table(header, rows(rep)))
    print(
        f"\ncpu {rep['cpu']} ({rep['cpu_isa']}), target {rep['target']}; first compile "
        f"{rep['first_compile_s']:.2f} s, first build with the blocking measured "
        f"{rep['first_build_s']:.2f} s, cached load {rep['cached_load_s'] * 1e3:.2f} ms; "
        f"flags {rep['flags']}; {rep['compiled_kernels']} kernel for both plant settings; "
        f"{rep['vector_width']} candidates per block ({rep['vectors_per_block']} vectors of "
        f"{rep['vector_lanes']})"
    )
    if "bound_source" in rep:
        print(
            f"one thread / bound: {rep['one_thread_over_bound']:.2f} (best of "
            f"{args.repeats} each), median of the paired runs "
            f"{rep['one_thread_over_bound_median']:.2f}"
        )
    per_cpu = rep["compiled_candidate_steps_per_cpu_s"]
    print(f"compiled per CPU-second (one core's worth): {per_cpu / 1e6:.3g} M")
    return 0
