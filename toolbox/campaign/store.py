"""The campaign folder: an index, one JSON file per finished task, and recorded runs.

Layout::

    <folder>/index.json            settings, config hash, tasks, invocations
    <folder>/tasks/<task_id>.json  one finished task (written atomically)
    <folder>/runs/<run_id>/        one recorded run (kind "campaign") per invocation,
                                   unless the run goes to a logs folder (``--logs``)
    <folder>/report.md, figures/   the report of the last invocation

    <folder>/.lock                 held (``flock``) by the campaign using the folder

A task file exists only once the task has finished (temp file + ``os.replace``),
so a killed campaign resumes by skipping the tasks whose files exist. A task
file that does not read back (e.g. written by hand, or damaged) is redone,
with a :class:`DamagedTaskWarning`. One campaign at a time uses a folder: a
second one started on it stops with a one-line error, while a killed campaign
leaves no stale lock (the operating system releases it with the process).
"""

from __future__ import annotations

import fcntl
import json
import os
import warnings
from collections.abc import Sequence
from pathlib import Path
from types import TracebackType
from typing import Any, Self

import numpy as np

from toolbox.errors import ToolboxError
from toolbox.jsonio import write_json_atomic
from toolbox.recording.recorder import RunRecorder

RESULTS_TOPIC = "/campaign/results"
LOCK_NAME = ".lock"


class DamagedTaskWarning(UserWarning):
    """A stored task file could not be read; the task is run again."""


class CampaignStore:
    """Reads and writes one campaign folder.

    Use it as a context manager (or call :meth:`close`): while open, it holds
    the folder's lock.

    Parameters
    ----------
    folder : str or Path
        The campaign folder (created when missing).
    """

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.tasks_dir = self.folder / "tasks"
        try:
            self.tasks_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ToolboxError(f"cannot create campaign folder {folder}: {exc.strerror}") from None
        self._lock: int | None = _lock_folder(self.folder / LOCK_NAME)

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def close(self) -> None:
        """Release the folder's lock (idempotent)."""
        if self._lock is not None:
            os.close(self._lock)
            self._lock = None

    @property
    def index_path(self) -> Path:
        """``<folder>/index.json``."""
        return self.folder / "index.json"

    @property
    def runs_dir(self) -> Path:
        """``<folder>/runs``: the recorded runs of the campaign."""
        return self.folder / "runs"

    def task_path(self, task_id: str) -> Path:
        """``<folder>/tasks/<task_id>.json``."""
        return self.tasks_dir / f"{task_id}.json"

    def has(self, task_id: str) -> bool:
        """True when the task has finished and its file reads back.

        A file that exists but does not read back as a JSON object is removed,
        with a :class:`DamagedTaskWarning`, so that the task runs again.
        """
        path = self.task_path(task_id)
        if not path.is_file():
            return False
        try:
            if isinstance(self.load(task_id), dict):
                return True
            problem = "not a JSON object"
        except (OSError, ValueError) as exc:
            problem = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        warnings.warn(
            DamagedTaskWarning(f"{path}: unreadable task file ({problem}); running it again"),
            stacklevel=2,
        )
        path.unlink(missing_ok=True)
        return False

    def save(self, task_id: str, result: dict[str, Any]) -> None:
        """Store a finished task atomically."""
        write_json_atomic(self.task_path(task_id), result, indent=1, sort_keys=True)

    def load(self, task_id: str) -> dict[str, Any]:
        """The stored result of a finished task."""
        with self.task_path(task_id).open() as fh:
            return json.load(fh)

    def read_index(self) -> dict[str, Any]:
        """``index.json`` (empty when the campaign is new)."""
        if not self.index_path.is_file():
            return {}
        with self.index_path.open() as fh:
            return json.load(fh)

    def write_index(self, index: dict[str, Any]) -> None:
        """Replace ``index.json`` atomically."""
        write_json_atomic(self.index_path, index, indent=1, sort_keys=True)


def _lock_folder(path: Path) -> int:
    """Take the exclusive lock ``path`` (non-blocking); its file descriptor.

    The lock file holds the pid of the holder, for the error message.
    """
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "?"
        os.close(fd)
        raise ToolboxError(
            f"campaign folder {path.parent} is in use by another campaign (pid {holder}); "
            "wait for it to finish or choose another --out"
        ) from None
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
    return fd


def record_results(
    store: CampaignStore,
    cfg_dict: dict[str, Any],
    results: Sequence[dict[str, Any]],
    optimizers: Sequence[str],
    metrics: dict[str, Any],
    config_path: str | None = None,
    logs: str | Path | None = None,
) -> str:
    """Record the campaign as a run (kind ``campaign``) under ``logs``
    (default ``<folder>/runs``).

    Topic ``/campaign/results`` holds one message per tuning task (scenario =
    space; message time = task number in s): ``optimizer``, ``optimizer_index``
    (position in ``optimizers``), ``seed``, ``space``, ``cost``, ``feasible`` and
    ``violation`` (the winner's standing under the requirements, in sample) and
    ``rmse_<scenario>_deg`` per set point. Returns the run id.
    """
    labels = {"controller": "sosmc", "optimizer": ",".join(optimizers)}
    with RunRecorder.create(
        store.runs_dir if logs is None else Path(logs),
        "campaign",
        cfg_dict,
        config_path=config_path,
        labels=labels,
        handle_signals=False,
    ) as rec:
        for space in dict.fromkeys(r["task"]["space"] for r in results):
            rows = [r for r in results if r["task"]["space"] == space]
            rec.write_signals(
                RESULTS_TOPIC, space, _task_times(results, rows), _result_fields(rows, optimizers)
            )
        rec.set_metrics(metrics)
    return rec.run_id


def _task_times(results: Sequence[dict[str, Any]], rows: Sequence[dict[str, Any]]) -> np.ndarray:
    """Message times: the position of each row in ``results``, s."""
    position = {id(r): i for i, r in enumerate(results)}
    return np.array([float(position[id(r)]) for r in rows])


def _result_fields(
    rows: Sequence[dict[str, Any]], optimizers: Sequence[str]
) -> dict[str, np.ndarray]:
    """Columns of ``/campaign/results`` for ``rows``."""
    order = list(optimizers)
    fields: dict[str, np.ndarray] = {
        "optimizer": np.array([r["task"]["optimizer"] for r in rows]),
        "optimizer_index": np.array([order.index(r["task"]["optimizer"]) for r in rows]),
        "seed": np.array([r["task"]["seed"] for r in rows]),
        "space": np.array([r["task"]["space"] for r in rows]),
        "cost": np.array([r["cost"] for r in rows], dtype=float),
        "feasible": np.array([bool(r["feasible"]) for r in rows]),
        "violation": np.array([float(r["violation"]) for r in rows], dtype=float),
    }
    for j, name in enumerate(rows[0]["scenarios"]):
        fields[f"rmse_{name}_deg"] = np.array([r["rmse_deg"][j] for r in rows], dtype=float)
    return fields
