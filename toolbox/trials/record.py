"""Recording a manoeuvre on the toolbox's plant as a run that reads back as a trial."""

from __future__ import annotations

import zlib
from pathlib import Path
from typing import Any

import numpy as np

from toolbox.trials.manoeuvres import ManoeuvreRun


def noise_rng(seed: int, name: str) -> np.random.Generator:
    """The measurement-noise generator of a manoeuvre: the seed and the scenario's name."""
    return np.random.default_rng([seed, zlib.crc32(name.encode())])


def record_manoeuvre(
    logs: str | Path,
    run: ManoeuvreRun,
    measured: dict[str, np.ndarray],
    config: dict[str, Any],
    seed: int,
    config_path: str | None = None,
) -> Any:
    """Write a manoeuvre run (true states, measured signals, command); returns the recorder."""
    from toolbox.recording import RunRecorder

    m, c = run.manoeuvre, run.columns
    name = m.name
    labels = {"manoeuvre": m.kind, "coefficients": str(config["plant"]["coefficients"])}
    with RunRecorder.create(
        logs, "manoeuvre", config, config_path=config_path, seed=seed, labels=labels
    ) as rec:
        t = c["t"]
        beta = c["v"] / run.speed
        rec.write_signals(
            "/auv/state",
            name,
            t,
            {"v": c["v"], "r": c["r"], "psi": c["psi"], "delta": c["delta"], "beta": beta},
        )
        rec.write_signals("/manoeuvre/measured", name, t, measured)
        rec.write_signals("/manoeuvre/command", name, t, {"delta_c": c["delta_cmd"], "U": c["u"]})
        rec.set_metrics(
            {
                "peak_yaw_rate_deg_s": float(np.degrees(np.max(np.abs(c["r"])))),
                "heading_change_deg": float(np.degrees(c["psi"][-1] - c["psi"][0])),
            }
        )
    return rec
