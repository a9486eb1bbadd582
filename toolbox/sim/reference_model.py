"""Step-by-step reference model: the simulator's third-order prefilter, one sample at a time.

:class:`ReferenceModel` turns a raw heading command (e.g. a step from a
mission planner) into a smooth ``(psi_d, psi_d_dot, psi_d_ddot)`` for
:class:`~toolbox.sim.controller.HeadingController`. It is Fossen's filter
``wn^3 / ((s + wn)(s^2 + 2 zeta wn s + wn^2))`` of
:class:`~toolbox.sim.scenarios.Prefilter`, discretised by the same code
(:meth:`~toolbox.sim.scenarios.Prefilter.discretise`, exact for a command held
over the step), so stepping it with the simulator's command and step ``dt``
gives the simulator's reference sample for sample::

    x_{k+1} = Ad x_k + Bd u_k,   x = (psi_d, psi_d_dot, psi_d_ddot)

:meth:`ReferenceModel.step` returns ``x_k`` (rad, rad/s, rad/s^2) and then
advances with ``u_k``, as :meth:`Prefilter.apply` does, bit for bit (both run
:func:`~toolbox.sim.scenarios.prefilter_step`, and so does the exported C). A
command that is NaN, infinite or out of the heading range is not used: the
model keeps filtering the last good one (initially ``psi0``) and
:attr:`ReferenceModel.fault` says so, so one bad sample never poisons the next.
"""

from __future__ import annotations

import math

from toolbox.config_io import require_finite, require_real
from toolbox.control.arguments import check_period, real_number
from toolbox.control.base import Reference
from toolbox.control.sample import ANGLE_MAX, usable_command
from toolbox.control.settings import PERIOD_RANGE
from toolbox.errors import ConfigError
from toolbox.sim.scenarios import Prefilter, prefilter_step


class ReferenceModel:
    """Third-order reference model stepped once per sample ``dt``.

    Parameters
    ----------
    omega : float
        Natural frequency wn, rad/s (> 0).
    zeta : float
        Relative damping (> 0).
    dt : float
        Sample period, s (> 0).
    psi0 : float
        Initial heading, rad; the filter starts at rest there.
    rate_max, accel_max : float
        Largest turn rate (rad/s) and turn acceleration (rad/s^2) the reference asks
        for (> 0; ``inf``, the default: the linear filter), as
        :func:`~toolbox.sim.scenarios.prefilter_step` applies them.
    """

    def __init__(
        self,
        omega: float = 0.5,
        zeta: float = 1.0,
        dt: float = 0.01,
        psi0: float = 0.0,
        *,
        rate_max: float = math.inf,
        accel_max: float = math.inf,
    ) -> None:
        require_real("ReferenceModel", "dt", dt, *PERIOD_RANGE)
        require_real("ReferenceModel", "rate_max", rate_max, 0.0, open_low=True)
        require_real("ReferenceModel", "accel_max", accel_max, 0.0, open_low=True)
        self.prefilter = Prefilter(
            enabled=True, omega=omega, zeta=zeta, rate_max_deg_s=math.degrees(rate_max),
            accel_max_deg_s2=math.degrees(accel_max),
        )  # fmt: skip
        self.dt = float(dt)
        self.limits = None if math.isinf(rate_max) and math.isinf(accel_max) else (
            float(rate_max), float(accel_max)
        )  # fmt: skip
        Ad, Bd = self.prefilter.discretise(self.dt)
        self.matrices = (tuple(tuple(map(float, row)) for row in Ad), tuple(map(float, Bd)))
        self.reset(psi0)

    @classmethod
    def from_prefilter(cls, prefilter: Prefilter, dt: float, psi0: float = 0.0) -> ReferenceModel:
        """The model of a ``[simulation.prefilter]`` section at step ``dt`` (s), its
        rate and acceleration limits included."""
        limits = prefilter.limits or (math.inf, math.inf)
        return cls(prefilter.omega, prefilter.zeta, dt, psi0, rate_max=limits[0],
                   accel_max=limits[1])  # fmt: skip

    def reset(self, psi0: float = 0.0) -> None:
        """At rest on heading ``psi0`` (rad), which is also the last good command."""
        require_real("ReferenceModel", "psi0", psi0, -ANGLE_MAX, ANGLE_MAX)  # step()'s range
        self._x: tuple[float, float, float] = (float(psi0), 0.0, 0.0)
        self._command = float(psi0)
        self.fault = False

    def get_state(self) -> Reference:
        """The reference the next :meth:`step` returns (psi_d, psi_d_dot, psi_d_ddot)."""
        return Reference(*self._x)

    def set_state(self, state: Reference) -> None:
        """Continue from ``state`` (three finite numbers: rad, rad/s, rad/s^2)."""
        values = tuple(state)
        if len(values) != 3:
            raise ConfigError(f"ReferenceModel.set_state takes 3 values, got {len(values)}")
        for name, value in zip(Reference._fields, values, strict=True):
            require_finite("ReferenceModel.set_state", name, value)
        psi_d, psi_d_dot, psi_d_ddot = (float(v) for v in values)
        self._x = (psi_d, psi_d_dot, psi_d_ddot)

    def step(self, psi_cmd: float, *, dt: float | None = None) -> Reference:
        """The reference at this sample, then one step towards the command ``psi_cmd`` (rad).

        A bad command (NaN, infinite, beyond the heading range) is replaced by the
        last good one and sets :attr:`fault` (until the next good command).

        Raises
        ------
        ConfigError
            ``psi_cmd`` not one real number, or ``dt`` given and not this model's step.
        """
        value = real_number("ReferenceModel.step", "psi_cmd", psi_cmd, "rad")
        check_period("ReferenceModel.step", dt, self.dt)
        self.fault = not usable_command(value)
        if not self.fault:
            self._command = value
        out = self.get_state()
        self._x = prefilter_step(*self.matrices, self._x, self._command, self.limits)
        return out
