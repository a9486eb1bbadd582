"""The Rerun side of a run in a forked child process, fed through a pipe.

Writing a run's ``.rrd`` file (rerun-sdk's import, with pyarrow and pandas, and
its encoding) costs as much as the MCAP side. :class:`BackgroundRerun` runs the
:class:`~toolbox.recording.rerun_writer.RerunWriter` in a child process: the
recorder sends it each batch (numpy arrays pickled over a pipe) and goes on with
the MCAP side on the other core (a thread feeds the pipe, so the recorder never
waits for the child); :meth:`BackgroundRerun.close` waits for the
file to be finished and raises, as one line, whatever went wrong in the child
(e.g. a full disk). The caller never imports rerun, so a command such as
``sosmc simulate`` does not pay for it; :func:`prestart` forks the child early
(at the start of a command), so that its import of rerun overlaps the caller's
work.

The child ignores SIGINT and SIGTERM (the recorder in the parent decides how a
run ends and then closes the file); when the parent goes away without closing,
the child finishes the file with what it received. A child is only forked while
rerun-sdk's native module is not loaded in the parent (a fork must not copy its
threads' state): otherwise, and where ``os.fork`` does not exist,
:func:`open_writer` returns an in-process :class:`RerunWriter`.
"""

from __future__ import annotations

import contextlib
import os
import queue
import signal
import sys
import threading
from collections.abc import Mapping
from multiprocessing.connection import Connection, Pipe
from typing import TYPE_CHECKING, Any

import numpy as np

from toolbox.errors import ToolboxError

if TYPE_CHECKING:
    from toolbox.recording.rerun_writer import RerunWriter

#: The native module of rerun-sdk: loaded in the parent, no child is forked.
NATIVE_MODULE = "rerun_bindings"


class _Child:
    """A forked child waiting for a recording to write; ``conn`` is the parent's end."""

    def __init__(self) -> None:
        parent_end, child_end = Pipe()
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:  # the child (other children's pipes closed at the fork): serve, leave
            parent_end.close()
            code = 0
            try:
                _serve(child_end)
            except BaseException:  # nothing to report to: the pipe is gone
                code = 1
            finally:
                os._exit(code)
        child_end.close()
        self.pid, self.conn = pid, parent_end
        _LIVE.append(parent_end)

    def wait(self) -> None:
        """Reap the child process."""
        if self.conn in _LIVE:
            _LIVE.remove(self.conn)
        if self.pid:
            os.waitpid(self.pid, 0)
            self.pid = 0


#: A child forked ahead of the next recording (:func:`prestart`).
_READY: list[_Child] = []
#: The parent's ends of the pipes of every child alive.
_LIVE: list[Connection] = []


def _after_fork() -> None:
    """In any forked child: the pipes and waiting child of the parent are not ours (an
    open copy would also keep a child from seeing its parent go)."""
    for conn in _LIVE:
        with contextlib.suppress(OSError):
            conn.close()
    _LIVE.clear()
    _READY.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_after_fork)


def can_fork() -> bool:
    """True where a child may be forked now (POSIX, rerun-sdk not loaded here)."""
    return hasattr(os, "fork") and NATIVE_MODULE not in sys.modules


def prestart() -> None:
    """Fork a child now, if none is waiting, for the next recording of this process."""
    if can_fork() and not _READY:
        _READY.append(_Child())


def open_writer(
    path: object, recording_id: str, properties: Mapping[str, str], start_ns: int
) -> BackgroundRerun | RerunWriter:
    """A Rerun writer for ``path``: in a child process where one can be forked (or is
    waiting, :func:`prestart`), else in this process."""
    if _READY or can_fork():
        child = _READY.pop() if _READY else _Child()
        return BackgroundRerun(child, path, recording_id, properties, start_ns)
    from toolbox.recording.rerun_writer import RerunWriter

    return RerunWriter(path, recording_id, properties, start_ns)


class BackgroundRerun:
    """A :class:`~toolbox.recording.rerun_writer.RerunWriter` in a child process.

    Parameters
    ----------
    child : _Child
        The forked child that writes the file.
    path, recording_id, properties, start_ns
        As for :class:`~toolbox.recording.rerun_writer.RerunWriter`.
    """

    def __init__(
        self,
        child: _Child,
        path: object,
        recording_id: str,
        properties: Mapping[str, str],
        start_ns: int,
    ) -> None:
        self.path = path
        self._child = child
        self.closed = False
        self._queue: queue.SimpleQueue[tuple[Any, ...] | None] = queue.SimpleQueue()
        self._sender = threading.Thread(target=self._pump, name="rerun-sender", daemon=True)
        self._sender.start()
        self._send(("open", str(path), recording_id, dict(properties), start_ns))

    def write_signals(
        self,
        topic: str,
        scenario: str,
        t_ns: np.ndarray,
        columns: Mapping[str, np.ndarray],
        units: Mapping[str, str],
    ) -> None:
        """Send one batch (see :meth:`RerunWriter.write_signals`)."""
        self._send(("write", topic, scenario, t_ns, dict(columns), dict(units)))

    def close(self) -> None:
        """Finish the file; one :class:`ToolboxError` when the child could not write it."""
        if self.closed:
            return
        self.closed = True
        self._queue.put(None)
        self._sender.join()
        try:
            self._child.conn.send(("close",))
            status, message = self._child.conn.recv()
        except (OSError, EOFError):
            status, message = "error", f"cannot write {self.path}: the Rerun writer stopped"
        finally:
            self._child.conn.close()
            self._child.wait()
        if status != "ok":
            raise ToolboxError(message)

    def _send(self, message: tuple[Any, ...]) -> None:
        """Queue a message for the child (sent by a thread: the caller never waits for
        the child, e.g. while it still imports rerun-sdk)."""
        self._queue.put(message)

    def _pump(self) -> None:
        """The sender thread: pass queued messages to the child until ``None``; a child
        that is gone is reported at :meth:`close`."""
        alive = True
        while (message := self._queue.get()) is not None:
            if alive:
                try:
                    self._child.conn.send(message)
                except (OSError, EOFError):
                    alive = False


def _serve(conn: Connection) -> None:
    """The child: write the recording the parent sends, then report how it ended."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    from toolbox.recording.rerun_writer import RerunWriter  # rerun-sdk, in the child only

    writer: RerunWriter | None = None
    problem: str | None = None
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):  # the parent is gone: finish what was received
            message = ("close",)
        kind, args = message[0], message[1:]
        if kind == "close":
            break
        if problem is not None:
            continue
        try:
            if kind == "open":
                writer = RerunWriter(*args)
            elif writer is not None:
                writer.write_signals(*args)
        except Exception as exc:  # reported at close, as the in-process writer would raise
            problem = str(exc) if isinstance(exc, ToolboxError) else f"{type(exc).__name__}: {exc}"
    try:
        if writer is not None:
            writer.close()
    except Exception as exc:
        problem = problem or (str(exc) if isinstance(exc, ToolboxError) else repr(exc))
    with contextlib.suppress(OSError, EOFError):
        conn.send(("ok", "") if problem is None else ("error", problem))
