"""One vehicle's heading controller, for use inside any simulation loop or on a vehicle.

:class:`HeadingController` wraps a batch law (:mod:`toolbox.control.base`) for a
single vehicle sampled every ``dt`` seconds::

    ctrl = HeadingController.from_config(cfg, gains)      # exactly what simulate runs
    delta = ctrl.step(psi, r, beta, psi_d, psi_d_dot, psi_d_ddot, speed=U)   # rad in, rad out
    ctrl.command.raw, ctrl.command.limited, ctrl.command.held

One sample is :func:`toolbox.control.sample.controller_sample` (the nominal model
scaled to the measured speed, the law, the actuator's command-side limits), the
same code the exported C is generated from. A sample whose inputs are NaN,
infinite or out of range (:data:`~toolbox.control.sample.INPUT_RANGES`) is
*held*: the output is the previous one, the law's state does not move, and
:attr:`HeadingController.fault` names the culprit; the output is never NaN and
no later sample is affected. A wrong *type* (a string, an array) is refused
with a :class:`~toolbox.errors.ConfigError`. The controller knows its sample
period and refuses a call made with another one; its state is a frozen
:class:`ControllerState` (:meth:`~HeadingController.get_state`,
:meth:`~HeadingController.set_state`). Driven by the toolbox's own plant it
reproduces :func:`toolbox.sim.closed_loop.simulate` step for step
(``docs/step_api.md``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from numpy.typing import ArrayLike

from toolbox.config_io import require_finite, require_real
from toolbox.control.arguments import (
    PERIOD_RTOL,
    check_options,
    check_period,
    describe,
    one_row,
    optional_instance,
    real_number,
)
from toolbox.control.base import HeadingLaw, Reference
from toolbox.control.controller_state import Command, ControllerState, checked_state
from toolbox.control.factory import build_law
from toolbox.control.gains import gains_to_dict
from toolbox.control.nominal import nominal_for
from toolbox.control.sample import (
    INPUT_UNITS,
    INPUTS,
    SPEED_RANGE,
    bad_inputs,
    controller_sample,
    inputs_read,
    usable_command,
)
from toolbox.control.settings import PERIOD_RANGE
from toolbox.errors import ConfigError
from toolbox.ops.numeric import SCALAR
from toolbox.plant.actuator import DELTA_MAX, Actuator

if TYPE_CHECKING:
    from toolbox.config import Config
    from toolbox.sim.reference_model import ReferenceModel

#: Fault name of a sample whose law returned a non-finite command or state.
LAW_FAULT = "law"


class HeadingController:
    """One vehicle's controller: ``step(...)`` once per sample period ``dt``.

    Parameters
    ----------
    law : HeadingLaw
        Any law (super-twisting explicit or implicit, first-order SMC, PID); its
        ``dt`` (s) is the controller's sample period.
    gains : array_like of shape (G,) or (1, G), or mapping
        One set of gains in ``law.gain_names`` order, or by name; each in its
        range (:func:`~toolbox.control.gains.gain_range`: ``[1e-6, 1e6]`` for a gain
        that must be positive, ``[0, 1e6]`` for one that may be 0).
    actuator : Actuator, optional
        The fin (:mod:`toolbox.plant.actuator`): its command-side limits (position,
        optional command rate) are applied to the output; its servo side is the
        plant's. Default none: the raw command (the toolbox's plant saturates it).
    nominal_speed : float, optional
        The surge speed (m/s) the law's nominal model was built for: ``step(...,
        speed=U)`` then scales it to ``U`` (``C1h ~ U``, ``C2h, C3h ~ U^2``).
    reference : ReferenceModel, optional
        The prefilter :meth:`reference` steps; default none (the command passes).
    speed_parts : pair of float, optional
        ``(C1h_c 1/s, C2h_c 1/s^2)``: the parts of the model's ``C1h`` independent of
        the speed and of its ``C2h`` proportional to it, for a hull with
        speed-independent damping (:mod:`toolbox.control.nominal`); needs
        ``nominal_speed``. Default (or both 0): the plain scaling above.

    Raises
    ------
    ConfigError
        Bad gains (not numbers, a batch, out of range), a bad sample period, speed
        or argument type.
    """

    def __init__(
        self,
        law: HeadingLaw,
        gains: ArrayLike | Mapping[str, float],
        actuator: Actuator | None = None,
        *,
        nominal_speed: float | None = None,
        reference: ReferenceModel | None = None,
        speed_parts: tuple[float, float] | None = None,
    ) -> None:
        from toolbox.sim.reference_model import ReferenceModel

        if not all(hasattr(law, a) for a in ("control", "check_gains", "gain_names", "n_states")):
            raise ConfigError(
                f"HeadingController: law = {describe(law)} must be a heading law "
                "(toolbox.control's sosmc, fosmc or pid; or use from_config or from_nominal)"
            )
        require_real("HeadingController", "dt", getattr(law, "dt", None), *PERIOD_RANGE)
        self.actuator = optional_instance("HeadingController", "actuator", actuator, Actuator)
        self.reference_model = optional_instance(
            "HeadingController", "reference", reference, ReferenceModel
        )
        if reference is not None and not math.isclose(reference.dt, law.dt, rel_tol=PERIOD_RTOL):
            raise ConfigError(
                f"HeadingController: reference runs at dt = {reference.dt!r} s, the law at "
                f"dt = {law.dt!r} s: build the ReferenceModel at the law's period"
            )
        if nominal_speed is not None:
            require_real("HeadingController", "nominal_speed", nominal_speed, *SPEED_RANGE)
            nominal_speed = float(nominal_speed)
        self.law = law
        self.nominal_speed = nominal_speed
        self.speed_parts = _speed_parts(speed_parts, nominal_speed)
        self._gains = one_row(law, gains, "HeadingController")
        self._columns = [float(g) for g in self._gains[0]]
        self.reads = _reads(law, self.actuator, nominal_speed is not None)
        self.reset()

    @classmethod
    def from_nominal(
        cls,
        kind: str,
        gains: ArrayLike | Mapping[str, float],
        *,
        dt: float,
        delta_max: float | None = None,
        actuator: Actuator | None = None,
        C1: float | None = None,
        C2: float | None = None,
        C3: float | None = None,
        K: float | None = None,
        T: float | None = None,
        measured_at: float | None = None,
        speed: float | None = None,
        use_beta: bool = True,
        anti_windup: bool = True,
        discretisation: str | None = None,
        switching: str | None = None,
    ) -> HeadingController:
        """A controller built from a nominal model given directly (no plant model needed).

        Parameters
        ----------
        kind : {"sosmc", "fosmc", "pid"}
            The law.
        gains : array_like or mapping
            As for the constructor.
        dt : float
            Sample period, s.
        delta_max : float, optional
            Rudder limit the anti-windup knows, rad; default ``actuator.delta_max``.
        actuator : Actuator, optional
            The fin, as for the constructor.
        C1, C2, C3, K, T, measured_at, speed : float, optional
            The nominal model (:func:`toolbox.control.nominal.nominal_model`): C1 1/s,
            C2 1/s^2, C3 1/s^2, or Nomoto K 1/s and T s; speeds m/s. PID takes none.
            The model measured at ``measured_at`` is scaled to ``speed`` (default: not
            scaled), which becomes the controller's ``nominal_speed``: ``step(...,
            speed=U)`` scales it on to the measured ``U``.
        use_beta, anti_windup, discretisation, switching
            The law's options: ``discretisation`` (sosmc only, default
            ``"explicit"``) and ``switching`` (fosmc only, default ``"sat"``) are
            refused when given to another law.
        """
        require_real("from_nominal", "dt", dt, *PERIOD_RANGE)
        optional_instance("from_nominal", "actuator", actuator, Actuator)
        model = {"C1": C1, "C2": C2, "C3": C3, "K": K, "T": T}
        at = speed if speed is not None or measured_at is None else measured_at
        nominal = nominal_for(kind, model, measured_at, at)  # checks kind first
        discretisation, switching = check_options(
            kind, use_beta, anti_windup, discretisation, switching
        )
        if delta_max is None:
            if actuator is None:
                raise ConfigError("from_nominal: give delta_max (rad) or an actuator")
            delta_max = actuator.delta_max
        require_real("from_nominal", "delta_max", delta_max, 0.0, DELTA_MAX, open_low=True)
        law = build_law(
            kind, nominal, delta_max, dt, use_beta=use_beta, anti_windup=anti_windup,
            discretisation=discretisation, switching=switching,
        )  # fmt: skip
        return cls(law, gains, actuator, nominal_speed=None if nominal is None else at)

    @classmethod
    def from_config(
        cls, cfg: Config, gains: ArrayLike | Mapping[str, float] | None = None,
        controller: str | None = None,
    ) -> HeadingController:  # fmt: skip
        """Exactly the controller ``cfg`` simulates (:meth:`toolbox.sim.design.Design.controller`).

        ``gains`` default to the configured ones, ``controller`` to ``[controller] kind``.
        """
        from toolbox.sim.design import Design

        return Design.from_config(cfg, gains, controller).controller()

    @classmethod
    def from_run(cls, run: str | Path, logs: str | Path = "logs") -> HeadingController:
        """Exactly the controller a recorded ``tune`` or ``simulate`` run used.

        ``run`` is a run id, a unique prefix, ``latest`` or a run folder under ``logs``.
        """
        from toolbox.sim.design import Design

        return Design.from_run(run, logs).controller()

    @property
    def dt(self) -> float:
        """Sample period, s."""
        return float(self.law.dt)

    @property
    def gains(self) -> dict[str, float]:
        """The gains by name."""
        return gains_to_dict(self.law, self._gains[0])

    @property
    def fault(self) -> tuple[str, ...]:
        """What made the last :meth:`step` (input names, or ``"law"``) or :meth:`reference`
        (``"psi_cmd"``) hold; empty when both computed."""
        held_ref = self.reference_model is not None and self.reference_model.fault
        return self._fault + (("psi_cmd",) if held_ref or self._ref_fault else ())

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Zero the internal state: integrators, previous output, clock and faults
        (and the reference model's, at rest on heading 0)."""
        self._z: tuple[float, ...] = (0.0,) * self.law.n_states
        self._previous = 0.0
        self._time: float | None = None
        self._fault: tuple[str, ...] = ()
        self._ref_fault = False
        self._ref_command = 0.0
        self.faults = 0
        self.command = Command(0.0, 0.0)
        self.last: dict[str, float] = {}
        if self.reference_model is not None:
            self.reference_model.reset()

    def get_state(self) -> ControllerState:
        """A snapshot of the internal state (restore it with :meth:`set_state`)."""
        return ControllerState(self._z, self._previous, self._time)

    def set_state(self, state: ControllerState) -> None:
        """Continue from ``state`` (e.g. a snapshot of this or another controller).

        Raises
        ------
        ConfigError
            Not a :class:`ControllerState`, the wrong number of integrators for this
            law, or a value that is not finite.
        """
        z, self._previous, self._time = checked_state(state, self.law)
        self._z = tuple(float(v) for v in z[0])

    # ------------------------------------------------------------------ step
    def step(
        self,
        psi: float,
        r: float,
        beta: float,
        psi_d: float,
        psi_d_dot: float = 0.0,
        psi_d_ddot: float = 0.0,
        *,
        speed: float | None = None,
        dt: float | None = None,
        t: float | None = None,
    ) -> float:
        """The rudder command for one sample, rad (after the actuator, if any).

        Parameters
        ----------
        psi, r, beta : float
            Measured heading (rad), yaw rate (rad/s) and sideslip (rad).
        psi_d, psi_d_dot, psi_d_ddot : float
            Reference heading (rad) and its derivatives (rad/s, rad/s^2), e.g.
            from :meth:`reference`.
        speed : float, optional
            Measured surge speed, m/s: the nominal model is scaled to it from
            :attr:`nominal_speed` (default: used as built).
        dt : float, optional
            The caller's sample period, s; refused unless it is the controller's.
        t : float, optional
            The caller's time stamp, s; refused unless it is one period after the last.

        Returns
        -------
        float
            The command, rad; the previous one if this sample is bad (see :attr:`fault`).

        Raises
        ------
        ConfigError
            An argument that is not one real number, a speed for a controller without
            a nominal speed, or a period (``dt`` or between time stamps) other than :attr:`dt`.
        """
        values = self._values((psi, r, beta, psi_d, psi_d_dot, psi_d_ddot), speed)
        self._check_period(dt, t)
        self._fault = bad_inputs(values, self.reads)
        if not self._fault:
            self._compute(values)
        if self._fault:
            self.faults += 1
            self.command = Command(self.command.raw, self._previous, True)
        return self._previous

    def _values(self, given: tuple[Any, ...], speed: Any) -> list[float]:
        """The seven inputs as floats (unread ones zero), or a one-line error."""
        named = zip(INPUTS[:6], given, INPUT_UNITS[:6], strict=True)
        values = [real_number("step", name, v, unit) for name, v, unit in named]
        if speed is not None and self.nominal_speed is None:
            raise ConfigError(
                "step: speed given, but this controller has no nominal_speed to scale its "
                "nominal model from (build it with from_config or nominal_speed=...)"
            )
        if speed is None:
            values.append(1.0 if self.nominal_speed is None else self.nominal_speed)
        else:
            values.append(real_number("step", "speed", speed, "m/s"))
        return [v if read else 0.0 for v, read in zip(values, self.reads, strict=True)]

    def _compute(self, values: list[float]) -> None:
        """One sample of the law (:func:`controller_sample` on floats); a sample whose
        result is not finite (or whose arithmetic fails) holds instead."""
        z0 = self._z[0] if self.law.n_states else None
        try:
            out, raw, z_next, aux = controller_sample(
                self.law, self._columns, z0, self._previous, values,
                self.nominal_speed, self.actuator, SCALAR, self.speed_parts,
            )  # fmt: skip
        except (ArithmeticError, ValueError):
            out = raw = math.nan
        state = () if z0 is None else (float(z_next),)
        result = (float(out), float(raw), *state)
        if not all(math.isfinite(v) for v in result):
            self._fault = (LAW_FAULT,)
            return
        self._previous = result[0]
        self._z = state
        self.command = Command(result[1], result[0])
        self.last = {k: float(v) for k, v in aux.items()}

    def _check_period(self, dt: float | None, t: float | None) -> None:
        """Refuse another period; advance the clock."""
        check_period("step", dt, self.dt)
        if t is None:
            self._time = None if self._time is None else self._time + self.dt
            return
        require_finite("step", "t", t)
        if self._time is not None and not math.isclose(
            t - self._time, self.dt, rel_tol=PERIOD_RTOL
        ):
            raise ConfigError(
                f"step: t = {t!r} s is {t - self._time!r} s after the last sample, "
                f"but this controller runs at dt = {self.dt!r} s"
            )
        self._time = float(t)

    # ------------------------------------------------------------------ reference
    def reset_reference(self, psi0: float) -> None:
        """The reference at rest on heading ``psi0`` (rad), which is also the last good
        command (the exported C's ``<prefix>_reference_reset``)."""
        require_finite("reset_reference", "psi0", psi0)
        if self.reference_model is not None:
            self.reference_model.reset(psi0)
        self._ref_command = float(psi0)
        self._ref_fault = False

    def reference(self, psi_cmd: float) -> Reference:
        """The reference of this sample for the heading command ``psi_cmd`` (rad).

        With a reference model, its output (then it advances one period); without,
        ``(psi_cmd, 0, 0)``. A NaN, infinite or out-of-range command is replaced by
        the last good one (:attr:`fault` says ``"psi_cmd"``).
        """
        if self.reference_model is not None:
            return self.reference_model.step(psi_cmd)
        value = real_number("reference", "psi_cmd", psi_cmd, "rad")
        self._ref_fault = not usable_command(value)
        if not self._ref_fault:
            self._ref_command = value
        return Reference(self._ref_command, 0.0, 0.0)


def _speed_parts(
    parts: tuple[float, float] | None, nominal_speed: float | None
) -> tuple[float, float] | None:
    """``parts`` as two finite floats, ``None`` when absent or both 0 (a one-line error
    for anything else, or for parts without a ``nominal_speed``)."""
    if parts is None:
        return None
    ok = isinstance(parts, (tuple, list)) and len(parts) == 2
    values = [real_number("HeadingController", "speed_parts", v, "1/s, 1/s^2") for v in
              (parts if ok else ())]  # fmt: skip
    if not ok or not all(math.isfinite(v) for v in values):
        raise ConfigError(
            f"HeadingController: speed_parts = {describe(parts)} must be two finite numbers "
            "(C1h_c 1/s, C2h_c 1/s^2)"
        )
    if nominal_speed is None and any(values):
        raise ConfigError("HeadingController: speed_parts need a nominal_speed to scale from")
    return None if not any(values) else (values[0], values[1])


def _reads(law: HeadingLaw, actuator: Actuator | None, scaled: bool) -> tuple[bool, ...]:
    """:func:`inputs_read`, cached when the law can be hashed (floats in its fields)."""
    try:
        hash((law, actuator))
    except TypeError:
        return inputs_read.__wrapped__(law, actuator, scaled)
    return inputs_read(law, actuator, scaled)  # type: ignore[arg-type]
