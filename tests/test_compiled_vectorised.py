"""Every lane loop of the step vectorises, on AVX2 and on AVX-512 alike (gcc's report).

Whether a loop of selects becomes vector code is the compiler's decision: without
AVX-512's masked operations gcc kept some lane loops scalar (the kernel ran at
0.59x the hand-written bound on an AVX2 CPU). The kernel is compiled here for
both instruction sets (x86-64-v3 and v4, which any x86-64 gcc can target; the
code is not run) with ``-fopt-info-vec-optimized``, and every ``LANES {`` loop of
the step must be reported as vectorised, for the paper's explicit law and the
engineering profile's implicit law with a rate-limited rudder.
"""

from __future__ import annotations

import platform
import re
import subprocess
from pathlib import Path

import pytest

from toolbox.profiles import load_profile
from toolbox.sim.compiled import find_compiler
from toolbox.sim.compiled.build import DEFAULT_FLAGS, compile_flags
from toolbox.sim.compiled.plants import PlantStructure
from toolbox.sim.compiled.source import kernel_source
from toolbox.sim.compiled.targets import X86_64, isa_target
from toolbox.sim.setup import build_closed_loop


def _gcc() -> str | None:
    cc = find_compiler()
    if cc is None or platform.machine() not in X86_64:
        return None
    version = subprocess.run([cc, "--version"], capture_output=True, text=True).stdout
    return cc if "gcc" in version.lower() or "GCC" in version else None


pytestmark = pytest.mark.skipif(_gcc() is None, reason="needs gcc on x86-64 (its report)")


@pytest.mark.parametrize("isa", ["avx2", "avx512"])
@pytest.mark.parametrize("profile", ["paper", "engineering"])
def test_every_lane_loop_of_the_step_is_vectorised(isa: str, profile: str, tmp_path: Path) -> None:
    loop = build_closed_loop(load_profile(profile))
    sig, target = loop.signals[0], isa_target(isa).blocked(2)
    source = kernel_source(
        PlantStructure.of(loop.model), loop.law, sig.dt, sig.hold, sig.n_steps, target.width
    )
    path = tmp_path / "kernel.c"
    path.write_text(source, encoding="utf-8")
    flags = compile_flags(target, DEFAULT_FLAGS, str(_gcc()))
    cmd = [str(_gcc()), *flags, "-fopt-info-vec-optimized", "-c", str(path), "-o", "/dev/null"]
    report = subprocess.run(cmd, capture_output=True, text=True, check=True).stderr
    lines = source.splitlines()
    step = next(i for i, line in enumerate(lines) if "for (long k = 0; k < NSTEPS" in line)
    loops = [i + 1 for i, line in enumerate(lines) if i > step and line == "    LANES {"]
    done = {int(m) for m in re.findall(r"kernel\.c:(\d+):\d+: optimized: loop vectorized", report)}
    assert loops and not [n for n in loops if n not in done], f"scalar lane loops at {loops}"
