"""Vectors per block: chosen by measurement at a kernel's first build, cached beside it.

A vectorised kernel runs candidates in blocks of ``W = lanes x vectors``. One
vector per block leaves each step one long chain of dependent operations; two
or four vectors per block give the CPU independent chains to overlap (the
hand-written bound ``limit_simd.c`` uses 8 lanes, two AVX2 vectors), at the
price of registers. Which is fastest depends on the CPU, the compiler and the
step, so the first build of a kernel compiles it for every blocking of
:data:`BLOCKINGS` (the compilers run at once), times each (CPU time of one thread) on rows
of the batch it was built for (cut or repeated to :data:`SAMPLE_ROWS`, a
multiple of every block, so the choice is the CPU's and not one batch's
padding), keeps the fastest and records the choice in a small JSON file beside
the library (``<library>.blocking.json``, named like it by the source, the
compiler, the flags and the CPU); the other libraries are deleted. Later builds
read the file. Results are bit-identical at any blocking, so the choice only
changes the speed.

``$SOSMC_BLOCKING`` (1, 2 or 4) pins the blocking and skips the measurement.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from toolbox.errors import ConfigError

#: Vectors per block the first build measures.
BLOCKINGS: tuple[int, ...] = (1, 2, 4)
#: Vectors per block when nothing was measured (no sample batch, no cached choice).
DEFAULT_VECTORS = 2
#: Environment variable that pins the blocking.
ENV = "SOSMC_BLOCKING"
#: Rows the sample batch is cut or repeated to: a multiple of every block, so no
#: blocking pays for padding (the choice is the CPU's, not one batch's), on one thread.
SAMPLE_ROWS = 128
#: Fewest timed runs per blocking (interleaved; the best is kept).
REPEATS = 3
#: Candidate-steps timed per blocking at least (short horizons run more repeats).
SAMPLE_WORK = 2_000_000
#: Most timed runs per blocking.
MAX_REPEATS = 50


@dataclass(frozen=True)
class BlockingChoice:
    """The blocking a first build chose and the times it measured.

    Attributes
    ----------
    vectors : int
        Vectors per block chosen.
    seconds : dict of int to float
        Best CPU time (one thread) of the sample batch per blocking, s.
    rows, steps, threads : int
        The sample batch (rows x steps) and the threads it ran on.
    """

    vectors: int
    seconds: dict[int, float]
    rows: int = 0
    steps: int = 0
    threads: int = 1

    def to_dict(self) -> dict[str, Any]:
        """JSON form (what the choice file holds)."""
        return {
            "vectors": self.vectors,
            "seconds": {str(k): v for k, v in sorted(self.seconds.items())},
            "rows": self.rows,
            "steps": self.steps,
            "threads": self.threads,
        }


def pinned_vectors() -> int | None:
    """The blocking ``$SOSMC_BLOCKING`` pins (None when unset or empty).

    Raises
    ------
    ConfigError
        When it is set to anything but one of :data:`BLOCKINGS`.
    """
    text = os.environ.get(ENV, "").strip()
    if not text:
        return None
    allowed = ", ".join(map(str, BLOCKINGS))
    if text not in {str(b) for b in BLOCKINGS}:
        raise ConfigError(f"${ENV} = {text!r}: vectors per block must be one of {allowed}")
    return int(text)


def choice_path(library: Path) -> Path:
    """The choice file of the kernel whose one-vector library would be ``library``."""
    return library.with_suffix(".blocking.json")


def read_choice(path: Path) -> BlockingChoice | None:
    """The recorded choice, or None when there is none (or it is unreadable: re-measured)."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        vectors = int(data["vectors"])
        seconds = {int(k): float(v) for k, v in data.get("seconds", {}).items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None
    if vectors not in BLOCKINGS:
        return None
    rows, steps, threads = (int(data.get(k, 0)) for k in ("rows", "steps", "threads"))
    return BlockingChoice(vectors, seconds, rows, steps, threads)


def write_choice(path: Path, choice: BlockingChoice) -> None:
    """Write the choice file atomically (a temporary file renamed into place)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".blocking-", suffix=".json")
    with os.fdopen(fd, "w", encoding="utf-8") as fh:
        json.dump(choice.to_dict(), fh, indent=1)
    os.replace(tmp, path)


def fastest(runs: Mapping[int, Callable[[], Any]], repeats: int = REPEATS) -> dict[int, float]:
    """Best CPU time of this thread for each run, s, timed in turn ``repeats`` times.

    The runs execute on the calling thread (one thread), so its CPU time is the
    kernel's, which other processes on a shared machine distort much less than
    wall time; taking them in turn exposes all to the same conditions.
    """
    best = dict.fromkeys(runs, math.inf)
    for _ in range(max(1, repeats)):
        for vectors, run in runs.items():
            t0 = time.thread_time()
            run()
            best[vectors] = min(best[vectors], time.thread_time() - t0)
    return best


def sample_repeats(work: int) -> int:
    """Timed runs per blocking for a sample of ``work`` candidate-steps: at least
    :data:`REPEATS`, enough for :data:`SAMPLE_WORK` in all, at most :data:`MAX_REPEATS`."""
    return int(min(MAX_REPEATS, max(REPEATS, math.ceil(SAMPLE_WORK / max(1, work)))))


def choose(seconds: Mapping[int, float]) -> int:
    """The blocking with the smallest time (the fewer vectors on a tie)."""
    return min(sorted(seconds), key=lambda v: seconds[v])
