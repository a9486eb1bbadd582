"""SIGINT/SIGTERM handling for a recording run.

While a :class:`InterruptGuard` is installed, SIGINT and SIGTERM raise
:class:`RunInterrupted` in the main thread, so the code producing data stops
and the recorder's ``__exit__`` finishes the files. A signal that arrives while
a batch is being written is held until the batch is complete, so files never
hold half a batch. The previous handlers are restored on exit.

With ``once=True`` only the first signal raises; later ones are noted and
ignored until the handlers are restored, so that a second Ctrl-C cannot cut
short the clean-up the first one started.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Any

#: Signals that interrupt a run.
HANDLED_SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM)


class RunInterrupted(KeyboardInterrupt):
    """A run was stopped by SIGINT or SIGTERM (a :class:`KeyboardInterrupt`).

    Parameters
    ----------
    signum : int
        The signal received.
    """

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        self.signal_name = signal.Signals(signum).name
        super().__init__(f"interrupted by {self.signal_name}")


class InterruptGuard:
    """Turns SIGINT/SIGTERM into :class:`RunInterrupted`, deferring them in critical parts.

    Parameters
    ----------
    once : bool
        Raise only on the first signal; ignore the later ones (see the module docstring).
    """

    def __init__(self, *, once: bool = False) -> None:
        self._previous: dict[signal.Signals, Any] = {}
        self._depth = 0
        self._pending: int | None = None
        self._once = once
        self.received: str | None = None

    def install(self) -> None:
        """Install the handlers (only possible, and only done, in the main thread)."""
        if threading.current_thread() is not threading.main_thread():
            return
        for sig in HANDLED_SIGNALS:
            self._previous[sig] = signal.signal(sig, self._handle)

    def restore(self) -> None:
        """Put the previous handlers back."""
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()

    def _handle(self, signum: int, _frame: FrameType | None) -> None:
        """Signal handler: raise now, or hold the signal inside a critical part."""
        if self._once and self.received is not None:
            return
        self.received = signal.Signals(signum).name
        if self._depth:
            self._pending = signum
            return
        raise RunInterrupted(signum)

    @contextmanager
    def critical(self, *, raise_pending: bool = True) -> Iterator[None]:
        """Hold signals inside the block; afterwards raise a held one if asked to."""
        self._depth += 1
        try:
            yield
        finally:
            self._depth -= 1
        if raise_pending and self._depth == 0 and self._pending is not None:
            pending, self._pending = self._pending, None
            raise RunInterrupted(pending)
