"""Catalogue of the recorded topics, their fields and units, and name checks.

The catalogue is documentation as data: the recorder accepts any topic and
field names that pass :func:`check_topic`, :func:`check_field` and
:func:`check_scenario`, and attaches the catalogue's units (as MCAP channel
metadata and Rerun series names) to the fields it knows. ``docs/logging.md``
lists the same table.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from toolbox.errors import ToolboxError

#: Fields every message carries before its own fields (protobuf numbers 1 and 2).
RESERVED_FIELDS: tuple[str, ...] = ("timestamp", "scenario")

#: Columns every query frame starts with (``run_id`` is added on reading).
FRAME_COLUMNS: tuple[str, ...] = ("run_id", "scenario", "timestamp", "t")

_TOPIC_RE = re.compile(r"^(/[A-Za-z][A-Za-z0-9_]*)+$")
_FIELD_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
_SCENARIO_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")

#: topic -> field -> (unit, description)
TOPICS: dict[str, dict[str, tuple[str, str]]] = {
    "/auv/state": {
        "v": ("m/s", "sway velocity"),
        "r": ("rad/s", "yaw rate"),
        "psi": ("rad", "heading"),
        "delta": ("rad", "actual rudder angle"),
        "beta": ("rad", "sideslip angle v/U"),
    },
    "/auv/reference": {
        "psi_d": ("rad", "desired heading"),
        "psi_d_dot": ("rad/s", "desired yaw rate"),
        "psi_d_ddot": ("rad/s^2", "desired yaw acceleration"),
    },
    "/controller/state": {
        "e": ("rad", "heading error ssa(psi - psi_d)"),
        "e_dot": ("rad/s", "heading error rate"),
        "x": ("rad/s", "sliding variable"),
        "nu": ("rad", "super-twisting integral state"),
        "u_eq": ("rad", "equivalent control"),
        "u_st": ("rad", "super-twisting control"),
        "delta_c": ("rad", "rudder command before saturation"),
        "delta_c_sat": ("rad", "saturated rudder command"),
    },
    "/env/disturbance": {
        "d": ("rad/s^2", "yaw-acceleration disturbance"),
    },
    "/sensors": {
        "psi_meas": ("rad", "measured heading"),
        "r_meas": ("rad/s", "measured yaw rate"),
    },
    "/manoeuvre/measured": {
        "u": ("m/s", "measured surge speed"),
        "v": ("m/s", "measured sway speed"),
        "r": ("rad/s", "measured yaw rate"),
        "psi": ("rad", "measured heading"),
        "delta": ("rad", "measured rudder angle"),
    },
    "/manoeuvre/command": {
        "delta_c": ("rad", "rudder command after the command-side limiter"),
        "U": ("m/s", "surge speed of the plant"),
    },
    "/optimizer/iteration": {
        "iteration": ("1", "iteration index"),
        "best": ("cost", "best cost so far"),
        "mean": ("cost", "mean cost of the population"),
        "fes": ("1", "function evaluations so far"),
    },
    "/optimizer/evaluations": {
        "fe": ("1", "function-evaluation index"),
        # Then one field per gain of the tuned law, named as the law names it; the
        # tuning recorder gives their units (GainSpec.unit), as the catalogue knows no law.
        "cost": ("cost", "cost of the candidate"),
        # Constrained tuning only (enforced requirements).
        "violation": ("1", "total normalised requirement violation (0: feasible)"),
        "feasible": ("1", "the candidate meets every requirement"),
    },
    # One message per certificate plant; the time axis is the plant index.
    "/certificate/plants": {
        "plant": ("1", "plant index in the certificate stream"),
        "noise_seed": ("1", "seed of the plant's sensor noise"),
        "speed": ("m/s", "surge speed U"),
        "rudder_scale": ("1", "factor on the rudder effectiveness"),
        "disturbance_scale": ("1", "factor on the disturbance amplitude"),
        "cost": ("cost", "J of the design on the plant"),
        "diverged": ("1", "a scenario diverged"),
        "violates": ("1", "some scenario breaks some requirement"),
        "overshoot_pct": ("%", "worst overshoot over the scenarios"),
        "settling_time_s": ("s", "worst settling time over the scenarios"),
        "final_max_abs_error_deg": ("deg", "worst max abs(e) in the steady window"),
        "final_rudder_p2p_deg": ("deg", "worst rudder peak-to-peak (basis of [requirements])"),
        "rudder_rate_rms_deg_s": ("deg/s", "worst RMS rudder rate"),
        "limit_fraction": ("1", "worst share of steps at a rudder limit"),
    },
}


@dataclass(frozen=True)
class PlotSeries:
    """One line of a default Rerun plot, taken from a recorded field.

    Attributes
    ----------
    topic, field : str
        Where the values come from.
    label : str
        Series name in the plot (and last part of its entity path).
    scale : float
        Factor applied to the SI value (``180/pi`` turns rad into deg).
    unit : str
        Unit after scaling.
    """

    topic: str
    field: str
    label: str
    scale: float
    unit: str


_DEG = 180.0 / math.pi

#: Default plots: plot name -> (title, series). Entity ``/plots/<scenario>/<plot>/<label>``.
PLOTS: dict[str, tuple[str, tuple[PlotSeries, ...]]] = {
    "heading": (
        "Heading vs command [deg]",
        (
            PlotSeries("/auv/state", "psi", "psi", _DEG, "deg"),
            PlotSeries("/auv/reference", "psi_d", "psi_d", _DEG, "deg"),
        ),
    ),
    "error": (
        "Error [deg] and sliding variable [deg/s]",
        (
            PlotSeries("/controller/state", "e", "e", _DEG, "deg"),
            PlotSeries("/controller/state", "x", "x", _DEG, "deg/s"),
        ),
    ),
    "rudder": (
        "Rudder [deg]",
        (
            PlotSeries("/auv/state", "delta", "delta", _DEG, "deg"),
            PlotSeries("/controller/state", "delta_c", "delta_c", _DEG, "deg"),
            PlotSeries("/controller/state", "delta_c_sat", "delta_c_sat", _DEG, "deg"),
        ),
    ),
    "convergence": (
        "Tuning cost: best and batch mean",
        (
            PlotSeries("/optimizer/iteration", "best", "best", 1.0, "cost"),
            PlotSeries("/optimizer/iteration", "mean", "mean", 1.0, "cost"),
        ),
    ),
}


def unit_of(topic: str, field: str) -> str:
    """The catalogue unit of ``field`` on ``topic``, or ``""`` when not catalogued."""
    return TOPICS.get(topic, {}).get(field, ("", ""))[0]


def plot_series_for(topic: str) -> list[tuple[str, PlotSeries]]:
    """The ``(plot name, series)`` pairs fed by ``topic``."""
    return [
        (plot, series)
        for plot, (_title, all_series) in PLOTS.items()
        for series in all_series
        if series.topic == topic
    ]


def check_topic(topic: str) -> str:
    """Return ``topic`` if it is a valid topic name (``/word/word``), else raise."""
    if not isinstance(topic, str) or not _TOPIC_RE.match(topic):
        raise ToolboxError(
            f"invalid topic {topic!r} (expected '/' separated words such as /auv/state)"
        )
    return topic


def check_field(topic: str, field: str) -> str:
    """Return ``field`` if it can be a protobuf field name on ``topic``, else raise."""
    if not isinstance(field, str) or not _FIELD_RE.match(field):
        raise ToolboxError(f"{topic}: invalid field name {field!r} (letters, digits, '_')")
    if field in RESERVED_FIELDS or field in FRAME_COLUMNS:
        raise ToolboxError(f"{topic}: field name {field!r} is reserved")
    return field


def check_scenario(scenario: str) -> str:
    """Return ``scenario`` if it is a valid scenario name, else raise."""
    if not isinstance(scenario, str) or not _SCENARIO_RE.match(scenario):
        raise ToolboxError(
            f"invalid scenario name {scenario!r} (letters, digits, '.', '_', '-'; at most 64)"
        )
    return scenario
