"""Run folders: readable unique run ids, name sanitising, never overwriting.

A run folder is ``<logs>/<run_id>/`` holding ``run.mcap``, ``run.rrd`` and
``summary.json``. A run id reads ``<UTC time>-<kind>-<config hash>``, e.g.
``20260105T141502Z-simulation-3fa2c1d9``; when that folder already exists a
suffix ``-2``, ``-3`` ... is added. Folders are created with an atomic
``mkdir`` so two processes can never share one.
"""

from __future__ import annotations

import json
import re
from datetime import UTC, datetime
from pathlib import Path

from toolbox.errors import LogReadError, ToolboxError

MCAP_NAME = "run.mcap"
RRD_NAME = "run.rrd"
SUMMARY_NAME = "summary.json"

#: Kinds of run the toolbox records.
RUN_KINDS: tuple[str, ...] = (
    "simulation",
    "tuning",
    "campaign",
    "manoeuvre",
    "certificate",
    "validation",
)

_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")
_MAX_NAME = 96
_MAX_ATTEMPTS = 1000


def sanitize_name(name: str) -> str:
    """Turn ``name`` into a safe file or folder name.

    Runs of characters other than letters, digits, ``.``, ``_`` and ``-`` become
    ``_``; leading dots and separators are dropped; the result is at most 96
    characters and never empty.

    Parameters
    ----------
    name : str
        Any text, e.g. a user-given label.

    Returns
    -------
    str
        A name without path separators that cannot climb out of a folder.
    """
    cleaned = _UNSAFE.sub("_", str(name)).lstrip("._-")[:_MAX_NAME].rstrip("._-")
    return cleaned or "run"


def make_run_id(kind: str, digest: str, when: datetime) -> str:
    """The readable base run id ``<YYYYmmddTHHMMSSZ>-<kind>-<digest>``."""
    stamp = when.astimezone(UTC).strftime("%Y%m%dT%H%M%SZ")
    return sanitize_name(f"{stamp}-{kind}-{digest}")


def create_run_dir(logs_dir: Path, base_id: str) -> tuple[str, Path]:
    """Create a new, empty run folder; never reuse an existing one.

    Parameters
    ----------
    logs_dir : Path
        Parent folder; created when missing.
    base_id : str
        Wanted run id; ``-2``, ``-3`` ... is appended while the folder exists.

    Returns
    -------
    run_id : str
        The id actually used (the folder name).
    run_dir : Path
        The new folder.
    """
    try:
        logs_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ToolboxError(f"cannot create logs folder {logs_dir}: {exc.strerror}") from None
    base = sanitize_name(base_id)
    for attempt in range(1, _MAX_ATTEMPTS + 1):
        run_id = base if attempt == 1 else f"{base}-{attempt}"
        run_dir = logs_dir / run_id
        try:
            run_dir.mkdir()
        except FileExistsError:
            continue
        except OSError as exc:
            raise ToolboxError(f"cannot create run folder {run_dir}: {exc.strerror}") from None
        return run_id, run_dir
    raise ToolboxError(f"{logs_dir}: more than {_MAX_ATTEMPTS} runs named {base}")


def is_run_dir(path: Path) -> bool:
    """Whether ``path`` is a folder holding a run (an MCAP file or a summary)."""
    return path.is_dir() and ((path / MCAP_NAME).exists() or (path / SUMMARY_NAME).exists())


def _start_key(run_dir: Path) -> tuple[str, str]:
    """Sort key: the start time in ``summary.json`` (to the microsecond), then the name."""
    try:
        start = json.loads((run_dir / SUMMARY_NAME).read_text(encoding="utf-8"))["start_time"]
    except (OSError, ValueError, KeyError, TypeError):
        start = ""
    return (str(start) or run_dir.name, run_dir.name)


def iter_run_dirs(logs_dir: Path) -> list[Path]:
    """The run folders directly under ``logs_dir``, oldest first."""
    if logs_dir.exists() and not logs_dir.is_dir():
        raise LogReadError(f"logs folder {logs_dir} is a file, expected a folder of runs")
    if not logs_dir.is_dir():
        raise LogReadError(f"logs folder not found: {logs_dir}")
    return sorted((p for p in logs_dir.iterdir() if is_run_dir(p)), key=_start_key)


def resolve_run(logs_dir: Path, ref: str) -> Path:
    """Find the run folder meant by ``ref``.

    Parameters
    ----------
    logs_dir : Path
        Folder searched for run ids.
    ref : str
        A path to a run folder or to a file inside one, a run id under
        ``logs_dir``, a unique prefix of one, or ``latest``.

    Returns
    -------
    Path
        The run folder.
    """
    path = Path(ref)
    if path.is_file() and is_run_dir(path.parent):
        return path.parent
    if is_run_dir(path):
        return path
    if sanitize_name(ref) != ref:
        raise LogReadError(f"run not found: {ref}")
    runs = iter_run_dirs(logs_dir)
    if ref == "latest" and runs:
        return runs[-1]
    exact = [p for p in runs if p.name == ref]
    matches = exact or [p for p in runs if p.name.startswith(ref)]
    if len(matches) == 1:
        return matches[0]
    if not matches:
        raise LogReadError(f"run not found: {ref} (in {logs_dir})")
    names = ", ".join(p.name for p in matches[:3])
    raise LogReadError(f"run {ref!r} is ambiguous in {logs_dir}: {names}, ...")
