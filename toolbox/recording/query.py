"""Load recorded runs into pandas: one frame per topic, and a runs table.

``sources`` is a run folder, an MCAP file, a logs folder (all its runs), or a
list of those. Every frame has the columns ``run_id``, ``scenario``,
``timestamp`` (int64 nanoseconds since the start of the scenario), ``t``
(float seconds, ``timestamp / 1e9``) and then the topic's fields, with rows
sorted by run, scenario (in recording order) and time.

Topic and time-window filters are pushed down to the MCAP reader (only the
matching channels and chunks are decoded); the scenario filter is applied to
the decoded columns. A file that cannot be read is reported with a
:class:`~toolbox.recording.mcap_read.LogReadWarning` naming it and skipped
(``errors="warn"``), or raises :class:`~toolbox.errors.LogReadError`
(``errors="raise"``).
"""

from __future__ import annotations

import math
import numbers
import os
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd

from toolbox.errors import ConfigError, LogReadError
from toolbox.recording.mcap_read import LogReadWarning, read_topics, require_topic
from toolbox.recording.metadata import RUN_COLUMNS
from toolbox.recording.run_folder import MCAP_NAME, is_run_dir, iter_run_dirs
from toolbox.recording.runinfo import RunInfo, read_run_info, unreadable
from toolbox.recording.topics import FRAME_COLUMNS

Source = str | os.PathLike[str]
Sources = Source | Iterable[Source]
OnError = Literal["warn", "raise"]


def _source_list(sources: Any) -> list[Source]:
    """``sources`` as a list of paths, or a one-line :class:`ConfigError`."""
    is_path = isinstance(sources, (str, os.PathLike))
    items = [sources] if is_path else list(sources) if isinstance(sources, Iterable) else None
    if not items or not all(isinstance(i, (str, os.PathLike)) for i in items):
        raise ConfigError(
            f"sources = {sources!r:.60}: expected a run folder, MCAP file or logs folder "
            "(str or path), or a list of them"
        )
    return items


def check_query(
    topics: Any, scenarios: Any, errors: Any
) -> tuple[list[str] | None, list[str] | None]:
    """The ``topics`` and ``scenarios`` filters as lists of names (a bare name is one
    name; None: all) and ``errors`` one of ``warn``, ``raise``; a one-line
    :class:`ConfigError` naming the argument otherwise."""
    out = []
    for key, value in (("topics", topics), ("scenarios", scenarios)):
        names = [value] if isinstance(value, str) else value
        if isinstance(names, Iterable):
            names = list(names)
        if names is not None and not (
            isinstance(names, list) and all(isinstance(n, str) for n in names)
        ):
            raise ConfigError(f"{key} = {value!r:.60}: expected a name or a list of names")
        out.append(names)
    if errors not in ("warn", "raise"):
        raise ConfigError(f"errors = {errors!r:.40} is out of range (allowed: warn, raise)")
    return out[0], out[1]


def find_mcap_files(sources: Sources) -> list[Path]:
    """The MCAP files meant by ``sources`` (run folders, files, logs folders), in order."""
    items = _source_list(sources)
    found: list[Path] = []
    for item in items:
        path = Path(item)
        if path.is_file():
            run_file = path.suffix != ".mcap" and is_run_dir(path.parent)
            found.append(path.parent / MCAP_NAME if run_file else path)
        elif is_run_dir(path):
            found.append(path / MCAP_NAME)
        elif path.is_dir():
            found.extend(run / MCAP_NAME for run in iter_run_dirs(path))
        else:
            raise LogReadError(f"not found: {path}")
    return list(dict.fromkeys(found))


#: Largest time a window may name, s (int64 nanoseconds, the recorded time stamps).
MAX_TIME_S = 9.2e9


def check_scenarios(sources: Sources, scenarios: Sequence[str] | None) -> None:
    """Raise unless every name of ``scenarios`` was recorded in one of the runs."""
    if not scenarios:
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LogReadWarning)  # the load itself reports them
        infos = run_infos(sources)
    _require_scenarios(infos, scenarios)


def _require_scenarios(infos: Sequence[RunInfo], scenarios: Sequence[str] | None) -> None:
    """A one-line :class:`ConfigError` naming the first of ``scenarios`` that none of
    the runs recorded, and the recorded ones."""
    recorded = dict.fromkeys(s for info in infos for s in info.scenarios)
    unknown = [s for s in scenarios or () if s not in recorded]
    if unknown:
        names = ", ".join(recorded) or "none"
        raise ConfigError(f"scenario '{unknown[0]}' was not recorded (recorded: {names})")


def time_window(start: float | None, end: float | None) -> tuple[int | None, int | None]:
    """Seconds ``[start, end)`` -> nanoseconds for the reader (None = open)."""
    for name, value in (("start", start), ("end", end)):
        real = isinstance(value, numbers.Real) and not isinstance(value, bool)
        if value is not None and not (real and math.isfinite(value) and abs(value) <= MAX_TIME_S):
            raise ConfigError(
                f"{name} = {value!r}: expected a finite time in seconds within +-{MAX_TIME_S:.3g}"
            )
    if start is not None and end is not None and end <= start:
        raise ConfigError(f"time window [{start}, {end}) is empty (end must exceed start)")
    start_ns = None if start is None else max(round(start * 1e9), 0)
    end_ns = None if end is None else max(round(end * 1e9), 0)
    return start_ns, end_ns


def _sorted(df: pd.DataFrame, codes: np.ndarray) -> pd.DataFrame:
    """Rows sorted by scenario code, then timestamp (stable; no copy when already sorted)."""
    stamps = df["timestamp"].to_numpy()
    step_code, step_time = np.diff(codes), np.diff(stamps)
    if ((step_code > 0) | ((step_code == 0) & (step_time >= 0))).all():
        return df.reset_index(drop=True)
    return df.iloc[np.lexsort((stamps, codes))].reset_index(drop=True)


def _frame(df: pd.DataFrame, info: RunInfo, scenarios: Sequence[str] | None) -> pd.DataFrame:
    """One topic of one run as a sorted frame with the standard leading columns."""
    if scenarios is not None:
        df = df[df["scenario"].isin(list(scenarios))]
    local, uniques = pd.factorize(df["scenario"])
    seen = set(uniques)
    order = [s for s in info.scenarios if s in seen] + sorted(seen - set(info.scenarios))
    rank = np.array([order.index(s) for s in uniques], dtype=np.int64)
    df = _sorted(df, rank[local])
    fields = [c for c in df.columns if c not in FRAME_COLUMNS]
    df["run_id"] = info.run_id
    df["t"] = df["timestamp"].to_numpy() / 1e9
    return df[[*FRAME_COLUMNS, *fields]]


def _report(exc: LogReadError, errors: OnError) -> None:
    """Raise or warn about an unreadable file."""
    if errors == "raise":
        raise exc
    warnings.warn(LogReadWarning(str(exc)), stacklevel=3)


def load_runs(
    sources: Sources,
    *,
    topics: Sequence[str] | None = None,
    scenarios: Sequence[str] | None = None,
    start: float | None = None,
    end: float | None = None,
    errors: OnError = "warn",
) -> dict[str, pd.DataFrame]:
    """Load many runs: one DataFrame per topic, runs stacked with a ``run_id`` column.

    Parameters
    ----------
    sources : path or iterable of paths
        Run folders, MCAP files or logs folders.
    topics : sequence of str, optional
        Topics to load (all when None); pushed down to the reader.
    scenarios : sequence of str, optional
        Keep only these scenarios.
    start, end : float, optional
        Time window ``[start, end)`` in seconds of sample time; pushed down.
    errors : {"warn", "raise"}
        What to do with a file that cannot be read.

    Returns
    -------
    dict of str to pandas.DataFrame
        Topic -> frame (see the module docstring for its columns); a recorded topic
        without samples that match the filters (e.g. the time window) is left out.

    Raises
    ------
    ConfigError
        A bad argument, or a scenario or topic that none of the runs recorded (one
        line naming it and the recorded ones).
    LogReadError
        An unreadable file, with ``errors="raise"``.
    """
    wanted, scenarios = check_query(topics, scenarios, errors)
    window = time_window(start, end)
    return load_files(find_mcap_files(sources), wanted, scenarios, window, errors, check=True)


def load_files(
    paths: Sequence[Path],
    topics: Sequence[str] | None,
    scenarios: Sequence[str] | None,
    window: tuple[int | None, int | None],
    errors: OnError,
    check: bool = False,
) -> dict[str, pd.DataFrame]:
    """The frames of :func:`load_runs` from MCAP files (filters already checked by
    :func:`check_query` and :func:`time_window`).

    With ``check``, a scenario or topic that none of the readable files recorded is a
    one-line :class:`ConfigError` naming it and the recorded ones (a filter that names
    something recorded but matches no sample, e.g. a time window, leaves the topic out);
    without it (``compare-runs``, which checks its scenarios over all its runs), such a
    filter just matches nothing.
    """
    readable: list[tuple[Path, RunInfo]] = []
    for path in paths:
        try:
            readable.append((path, read_run_info(path)))
        except LogReadError as exc:
            _report(exc, errors)
    if check and readable:  # unreadable files were reported (errors=) above
        _require_scenarios([info for _, info in readable], scenarios)
    per_topic: dict[str, list[pd.DataFrame]] = {}
    for path, info in readable:
        try:
            frames = read_topics(path, None if topics is None else list(topics), *window)
        except LogReadError as exc:
            _report(exc, errors)
            continue
        for topic, frame in frames.items():
            per_topic.setdefault(topic, []).append(_frame(frame, info, scenarios))
    if check and readable:  # a topic that came back empty: recorded at all?
        empty = [topic for topic in topics or () if topic not in per_topic]
        require_topic([path for path, _ in readable], *empty)
    return {
        topic: pd.concat(frames, ignore_index=True) for topic, frames in sorted(per_topic.items())
    }


def load_run(
    source: Source,
    *,
    topics: Sequence[str] | None = None,
    scenarios: Sequence[str] | None = None,
    start: float | None = None,
    end: float | None = None,
) -> dict[str, pd.DataFrame]:
    """Load one run (a run folder, its MCAP file, or a logs folder holding exactly one
    run), as :func:`load_runs`; unreadable files raise :class:`LogReadError`.

    Raises
    ------
    ConfigError
        ``source`` holds no run or more than one (:func:`load_runs` and
        :func:`load_topic` read many), or a filter names a scenario or topic the run
        did not record.
    """
    wanted, scenarios = check_query(topics, scenarios, "raise")
    window = time_window(start, end)
    paths = find_mcap_files([source])
    if len(paths) != 1:
        raise ConfigError(
            f"load_run: {source} holds {len(paths)} runs, expected one (give a run folder or "
            "its run.mcap; load_runs or load_topic read many)"
        )
    return load_files(paths, wanted, scenarios, window, "raise", check=True)


def load_topic(
    sources: Sources,
    topic: str,
    *,
    scenarios: Sequence[str] | None = None,
    start: float | None = None,
    end: float | None = None,
    errors: OnError = "warn",
) -> pd.DataFrame:
    """One topic of one or many runs as a single DataFrame.

    Empty (with the standard columns) when the topic was recorded but no sample
    matches the filters (e.g. a time window); a topic or scenario that no run
    recorded is a one-line :class:`ConfigError` naming it and the recorded ones.
    """
    if not isinstance(topic, str):
        raise ConfigError(f"topic = {topic!r:.40}: expected a topic name such as /auv/state")
    frames = load_runs(
        sources, topics=[topic], scenarios=scenarios, start=start, end=end, errors=errors
    )
    return frames.get(topic, pd.DataFrame(columns=list(FRAME_COLUMNS)))


def run_infos(sources: Sources = "logs", errors: OnError = "warn") -> list[RunInfo]:
    """The :class:`RunInfo` of every run; unreadable ones get status ``unreadable``."""
    check_query(None, None, errors)
    infos = []
    for path in find_mcap_files(sources):
        try:
            infos.append(read_run_info(path))
        except LogReadError as exc:
            _report(exc, errors)
            infos.append(unreadable(path, str(exc)))
    return infos


def runs_table(sources: Sources = "logs", errors: OnError = "warn") -> pd.DataFrame:
    """One row per run from the MCAP metadata.

    Columns: ``run_id``, ``kind``, ``status``, ``complete``, ``controller``,
    ``optimizer``, ``seed``, ``start_time``, ``end_time``, ``duration_s``,
    ``scenarios`` (comma separated), ``config_hash``, ``code_revision``,
    ``path``, ``error``, then any other labels and the headline metrics.
    """
    rows = [info.row() for info in run_infos(sources, errors)]
    return pd.DataFrame(rows) if rows else pd.DataFrame(columns=list(RUN_COLUMNS))
