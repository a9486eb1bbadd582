"""Write closed-loop trajectories to a run recorder (topics of ``docs/logging.md``)."""

from __future__ import annotations

from typing import Protocol

from numpy.typing import ArrayLike

from toolbox.recording.topics import TOPICS
from toolbox.sim.closed_loop import Trajectories

#: topic -> trace names written on it: the catalogue's fields of the topics that
#: come from the traces (each a name of :data:`~toolbox.sim.closed_loop.TRACE_NAMES`).
SIM_TOPICS: dict[str, tuple[str, ...]] = {
    topic: tuple(TOPICS[topic]) for topic in ("/auv/state", "/controller/state", "/sensors")
}


class SignalSink(Protocol):
    """What :func:`record_trajectories` needs of a recorder."""

    def write_signals(
        self, topic: str, scenario: str, t: ArrayLike, fields: dict[str, ArrayLike]
    ) -> None: ...


def record_trajectories(rec: SignalSink, trajs: list[Trajectories], candidate: int = 0) -> None:
    """Record one candidate's traces of every scenario, plus reference and disturbance."""
    for tr in trajs:
        sig = tr.signals
        name = sig.name
        for topic, names in SIM_TOPICS.items():
            rec.write_signals(topic, name, sig.t, {n: tr.traces[n][candidate] for n in names})
        rec.write_signals(
            "/auv/reference",
            name,
            sig.t,
            {"psi_d": sig.ref[0], "psi_d_dot": sig.ref[1], "psi_d_ddot": sig.ref[2]},
        )
        rec.write_signals("/env/disturbance", name, sig.t, {"d": sig.dist[0]})
