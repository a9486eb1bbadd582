"""Where each signal of a trial is in a log: the trial mapping (TOML, strict).

The shipped ``default_mapping.toml`` follows common ROS 2 conventions
(``nav_msgs/Odometry`` for attitude, body velocities and rates,
``sensor_msgs/JointState`` for the fin command and angle, frames read from the
frame ids) and the CSV columns of the shared trials. A user file lays only the
keys it changes over those defaults; unknown keys, units and frames are errors
naming the file and key.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any

from toolbox.config_io import from_dict, read_toml, require
from toolbox.errors import ConfigError

#: Signals of a trial, in frame column order; the first five are required by default.
SIGNALS: tuple[str, ...] = ("u", "v", "r", "psi", "delta_cmd", "delta")
#: Units each signal may be given in (converted to the first, SI).
UNITS: dict[str, tuple[str, ...]] = {
    "t": ("s",),
    "u": ("m/s", "cm/s", "knot"),
    "v": ("m/s", "cm/s", "knot"),
    "r": ("rad/s", "deg/s"),
    "psi": ("rad", "deg", "quaternion"),
    "delta_cmd": ("rad", "deg"),
    "delta": ("rad", "deg"),
}
#: Factor from each unit to SI.
TO_SI: dict[str, float] = {
    "s": 1.0, "m/s": 1.0, "cm/s": 0.01, "knot": 1852.0 / 3600.0, "rad/s": 1.0,
    "deg/s": math.pi / 180.0, "rad": 1.0, "deg": math.pi / 180.0, "quaternion": 1.0,
}  # fmt: skip
FRAMES_WORLD = ("auto", "ned", "enu")
FRAMES_BODY = ("auto", "frd", "flu")


@dataclass(frozen=True)
class BagSignal:
    """One signal of a ROS 2 bag: a message field on a topic.

    Attributes
    ----------
    topic : str
        Topic name; ``""`` = not logged.
    field : str
        Dotted path into the message (``twist.twist.angular.z``); a
        ``geometry_msgs/Quaternion`` (unit ``quaternion``) gives the yaw.
    unit : str
        Unit of the field (:data:`UNITS`).
    joint : str
        For a sequence field (``JointState.position``): the entry whose
        ``name`` is this joint; ``""`` with ``index``.
    index : int
        For a sequence field without ``joint``: the entry's index.
    sign : float
        +1 or -1: -1 flips a fin whose positive angle turns the vehicle to port.
    required : bool
        A required signal's absence is an error; an optional one is left out.
    interpolate : str
        ``linear`` or ``previous`` (a held command) onto the trial's time base.
    """

    topic: str = ""
    field: str = ""
    unit: str = "rad"
    joint: str = ""
    index: int = 0
    sign: float = 1.0
    required: bool = True
    interpolate: str = "linear"

    def __post_init__(self) -> None:
        require(self.sign in (1.0, -1.0), "sign", self.sign, "1 or -1")
        require(
            self.interpolate in ("linear", "previous"),
            "interpolate",
            self.interpolate,
            "linear, previous",
        )
        require(self.index >= 0, "index", self.index, "an index >= 0")


@dataclass(frozen=True)
class CsvSignal:
    """One signal of a CSV file: a column (``""`` = absent), its unit and sign."""

    column: str = ""
    unit: str = "rad"
    sign: float = 1.0
    required: bool = True

    def __post_init__(self) -> None:
        require(self.sign in (1.0, -1.0), "sign", self.sign, "1 or -1")


@dataclass(frozen=True)
class BagSignals:
    """The bag signals of a trial (:data:`SIGNALS`)."""

    u: BagSignal = field(default_factory=BagSignal)
    v: BagSignal = field(default_factory=BagSignal)
    r: BagSignal = field(default_factory=BagSignal)
    psi: BagSignal = field(default_factory=BagSignal)
    delta_cmd: BagSignal = field(default_factory=BagSignal)
    delta: BagSignal = field(default_factory=BagSignal)


@dataclass(frozen=True)
class CsvSignals:
    """The CSV columns of a trial: time ``t`` and :data:`SIGNALS`."""

    t: CsvSignal = field(default_factory=CsvSignal)
    u: CsvSignal = field(default_factory=CsvSignal)
    v: CsvSignal = field(default_factory=CsvSignal)
    r: CsvSignal = field(default_factory=CsvSignal)
    psi: CsvSignal = field(default_factory=CsvSignal)
    delta_cmd: CsvSignal = field(default_factory=CsvSignal)
    delta: CsvSignal = field(default_factory=CsvSignal)


@dataclass(frozen=True)
class TrialMapping:
    """The whole mapping: frames, time source, gap rule, bag and CSV signals.

    Attributes
    ----------
    world_frame : str
        ``auto``, ``ned`` or ``enu`` (see ``default_mapping.toml``).
    body_frame : str
        ``auto``, ``frd`` or ``flu``.
    time : str
        ``header`` (message header stamps) or ``log`` (bag receive times).
    gap_factor : float
        A stamp spacing above ``gap_factor`` x the median spacing is an error.
    bag, csv : BagSignals, CsvSignals
        Where each signal is.
    source : str
        The mapping file (``""`` for the defaults), for messages.
    """

    world_frame: str = "auto"
    body_frame: str = "auto"
    time: str = "header"
    gap_factor: float = 5.0
    bag: BagSignals = field(default_factory=BagSignals)
    csv: CsvSignals = field(default_factory=CsvSignals)
    source: str = ""

    def __post_init__(self) -> None:
        require(self.world_frame in FRAMES_WORLD, "world_frame", self.world_frame, "auto, ned, enu")
        require(self.body_frame in FRAMES_BODY, "body_frame", self.body_frame, "auto, frd, flu")
        require(self.time in ("header", "log"), "time", self.time, "header, log")
        require(
            math.isfinite(self.gap_factor) and self.gap_factor > 1.0,
            "gap_factor",
            self.gap_factor,
            "a finite number > 1",
        )
        for group in ("bag", "csv"):
            for name in ("t", *SIGNALS):
                sig = getattr(getattr(self, group), name, None)
                if sig is not None:
                    allowed = UNITS[name]
                    require(
                        sig.unit in allowed, f"{group}.{name}.unit", sig.unit, ", ".join(allowed)
                    )


def _default_data() -> dict[str, Any]:
    text = resources.files("toolbox.trials").joinpath("default_mapping.toml").read_text()
    return tomllib.loads(text)


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """``over`` laid on ``base`` (tables merged key by key)."""
    out = dict(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def load_mapping(path: str | Path | None = None) -> TrialMapping:
    """The default mapping, with the TOML file ``path`` (if given) laid over it.

    Raises
    ------
    ConfigError
        Unknown keys, wrong types, units or frames (one line naming file and key).
    """
    data = _default_data()
    where = "default trial mapping"
    if path is not None:
        where = str(path)
        user = read_toml(path, "trial mapping")
        if "source" in user:
            raise ConfigError(f"{path}: unknown key 'source'")
        data = _merge(data, user)
    return replace(from_dict(TrialMapping, data, where), source=str(path or ""))
