"""Native (Rust) log lines on stderr, turned into one plain warning line.

The Rerun reader logs ``WARN`` lines with ANSI colour codes straight to file
descriptor 2, past Python's :mod:`sys`. :func:`plain_native_warnings` sends
descriptor 2 to a temporary file for the duration of a block, then writes what
it caught back: Python's own lines unchanged, the native log lines as one
``warning:`` line (the first message and how many there were), or none when the
toolbox's own warnings already report the fault they are about (a truncated or
damaged file: one line per file, as ``docs/logging.md`` says).
"""

from __future__ import annotations

import os
import re
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager

#: ANSI escape sequences (colours, styles).
_ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")
#: A native log line: ``<time> <LEVEL> <target>: <message>``.
_NATIVE = re.compile(r"^\S+Z\s+(TRACE|DEBUG|INFO|WARN|ERROR)\s+(\S+?):\s+(.*)$")
#: The toolbox's own warning of a file the Rerun reader then recovers (it logs the same).
_REPORTED = re.compile(r"^warning: .*(MCAP file is truncated|damaged)")


def summarise(text: str, error: str = "") -> list[str]:
    """The lines to show for caught stderr ``text``: native log lines as one line (none
    when the toolbox's warnings, or the ``error`` the block ended with, report the fault)."""
    kept, native = [], []
    for line in _ANSI.sub("", text).splitlines():
        match = _NATIVE.match(line.strip())
        if match:
            native.append(match.group(3))
        elif line.strip():
            kept.append(line)
    reported = any(_REPORTED.match(line) for line in [*kept, f"warning: {error}"])
    if native and not reported:
        more = f" (and {len(native) - 1} more)" if len(native) > 1 else ""
        kept.append(f"warning: Rerun reader: {native[0]}{more}")
    return kept


@contextmanager
def plain_native_warnings() -> Iterator[None]:
    """Inside the block, stderr is caught; afterwards it is shown through :func:`summarise`."""
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):  # stderr replaced (tests, notebooks)
        yield
        return
    sys.stderr.flush()
    saved = os.dup(fd)
    error = ""
    with tempfile.TemporaryFile() as caught:
        os.dup2(caught.fileno(), fd)
        try:
            yield
        except Exception as exc:  # the one line the command will print for it
            error = str(exc)
            raise
        finally:
            sys.stderr.flush()
            os.dup2(saved, fd)
            os.close(saved)
            caught.seek(0)
            for line in summarise(caught.read().decode("utf-8", "replace"), error):
                print(line, file=sys.stderr)
