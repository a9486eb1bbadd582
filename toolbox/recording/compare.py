"""One Rerun recording that overlays several runs in shared plots.

For every scenario the runs have in common (or the ones asked for), the
comparison holds the default plots (heading vs command, error and sliding
variable, rudder) with one line per run and series, at
``/plots/<scenario>/<plot>/<run_id>/<label>``. The blueprint has one tab per
scenario, as for a single run.
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from toolbox.errors import ToolboxError
from toolbox.jsonio import config_hash
from toolbox.recording.query import load_files
from toolbox.recording.rerun_writer import RerunWriter, label
from toolbox.recording.run_folder import MCAP_NAME
from toolbox.recording.runinfo import read_run_info
from toolbox.recording.topics import PLOTS, plot_series_for

#: Topics that feed the default plots.
PLOT_TOPICS: tuple[str, ...] = tuple(
    dict.fromkeys(s.topic for _title, series in PLOTS.values() for s in series)
)


@dataclass(frozen=True)
class Comparison:
    """What :func:`write_comparison` wrote.

    Attributes
    ----------
    path : Path
        The ``.rrd`` file.
    recording_id : str
        ``compare-<hash of the run ids>``.
    run_ids : tuple of str
        The runs overlaid, in the order given.
    scenarios : tuple of str
        Scenarios that got plots.
    """

    path: Path
    recording_id: str
    run_ids: tuple[str, ...]
    scenarios: tuple[str, ...]


def _send_frame(writer: RerunWriter, run_id: str, topic: str, frame: pd.DataFrame) -> None:
    """Send the plotted fields of one topic of one run, scenario by scenario."""
    for scenario, group in frame.groupby("scenario", sort=False):
        t_ns = group["timestamp"].to_numpy(dtype=np.int64)
        for plot, series in plot_series_for(topic):
            if series.field in group:
                values = group[series.field].to_numpy(dtype=np.float64) * series.scale
                writer.send_plot_series(
                    str(scenario),
                    plot,
                    (run_id, series.label),
                    t_ns,
                    values,
                    f"{run_id}: {label(series.label, series.unit)}",
                )


def write_comparison(
    run_dirs: Sequence[Path], out: Path, scenarios: Sequence[str] | None = None
) -> Comparison:
    """Write a recording overlaying the default plots of several runs.

    Parameters
    ----------
    run_dirs : sequence of Path
        Run folders, at least two, each with a ``run.mcap``.
    out : Path
        The ``.rrd`` file to create (an existing file is an error).
    scenarios : sequence of str, optional
        Scenarios to include (all when None).

    Returns
    -------
    Comparison
        Where the recording went and what it holds.
    """
    if len(run_dirs) < 2:
        raise ToolboxError("compare-runs needs at least two runs")
    if os.path.lexists(out):  # a dangling link too
        raise ToolboxError(f"{out} exists; choose another --out")
    infos = [read_run_info(Path(d) / MCAP_NAME) for d in run_dirs]
    run_ids = tuple(info.run_id for info in infos)
    twice = sorted({r for r in run_ids if run_ids.count(r) > 1})
    if twice:
        raise ToolboxError(f"compare-runs: run {', '.join(twice)} is given twice")
    # a run need not hold every plotted topic or every chosen scenario (the command
    # checked the scenarios over all the runs)
    frames = [
        load_files([info.path], PLOT_TOPICS, scenarios, (None, None), "raise") for info in infos
    ]
    recording_id = f"compare-{config_hash(sorted(run_ids))}"
    out.parent.mkdir(parents=True, exist_ok=True)
    writer = RerunWriter(out, recording_id, {"runs": ",".join(run_ids)}, time.time_ns())
    try:
        for run_id, run_frames in zip(run_ids, frames, strict=True):
            for topic, frame in run_frames.items():
                _send_frame(writer, run_id, topic, frame)
    finally:
        writer.close()
    return Comparison(out, recording_id, run_ids, tuple(writer.plots))


def default_output(logs_dir: Path, run_ids: Sequence[str]) -> Path:
    """``<logs>/compare-<UTC time>-<hash of the run ids>.rrd``, with a suffix if taken."""
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    base = f"compare-{stamp}-{config_hash(sorted(run_ids))}"
    candidate = logs_dir / f"{base}.rrd"
    suffix = 1
    while candidate.exists():
        suffix += 1
        candidate = logs_dir / f"{base}-{suffix}.rrd"
    return candidate
