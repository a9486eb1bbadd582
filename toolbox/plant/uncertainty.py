"""The set of plants a design must work on: ranges of the uncertain parameters.

One definition serves two uses: drawing an ensemble of plants (robust tuning,
out-of-sample scores; :meth:`PlantUncertainty.draw`) and bounding every plant of
the box at once (interval certificates of the eq. 15 conditions;
:meth:`PlantUncertainty.coefficient_ranges`). It is the ``[uncertainty]``
section of a config file.

The ranges act on the true plant only; a controller keeps its nominal model.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from toolbox.config_io import require, require_interval
from toolbox.plant.coefficients import Coefficients
from toolbox.plant.params import SPEED_MAX, SPEED_MIN

#: Coefficients never perturbed: rigid-body mass and inertia (known by weighing).
RIGID: tuple[str, ...] = ("m", "Izz")
#: Coefficients of the rudder force and moment, scaled together by ``rudder_scale``.
RUDDER: tuple[str, ...] = ("Yuu_delta", "Nuu_delta")
#: Hydrodynamic coefficients scaled one by one by ``coef_scale`` (added mass included).
HYDRO: tuple[str, ...] = tuple(
    f.name for f in fields(Coefficients) if f.name not in ("name", "description", *RIGID, *RUDDER)
)


@dataclass(frozen=True)
class PlantUncertainty:
    """Ranges of the uncertain plant parameters (each a closed interval ``(low, high)``).

    Attributes
    ----------
    coef_scale : tuple of float
        Factor on each hydrodynamic coefficient of :data:`HYDRO`, drawn
        independently per coefficient (default 0.7 to 1.3).
    rudder_scale : tuple of float
        Factor on the rudder effectiveness (``Yuu_delta`` and ``Nuu_delta``
        together; default 0.5 to 1.5).
    speed_range : tuple of float
        Surge speed U, m/s (default 1 to 2). The controller measures the speed,
        so its nominal model follows it.
    disturbance_scale : tuple of float
        Factor on the amplitude of the yaw disturbance (default 0 to 2).
    """

    coef_scale: tuple[float, ...] = (0.7, 1.3)
    rudder_scale: tuple[float, ...] = (0.5, 1.5)
    speed_range: tuple[float, ...] = (1.0, 2.0)
    disturbance_scale: tuple[float, ...] = (0.0, 2.0)

    def __post_init__(self) -> None:
        for name in ("coef_scale", "rudder_scale", "speed_range"):
            require_interval(f"uncertainty.{name}", getattr(self, name), strict=True)
        require_interval("uncertainty.disturbance_scale", self.disturbance_scale, strict=False)
        require(
            self.speed_range[0] >= SPEED_MIN and self.speed_range[1] <= SPEED_MAX,
            "uncertainty.speed_range",
            list(self.speed_range),
            f"speeds in [{SPEED_MIN:g}, {SPEED_MAX:g}] m/s, plant.speed's range",
        )

    @property
    def is_nominal(self) -> bool:
        """True when every range is a single point at the nominal value (1 or no spread)."""
        return all(r[0] == r[1] for r in (self.coef_scale, self.rudder_scale, self.speed_range))

    def draw(self, coefficients: Coefficients, rng: np.random.Generator) -> PlantDraw:
        """One plant of the box, drawn uniformly.

        Draw order (fixed, for reproducibility): speed, disturbance factor, the
        :data:`HYDRO` factors in field order, the rudder factor.
        """
        speed = float(rng.uniform(*self.speed_range))
        scale = float(rng.uniform(*self.disturbance_scale))
        hydro = rng.uniform(*self.coef_scale, len(HYDRO))
        rudder = float(rng.uniform(*self.rudder_scale))
        factors = dict(zip(HYDRO, hydro.tolist(), strict=True))
        factors.update({name: rudder for name in RUDDER})
        true = replace(
            coefficients, **{k: getattr(coefficients, k) * f for k, f in factors.items()}
        )
        return PlantDraw(true, speed, scale)

    def coefficient_ranges(self, coefficients: Coefficients) -> dict[str, tuple[float, float]]:
        """Closed range ``(low, high)`` of every numeric coefficient over the box.

        Rigid-body values are points; a negative coefficient's range is ordered
        (``low <= high``) whatever the sign of the factor range.
        """
        out: dict[str, tuple[float, float]] = {}
        for f in fields(Coefficients):
            if f.name in ("name", "description"):
                continue
            value = getattr(coefficients, f.name)
            scale = (
                self.rudder_scale
                if f.name in RUDDER
                else self.coef_scale
                if f.name in HYDRO
                else (1.0, 1.0)
            )
            a, b = value * scale[0], value * scale[1]
            out[f.name] = (min(a, b), max(a, b))
        return out


@dataclass(frozen=True)
class PlantDraw:
    """One plant of a :class:`PlantUncertainty` box.

    Attributes
    ----------
    coefficients : Coefficients
        The true plant's coefficients.
    speed : float
        Surge speed, m/s.
    disturbance_scale : float
        Factor on the disturbance amplitude.
    """

    coefficients: Coefficients
    speed: float
    disturbance_scale: float
