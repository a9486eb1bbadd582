"""The rudder: one model of the fin for the simulator, the step API and the exported C.

A fin has two sides, and each limit belongs to one of them::

    command side (applied to the controller's output, every sample):
        delta_out[k] = clip(delta_c[k], -delta_max, delta_max)              (position)
        delta_out[k] = clip(delta_out[k], delta_out[k-1] - R_c dt,
                            delta_out[k-1] + R_c dt)         (optional command rate R_c)
    servo side (the fin's own dynamics, continuous time):
        delta_dot = clip((delta_cmd - delta) / T_delta, -rate_max, rate_max)

with ``delta_cmd`` the command after the position limit. The toolbox's plant
integrates the servo side (:func:`servo_rate` is the one equation
:meth:`~toolbox.plant.parameters.PlantParameters.servo_rate` evaluates) and
saturates the command, so a design tuned with ``[plant] rudder_rate_max_deg_s``
assumes a *servo* that cannot move faster than that; applying the same number to
the 100 Hz command as well (``command_rate_max``) is a different, slower actuator.
:class:`~toolbox.sim.controller.HeadingController` applies the command side
only; the servo side is the plant's (the toolbox's, or the user's own simulator,
which can integrate :meth:`Actuator.servo_rate` or step :meth:`Actuator.servo_step`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from toolbox.config_io import require_finite, require_real
from toolbox.errors import ConfigError
from toolbox.ops.numeric import NUMPY, Ops
from toolbox.plant.params import RUDDER_MAX_DEG, PlantSettings

#: Largest position limit of a fin, rad (the plant's ``rudder_max_deg`` range).
DELTA_MAX = math.radians(RUDDER_MAX_DEG)


def servo_rate(
    delta: Any, delta_cmd: Any, time_constant: Any, rate_max: Any | None, ops: Ops = NUMPY
) -> Any:
    """Fin rate ``clip((delta_cmd - delta) / T_delta, -rate_max, rate_max)``, rad/s.

    ``delta_cmd`` is the command after the position limit (rad), ``delta`` the fin
    (rad), ``time_constant`` T_delta (s); ``rate_max`` None: no rate limit. Any
    backend (numpy arrays, floats, CasADi symbols).
    """
    rate = (delta_cmd - delta) / time_constant
    if rate_max is None:
        return rate
    return ops.clip(rate, -rate_max, rate_max)


@dataclass(frozen=True)
class Actuator:
    """The fin: position limit, servo time constant and rate limit, optional command rate limit.

    Attributes
    ----------
    delta_max : float
        Position limit, rad (> 0): the command is saturated to ``+-delta_max``
        (command side; the servo's travel).
    rate_max : float
        The servo's rate limit, rad/s (> 0, ``inf`` = none): servo side, the
        plant's; the controller does not apply it.
    time_constant : float
        Servo time constant T_delta, s (0 < T_delta <= 5, the plant's range).
    command_rate_max : float
        Rate limit on the command itself, rad/s (> 0, ``inf`` = none, the default):
        command side, applied to the controller's output at its sample period.
        For a servo that accepts any step; a design tuned in the toolbox assumes none.
    """

    delta_max: float
    rate_max: float = math.inf
    time_constant: float = 0.1
    command_rate_max: float = math.inf

    def __post_init__(self) -> None:
        require_real("actuator", "delta_max", self.delta_max, 0.0, DELTA_MAX, open_low=True)
        require_real("actuator", "rate_max", self.rate_max, 0.0, open_low=True)
        require_real("actuator", "time_constant", self.time_constant, 0.0, 5.0, open_low=True)
        require_real("actuator", "command_rate_max", self.command_rate_max, 0.0, open_low=True)

    @classmethod
    def from_degrees(
        cls,
        delta_max_deg: float,
        rate_max_deg_s: float = math.inf,
        time_constant: float = 0.1,
        command_rate_max_deg_s: float = math.inf,
    ) -> Actuator:
        """The same fin with its angles in deg and rates in deg/s (``time_constant`` in s)."""
        for key, value in (
            ("delta_max_deg", delta_max_deg),
            ("rate_max_deg_s", rate_max_deg_s),
            ("command_rate_max_deg_s", command_rate_max_deg_s),
        ):
            require_real("actuator", key, value, 0.0, open_low=True)
        return cls(
            math.radians(delta_max_deg),
            math.radians(rate_max_deg_s),
            time_constant,
            math.radians(command_rate_max_deg_s),
        )

    @classmethod
    def from_plant(cls, plant: PlantSettings) -> Actuator:
        """The fin of a ``[plant]`` section: its limit, servo time constant and servo rate
        limit; no command rate limit (the simulator applies none)."""
        if not isinstance(plant, PlantSettings):
            raise ConfigError(f"Actuator.from_plant: plant = {plant!r:.40} must be a PlantSettings")
        return cls(plant.delta_max, plant.rate_max, plant.rudder_time_constant)

    @property
    def command_rate_limited(self) -> bool:
        """Whether the command side has a rate limit."""
        return not math.isinf(self.command_rate_max)

    def command(self, delta_c: Any, previous: Any, dt: float, ops: Ops = NUMPY) -> Any:
        """The command-side limits (module equations): the output for the law's
        ``delta_c`` (rad) after the previous output ``previous`` (rad), period ``dt`` (s).

        Any backend (numpy arrays, floats, CasADi symbols).
        """
        held = ops.clip(delta_c, -self.delta_max, self.delta_max)
        if not self.command_rate_limited:
            return held
        step = self.command_rate_max * dt
        return ops.clip(held, previous - step, previous + step)

    def servo_rate(self, delta: Any, delta_c: Any, ops: Ops = NUMPY) -> Any:
        """Fin rate, rad/s, for fin ``delta`` and command ``delta_c`` (rad; saturated
        here): the servo side, the equation the toolbox's plant integrates."""
        cmd = ops.clip(delta_c, -self.delta_max, self.delta_max)
        rate_max = None if math.isinf(self.rate_max) else self.rate_max
        return servo_rate(delta, cmd, self.time_constant, rate_max, ops)

    def servo_step(self, delta: float, delta_c: float, dt: float) -> float:
        """The fin after ``dt`` s with ``delta_c`` held (rad), solved exactly.

        The rate-limited lag moves at ``rate_max`` while ``|cmd - delta| > rate_max
        T_delta``, then decays exponentially with ``T_delta``.
        """
        require_finite("servo_step", "delta", delta)  # rad
        require_finite("servo_step", "delta_c", delta_c)  # rad
        require_real("servo_step", "dt", dt, 0.0, open_low=True)
        cmd = min(max(delta_c, -self.delta_max), self.delta_max)
        gap = cmd - delta
        band = self.rate_max * self.time_constant  # |gap| below which the lag is linear
        direction = math.copysign(1.0, gap)
        t_slew = 0.0 if abs(gap) <= band else (abs(gap) - band) / self.rate_max
        if t_slew >= dt:
            return float(delta) + direction * self.rate_max * dt
        start = gap if t_slew == 0.0 else direction * band
        return cmd - start * math.exp(-(dt - t_slew) / self.time_constant)
