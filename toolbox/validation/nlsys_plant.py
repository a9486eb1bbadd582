"""A python-control ``NonlinearIOSystem`` behind the validation protocol.

A model a user already has in python-control (``control.nlsys(updfcn, outfcn,
states=..., inputs=..., outputs=...)``) validates a design without a wrapper
of their own::

    plant = NlsysPlant(my_sys, command="delta_c", disturbance="d")
    toolbox.validate(plant, design, profile="engineering")

``advance(dt, delta_c)`` integrates ``sys.dynamics`` by classical RK4 in at most
``max_step`` sub-steps, the command held and the disturbance input (if the system
has one) evaluated at each stage's time; ``output()`` reads ``sys.output``.
Signals are matched by name (:data:`NAMES`), or mapped with ``states=`` and
``outputs=``; a speed parameter (``speed_param``, default ``U``) takes the surge
speed of :meth:`reset`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from toolbox.errors import ConfigError
from toolbox.validation.protocol import DisturbanceFunction, PlantOutput, PlantStart

#: Protocol signals looked up by these names in the system's states and outputs.
NAMES: tuple[str, ...] = ("psi", "r", "v", "beta", "u", "delta")


class NlsysPlant:
    """``sys`` (a ``control.NonlinearIOSystem``) as a validation plant (module docstring).

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        The model; its input ``command`` is the fin command (rad).
    command : str
        Input label of the fin command.
    disturbance : str or None
        Input label of the yaw-acceleration disturbance (rad/s^2); ``None``: the
        system has none (then the plant has no ``set_disturbance``). Default: ``"d"``
        when the system has such an input.
    states, outputs : mapping, optional
        Protocol name -> the system's state label (what :meth:`reset` sets: ``v``,
        ``r``, ``psi``, ``delta``) or output label (what :meth:`output` reads:
        ``psi``, ``r``, ``v`` or ``beta``, ``u``, ``delta``); default: the same names.
    speed_param : str
        Parameter that takes :attr:`PlantStart.u` (ignored when the system has none).
    max_step : float
        Longest RK4 sub-step, s.
    name : str, optional
        Label in reports (default the system's name).
    """

    def __init__(
        self,
        sys: Any,
        command: str = "delta_c",
        disturbance: str | None = "d",
        states: Mapping[str, str] | None = None,
        outputs: Mapping[str, str] | None = None,
        speed_param: str = "U",
        max_step: float = 0.01,
        name: str | None = None,
    ) -> None:
        for attr in ("dynamics", "output", "input_labels", "state_labels", "output_labels"):
            if not hasattr(sys, attr):
                raise ConfigError(f"NlsysPlant: sys has no {attr} (a control.NonlinearIOSystem?)")
        inputs = list(sys.input_labels)
        if command not in inputs:
            raise ConfigError(f"NlsysPlant: no input {command!r} (inputs: {', '.join(inputs)})")
        self.sys, self.max_step = sys, float(max_step)
        self.name = name or str(getattr(sys, "name", "nlsys"))
        self._command = inputs.index(command)
        self._dist = inputs.index(disturbance) if disturbance in inputs else None
        self._n_inputs = len(inputs)
        self._states = _indices("state", states, list(sys.state_labels), ("v", "r", "psi", "delta"))
        self._outputs = _indices("output", outputs, list(sys.output_labels), NAMES)
        if not {"psi", "r"} <= set(self._outputs):
            raise ConfigError("NlsysPlant: the outputs need psi and r (map them with outputs=)")
        if not {"v", "beta"} & set(self._outputs):
            raise ConfigError("NlsysPlant: the outputs need v or beta (map them with outputs=)")
        self._speed_param = speed_param
        self._params: dict[str, Any] = dict(getattr(sys, "params", {}) or {})
        self._d: DisturbanceFunction | None = None
        self.reset(PlantStart(float(self._params.get(speed_param, 1.0))))
        if self._dist is None:  # no disturbance input: the optional method is absent
            self.set_disturbance = None  # type: ignore[assignment]

    def reset(self, start: PlantStart) -> None:
        """Zero state, then the named states of ``start``; the speed parameter to ``u``."""
        self.x = np.zeros(self.sys.nstates)
        for key, index in self._states.items():
            self.x[index] = getattr(start, key)
        if self._speed_param in self._params:
            self._params[self._speed_param] = start.u
        self.t, self._d = 0.0, None

    def set_disturbance(self, d: DisturbanceFunction) -> None:
        """Yaw acceleration ``d(t)`` (rad/s^2) on the disturbance input."""
        self._d = d

    def advance(self, dt: float, delta_c: float) -> None:
        """RK4 of ``sys.dynamics`` over ``dt`` s (sub-steps of at most ``max_step``)."""
        n = max(1, math.ceil(dt / self.max_step - 1e-9))
        h, t0 = dt / n, self.t
        for i in range(n):
            self.x = self._rk4(self.x, t0 + i * h, h, delta_c)
        self.t = t0 + dt

    def output(self) -> PlantOutput:
        """The mapped outputs of ``sys.output`` at the present state."""
        y = np.asarray(self.sys.output(self.t, self.x, self._inputs(self.t, 0.0), self._params))
        values = {key: float(y[i]) for key, i in self._outputs.items()}
        return PlantOutput(**values)

    def _inputs(self, t: float, delta_c: float) -> np.ndarray:
        u = np.zeros(self._n_inputs)
        u[self._command] = delta_c
        if self._dist is not None and self._d is not None:
            u[self._dist] = self._d(t)
        return u

    def _rate(self, t: float, x: np.ndarray, delta_c: float) -> np.ndarray:
        return np.asarray(self.sys.dynamics(t, x, self._inputs(t, delta_c), self._params))

    def _rk4(self, x: np.ndarray, t: float, h: float, delta_c: float) -> np.ndarray:
        k1 = self._rate(t, x, delta_c)
        k2 = self._rate(t + h / 2, x + 0.5 * h * k1, delta_c)
        k3 = self._rate(t + h / 2, x + 0.5 * h * k2, delta_c)
        k4 = self._rate(t + h, x + h * k3, delta_c)
        return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def _indices(
    what: str, mapping: Mapping[str, str] | None, labels: list[str], names: tuple[str, ...]
) -> dict[str, int]:
    """Protocol name -> index of the system's signal (mapped, or by the same name)."""
    if mapping is None:
        return {n: labels.index(n) for n in names if n in labels}
    out = {}
    for key, label in mapping.items():
        if key not in names:
            raise ConfigError(
                f"NlsysPlant: {what}s: unknown name {key!r} (allowed: {', '.join(names)})"
            )
        if label not in labels:
            raise ConfigError(
                f"NlsysPlant: no {what} {label!r} (the system's: {', '.join(labels)})"
            )
        out[key] = labels.index(label)
    return out
