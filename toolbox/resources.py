"""What a request would cost this machine: memory and time, estimated up front.

A request whose estimate is out of reach (a tuning budget of 1e20 FEs, a
simulation step of 1e-300 s, a sweep of a billion points) is refused before
anything runs or is created, with a one-line
:class:`~toolbox.errors.ConfigError` giving the estimate. The estimates are
lower bounds (the fastest simulation speed the toolbox could reach, not the
speed of this machine), so a request that is refused could never have finished;
requests that are merely long are left alone (``docs/configuration.md``, "Checks
every command shares").

No numerical package is imported here (``sosmc --help`` stays light).
"""

from __future__ import annotations

import math
import os

from toolbox.errors import ConfigError

#: Fraction of the physical memory one request may take.
MEMORY_FRACTION = 0.5
#: Candidate-steps (one candidate advanced by one integration step) per second that no
#: simulator of the toolbox reaches: about 40 times the fastest kernel measured (one
#: thread, docs/performance.md), so time estimates from it are lower bounds.
FASTEST_STEPS_PER_S = 1.0e9
#: Longest lower-bound time estimate a request may have, s (30 days).
TIME_LIMIT_S = 30 * 86400.0


def physical_memory() -> int:
    """Bytes of physical memory (a large fallback when the system does not say)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (OSError, ValueError, AttributeError):
        return 1 << 40


def check_memory(estimate: float, what: str) -> None:
    """Refuse up front a request whose memory ``estimate`` (bytes) is too large."""
    limit = MEMORY_FRACTION * physical_memory()
    if not math.isfinite(estimate) or estimate > limit:
        raise ConfigError(
            f"{what} needs about {human_bytes(estimate)} of memory, more than the "
            f"{human_bytes(limit)} allowed ({MEMORY_FRACTION:.0%} of this machine's memory)"
        )


def check_steps(candidate_steps: float, what: str) -> None:
    """Refuse up front a request of ``candidate_steps`` simulated candidate-steps whose
    lower-bound time (at :data:`FASTEST_STEPS_PER_S`) exceeds :data:`TIME_LIMIT_S`."""
    seconds = candidate_steps / FASTEST_STEPS_PER_S
    if not math.isfinite(seconds) or seconds > TIME_LIMIT_S:
        raise ConfigError(
            f"{what} would simulate {candidate_steps:.3g} candidate-steps: at least "
            f"{human_seconds(seconds)} even at {FASTEST_STEPS_PER_S:.0e} steps/s, more than "
            f"the {human_seconds(TIME_LIMIT_S)} allowed"
        )


def human_bytes(n: float) -> str:
    """``n`` bytes in a readable unit."""
    if not math.isfinite(n):
        return "unbounded"
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if n < 1000 or unit == "PB":
            return f"{n:.3g} {unit}"
        n /= 1000
    return f"{n:.3g} PB"


def human_seconds(s: float) -> str:
    """``s`` seconds in a readable unit (s, min, h, days, years)."""
    if not math.isfinite(s):
        return "forever"
    for unit, size in (("years", 365.25 * 86400.0), ("days", 86400.0), ("h", 3600.0)):
        if s >= size:
            return f"{s / size:.3g} {unit}"
    return f"{s / 60.0:.3g} min" if s >= 60.0 else f"{s:.3g} s"
