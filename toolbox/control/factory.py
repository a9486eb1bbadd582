"""Build a controller law and its gain vector from the ``[controller]`` settings."""

from __future__ import annotations

from toolbox.control.base import Array, HeadingLaw, NominalModel
from toolbox.control.fosmc import FirstOrderSMC
from toolbox.control.pid import PID
from toolbox.control.settings import ControllerSettings
from toolbox.control.sosmc import SuperTwisting
from toolbox.plant.model import SwayYawModel


def make_law(s: ControllerSettings, model: SwayYawModel, kind: str | None = None) -> HeadingLaw:
    """The law named ``kind`` (default ``s.kind``), nominal model from the linearisation."""
    kind = kind or s.kind
    dt = 1.0 / s.rate_hz
    nominal = NominalModel.from_paper_form(model.paper_form, s.nominal_scale)  # type: ignore[arg-type]
    if kind == "sosmc":
        return SuperTwisting(
            nominal, model.delta_max, dt, s.use_beta, s.anti_windup, s.sosmc.discretisation
        )
    if kind == "fosmc":
        return FirstOrderSMC(nominal, model.delta_max, dt, s.use_beta, s.fosmc.switching)
    return PID(model.delta_max, dt, s.anti_windup)


def default_gains(s: ControllerSettings, kind: str | None = None) -> Array:
    """The configured gains of law ``kind`` as a vector in the law's ``gain_names`` order."""
    return s.gain_vector(kind)
