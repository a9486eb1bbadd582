"""What a vehicle can do: its turn rate and turn acceleration, and what holding takes.

Measured on the plant model itself (any coefficient set, an identified one
included), open loop: from straight running at the model's speed the rudder is
commanded to ``delta`` (through the model's own servo: lag, rate limit,
saturation) and held; the yaw rate's final value is the steady **turn rate**
and its largest rate of change the **turn acceleration**::

    r(t):  0 -> r_ss (the turn rate at delta),   max |r_dot| (the turn acceleration)

The fastest a heading change of ``A`` can be made (full rudder, no disturbance)
is then bounded below by the trapezoidal profile with those limits
(:func:`min_turn_time`): what no controller beats on this vehicle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from toolbox.plant.model import SwayYawModel, rk4
from toolbox.plant.params import DisturbanceSettings
from toolbox.requirements.need import holding_rudder

#: Integration step of the open-loop turn, s, and its length in turn time constants.
TURN_DT, TURN_LENGTH = 0.01, 60.0


@dataclass(frozen=True)
class TurnCapability:
    """One steady turn of a vehicle model.

    Attributes
    ----------
    delta : float
        Rudder held, rad.
    turn_rate : float
        Steady yaw rate, rad/s (>= 0).
    turn_accel : float
        Largest yaw acceleration on the way there, rad/s^2.
    rise_time : float
        Time to 63 % of the turn rate, s.
    settled : bool
        Whether the yaw rate settled (its last second within 0.1 % of its mean).
    """

    delta: float
    turn_rate: float
    turn_accel: float
    rise_time: float
    settled: bool


def steady_turn(model: SwayYawModel, delta: float, duration: float | None = None) -> TurnCapability:
    """The open-loop turn of ``model`` with the rudder commanded to ``delta`` (rad).

    The model runs from straight running (``v = r = psi = delta = 0``) with RK4 at
    :data:`TURN_DT`, second by second, until the yaw rate has settled (its last
    second within 0.1 % of its mean) or ``duration`` s have passed (default
    :data:`TURN_LENGTH`, long enough for the slowest vehicle of interest).
    """
    limit = int(round((TURN_LENGTH if duration is None else duration) / TURN_DT))
    second = int(round(1.0 / TURN_DT))
    x = tuple(np.zeros(1) for _ in range(4))
    command, zero = np.array([delta]), (0.0, 0.0, 0.0)
    sign = 1.0 if delta >= 0 else -1.0
    r = [0.0]
    settled = False
    while len(r) <= limit and not settled:
        for _ in range(min(second, limit + 1 - len(r))):
            x = rk4(model, x, command, zero, TURN_DT)
            r.append(sign * float(x[1][0]))
        tail = np.array(r[-second:])
        settled = len(r) > second and bool(np.ptp(tail) <= 1e-3 * max(abs(tail.mean()), 1e-9))
    trace = np.array(r)
    rate = float(trace[-second:].mean())
    accel = float(np.max(np.abs(np.diff(trace))) / TURN_DT)
    reached = np.nonzero(trace >= 0.632 * rate)[0] if rate > 0 else np.array([], dtype=int)
    rise = float(reached[0] * TURN_DT) if reached.size else math.inf
    return TurnCapability(delta, max(rate, 0.0), accel, rise, settled)


def min_turn_time(angle: float, rate: float, accel: float) -> float:
    """Least time (s) to change the heading by ``angle`` (rad) at most ``rate`` (rad/s)
    and ``accel`` (rad/s^2), starting and ending at rest (a trapezoidal, or when the
    turn is short a triangular, rate profile)."""
    angle = abs(angle)
    if angle == 0.0:
        return 0.0
    if rate <= 0.0 or accel <= 0.0:
        return math.inf
    if angle >= rate * rate / accel:
        return angle / rate + rate / accel
    return 2.0 * math.sqrt(angle / accel)


@dataclass(frozen=True)
class HoldingRudder:
    """The rudder holding the heading against a disturbance (linear model, rad):
    ``bias`` (constant part), ``amplitude`` (of the sine), ``peak`` = their sum,
    ``rate`` (the sine's largest rate, rad/s)."""

    bias: float
    amplitude: float
    peak: float
    rate: float


def holding(model: SwayYawModel, dist: DisturbanceSettings, scale: float = 1.0) -> HoldingRudder:
    """:class:`HoldingRudder` of ``model`` under ``scale`` times ``dist``
    (:func:`toolbox.requirements.need.holding_rudder`)."""
    d0, _ = holding_rudder(model, scale * dist.bias, 0.0)
    d1, _ = holding_rudder(model, scale * dist.amplitude, dist.omega)
    bias, amp = abs(d0.real), abs(d1)
    return HoldingRudder(bias, amp, bias + amp, amp * dist.omega)
