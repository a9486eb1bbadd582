"""Checks of command-line inputs, run before any work starts or any file is made.

One helper per family of bad input, shared by every command: output folders and
files (kind, parents, name lengths, write permission; :mod:`toolbox.paths`, which
the library uses too), number options at the edges of the float range, and
requests whose memory estimate exceeds what the machine has
(:mod:`toolbox.resources`). Each
raises a one-line :class:`~toolbox.errors.ConfigError` naming the option and value.
"""

from __future__ import annotations

import math
from pathlib import Path

from toolbox.errors import ConfigError
from toolbox.paths import _kind, _short
from toolbox.paths import check_output_dir as check_output_dir  # re-exported
from toolbox.paths import check_output_file as check_output_file
from toolbox.paths import check_path_length as check_path_length
from toolbox.resources import MEMORY_FRACTION as MEMORY_FRACTION
from toolbox.resources import check_memory as check_memory
from toolbox.resources import physical_memory as physical_memory


def check_logs(path: Path) -> None:
    """``--logs``: a folder to write run folders into."""
    check_output_dir(path, "--logs")


def check_run_refs(logs: Path, refs: list[str] | tuple[str, ...]) -> None:
    """Runs to read: ``--logs`` and each run reference hold names the system accepts,
    and ``--logs`` is a folder when it exists (a file is refused, not listed)."""
    check_path_length(Path(logs), "--logs")
    if _kind(Path(logs)) == "file":
        raise ConfigError(f"--logs {_short(Path(logs))}: is a file, expected a folder of runs")
    for ref in refs:
        check_path_length(Path(ref), "run")


def check_real(
    value: float | None, option: str, low: float, high: float, open_low: bool = False
) -> None:
    """A number option in ``[low, high]`` (``(low, high]`` with ``open_low``); ``None`` passes."""
    if value is None:
        return
    ok = math.isfinite(value) and (value > low if open_low else value >= low) and value <= high
    if not ok:
        bracket = "(" if open_low else "["
        raise ConfigError(
            f"{option} = {value!r} is out of range (allowed: {bracket}{low}, {high}])"
        )
