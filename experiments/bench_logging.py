"""Benchmark of the recording layer: write and read 1,000,000 samples.

The measurement is :func:`toolbox.bench.recording.run_benchmark` (also
``sosmc bench --logging``): one ``/controller/state`` message per sample
(timestamp, scenario and 8 float64 fields) in four scenarios, written with
``RunRecorder`` (MCAP + RRD) and read back into pandas with the toolbox's
``load_topic``, rerun-sdk's MCAP reader alone and the pure-Python ``mcap`` +
``mcap_protobuf`` reader, side by side in one run, each checked bit for bit.

Usage: ``python experiments/bench_logging.py [--samples N] [--repeats R] [--out DIR]``.
Results are printed as Markdown tables and saved to ``<out>/bench_logging.json``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from toolbox.bench.recording import run_benchmark

READERS = (
    ("toolbox `load_topic` (column decoder, CRC check, sort)", "log_read_s", "load_topic"),
    ("rerun-sdk `McapReader` -> Arrow -> pandas", "log_read_rerun_s", "rerun"),
    ("`mcap` + `mcap_protobuf` (pure Python)", "log_read_python_s", "python"),
)


def report(results: dict[str, Any]) -> None:
    """Print the figures as Markdown."""
    n = results["samples"]
    print(f"{n:,} samples x {results['fields']} float64 fields, median of {results['repeats']}\n")
    print("| step | seconds | samples/s |\n|---|---:|---:|")
    for label, key in (
        ("write with `RunRecorder` (MCAP + RRD)", "log_write_s"),
        ("MCAP part alone", "log_write_mcap_s"),
        ("Rerun part alone", "log_write_rrd_s"),
    ):
        print(f"| {label} | {results[key]:.2f} | {n / results[key]:,.0f} |")
    mcap_mb, rrd_mb = results["mcap_bytes"] / 1e6, results["rrd_bytes"] / 1e6
    print(f"\nrun.mcap {mcap_mb:.1f} MB, run.rrd {rrd_mb:.1f} MB\n")
    print("| reader | seconds | samples/s | exact |\n|---|---:|---:|:---:|")
    for label, key, name in READERS:
        if results[key] is not None:
            ok = "yes" if results["exact"][name] else "NO"
            print(f"| {label} | {results[key]:.2f} | {n / results[key]:,.0f} | {ok} |")


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Run the benchmark; print and save the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=Path("experiments/output"))
    args = parser.parse_args(argv)
    results = run_benchmark(args.samples, args.repeats)
    report(results)
    args.out.mkdir(parents=True, exist_ok=True)
    text = json.dumps(results, indent=2) + "\n"
    (args.out / "bench_logging.json").write_text(text, encoding="utf-8")
    return results


if __name__ == "__main__":
    main()
