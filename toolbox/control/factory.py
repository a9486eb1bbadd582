"""Build a controller law and its gain vector from the ``[controller]`` settings."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from toolbox.config_io import require
from toolbox.control.base import Array, HeadingLaw, NominalModel
from toolbox.control.fosmc import DEFAULT_SWITCHING, FirstOrderSMC
from toolbox.control.pid import PID
from toolbox.control.settings import CONTROLLERS, ControllerSettings
from toolbox.control.sosmc import SuperTwisting
from toolbox.errors import ConfigError
from toolbox.plant.model import SwayYawModel
from toolbox.plant.parameters import LINEAR_PARTS


def make_law(s: ControllerSettings, model: SwayYawModel, kind: str | None = None) -> HeadingLaw:
    """The law named ``kind`` (default ``s.kind``), nominal model from the linearisation.

    ``model`` is the controller's model of the plant at the measured speed (the
    nominal coefficients); a speed-scheduled law also gets ``C3h_design``, the same model's
    rudder effectiveness at ``s.design_speed``.
    """
    kind = kind or s.kind
    if not model.paper_form.C3 > 0:  # every law's sign convention; the nominal models' too
        raise ConfigError(
            f"coefficients '{model.coefficients.name}' at U = {model.speed:g} m/s: the "
            f"rudder's yaw gain C3 = {model.paper_form.C3:.4g} must be > 0 (a positive rudder "
            "turns the vehicle to positive yaw; check the signs of Nuu_delta and Yuu_delta)"
        )
    nominal = NominalModel.from_paper_form(model.paper_form, s.nominal_scale)  # type: ignore[arg-type]
    schedule = s.schedule(kind)
    return build_law(
        kind,
        nominal,
        model.delta_max,
        1.0 / s.rate_hz,
        use_beta=s.use_beta,
        anti_windup=s.anti_windup,
        discretisation=s.sosmc.discretisation,
        switching=s.fosmc.switching,
        schedule=schedule,
        feedforward=s.pid.feedforward,
        design_C3h=design_rudder_gain(s, model) if schedule == "speed" else None,
    )


def design_rudder_gain(s: ControllerSettings, model: SwayYawModel) -> float:
    """``C3h_design``: the nominal rudder effectiveness at ``s.design_speed`` (1/s^2), from the
    same coefficients and ``nominal_scale`` as the model at the measured speed."""
    at_design = replace(model, speed=s.design_speed)
    return NominalModel.from_paper_form(at_design.paper_form, s.nominal_scale).C3h  # type: ignore[arg-type]


def speed_parts(s: ControllerSettings, model: SwayYawModel) -> tuple[float, float] | None:
    """``(C1h_c 1/s, C2h_c 1/s^2)``: the parts of the nominal ``C1h`` independent of the
    speed and of ``C2h`` proportional to it, at ``model.speed`` (times ``nominal_scale``),
    so that the model follows the measured speed as the linearisation does
    (:func:`toolbox.control.nominal.scaled`); ``None`` for a hull whose linear damping is
    all proportional to U (the built-in sets: then ``C1h ~ U``, ``C2h ~ U^2`` exactly).

    They are the model's ``C1``, ``C2`` less those of the same hull without its
    speed-independent damping terms (``Yv``, ``Yr``, ``Nv``, ``Nr``).
    """
    c = model.coefficients
    fixed: dict[str, Any] = {
        name: 0.0 for name in LINEAR_PARTS.values() if getattr(c, name, 0.0) != 0.0
    }
    if not fixed:
        return None
    full = model.paper_form
    proportional = replace(model, coefficients=replace(c, **fixed)).paper_form
    scale = s.nominal_scale
    return (full.C1 - proportional.C1) * scale[0], (full.C2 - proportional.C2) * scale[1]


def build_law(
    kind: str,
    nominal: NominalModel | None,
    delta_max: float,
    dt: float,
    *,
    use_beta: bool = True,
    anti_windup: bool = True,
    discretisation: str = "explicit",
    switching: str = DEFAULT_SWITCHING,
    schedule: str = "none",
    feedforward: str = "none",
    design_C3h: float | None = None,
) -> HeadingLaw:
    """The law named ``kind`` from its settings.

    ``nominal`` is needed by ``sosmc`` and ``fosmc``, and by ``pid`` when it is
    scheduled or fed forward (the plain PID ignores it); ``delta_max`` (rad) is the
    rudder limit the anti-windup knows, ``dt`` the sample period (s).
    ``discretisation`` applies to ``sosmc``, ``switching`` to ``fosmc``, ``schedule``
    (with ``design_C3h``, 1/s^2) to ``fosmc`` and ``pid``, ``feedforward`` to ``pid``.
    """
    require(kind in CONTROLLERS, "controller", kind, ", ".join(CONTROLLERS))
    if kind == "pid":
        if schedule == "none" and feedforward == "none":
            return PID(delta_max, dt, anti_windup)  # the plain PID reads no model
        if nominal is None:
            raise ConfigError(
                "controller pid: the speed schedule and the feed-forward need a nominal model "
                "(C1, C2, C3)"
            )
        return PID(delta_max, dt, anti_windup, nominal, use_beta, schedule, feedforward, design_C3h)
    if nominal is None:
        raise ConfigError(f"controller {kind} needs a nominal model (C1, C2, C3)")
    if kind == "sosmc":
        return SuperTwisting(nominal, delta_max, dt, use_beta, anti_windup, discretisation)
    return FirstOrderSMC(nominal, delta_max, dt, use_beta, switching, schedule, design_C3h)


def default_gains(s: ControllerSettings, kind: str | None = None) -> Array:
    """The configured gains of law ``kind`` as a vector in the law's ``gain_names`` order."""
    return s.gain_vector(kind)
