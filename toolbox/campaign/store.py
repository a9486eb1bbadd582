"""The campaign folder: an index, one JSON file per finished task, and recorded runs.

Layout::

    <folder>/index.json            settings, config hash, tasks, invocations
    <folder>/tasks/<task_id>.json  one finished task (written atomically)
    <folder>/runs/<run_id>/        one recorded run (kind "campaign") per invocation,
                                   unless the run goes to a logs folder (``--logs``)
    <folder>/report.md, figures/   the report of the last invocation

A task file exists only once the task has finished (temp file + ``os.replace``),
so a killed campaign resumes by skipping the tasks whose files exist.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from toolbox.jsonio import write_json_atomic
from toolbox.recording.recorder import RunRecorder

RESULTS_TOPIC = "/campaign/results"


class CampaignStore:
    """Reads and writes one campaign folder.

    Parameters
    ----------
    folder : str or Path
        The campaign folder (created when missing).
    """

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.tasks_dir = self.folder / "tasks"
        self.tasks_dir.mkdir(parents=True, exist_ok=True)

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
        """True when the task has finished."""
        return self.task_path(task_id).is_file()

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
    (position in ``optimizers``), ``seed``, ``space``, ``cost`` and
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
    }
    for j, name in enumerate(rows[0]["scenarios"]):
        fields[f"rmse_{name}_deg"] = np.array([r["rmse_deg"][j] for r in rows], dtype=float)
    return fields
