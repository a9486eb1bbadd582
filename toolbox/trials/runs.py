"""The toolbox's own run recordings as trials (one trial per recorded scenario).

A manoeuvre run (``sosmc manoeuvre``) records what a trial log holds: the
measured signals on ``/manoeuvre/measured`` (``u, v, r, psi, delta``, with
noise) and the command on ``/manoeuvre/command`` (``delta_c``); the true
states of ``/auv/state`` come along as ``v_true, r_true, psi_true,
delta_true``. Any other simulation run (``sosmc simulate``) reads as a
closed-loop trial: ``psi``, ``r`` from ``/sensors`` (measured), ``v``,
``delta`` from ``/auv/state`` (true: the simulator measures no sway),
``delta_cmd`` from ``/controller/state`` ``delta_c_sat`` and ``u`` the
recorded ``plant.speed`` (the surge speed is frozen).
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from toolbox.errors import ConfigError
from toolbox.trials.mapping import TrialMapping
from toolbox.trials.trial import Trial, check_stamps, finish_frame

MEASURED = "/manoeuvre/measured"
COMMAND = "/manoeuvre/command"
#: (column, topic, field) of a closed-loop simulation run.
SIMULATION_SIGNALS: tuple[tuple[str, str, str], ...] = (
    ("psi", "/sensors", "psi_meas"),
    ("r", "/sensors", "r_meas"),
    ("v", "/auv/state", "v"),
    ("delta", "/auv/state", "delta"),
    ("delta_cmd", "/controller/state", "delta_c_sat"),
)


def read_run(path: str | Path, mapping: TrialMapping) -> list[Trial]:
    """Every scenario of a recorded run (folder or its ``run.mcap``) as a trial."""
    from toolbox.recording import load_run, read_run_info
    from toolbox.recording.mcap_read import LogReadWarning

    src = Path(path)
    mcap = src / "run.mcap" if src.is_dir() else src
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", LogReadWarning)
        info = read_run_info(mcap)
        frames = load_run(mcap)
    damage = [str(w.message) for w in caught if issubclass(w.category, LogReadWarning)]
    try:
        trials = []
        for scenario in info.scenarios:
            parts = {t: f[f["scenario"] == scenario] for t, f in frames.items()}
            if MEASURED in frames:
                trials.append(_manoeuvre_trial(mcap, info.run_id, scenario, parts, mapping))
            else:
                speed = info.config.get("plant.speed")
                trials.append(_simulation_trial(mcap, info.run_id, scenario, parts, speed, mapping))
        if not trials:
            raise ConfigError(f"{src}: the run recorded no scenario")
    except ConfigError as exc:  # a cut or damaged run: say so in the one line
        if damage:
            raise ConfigError(f"{exc} (because {damage[0]})") from None
        raise
    for w in caught:  # a usable run read in part: its warnings, once each
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return trials


def _topic(parts: dict[str, pd.DataFrame], topic: str, where: str) -> pd.DataFrame:
    if topic not in parts or parts[topic].empty:
        raise ConfigError(f"{where}: topic {topic} is not in the run (topics: {', '.join(parts)})")
    return parts[topic]


def _aligned(frame: pd.DataFrame, base: np.ndarray, where: str, field: str) -> np.ndarray:
    if field not in frame.columns:
        raise ConfigError(f"{where}: no field {field}")
    ts = frame["timestamp"].to_numpy()
    if not np.array_equal(ts, base):
        raise ConfigError(f"{where}: time stamps differ from the heading's")
    return frame[field].to_numpy(dtype=float)


def _manoeuvre_trial(
    mcap: Path, run_id: str, scenario: str, parts: dict[str, pd.DataFrame], mapping: TrialMapping
) -> Trial:
    where = f"{mcap}: {scenario}"
    meas = _topic(parts, MEASURED, where)
    base = meas["timestamp"].to_numpy()
    check_stamps(base * 1e-9, f"{where}: {MEASURED}", mapping.gap_factor)
    columns = {"t": base * 1e-9}
    origin = {"t": f"{MEASURED} timestamp"}
    for col in ("u", "v", "r", "psi", "delta"):
        columns[col] = _aligned(meas, base, f"{where}: {MEASURED}", col)
        origin[col] = f"{MEASURED} {col}"
    cmd = _topic(parts, COMMAND, where)
    columns["delta_cmd"] = _aligned(cmd, base, f"{where}: {COMMAND}", "delta_c")
    origin["delta_cmd"] = f"{COMMAND} delta_c"
    if "/auv/state" in parts and not parts["/auv/state"].empty:
        state = parts["/auv/state"]
        for col in ("v", "r", "psi", "delta"):
            columns[f"{col}_true"] = _aligned(state, base, f"{where}: /auv/state", col)
    return finish_frame(
        columns, f"{run_id}/{scenario}", where, origin, _meta(mcap, run_id, scenario)
    )


def _simulation_trial(
    mcap: Path,
    run_id: str,
    scenario: str,
    parts: dict[str, pd.DataFrame],
    speed: object,
    mapping: TrialMapping,
) -> Trial:
    where = f"{mcap}: {scenario}"
    if not isinstance(speed, (int, float)):
        raise ConfigError(f"{where}: the run recorded no plant.speed")
    first = _topic(parts, "/sensors", where)
    base = first["timestamp"].to_numpy()
    check_stamps(base * 1e-9, f"{where}: /sensors", mapping.gap_factor)
    columns = {"t": base * 1e-9, "u": np.full(base.size, float(speed))}
    origin = {"t": "/sensors timestamp", "u": "config plant.speed"}
    for col, topic, field in SIMULATION_SIGNALS:
        columns[col] = _aligned(_topic(parts, topic, where), base, f"{where}: {topic}", field)
        origin[col] = f"{topic} {field}"
    return finish_frame(
        columns, f"{run_id}/{scenario}", where, origin, _meta(mcap, run_id, scenario)
    )


def _meta(mcap: Path, run_id: str, scenario: str) -> dict[str, Any]:
    """The trial metadata of one scenario of a toolbox run (NED world, FRD body)."""
    return {
        "source": str(mcap),
        "format": "toolbox",
        "run_id": run_id,
        "scenario": scenario,
        "frames": {"world": "ned", "body": "frd"},
    }
