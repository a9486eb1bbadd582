"""Logging benchmark: write and read N samples of 8 float64 fields, side by side.

A sample is one ``/controller/state`` message (timestamp, scenario and the 8
float64 fields of the widest simulation topic), with smooth synthetic values
(:mod:`toolbox.bench.synthetic`) in four scenarios. :func:`run_benchmark`
times, in one process and one run,

* writing with :class:`~toolbox.recording.recorder.RunRecorder` (MCAP + RRD),
  and the MCAP and Rerun parts alone;
* reading the topic back into pandas with :func:`~toolbox.recording.query.load_topic`
  (a first read: chunk CRCs are checked), with rerun-sdk's MCAP reader alone,
  and with the pure-Python ``mcap`` reader + ``mcap_protobuf`` decoder,

and checks that every reader returns exactly the values written. Timed steps
are repeated and the median is reported.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc

from toolbox.bench.synthetic import scenario_signals
from toolbox.recording.mcap_columns import forget_checked
from toolbox.recording.mcap_writer import McapRunWriter
from toolbox.recording.query import load_topic
from toolbox.recording.recorder import RunRecorder
from toolbox.recording.schema import SchemaBuilder

TOPIC = "/controller/state"
FIELDS = ("e", "e_dot", "x", "nu", "u_eq", "u_st", "delta_c", "delta_c_sat")
SCENARIOS = ("setpoint1", "setpoint2", "setpoint3", "setpoint4")
DT = 0.01
Data = dict[str, dict[str, np.ndarray]]


def bench_data(samples: int) -> Data:
    """Scenario -> ``t`` (s) and the 8 fields, ``samples`` in all (split evenly)."""
    per = samples // len(SCENARIOS)
    t = np.arange(per) * DT
    return {
        name: {"t": t, **scenario_signals(t, np.radians(10.0 * (k + 1)), k)[TOPIC]}
        for k, name in enumerate(SCENARIOS)
    }


def write_run(logs: Path, data: Data) -> tuple[RunRecorder, float]:
    """Record ``data`` with ``RunRecorder``; return the recorder and the seconds taken."""
    start = time.perf_counter()
    with RunRecorder.create(logs, "simulation", {"bench": True}, seed=0) as rec:
        for name, columns in data.items():
            rec.write_signals(TOPIC, name, columns["t"], {f: columns[f] for f in FIELDS})
    return rec, time.perf_counter() - start


def write_parts(folder: Path, data: Data) -> tuple[float, float]:
    """Seconds for the MCAP side alone (encoding + writer) and the Rerun side alone."""
    schema = SchemaBuilder().build(TOPIC, tuple((f, "f") for f in FIELDS))
    times = {name: np.rint(c["t"] * 1e9).astype(np.int64) for name, c in data.items()}
    start = time.perf_counter()
    writer = McapRunWriter(folder / "alone.mcap")
    writer.register(schema, {})
    for name, columns in data.items():
        writer.write(TOPIC, times[name], schema.encode_pieces(name, times[name], columns))
    writer.finish()
    mcap_s = time.perf_counter() - start
    from toolbox.recording.rerun_writer import RerunWriter  # rerun-sdk in this process

    start = time.perf_counter()
    rerun = RerunWriter(folder / "alone.rrd", "bench", {}, time.time_ns())
    for name, columns in data.items():
        rerun.write_signals(TOPIC, name, times[name], {f: columns[f] for f in FIELDS}, {})
    rerun.close()
    return mcap_s, time.perf_counter() - start


def read_toolbox(path: Path) -> pd.DataFrame:
    """The query API, as a first read of the file (its chunk CRCs are checked)."""
    forget_checked()
    return load_topic(path, TOPIC)


def read_rerun(path: Path) -> pd.DataFrame:
    """rerun-sdk's MCAP reader alone: protobuf -> Arrow structs -> pandas."""
    from rerun.chunk import McapReader

    reader = McapReader(
        path, timeline_type="duration_ns", decoders=["protobuf"], include_topic_regex=[f"^{TOPIC}$"]
    )
    parts = []
    for chunk in reader.stream().to_chunks():
        batch = chunk.to_record_batch()
        for index, field in enumerate(batch.schema):
            if field.name.endswith(":message"):
                parts.append(pc.list_flatten(batch.column(index)))
    structs = pa.concat_arrays(parts)
    stamp = structs.field("timestamp")
    seconds = pc.multiply(stamp.field("seconds"), 10**9)
    table = {
        "timestamp": pc.add(seconds, stamp.field("nanos").cast(pa.int64())),
        "scenario": structs.field("scenario"),
        **{name: structs.field(name) for name in FIELDS},
    }
    return pa.table(table).to_pandas()


def read_python(path: Path) -> pd.DataFrame:
    """Pure Python: the ``mcap`` reader + ``mcap_protobuf`` decoder, message by message."""
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    rows = []
    with path.open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _schema, _channel, message, proto in reader.iter_decoded_messages(topics=[TOPIC]):
            rows.append((message.log_time, proto.scenario, *(getattr(proto, f) for f in FIELDS)))
    return pd.DataFrame(rows, columns=["timestamp", "scenario", *FIELDS])


def exact(frame: pd.DataFrame, data: Data) -> bool:
    """Whether ``frame`` holds exactly the written values (any row order)."""
    frame = frame.sort_values(["scenario", "timestamp"], kind="stable")
    for name, columns in data.items():
        part = frame[frame["scenario"] == name]
        t_ns = np.rint(columns["t"] * 1e9).astype(np.int64)
        if not np.array_equal(part["timestamp"].to_numpy(), t_ns):
            return False
        if any(part[f].to_numpy().tobytes() != columns[f].tobytes() for f in FIELDS):
            return False
    return True


def _timed(fn: Callable[[], Any]) -> tuple[Any, float]:
    """Result of ``fn()`` and the seconds it took."""
    start = time.perf_counter()
    result = fn()
    return result, time.perf_counter() - start


def _read(fn: Callable[[Path], pd.DataFrame], path: Path, data: Data, repeats: int) -> dict:
    """Median seconds of ``repeats`` reads and whether every read was exact."""
    runs = [_timed(lambda: fn(path)) for _ in range(repeats)]
    return {
        "seconds": statistics.median(s for _, s in runs),
        "exact": all(exact(frame, data) for frame, _ in runs),
    }


def _python_reader_available() -> bool:
    """Whether ``mcap_protobuf`` (the test extra) is installed."""
    try:
        import mcap_protobuf.decoder  # noqa: F401
    except ImportError:
        return False
    return True


def run_benchmark(samples: int = 1_000_000, repeats: int = 3, python: bool = True) -> dict:
    """Write and read ``samples`` samples; medians of ``repeats`` (pure Python: once).

    Returns
    -------
    dict
        ``samples``, ``fields``, ``repeats``, ``log_write_s`` (RunRecorder, MCAP +
        RRD, the Rerun side in its child process: timed before anything here
        loads rerun-sdk), ``log_write_mcap_s``, ``log_write_rrd_s`` (each side
        alone, in this process), ``log_read_s`` (load_topic),
        ``log_read_rerun_s``, ``log_read_python_s`` (None when not measured),
        ``exact`` (reader -> bool), ``mcap_bytes``, ``rrd_bytes``.
    """
    data = bench_data(samples)
    n = sum(len(c["t"]) for c in data.values())
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        writes = [write_run(folder / f"logs{k}", data) for k in range(repeats)]
        parts = [write_parts(folder / f"logs{k}", data) for k in range(repeats)]
        rec = writes[0][0]
        reads = {
            "load_topic": _read(read_toolbox, rec.mcap_path, data, repeats),
            "rerun": _read(read_rerun, rec.mcap_path, data, repeats),
        }
        if python and _python_reader_available():
            reads["python"] = _read(read_python, rec.mcap_path, data, 1)
        sizes = (rec.mcap_path.stat().st_size, rec.rrd_path.stat().st_size)
    return {
        "samples": n,
        "fields": len(FIELDS),
        "repeats": repeats,
        "log_write_s": statistics.median(s for _, s in writes),
        "log_write_mcap_s": statistics.median(m for m, _ in parts),
        "log_write_rrd_s": statistics.median(r for _, r in parts),
        "log_read_s": reads["load_topic"]["seconds"],
        "log_read_rerun_s": reads["rerun"]["seconds"],
        "log_read_python_s": reads["python"]["seconds"] if "python" in reads else None,
        "exact": {name: row["exact"] for name, row in reads.items()},
        "mcap_bytes": sizes[0],
        "rrd_bytes": sizes[1],
    }
