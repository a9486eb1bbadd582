"""Checks of command-line inputs, run before any work starts or any file is made.

One helper per family of bad input, shared by every command: output folders and
files (kind, parents, name lengths), number options at the edges of the float
range, and requests whose memory estimate exceeds what the machine has. Each
raises a one-line :class:`~toolbox.errors.ConfigError` naming the option and value.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

from toolbox.errors import ConfigError
from toolbox.resources import MEMORY_FRACTION as MEMORY_FRACTION  # re-exported
from toolbox.resources import check_memory as check_memory
from toolbox.resources import physical_memory as physical_memory


def _kind(path: Path) -> str | None:
    """``"folder"``, ``"file"`` or ``None`` (missing, or a name the system refuses)."""
    try:
        return "folder" if path.is_dir() else ("file" if path.exists() else None)
    except OSError:
        return None


def _limits(path: Path) -> tuple[int, int]:
    """Longest file name and path the file system holding ``path`` accepts."""
    probe = next((p for p in (path, *path.parents) if _kind(p)), Path("."))
    try:
        return os.pathconf(probe, "PC_NAME_MAX"), os.pathconf(probe, "PC_PATH_MAX")
    except (OSError, ValueError):
        return 255, 4096


def check_path_length(path: Path, option: str) -> None:
    """Refuse a path with a name or total length the file system cannot hold."""
    name_max, path_max = _limits(path)
    if len(os.fsencode(path.absolute())) >= path_max:
        raise ConfigError(f"{option} {_short(path)}: path too long (limit {path_max} bytes)")
    for part in path.parts:
        if len(os.fsencode(part)) > name_max:
            raise ConfigError(
                f"{option} {_short(path)}: name '{_short(Path(part))}' too long "
                f"(limit {name_max} bytes)"
            )


def _short(path: Path, width: int = 60) -> str:
    """``path`` as text, cut in the middle when long."""
    text = str(path)
    return text if len(text) <= width else f"{text[:28]}...{text[-28:]}"


def _check_parents(path: Path, option: str) -> None:
    """The nearest existing ancestor of ``path`` is a folder this process may write
    into (so the path can be created)."""
    for parent in path.parents:
        if _kind(parent):
            if _kind(parent) != "folder":
                raise ConfigError(f"{option} {_short(path)}: {_short(parent)} is not a folder")
            _check_writable(parent, path, option)
            return


def _check_writable(folder: Path, path: Path, option: str) -> None:
    """Refuse ``path`` when ``folder`` (a folder) cannot be written: no permission, or a
    read-only file system (``os.access`` says so for both, also for root)."""
    if not os.access(folder, os.W_OK | os.X_OK):
        why = "read-only file system" if _read_only(folder) else "permission denied"
        raise ConfigError(f"{option} {_short(path)}: cannot write into {_short(folder)} ({why})")


def _read_only(folder: Path) -> bool:
    """True when ``folder`` is on a file system mounted read-only."""
    try:
        return bool(os.statvfs(folder).f_flag & os.ST_RDONLY)
    except (OSError, AttributeError):
        return False


def check_output_dir(path: Path, option: str) -> None:
    """A folder to create or reuse: not a file, and creatable (no file on the way)."""
    path = Path(path)
    check_path_length(path, option)
    if _kind(path) == "file":
        raise ConfigError(f"{option} {_short(path)}: exists and is not a folder")
    if _kind(path) == "folder":
        _check_writable(path, path, option)
        return
    _check_parents(path, option)


def check_output_file(
    path: Path, option: str, create_parents: bool = False, new: bool = False
) -> None:
    """A file to write: not a folder, and its folder exists (or, with
    ``create_parents``, can be created); with ``new``, not there yet (not even as a
    dangling link)."""
    path = Path(path)
    check_path_length(path, option)
    if _kind(path) == "folder" or str(path).endswith(os.sep):
        raise ConfigError(f"{option} {_short(path)}: is a folder, expected a file name")
    if new and os.path.lexists(path):
        raise ConfigError(f"{option} {_short(path)}: exists; choose another file name")
    if create_parents:
        _check_parents(path, option)
        return
    parent = path.parent
    if _kind(parent) != "folder":
        what = "is not a folder" if _kind(parent) else "does not exist"
        raise ConfigError(f"{option} {_short(path)}: {_short(parent)} {what}")
    _check_writable(parent, path, option)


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
