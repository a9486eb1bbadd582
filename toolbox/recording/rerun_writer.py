"""The Rerun side of a run: one recording saved to ``run.rrd``, columns, blueprint.

The recording's application id is :data:`toolbox.APP_ID` and its recording id
is the run id. Arrays go in with ``send_columns`` (one call per entity and
batch, never one ``log`` call per sample). The default blueprint is sent when
the recording is closed, once the scenarios are known.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import rerun as rr

from toolbox import APP_ID
from toolbox.errors import ToolboxError
from toolbox.recording.blueprint import TIMELINE, build_blueprint, plot_path, signal_path
from toolbox.recording.topics import plot_series_for


def label(name: str, unit: str) -> str:
    """Series name shown in legends: ``psi [deg]``."""
    return f"{name} [{unit}]" if unit else name


class RerunWriter:
    """A Rerun recording streamed to a file, with named scalar series.

    Parameters
    ----------
    path : Path-like
        The ``.rrd`` file to write.
    recording_id : str
        Recording id (the run id, or a comparison id).
    properties : mapping of str to str
        Shown as the recording property ``run`` in the viewer.
    start_ns : int
        Wall-clock start of the recording (ns since the Unix epoch).
    """

    def __init__(
        self, path: object, recording_id: str, properties: Mapping[str, str], start_ns: int
    ) -> None:
        self.path = path
        self._rec = rr.RecordingStream(APP_ID, recording_id=recording_id)
        try:
            self._rec.save(str(path))
        except RuntimeError as exc:  # the file cannot be created
            raise ToolboxError(f"cannot write {path}: {str(exc).split(', path:')[0]}") from None
        self._rec.send_recording_name(recording_id)
        self._rec.send_recording_start_time_nanos(start_ns)
        if properties:
            self._rec.send_property("run", rr.AnyValues(**dict(properties)))  # type: ignore[arg-type]
        self._named: set[str] = set()
        self.plots: dict[str, list[str]] = {}
        self.topics: dict[str, list[str]] = {}
        self.closed = False

    def send_series(
        self, path: str, t_ns: np.ndarray, values: np.ndarray, names: list[str]
    ) -> None:
        """Send one or several scalar series on one entity.

        Parameters
        ----------
        path : str
            Entity path.
        t_ns : ndarray of int64, shape (N,)
            Times on the ``time`` timeline, in nanoseconds.
        values : ndarray, shape (N,) or (N, K)
            Scalars (converted to float64); K series share the entity.
        names : list of str, length K
            Legend names, set once per entity as a static ``SeriesLines``.
        """
        if path not in self._named:
            self._rec.log(path, rr.SeriesLines(names=names), static=True)
            self._named.add(path)
        self._rec.send_columns(
            path,
            indexes=[rr.TimeColumn(TIMELINE, duration=t_ns.astype("timedelta64[ns]"))],
            columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=np.float64)),
        )

    def _note(self, table: dict[str, list[str]], scenario: str, name: str) -> None:
        """Remember that ``scenario`` has ``name`` (a topic or a plot), in order."""
        names = table.setdefault(scenario, [])
        if name not in names:
            names.append(name)

    def send_plot_series(
        self,
        scenario: str,
        plot: str,
        parts: tuple[str, ...],
        t_ns: np.ndarray,
        values: np.ndarray,
        name: str,
    ) -> None:
        """Send one series of a default plot to ``/plots/<scenario>/<plot>/<parts...>``.

        Parameters
        ----------
        scenario, plot : str
            Tab and view of the default blueprint the series appears in.
        parts : tuple of str
            Rest of the entity path (e.g. ``("psi",)`` or ``(run_id, "psi")``).
        t_ns : ndarray of int64, shape (N,)
            Sample times in nanoseconds.
        values : ndarray of float, shape (N,)
            Values in plot units.
        name : str
            Legend name.
        """
        self.send_series(plot_path(scenario, plot, *parts), t_ns, values, [name])
        self._note(self.plots, scenario, plot)

    def write_signals(
        self,
        topic: str,
        scenario: str,
        t_ns: np.ndarray,
        columns: Mapping[str, np.ndarray],
        units: Mapping[str, str],
    ) -> None:
        """Send the numeric fields of one batch as raw signals and default plots.

        Parameters
        ----------
        topic, scenario : str
            Where the batch belongs.
        t_ns : ndarray of int64, shape (N,)
            Sample times in nanoseconds.
        columns : mapping of str to ndarray, each shape (N,)
            Field values; string fields are not sent to Rerun.
        units : mapping of str to str
            Field -> SI unit, for legend names.
        """
        numeric = {k: v for k, v in columns.items() if v.dtype.kind in "fiub"}
        if numeric:
            stacked = np.column_stack([v.astype(np.float64) for v in numeric.values()])
            names = [label(field, units.get(field, "")) for field in numeric]
            self.send_series(signal_path(scenario, topic), t_ns, stacked, names)
            self._note(self.topics, scenario, topic)
        for plot, series in plot_series_for(topic):
            if series.field in numeric:
                with np.errstate(over="ignore"):
                    values = numeric[series.field].astype(np.float64) * series.scale
                self.send_plot_series(
                    scenario, plot, (series.label,), t_ns, values, label(series.label, series.unit)
                )

    def close(self) -> None:
        """Send the default blueprint, flush and close the file.

        A file that could not be written (e.g. a full disk: rerun-sdk's writer
        thread stops) raises one :class:`~toolbox.errors.ToolboxError`.
        """
        if self.closed:
            return
        self.closed = True
        self._rec.send_blueprint(
            build_blueprint(self.plots, self.topics), make_active=True, make_default=True
        )
        try:
            self._rec.flush()
        except RuntimeError as exc:
            raise ToolboxError(f"cannot write {self.path}: {exc}") from None
        finally:
            self._rec.disconnect()
