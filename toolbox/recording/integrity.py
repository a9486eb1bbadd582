"""Is a run's data intact? Damage in ``run.mcap`` and ``run.rrd``, one line per finding.

Used by the runs table (status ``damaged``) and by ``sosmc replay``. Checking
an MCAP file decompresses every chunk and checks its CRC (once per file
version in a process); checking a Rerun file decodes it with rerun-sdk's
reader. A Rerun file is only expected to be whole once its run has finished.
"""

from __future__ import annotations

import warnings
from pathlib import Path

from toolbox.errors import LogReadError
from toolbox.recording.mcap_columns import ALL_CHUNKS, checked_chunks, chunk_damage
from toolbox.recording.mcap_read import mcap_state, stream_damage
from toolbox.recording.mcap_scan import file_summary

_RRD_CHECKED: dict[tuple[str, int, int, int], str | None] = {}


def mcap_damage(path: Path) -> list[str]:
    """What is damaged in an MCAP file (empty when intact).

    A finished file's summary section and every chunk are checked; in a file
    without footer, the unreadable tail is the unfinished last chunk, not damage.
    """
    complete = mcap_state(path)
    checked = checked_chunks(path)
    if not complete:
        return [] if ALL_CHUNKS in checked else stream_damage(path, complete)
    if ALL_CHUNKS in checked:
        return file_summary(path)[1]
    return chunk_damage(path, checked)


def rrd_damage(path: Path) -> str | None:
    """Why a Rerun file cannot be read in full, or None when it can."""
    try:
        stat = path.stat()
    except FileNotFoundError:
        return f"{path.name} is missing"
    key = (str(path.resolve()), stat.st_size, stat.st_mtime_ns, stat.st_ino)
    if key not in _RRD_CHECKED:
        _RRD_CHECKED[key] = _decode_rrd(path)
    return _RRD_CHECKED[key]


def _decode_rrd(path: Path) -> str | None:
    """Decode every chunk of a Rerun file; the first error line, if any.

    A file cut at a message boundary decodes, but has lost its footer (the
    manifest a finished recording ends with): it is truncated, as ``rerun rrd
    verify`` says too.
    """
    from rerun.chunk import RrdReader

    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            for _chunk in RrdReader(path).stream().to_chunks():
                pass
    except (RuntimeError, OSError, ValueError) as exc:
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        return f"{path.name} is damaged ({text.split(': ', 1)[-1]})"
    if any("no footer" in str(w.message) for w in caught):
        return f"{path.name} is truncated (no RRD footer: the recording was cut short)"
    return None


def require_intact_rrd(path: Path) -> None:
    """Raise a one-line :class:`LogReadError` unless the Rerun file reads in full."""
    problem = rrd_damage(path)
    if problem is not None:
        raise LogReadError(f"{path.parent}: cannot replay: {problem}")
