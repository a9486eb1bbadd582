"""The result of ``identify``: what ``--json`` prints and what the vehicle file holds."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

from toolbox.identification.family import (
    DIMENSIONAL,
    SERVO,
    UNITS,
    Structure,
    to_coefficients,
)
from toolbox.identification.settings import IdentificationSettings
from toolbox.identification.stats import Estimates
from toolbox.identification.vehicle import VehicleModel


@dataclass(frozen=True)
class ServoReport:
    """The servo's rate limit: identified or given, and why.

    Attributes
    ----------
    rate_max : float
        Rate limit used, rad/s (``inf`` = none).
    identified : bool
        True when the data determine it.
    peak_rate : float
        Fastest servo motion the commands ask for (model without a limit), rad/s.
    why : str
        The test's verdict in words.
    gain : float
        Drop of the rudder channel's cost with the limit, in residual variances.
    """

    rate_max: float
    identified: bool
    peak_rate: float
    why: str
    gain: float


def _normalised_names(structure: Structure) -> tuple[str, ...]:
    return structure.hull_parameters


@dataclass(frozen=True)
class IdentificationResult:
    """Everything ``identify`` found (see :meth:`to_dict` for the JSON layout)."""

    trials: tuple[dict[str, Any], ...]
    settings: IdentificationSettings
    sigma: tuple[float, ...]
    sigma_estimated: tuple[float, ...]
    structure: Structure
    candidates: tuple[Any, ...]
    why: str
    values: dict[str, float]
    estimates: Estimates
    servo: ServoReport
    delta_max: float
    speed_range: tuple[float, float]
    fits: dict[str, Any]
    residuals: dict[str, Any]
    cost: float
    samples: int
    timings: dict[str, float] = field(default_factory=dict)

    def vehicle(self, name: str = "identified", description: str = "") -> VehicleModel:
        """The :class:`VehicleModel` to write with ``--out``."""
        mass = self.settings.mass
        theta = {n: self.values[n] for n in self.structure.hull_parameters}
        text = description or (
            f"identified by sosmc identify ({self.structure.name} structure) from "
            f"{len(self.trials)} trials at {self.speed_range[0]:.3g}-{self.speed_range[1]:.3g} m/s"
        )
        coef = to_coefficients(theta, mass, name, text)
        box: dict[str, tuple[float, float]] = {}
        for n in self.structure.hull_parameters:
            lo, hi = self.estimates.interval(n)
            term = n[1:]
            y_name, n_name = DIMENSIONAL[term]
            inertia = mass.sway_inertia if n[0] == "y" else mass.yaw_inertia
            sign = -1.0 if term == "Ud" else 1.0
            offset = mass.m if (term == "Ur" and n[0] == "y") else 0.0
            ends = sorted((sign * inertia * lo + offset, sign * inertia * hi + offset))
            box[y_name if n[0] == "y" else n_name] = (ends[0], ends[1])
        lo_t, hi_t = self.estimates.interval("T_delta")
        return VehicleModel(
            coefficients=coef,
            rudder_time_constant=self.values["T_delta"],
            rudder_rate_max=self.servo.rate_max,
            rudder_max=self.delta_max,
            speed_range=self.speed_range,
            structure=self.structure.name,
            terms=self.structure.terms,
            given=self.given(),
            normalised={n: self.values[n] for n in self.structure.hull_parameters},
            normalised_box={n: self.estimates.interval(n) for n in self.structure.hull_parameters},
            coefficient_box=box,
            servo_box={"T_delta": (max(lo_t, 1e-4), hi_t)},
            level=self.settings.level,
            trials=tuple(str(t["name"]) for t in self.trials),
        )

    def given(self) -> tuple[str, ...]:
        """What the data do not determine and was given."""
        out = ["m", "Izz", "Yvdot", "Nrdot", "rudder_max"]
        if not self.servo.identified:
            out.append("rudder_rate_max")
        return tuple(out)

    def to_dict(self) -> dict[str, Any]:
        """What ``sosmc identify --json`` prints."""
        est = self.estimates.to_dict()
        for name, entry in est["parameters"].items():
            if name in SERVO:
                entry["unit"] = "s" if name == "T_delta" else "rad/s"
            else:
                entry["unit"] = UNITS[name[1:]][0 if name[0] == "y" else 1]
        vehicle = self.vehicle()
        return {
            "structure": self.structure.name,
            "terms": list(self.structure.terms),
            "why": self.why,
            "candidates": [c.to_dict() for c in self.candidates],
            "trials": list(self.trials),
            "speed_range_m_s": list(self.speed_range),
            "noise_sigma": dict(zip(("v", "r", "psi", "delta"), self.sigma, strict=True)),
            "noise_sigma_estimated": dict(
                zip(("v", "r", "psi", "delta"), self.sigma_estimated, strict=True)
            ),
            "signals": list(self.settings.signals),
            "estimates": est,
            "servo": {
                "time_constant_s": self.values["T_delta"],
                "time_constant_interval_s": list(self.estimates.interval("T_delta")),
                "rate_max_deg_s": math.degrees(self.servo.rate_max),
                "rate_limit_identified": self.servo.identified,
                "peak_commanded_rate_deg_s": math.degrees(self.servo.peak_rate),
                "rate_limit": self.servo.why,
                "rudder_max_deg": math.degrees(self.delta_max),
            },
            "given": {
                "names": list(self.given()),
                "mass": asdict(self.settings.mass),
                "why": (
                    "trials determine accelerations: the mass-normalised terms; the mass "
                    "properties only scale them into forces and moments"
                ),
            },
            "coefficients": vehicle.coefficient_dict(),
            "uncertainty": vehicle.uncertainty_dict(),
            "fits": self.fits,
            "residuals": self.residuals,
            "cost": self.cost,
            "residual_count": self.samples,
            "timings": self.timings,
        }
