"""Benchmark of the hand-written MCAP reading paths against the ``mcap`` package's reader.

A run of N samples (default 1,000,000 ``/controller/state`` messages, the
file ``sosmc bench --logging`` writes) is recorded with ``RunRecorder``, then
each step is timed with the toolbox's own path and with the ``mcap`` package's
reader, side by side and alternately in one process, ``--repeats`` times:

* chunks: parse, decompress and CRC-check every chunk (``mcap_chunk_read``
  vs ``StreamReader(emit_chunks=True)`` + ``get_chunk_data_stream``);
* scan: rebuild schemas, channels and chunk indexes from the data section
  (``mcap_scan.scan`` vs a ``StreamReader`` walk of every record, the
  library's way to read a file without its summary section);
* read: every message of the topic, as a first read of the file (CRCs checked):
  ``read_columns`` (values as columns) vs ``make_reader().iter_messages``
  (undecoded bytes, file order); the library + ``mcap_protobuf`` decoder runs once;
* window: a tenth of the run's time range, a later read (CRCs already
  checked): ``read_columns`` vs ``iter_messages(start_time, end_time)``.

Usage: ``python experiments/bench_mcap_read.py [--samples N] [--repeats R]``.
Prints a Markdown table of medians (min-max) and message counts.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from mcap.reader import make_reader
from mcap.records import Chunk
from mcap.stream_reader import StreamReader, get_chunk_data_stream

from toolbox.bench.recording import TOPIC, bench_data, exact, read_python, write_run
from toolbox.recording.mcap_chunk_read import check_crc, chunk_head, chunk_records
from toolbox.recording.mcap_columns import ALL_CHUNKS, read_columns, read_summary
from toolbox.recording.mcap_scan import scan

Window = tuple[int | None, int | None]


def ours_chunks(path: Path) -> int:
    """Bytes of records of every chunk, by the toolbox's chunk reader (CRC checked)."""
    data = memoryview(path.read_bytes())
    total = 0
    for index in read_summary(path).chunk_indexes:
        head = chunk_head(data, index.chunk_start_offset)
        raw = chunk_records(data, head)
        check_crc(raw, head.crc)
        total += len(raw)
    return total


def library_chunks(path: Path) -> int:
    """Bytes of records of every chunk, by the ``mcap`` stream reader (CRC checked)."""
    total = 0
    with path.open("rb") as fh:
        for record in StreamReader(fh, emit_chunks=True).records:
            if isinstance(record, Chunk):
                total += get_chunk_data_stream(record, validate_crc=True)[1]
    return total


def ours_scan(path: Path) -> int:
    """Chunks found by the linear scan."""
    return len(scan(memoryview(path.read_bytes())).summary.chunk_indexes)


def library_scan(path: Path) -> int:
    """Records of the file walked by the ``mcap`` stream reader (chunks opened)."""
    with path.open("rb") as fh:
        return sum(1 for _ in StreamReader(fh).records)


def ours_read(path: Path, window: Window = (None, None), checked: int | None = None) -> int:
    """Messages of the topic read as columns (``checked``: chunks already checked)."""
    frames, _ = read_columns(path, [TOPIC], window, set() if checked is None else {checked})
    return len(frames[TOPIC])


def library_read(path: Path, window: Window = (None, None)) -> int:
    """Messages of the topic, undecoded and in file order, by ``make_reader().iter_messages``."""
    with path.open("rb") as fh:
        reader = make_reader(fh)
        messages = reader.iter_messages(
            topics=[TOPIC],
            log_time_order=False,
            starting_at=window[0],
            ending_before=window[1],
        )
        return sum(1 for _ in messages)


def _timed(fn: Callable[[], Any]) -> tuple[Any, float]:
    """Result of ``fn()`` and the seconds it took."""
    start = time.perf_counter()
    result = fn()
    return result, time.perf_counter() - start


def compare(steps: dict[str, tuple[Callable[[], Any], Callable[[], Any]]], repeats: int) -> list:
    """Time each step's two paths alternately ``repeats`` times.

    Returns
    -------
    list of (str, list of float, list of float, Any, Any)
        Step, seconds of the toolbox's path, seconds of the library's, and
        what each returned.
    """
    rows = []
    for name, (ours, library) in steps.items():
        a, b = [], []
        for _ in range(repeats):
            got_a, s = _timed(ours)
            a.append(s)
            got_b, s = _timed(library)
            b.append(s)
        rows.append((name, a, b, got_a, got_b))
    return rows


def _cell(seconds: list[float]) -> str:
    """Median (min-max) in seconds."""
    median = statistics.median(seconds)
    return f"{median:.3f} ({min(seconds):.3f}-{max(seconds):.3f})"


def main(argv: list[str] | None = None) -> None:
    """Record the run, time both paths of every step, print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--no-python", action="store_true", help="skip the decoded library read")
    args = parser.parse_args(argv)
    data = bench_data(args.samples)
    with tempfile.TemporaryDirectory() as tmp:
        path = write_run(Path(tmp), data)[0].mcap_path
        summary = read_summary(path)
        low = min(i.message_start_time for i in summary.chunk_indexes)
        high = max(i.message_end_time for i in summary.chunk_indexes)
        window = (low + (high - low) * 4 // 10, low + (high - low) * 5 // 10)
        steps = {
            "chunks": (lambda: ours_chunks(path), lambda: library_chunks(path)),
            "scan": (lambda: ours_scan(path), lambda: library_scan(path)),
            "read": (lambda: ours_read(path), lambda: library_read(path)),
            "window": (
                lambda: ours_read(path, window, ALL_CHUNKS),
                lambda: library_read(path, window),
            ),
        }
        rows = compare(steps, args.repeats)
        decoded = None if args.no_python else _timed(lambda: read_python(path))
        size = path.stat().st_size
    print(f"{args.samples:,} samples, run.mcap {size / 1e6:.1f} MB, {len(summary.chunk_indexes)}")
    print(f"chunks; seconds, median (min-max) of {args.repeats}, alternating\n")
    print("| step | toolbox | `mcap` package | ratio | results (toolbox, mcap) |")
    print("|---|---:|---:|---:|---|")
    for name, a, b, got_a, got_b in rows:
        ratio = statistics.median(b) / statistics.median(a)
        print(f"| {name} | {_cell(a)} | {_cell(b)} | {ratio:.1f}x | {got_a}, {got_b} |")
    if decoded is not None:
        frame, seconds = decoded
        print(f"\n`mcap` + `mcap_protobuf` decoded read (once): {seconds:.2f} s, ", end="")
        print(f"{len(frame)} messages, exact: {exact(frame, data)}")


if __name__ == "__main__":
    main()
