"""The toolbox's own sway-yaw plant behind the :class:`~toolbox.validation.protocol.HeadingPlant`
protocol: the reference a foreign plant is compared with, and the check that
:func:`toolbox.validate` reproduces :func:`toolbox.simulate`.

``advance(dt, delta_c)`` is one classical RK4 step of :func:`toolbox.plant.model.rk4`
(the simulator's integrator) with the disturbance sampled at ``t``, ``t + dt/2`` and
``t + dt``; the time after ``k`` equal steps is ``k dt`` (not a running sum), as on
the simulator's grid.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from toolbox.config import Config, require_config
from toolbox.errors import ConfigError
from toolbox.plant.model import SwayYawModel, rk4
from toolbox.validation.protocol import DisturbanceFunction, PlantOutput, PlantStart


class ToolboxPlant:
    """:class:`~toolbox.plant.model.SwayYawModel` as a validation plant.

    Parameters
    ----------
    model : SwayYawModel
        The plant (coefficients, servo, limits); its surge speed is replaced by
        the ``u`` of every :meth:`reset`.
    name : str, optional
        Label in reports (default ``toolbox:<coefficients>``).
    """

    def __init__(self, model: SwayYawModel, name: str | None = None) -> None:
        if not isinstance(model, SwayYawModel):
            raise ConfigError(
                f"ToolboxPlant: model = {model!r:.40} must be a toolbox.SwayYawModel "
                "(or use ToolboxPlant.from_config(cfg))"
            )
        self.model = model
        self.name = name or f"toolbox:{model.coefficients.name}"
        self._d: DisturbanceFunction | None = None
        self.reset(PlantStart(model.speed))

    @classmethod
    def from_config(cls, cfg: Config) -> ToolboxPlant:
        """The ``[plant]`` of ``cfg``."""
        cfg = require_config(cfg, "ToolboxPlant.from_config")
        return cls(SwayYawModel.from_settings(cfg.plant))

    @property
    def delta_max(self) -> float:
        """Fin position limit, rad."""
        return self.model.delta_max

    @property
    def rate_max(self) -> float:
        """Fin rate limit, rad/s (``inf``: none)."""
        return self.model.rate_max

    @property
    def rudder_time_constant(self) -> float:
        """Servo time constant, s."""
        return self.model.rudder_time_constant

    def reset(self, start: PlantStart) -> None:
        """State ``(v, r, psi, delta)`` of ``start`` at time 0, surge speed ``start.u``;
        no disturbance until :meth:`set_disturbance`."""
        if start.u != self.model.speed:
            self.model = replace(self.model, speed=start.u)
        self._x = tuple(np.array([float(v)]) for v in (start.v, start.r, start.psi, start.delta))
        self._d = None
        self._steps, self._dt, self._t, self._uniform = 0, math.nan, 0.0, True

    def set_disturbance(self, d: DisturbanceFunction) -> None:
        """Yaw acceleration ``d(t)`` (rad/s^2), entering as the moment ``(Izz - Nrdot) d``."""
        self._d = d

    def set_current(self, speed: float, direction: float) -> None:
        """Constant current ``speed`` (m/s) flowing towards ``direction`` (rad)."""
        self.model = replace(self.model, current_speed=speed, current_direction=direction)

    def advance(self, dt: float, delta_c: float) -> None:
        """One RK4 step of ``dt`` seconds with the command ``delta_c`` (rad) held."""
        t, d = self._t, self._d
        dist = (0.0, 0.0, 0.0) if d is None else (d(t), d(t + dt / 2), d(t + dt))
        v, r, psi, delta = rk4(self.model, self._x, np.array([delta_c]), dist, dt)
        self._x = (v, r, psi, delta)
        self._uniform = self._uniform and (self._steps == 0 or dt == self._dt)
        self._steps, self._dt = self._steps + 1, dt
        self._t = self._steps * dt if self._uniform else t + dt

    def output(self) -> PlantOutput:
        """``psi``, ``r``, ``v``, the surge speed ``u`` and the fin angle ``delta``."""
        v, r, psi, delta = (float(x[0]) for x in self._x)
        return PlantOutput(psi=psi, r=r, v=v, u=self.model.speed, delta=delta)
