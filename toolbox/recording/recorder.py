"""``RunRecorder``: one run folder with ``run.mcap``, ``run.rrd`` and ``summary.json``.

Usage::

    with RunRecorder.create("logs", "simulation", config, seed=7,
                            labels={"controller": "stsmc"}) as rec:
        rec.write_signals("/auv/state", "setpoint1", t, {"psi": psi, "r": r})
        rec.set_metrics({"iae": 0.12})

``summary.json`` is written at once with status ``running`` and rewritten at
the end with ``complete`` (clean exit), ``interrupted`` (SIGINT, SIGTERM,
KeyboardInterrupt) or ``failed`` (any other exception, which still propagates).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import socket
import time
from collections.abc import Callable, Mapping
from datetime import UTC, datetime
from pathlib import Path
from types import TracebackType
from typing import Any, Self

import numpy as np
from numpy.typing import ArrayLike

from toolbox import APP_ID
from toolbox.config_io import dumps_toml
from toolbox.errors import ToolboxError
from toolbox.jsonio import config_hash, write_json_atomic
from toolbox.recording import metadata as md
from toolbox.recording.interrupts import InterruptGuard
from toolbox.recording.mcap_writer import DEFAULT_CHUNK_SIZE, DEFAULT_FLUSH_INTERVAL, McapRunWriter
from toolbox.recording.rerun_process import open_writer
from toolbox.recording.run_folder import (
    MCAP_NAME,
    RRD_NAME,
    RUN_KINDS,
    SUMMARY_NAME,
    create_run_dir,
    make_run_id,
)
from toolbox.recording.samples import prepare_batch
from toolbox.recording.schema import SchemaBuilder, TopicSchema, field_kind
from toolbox.recording.topics import check_scenario, check_topic, unit_of

_END_STATUSES = ("complete", "interrupted", "failed")

#: The effective configuration of a run, as TOML, in its folder.
CONFIG_NAME = "config.toml"


class RunRecorder:
    """Records one run; build it with :meth:`create` and use it as a context manager.

    Entering the recorder installs the SIGINT/SIGTERM handling; leaving it closes
    the run (:meth:`close`) with a status that depends on how the block ended.
    """

    def __init__(
        self,
        run_id: str,
        run_dir: Path,
        info: dict[str, Any],
        config: dict[str, Any],
        attachment: tuple[str, str, bytes],
        writer_options: dict[str, Any],
        handle_signals: bool,
    ) -> None:
        self.run_id = run_id
        self.run_dir = run_dir
        self._info = info
        self._config = config
        self._schemas = SchemaBuilder()
        self._topics: dict[str, TopicSchema] = {}
        self._scenarios: list[str] = []
        self._metrics: dict[str, Any] = {}
        self._counts: dict[str, int] = {}
        self._status = "running"
        self._reason: str | None = None
        self._end_ns: int | None = None
        self._guard = InterruptGuard()
        self._handle_signals = handle_signals
        self._write_summary()
        properties = {
            "run_id": run_id,
            "kind": info["kind"],
            "seed": str(info["seed"]),
            **{f"label.{k}": v for k, v in info["labels"].items()},
        }
        self._rerun = open_writer(self.rrd_path, run_id, properties, info["start_ns"])
        try:
            self._mcap = McapRunWriter(self.mcap_path, **writer_options)
        except BaseException:
            with contextlib.suppress(ToolboxError):  # the first error is the one to report
                self._rerun.close()
            raise
        self._write_start_records(attachment)
        self._before_close: list[Callable[[], None]] = []

    @classmethod
    def create(
        cls,
        logs_dir: str | os.PathLike[str],
        kind: str,
        config: Mapping[str, Any],
        *,
        config_path: str | Path | None = None,
        seed: int | None = None,
        labels: Mapping[str, str] | None = None,
        handle_signals: bool = True,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        flush_interval: float = DEFAULT_FLUSH_INTERVAL,
    ) -> RunRecorder:
        """Create a new run folder under ``logs_dir`` and open its files.

        Parameters
        ----------
        logs_dir : str or Path
            Parent folder of the run folders (created when missing).
        kind : {"simulation", "tuning", "campaign", "manoeuvre", "certificate", "validation"}
            What the run is.
        config : mapping
            The run's full, effective configuration (every override applied;
            JSON-like values; tuples, numpy scalars, paths and non-finite floats
            are converted). Its hash names the run, and it is written as
            ``<run_dir>/config.toml``, which reproduces the run (``--config``).
        config_path : str or Path, optional
            The source config file, stored as given as an MCAP attachment (else
            the config as JSON).
        seed : int, optional
            Random seed of the run.
        labels : mapping of str to str, optional
            Short descriptors such as ``controller`` and ``optimizer`` (runs-table columns).
        handle_signals : bool
            Turn SIGINT/SIGTERM into :class:`~toolbox.recording.interrupts.RunInterrupted`
            while the recorder is entered (main thread only).
        chunk_size, flush_interval : int, float
            MCAP chunk size in bytes and longest time a chunk stays open, in seconds.

        Returns
        -------
        RunRecorder
            Open recorder; ``summary.json`` already says ``running``.
        """
        if kind not in RUN_KINDS:
            raise ToolboxError(f"invalid run kind {kind!r} (allowed: {', '.join(RUN_KINDS)})")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)):
            raise ToolboxError(f"seed = {seed!r}: expected an integer")
        labels = dict(labels or {})
        md.check_names(
            "label", labels, tuple(c for c in md.RUN_COLUMNS if c not in md.LABEL_COLUMNS)
        )
        if not all(isinstance(v, str) for v in labels.values()):
            raise ToolboxError("label values must be strings")
        plain = md.jsonable(dict(config), "config")
        toml_text = dumps_toml(config)
        start_ns = time.time_ns()
        digest = config_hash(plain)
        base = make_run_id(kind, digest, datetime.fromtimestamp(start_ns / 1e9, tz=UTC))
        path = Path(config_path) if config_path is not None else None
        attachment = md.config_attachment(path, plain)
        run_id, run_dir = create_run_dir(Path(logs_dir), base)
        info = {
            "kind": kind,
            "seed": seed,
            "labels": labels,
            "start_ns": start_ns,
            "config_hash": digest,
            "config_file": path.name if path else None,
            "code_revision": md.code_revision(),
            "versions": md.package_versions(),
        }
        options = {"chunk_size": chunk_size, "flush_interval": flush_interval}
        try:
            (run_dir / CONFIG_NAME).write_text(toml_text, encoding="utf-8")
            return cls(run_id, run_dir, info, plain, attachment, options, handle_signals)
        except KeyboardInterrupt:
            # Interrupted before the run existed: leave no half-made folder behind.
            shutil.rmtree(run_dir, ignore_errors=True)
            raise
        except OSError as exc:
            shutil.rmtree(run_dir, ignore_errors=True)
            raise ToolboxError(f"cannot write {run_dir / CONFIG_NAME}: {exc.strerror}") from None

    @property
    def mcap_path(self) -> Path:
        """``<run_dir>/run.mcap``."""
        return self.run_dir / MCAP_NAME

    @property
    def rrd_path(self) -> Path:
        """``<run_dir>/run.rrd``."""
        return self.run_dir / RRD_NAME

    @property
    def summary_path(self) -> Path:
        """``<run_dir>/summary.json``."""
        return self.run_dir / SUMMARY_NAME

    @property
    def status(self) -> str:
        """``running``, ``complete``, ``interrupted`` or ``failed``."""
        return self._status

    def __enter__(self) -> Self:
        if self._handle_signals:
            self._guard.install()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc is None:
            self.close()
        elif isinstance(exc, KeyboardInterrupt):
            self.close("interrupted", str(exc) or "interrupted by SIGINT")
        else:
            first_line = (str(exc).splitlines() or [""])[0]
            self.close("failed", f"{type(exc).__name__}: {first_line}")

    def write_signals(
        self,
        topic: str,
        scenario: str,
        t: ArrayLike,
        fields: Mapping[str, ArrayLike],
        units: Mapping[str, str] | None = None,
    ) -> None:
        """Record a batch of samples: one MCAP message per sample, Rerun columns.

        The batch is encoded as whole columns (protobuf wire format and MCAP
        records laid out with numpy), not message by message.

        Parameters
        ----------
        topic : str
            MCAP topic, e.g. ``/controller/state``; its fields are fixed by its first batch.
        scenario : str
            Scenario the batch belongs to (the ``scenario`` field of every message).
        t : array_like of float, shape (N,)
            Sample times in seconds (>= 0), stored as integer nanoseconds.
        fields : mapping of str to array_like, each shape (N,)
            Field values: floats (recorded as float64), integers, bools or strings.
        units : mapping of str to str, optional
            Units of fields the topic catalogue does not hold (e.g. a law's gains,
            which only the caller knows), or in its place; registered with the
            topic's first batch.
        """
        self._check_open()
        check_topic(topic)
        check_scenario(scenario)
        t_ns, columns = prepare_batch(topic, t, fields)
        if t_ns.size == 0:
            return
        given = dict(units or {})
        units_now = {name: given.get(name) or unit_of(topic, name) for name in columns}
        schema = self._schema_for(topic, columns, units_now)
        payload = schema.encode_pieces(scenario, t_ns, columns)
        with self._guard.critical():
            self._rerun.write_signals(topic, scenario, t_ns, columns, units_now)
            self._mcap.write(topic, t_ns, payload)
            self._counts[topic] = self._counts.get(topic, 0) + t_ns.size
            if scenario not in self._scenarios:
                self._mcap.add_metadata(
                    "scenario", {"name": scenario, "index": str(len(self._scenarios))}
                )
                self._scenarios.append(scenario)

    def before_close(self, fn: Callable[[], None]) -> None:
        """Call ``fn`` when the run is closed, before its files are finished, however
        it ends (e.g. a logger flushing what it buffered)."""
        self._before_close.append(fn)

    def set_metrics(self, metrics: Mapping[str, Any]) -> None:
        """Add headline metrics (name -> number, string, bool or None) to the run."""
        self._check_open()
        md.check_names("metric", metrics, md.RUN_COLUMNS)
        self._metrics.update(md.jsonable(dict(metrics), "metrics"))

    def close(self, status: str = "complete", reason: str | None = None) -> None:
        """Finish the files and write the final ``summary.json`` (idempotent).

        A file that cannot be finished (e.g. a full disk) marks the run
        ``failed`` in ``summary.json`` where that can still be written (see
        :func:`~toolbox.jsonio.write_json_atomic`); the MCAP file then reads
        like that of a killed run. On a clean close this raises one
        :class:`~toolbox.errors.ToolboxError`; when closing after an exception
        it does not, so that the first error is the one that propagates.
        """
        if self._status != "running":
            return
        if status not in _END_STATUSES:
            allowed = ", ".join(_END_STATUSES)
            raise ToolboxError(f"invalid run status {status!r} (allowed: {allowed})")
        with self._guard.critical(raise_pending=False):
            problem = self._flush_buffers()
            self._status, self._reason, self._end_ns = status, reason, time.time_ns()
            problem = self._finish_files() or problem
            if problem is not None:
                self._status = "failed"
                known = [] if status == "complete" or not reason else [reason]
                news = [part for part in problem.split("; ") if not any(part in k for k in known)]
                self._reason = "; ".join(known + news)
            problem = self._write_summary(final=True) or problem
        self._guard.restore()
        if problem is not None and status == "complete":
            raise ToolboxError(problem)

    def _flush_buffers(self) -> str | None:
        """Run the :meth:`before_close` callbacks; why one failed (one line), or None."""
        hooks, self._before_close = self._before_close, []
        for fn in hooks:
            try:
                fn()
            except ToolboxError as exc:
                return str(exc)
        return None

    def _check_open(self) -> None:
        """Raise unless the recorder still accepts data."""
        if self._status != "running":
            raise ToolboxError(f"run {self.run_id} is closed ({self._status})")

    def _schema_for(
        self, topic: str, columns: Mapping[str, np.ndarray], units: Mapping[str, str]
    ) -> TopicSchema:
        """The topic's schema, built and registered (with ``units``) on its first batch."""
        fields = tuple((name, field_kind(topic, name, v)) for name, v in columns.items())
        known = self._topics.get(topic)
        if known is None:
            known = self._topics[topic] = self._schemas.build(topic, fields)
            self._mcap.register(known, {name: units[name] for name, _ in fields})
        elif sorted(known.fields) != sorted(fields):
            raise ToolboxError(
                f"{topic}: fields {sorted(dict(fields))} differ from the first "
                f"batch {sorted(dict(known.fields))}"
            )
        return known

    def _write_start_records(self, attachment: tuple[str, str, bytes]) -> None:
        """Metadata records ``run``, ``config``, ``versions`` and the config attachment."""
        info = self._info
        run = {
            "run_id": self.run_id,
            "kind": info["kind"],
            "app_id": APP_ID,
            "start_time": md.iso_utc(info["start_ns"]),
            "start_time_ns": str(info["start_ns"]),
            "seed": md.to_json(info["seed"]),
            "config_hash": info["config_hash"],
            "config_file": info["config_file"] or "",
            "code_revision": info["code_revision"] or "",
            "host": socket.gethostname(),
            "pid": str(os.getpid()),
            **{f"label.{k}": v for k, v in info["labels"].items()},
        }
        self._mcap.add_metadata("run", run)
        self._mcap.add_metadata("config", md.flatten(self._config))
        self._mcap.add_metadata("versions", info["versions"])
        self._mcap.add_attachment(*attachment, info["start_ns"])

    def _finish_files(self) -> str | None:
        """Write the ``run_end`` record, close the MCAP and the Rerun recording.

        Returns why the files could not be finished (one line), or None.
        """
        end = {
            "status": self._status,
            "reason": self._reason or "",
            "end_time": md.iso_utc(self._end_ns or 0),
            "end_time_ns": str(self._end_ns),
            "duration_s": md.to_json(self._duration()),
            **{f"metric.{k}": md.to_json(v) for k, v in self._metrics.items()},
        }
        problems = []
        for finish in (lambda: self._mcap.add_metadata("run_end", end), self._mcap.finish):
            try:
                finish()
            except ToolboxError as exc:
                problems.append(str(exc))
                break
        try:
            self._rerun.close()
        except ToolboxError as exc:
            problems.append(str(exc))
        return "; ".join(problems) or None

    def _duration(self) -> float | None:
        """Wall-clock seconds from start to end, once ended."""
        if self._end_ns is None:
            return None
        return round((self._end_ns - self._info["start_ns"]) / 1e9, 6)

    def _write_summary(self, final: bool = False) -> str | None:
        """Write ``summary.json`` for the current state.

        The final summary, on a full disk, overwrites the old one in place;
        returns why it could not be written at all (one line), or None.
        """
        try:
            write_json_atomic(self.summary_path, self._summary(), in_place_when_full=final)
        except OSError as exc:
            if not final:
                raise ToolboxError(f"cannot write {self.summary_path}: {exc.strerror}") from None
            return f"cannot write {self.summary_path}: {exc.strerror}"
        return None

    def _summary(self) -> dict[str, Any]:
        """The content of ``summary.json``."""
        info = self._info
        return {
            "run_id": self.run_id,
            "kind": info["kind"],
            "status": self._status,
            "reason": self._reason,
            "app_id": APP_ID,
            "start_time": md.iso_utc(info["start_ns"]),
            "end_time": md.iso_utc(self._end_ns) if self._end_ns else None,
            "duration_s": self._duration(),
            "seed": info["seed"],
            "labels": info["labels"],
            "metrics": self._metrics,
            "scenarios": self._scenarios,
            "topics": dict(self._counts),
            "config_hash": info["config_hash"],
            "config_file": info["config_file"],
            "files": {"mcap": MCAP_NAME, "rrd": RRD_NAME},
            "code_revision": info["code_revision"],
            "versions": info["versions"],
            "host": socket.gethostname(),
            "pid": os.getpid(),
        }
