"""What a run's MCAP metadata says about it: the rows of the runs table.

Status of a run:

* ``complete``, ``interrupted`` or ``failed``: from the ``run_end`` record of a
  finished file;
* ``running``: no ``run_end`` yet, ``summary.json`` names this host, and a live
  process holds the writer's lock on ``run.mcap``;
* ``incomplete``: no footer or no ``run_end`` and no live writer (e.g. the
  process was killed with ``kill -9``); the data reads up to the last chunk;
  ``failed`` or ``interrupted`` instead when ``summary.json`` says so (the
  MCAP file could not be finished, e.g. on a full disk);
* ``damaged``: readable in part: chunks that fail their CRC, a damaged summary
  section, or (for a finished run) a damaged ``run.rrd``; the ``error`` column
  says what, and how the run ended. The good chunks still load;
* ``unreadable``: not an MCAP file, or corrupt (see the ``error`` column).
"""

from __future__ import annotations

import json
import socket
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from toolbox.errors import LogReadError
from toolbox.recording.integrity import mcap_damage, rrd_damage
from toolbox.recording.mcap_read import read_metadata
from toolbox.recording.mcap_writer import writer_alive
from toolbox.recording.metadata import LABEL_COLUMNS
from toolbox.recording.run_folder import MCAP_NAME, RRD_NAME, SUMMARY_NAME


def _json(text: str | None) -> Any:
    """Decode a JSON-text metadata value; plain text is returned as is."""
    if text is None or text == "":
        return None
    try:
        return json.loads(text)
    except ValueError:
        return text


@dataclass(frozen=True)
class RunInfo:
    """One run as described by its MCAP metadata.

    Attributes
    ----------
    run_id, kind, status : str
        Identity and state (see the module docstring for the statuses).
    path : Path
        The MCAP file.
    start_time, end_time : str or None
        ISO 8601 UTC times.
    seed : int or None
    labels : dict of str to str
        e.g. ``controller``, ``optimizer``.
    metrics : dict
        Headline metrics given to ``RunRecorder.set_metrics``.
    scenarios : tuple of str
        Scenarios in the order they were first written.
    config : dict
        Flattened config: dotted key -> value.
    versions : dict of str to str
        Python and package versions.
    """

    run_id: str
    path: Path
    kind: str | None = None
    status: str = "incomplete"
    start_time: str | None = None
    end_time: str | None = None
    duration_s: float | None = None
    seed: int | None = None
    labels: dict[str, str] = field(default_factory=dict)
    metrics: dict[str, Any] = field(default_factory=dict)
    scenarios: tuple[str, ...] = ()
    config: dict[str, Any] = field(default_factory=dict)
    versions: dict[str, str] = field(default_factory=dict)
    config_hash: str | None = None
    code_revision: str | None = None
    reason: str | None = None
    error: str | None = None

    @property
    def complete(self) -> bool:
        """Whether the run finished normally."""
        return self.status == "complete"

    def row(self) -> dict[str, Any]:
        """The runs-table row: base columns, other labels, then metrics."""
        labels = dict(self.labels)
        row = {
            "run_id": self.run_id,
            "kind": self.kind,
            "status": self.status,
            "complete": self.complete,
            **{name: labels.pop(name, None) for name in LABEL_COLUMNS},
            "seed": self.seed,
            "start_time": self.start_time,
            "end_time": self.end_time,
            "duration_s": self.duration_s,
            "scenarios": ",".join(self.scenarios),
            "config_hash": self.config_hash,
            "code_revision": self.code_revision,
            "path": str(self.path.parent),
            "error": self.error or self.reason,
        }
        return row | labels | self.metrics


def _read_summary(run_dir: Path) -> dict[str, Any]:
    """``summary.json`` of a run folder (empty when missing or unreadable)."""
    try:
        summary = json.loads((run_dir / SUMMARY_NAME).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return summary if isinstance(summary, dict) else {}


def _status(
    records: dict[str, dict[str, str]], complete: bool, run_dir: Path
) -> tuple[str, str | None]:
    """The run's status from its end record, file state and writer; and the reason.

    Without an end record, ``running`` needs ``summary.json`` to say so for
    this host and a live process holding the writer's lock on ``run.mcap``
    (a killed writer's pid may belong to another process by now); a run whose
    MCAP file could not be finished (e.g. a full disk) is ``failed`` when its
    ``summary.json`` says so.
    """
    end = records.get("run_end")
    if end is not None and complete:
        return end.get("status", "incomplete"), end.get("reason") or None
    summary = _read_summary(run_dir)
    said = summary.get("status")
    if said == "running" and summary.get("host") == socket.gethostname():
        return ("running" if writer_alive(run_dir / MCAP_NAME) else "incomplete"), None
    if said in ("interrupted", "failed"):
        return said, summary.get("reason")
    return "incomplete", None


def _damage(path: Path, finished: bool, run_id: str | None, ended: str | None) -> list[str]:
    """What is damaged in the run's files; ``run.rrd`` only when the MCAP file is finished,
    ``summary.json`` when it is there (beside a ``run.mcap``)."""
    damage = mcap_damage(path)
    if finished:
        rrd = rrd_damage(path.parent / RRD_NAME)
        damage += [rrd] if rrd else []
    if path.name == MCAP_NAME:
        damage += _summary_damage(path.parent / SUMMARY_NAME, run_id, ended if finished else None)
    return damage


def _summary_damage(path: Path, run_id: str | None, ended: str | None) -> list[str]:
    """What is wrong with a run's ``summary.json`` (empty when it is missing or sound):
    not a JSON object, another run's, or a status other than the one the finished
    MCAP file's ``run_end`` record gives (``ended``)."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return []
    except (OSError, UnicodeDecodeError) as exc:
        return [f"{SUMMARY_NAME} cannot be read ({getattr(exc, 'strerror', None) or exc})"]
    try:
        summary = json.loads(text)
    except ValueError:
        return [f"{SUMMARY_NAME} is damaged (not JSON)"]
    if not isinstance(summary, dict):
        return [f"{SUMMARY_NAME} is damaged (not a JSON object)"]
    if run_id is not None and summary.get("run_id") != run_id:
        return [f"{SUMMARY_NAME} is damaged (run_id {summary.get('run_id')!r}, not {run_id!r})"]
    if ended is not None and summary.get("status") != ended:
        return [f"{SUMMARY_NAME} says status {summary.get('status')!r}, the run ended {ended!r}"]
    return []


def read_run_info(mcap_path: Path) -> RunInfo:
    """Read a run's metadata records into a :class:`RunInfo` (raises :class:`LogReadError`)."""
    path = Path(mcap_path)
    if path.is_dir():
        raise LogReadError(f"{path}: expected an MCAP file, got a folder")
    found, complete = read_metadata(path)
    records = {name: data for name, data in found if name != "scenario"}
    scenarios = sorted(
        (int(d.get("index", 0)), d.get("name", "")) for n, d in found if n == "scenario"
    )
    run, end = records.get("run", {}), records.get("run_end", {})
    status, reason = _status(records, complete, path.parent)
    ended = end.get("status")
    damage = _damage(path, complete and "run_end" in records, run.get("run_id"), ended)
    return RunInfo(
        run_id=run.get("run_id") or path.parent.name,
        path=path,
        kind=run.get("kind"),
        status="damaged" if damage else status,
        error=f"{'; '.join(damage)} (run {status})" if damage else None,
        start_time=run.get("start_time"),
        end_time=end.get("end_time"),
        duration_s=_json(end.get("duration_s")),
        seed=_json(run.get("seed")),
        labels={k[6:]: v for k, v in run.items() if k.startswith("label.")},
        metrics={k[7:]: _json(v) for k, v in end.items() if k.startswith("metric.")},
        scenarios=tuple(name for _, name in scenarios),
        config={k: _json(v) for k, v in records.get("config", {}).items()},
        versions=records.get("versions", {}),
        config_hash=run.get("config_hash"),
        code_revision=run.get("code_revision") or None,
        reason=reason,
    )


def unreadable(path: Path, error: str) -> RunInfo:
    """The runs-table entry of a file that cannot be read."""
    return RunInfo(run_id=path.parent.name, path=path, status="unreadable", error=error)
