"""A hand-written C bound timed beside the kernel (``sosmc bench --bound FILE.c``).

The bound is a C program of the same closed loop, built with the ``gcc`` line of
its header comment (``-march=native`` replaced by the instruction set's own
``-march`` for another target, see :mod:`toolbox.sim.compiled.targets`) and run
as ``bound B N``; it prints JSON with ``candidate_steps_per_s``.
"""

from __future__ import annotations

import json
import math
import shlex
import subprocess
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from toolbox.errors import ConfigError
from toolbox.sim.compiled.targets import NATIVE_MARCH


def bound_command(source: Path, march: str = "") -> list[str]:
    """The ``gcc`` line of ``source``'s header comment, as arguments.

    The first line of the file's leading comment that starts with ``gcc``; the
    word naming the file is replaced by its path, and ``-march=native`` by
    ``march`` when given.

    Raises
    ------
    ConfigError
        When the file cannot be read or has no such line.
    """
    try:
        text = source.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"--bound {source}: cannot read it ({exc.strerror})") from None
    header = text.split("*/", 1)[0] if text.lstrip().startswith("/*") else ""
    for line in header.splitlines():
        line = line.strip().lstrip("/*").strip()
        if line.startswith("gcc "):
            words = [str(source) if w == source.name else w for w in shlex.split(line)]
            return [march if w == NATIVE_MARCH and march else w for w in words]
    raise ConfigError(f"--bound {source}: no 'gcc ...' line in its header comment")


def build_bound(source: Path, folder: Path, march: str = "") -> Path:
    """Compile the bound ``source`` into ``folder`` with its own gcc line; the executable."""
    exe = folder / "bound"
    cmd = [*bound_command(source, march), "-o", str(exe)]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise ConfigError(f"--bound {source}: gcc failed: {proc.stderr.strip()[:200]}")
    return exe


def bound_rate(exe: Path, candidates: int, steps: int) -> float:
    """Candidate-steps per second the bound reports for ``candidates`` x ``steps``."""
    proc = subprocess.run(
        [str(exe), str(candidates), str(steps)], capture_output=True, text=True, check=False
    )
    try:
        return float(json.loads(proc.stdout)["candidate_steps_per_s"])
    except (ValueError, KeyError, TypeError):
        raise ConfigError(
            f"bound {exe.name}: no JSON candidate_steps_per_s in its output"
        ) from None


def one_thread_and_bound(
    single: Callable[[], Any],
    bound: Path | None,
    candidates: int,
    steps: int,
    repeats: int,
    march: str = "",
) -> tuple[list[float], list[float]]:
    """Wall times of ``single``, s, and the bound's rates (empty without one), in turn.

    One run of each per repeat, alternating, so both see the same load.
    """
    times: list[float] = []
    rates: list[float] = []
    with tempfile.TemporaryDirectory() as folder:
        exe = build_bound(bound, Path(folder), march) if bound is not None else None
        for _ in range(max(1, repeats)):
            times.append(_timed(single))
            if exe is not None:
                rates.append(bound_rate(exe, candidates, steps))
    return times, rates


def _timed(fn: Callable[[], Any]) -> float:
    """Wall time of one call of ``fn``, s."""
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def best(values: list[float], largest: bool = True) -> float:
    """The best of ``values`` (NaN when empty)."""
    if not values:
        return math.nan
    return max(values) if largest else min(values)
