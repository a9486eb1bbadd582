"""Synthetic, simulator-shaped signals for exercising the recording layer.

The values are smooth closed-form curves (a first-order heading response to a
set point, with a sinusoidal disturbance), not a simulation. They have the
topics and fields of :data:`toolbox.recording.topics.TOPICS`, so tests and the
logging benchmark can write and read realistic runs without the simulator.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from toolbox.recording.recorder import RunRecorder

#: Simulation topics produced by :func:`scenario_signals`.
SIM_TOPICS: tuple[str, ...] = (
    "/auv/state",
    "/auv/reference",
    "/controller/state",
    "/env/disturbance",
    "/sensors",
)


def scenario_signals(
    t: np.ndarray, setpoint: float, seed: int = 0
) -> dict[str, dict[str, np.ndarray]]:
    """Signals of one set-point scenario.

    Parameters
    ----------
    t : ndarray of float, shape (N,)
        Sample times in seconds.
    setpoint : float
        Heading set point in radians.
    seed : int
        Seed of the measurement noise.

    Returns
    -------
    dict of str to dict of str to ndarray
        Topic -> field -> values, each shape (N,).
    """
    rng = np.random.default_rng(seed)
    rise = 1.0 - np.exp(-t / 2.0)
    psi = setpoint * rise
    r = setpoint * np.exp(-t / 2.0) / 2.0
    e = psi - setpoint
    x = r + 0.8 * e
    delta_c = -0.5 * x - 0.05 * np.sin(0.5 * t)
    delta_c_sat = np.clip(delta_c, -np.radians(15.0), np.radians(15.0))
    return {
        "/auv/state": {
            "v": 0.02 * r,
            "r": r,
            "psi": psi,
            "delta": 0.9 * delta_c_sat,
            "beta": 0.01 * r,
        },
        "/auv/reference": {
            "psi_d": np.full_like(t, setpoint),
            "psi_d_dot": np.zeros_like(t),
            "psi_d_ddot": np.zeros_like(t),
        },
        "/controller/state": {
            "e": e,
            "e_dot": r,
            "x": x,
            "nu": -0.1 * e,
            "u_eq": -0.4 * x,
            "u_st": -0.1 * x,
            "delta_c": delta_c,
            "delta_c_sat": delta_c_sat,
        },
        "/env/disturbance": {"d": 0.02 + 0.05 * np.sin(0.5 * t)},
        "/sensors": {
            "psi_meas": psi + rng.normal(0.0, np.radians(0.1), t.size),
            "r_meas": r + rng.normal(0.0, np.radians(0.05), t.size),
        },
    }


def write_scenario(
    rec: RunRecorder, scenario: str, t: np.ndarray, signals: Mapping[str, Mapping[str, np.ndarray]]
) -> None:
    """Write every topic of one scenario with :meth:`RunRecorder.write_signals`."""
    for topic, fields in signals.items():
        rec.write_signals(topic, scenario, t, fields)


def record_synthetic_run(
    logs_dir: Path,
    scenarios: Iterable[str] = ("setpoint1", "setpoint2"),
    *,
    duration: float = 5.0,
    dt: float = 0.01,
    seed: int = 0,
    config: Mapping[str, Any] | None = None,
    labels: Mapping[str, str] | None = None,
    **options: Any,
) -> RunRecorder:
    """Record a complete synthetic simulation run and return its (closed) recorder.

    Parameters
    ----------
    logs_dir : Path
        Parent of the run folder.
    scenarios : iterable of str
        Scenario names; the k-th gets the set point ``(k + 1) * 10`` degrees.
    duration, dt : float
        Length and step of each scenario in seconds.
    seed : int
        Recorded seed (also seeds the noise).
    config, labels : mapping, optional
        Passed to :meth:`RunRecorder.create` (defaults: a small config and
        ``controller = stsmc``).
    **options
        Further keyword arguments of :meth:`RunRecorder.create`.
    """
    t = np.arange(0.0, duration, dt)
    cfg = dict(config or {"sim": {"dt": dt, "duration": duration}, "controller": "stsmc"})
    with RunRecorder.create(
        logs_dir,
        "simulation",
        cfg,
        seed=seed,
        labels=dict(labels or {"controller": "stsmc"}),
        **options,
    ) as rec:
        for k, name in enumerate(scenarios):
            write_scenario(rec, name, t, scenario_signals(t, np.radians(10.0 * (k + 1)), seed))
        rec.set_metrics({"iae": 0.25, "overshoot_deg": 1.5})
    return rec
