"""Time one sample of the exported C controller beside the step API, in one run.

    python experiments/bench_export.py [--steps 1000000]

Exports the engineering design (the README's gains) and the same design's PID
and first-order SMC to a temporary folder, compiles each with ``-O2`` and a small
driver that calls ``hc_reference`` and ``hc_step`` on varying inputs, and prints
the time per sample of the C and of ``HeadingController.step`` (Python floats),
measured side by side. Say which CPU gave the figures (``lscpu``).
"""

from __future__ import annotations

import argparse
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

import toolbox
from toolbox.export import export_design
from toolbox.sim.compiled.build import find_compiler
from toolbox.sim.design import Design

DRIVER = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>
#include "hc.h"

int main(int argc, char **argv)
{
  static hc_state s;
  long n = 0, k;
  double sum = 0.0, ref[3];
  struct timespec a, b;
  if (argc > 1) sscanf(argv[1], "%ld", &n);
  hc_init(&s);
  clock_gettime(CLOCK_MONOTONIC, &a);
  for (k = 0; k < n; ++k) {
    const double phase = 0.001 * (double)(k % 5000);
    hc_reference(&s, 0.5, ref);
    sum += hc_step(&s, 0.4 * phase, 0.01 * phase, 0.001, ref[0], ref[1], ref[2], 1.5);
  }
  clock_gettime(CLOCK_MONOTONIC, &b);
  printf("%.3f %g\n", ((double)(b.tv_sec - a.tv_sec) * 1e9 + (double)(b.tv_nsec - a.tv_nsec))
         / (double)n, sum);
  return 0;
}
"""

DESIGNS = {
    "sosmc": [0.328, 0.439, 1.962, 0.221],
    "fosmc": [0.249, 0.5796, 0.03754],
    "pid": [4.078, 0.0, 9.999],
}


def c_ns_per_sample(design: Design, folder: Path, steps: int) -> float:
    """Compile the export with the driver; nanoseconds per reference + step."""
    export_design(design, folder)
    (folder / "bench.c").write_text(DRIVER)
    exe = folder / "bench"
    cc = find_compiler() or "cc"
    subprocess.run([cc, "-O2", "-std=c99", "-I", str(folder), str(folder / "bench.c"),
                    str(folder / "hc.c"), "-lm", "-o", str(exe)], check=True)  # fmt: skip
    out = subprocess.run([str(exe), str(steps)], capture_output=True, text=True, check=True)
    return float(out.stdout.split()[0])


def python_us_per_sample(design: Design, steps: int) -> float:
    """Microseconds per ``reference`` + ``step`` of ``HeadingController``."""
    ctrl = design.controller()
    phases = (0.001 * (np.arange(steps) % 5000)).tolist()
    start = time.perf_counter()
    for phase in phases:
        ref = ctrl.reference(0.5)
        ctrl.step(0.4 * phase, 0.01 * phase, 0.001, *ref, speed=1.5)
    return (time.perf_counter() - start) / steps * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1_000_000, help="C samples per law")
    args = parser.parse_args()
    cfg = toolbox.load_profile("engineering")
    print("law     C ns/sample  Python us/sample  ratio")
    with tempfile.TemporaryDirectory() as tmp:
        for kind, gains in DESIGNS.items():
            design = Design.from_config(cfg, gains, kind)
            c_ns = c_ns_per_sample(design, Path(tmp) / kind, args.steps)
            py_us = python_us_per_sample(design, max(1000, args.steps // 100))
            print(f"{kind:6s}  {c_ns:11.1f}  {py_us:16.1f}  {py_us * 1e3 / c_ns:5.0f}")


if __name__ == "__main__":
    main()
