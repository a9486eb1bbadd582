"""Build a controller law and its gain vector from the ``[controller]`` settings."""

from __future__ import annotations

from toolbox.config_io import require
from toolbox.control.base import Array, HeadingLaw, NominalModel
from toolbox.control.fosmc import DEFAULT_SWITCHING, FirstOrderSMC
from toolbox.control.pid import PID
from toolbox.control.settings import CONTROLLERS, ControllerSettings
from toolbox.control.sosmc import SuperTwisting
from toolbox.errors import ConfigError
from toolbox.plant.model import SwayYawModel


def make_law(s: ControllerSettings, model: SwayYawModel, kind: str | None = None) -> HeadingLaw:
    """The law named ``kind`` (default ``s.kind``), nominal model from the linearisation."""
    kind = kind or s.kind
    if not model.paper_form.C3 > 0:  # every law's sign convention; the nominal models' too
        raise ConfigError(
            f"coefficients '{model.coefficients.name}' at U = {model.speed:g} m/s: the "
            f"rudder's yaw gain C3 = {model.paper_form.C3:.4g} must be > 0 (a positive rudder "
            "turns the vehicle to positive yaw; check the signs of Nuu_delta and Yuu_delta)"
        )
    nominal = NominalModel.from_paper_form(model.paper_form, s.nominal_scale)  # type: ignore[arg-type]
    return build_law(
        kind,
        nominal,
        model.delta_max,
        1.0 / s.rate_hz,
        use_beta=s.use_beta,
        anti_windup=s.anti_windup,
        discretisation=s.sosmc.discretisation,
        switching=s.fosmc.switching,
    )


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
) -> HeadingLaw:
    """The law named ``kind`` from its settings.

    ``nominal`` is needed by ``sosmc`` and ``fosmc`` (PID has none); ``delta_max``
    (rad) is the rudder limit the anti-windup knows, ``dt`` the sample period (s).
    ``discretisation`` applies to ``sosmc``, ``switching`` to ``fosmc``.
    """
    require(kind in CONTROLLERS, "controller", kind, ", ".join(CONTROLLERS))
    if kind == "pid":
        return PID(delta_max, dt, anti_windup)
    if nominal is None:
        raise ConfigError(f"controller {kind} needs a nominal model (C1, C2, C3)")
    if kind == "sosmc":
        return SuperTwisting(nominal, delta_max, dt, use_beta, anti_windup, discretisation)
    return FirstOrderSMC(nominal, delta_max, dt, use_beta, switching)


def default_gains(s: ControllerSettings, kind: str | None = None) -> Array:
    """The configured gains of law ``kind`` as a vector in the law's ``gain_names`` order."""
    return s.gain_vector(kind)
