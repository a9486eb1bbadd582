"""The set of plants a design must work on: ranges of the uncertain parameters.

One definition serves every use: drawing plants (robust tuning, validation
scores, the certificate, the campaign's robustness Monte Carlo;
:meth:`PlantUncertainty.draw`) and bounding every plant of the box at once
(interval certificates of the eq. 15 conditions;
:meth:`PlantUncertainty.coefficient_ranges`). It is the ``[uncertainty]``
section of a config file (the box a design must work on) and, with the same
keys and checks, the ``[campaign.uncertainty]`` table (the box of the
campaign's robustness study).

The ranges act on the true plant only; a controller keeps its nominal model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import ClassVar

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
#: Values of ``rudder_factor``: one factor for both rudder coefficients, or one each.
RUDDER_FACTORS: tuple[str, ...] = ("shared", "each")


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
    rudder_factor : str
        ``shared`` (default): one factor of ``rudder_scale`` scales ``Yuu_delta``
        and ``Nuu_delta`` together (the rudder's effectiveness); ``each``: each
        of the two has its own factor, drawn after the hydrodynamic ones (the
        campaign's robustness study, in which every coefficient but ``m`` and
        ``Izz`` is scaled independently). The interval certificate bounds one
        rudder factor, so ``[uncertainty]`` itself takes ``shared`` only.
    coefficient_box : tuple of (str, float, float)
        Per-coefficient ranges ``[name, low, high]`` in the coefficient's own
        unit (e.g. an identified vehicle's 95 % intervals; ``--vehicle`` fills
        it). A named coefficient is drawn uniformly in its range instead of
        scaled by ``coef_scale`` or ``rudder_scale``; any numeric coefficient
        of the plant's set may be named (the wider family's terms too), the
        rigid-body ``m`` and ``Izz`` excepted. Default: none.
    """

    coef_scale: tuple[float, ...] = (0.7, 1.3)
    rudder_scale: tuple[float, ...] = (0.5, 1.5)
    speed_range: tuple[float, ...] = (1.0, 2.0)
    disturbance_scale: tuple[float, ...] = (0.0, 2.0)
    rudder_factor: str = "shared"
    coefficient_box: tuple[tuple[str | float, ...], ...] = ()

    #: The section the range checks name (a table elsewhere, e.g. ``[campaign.uncertainty]``,
    #: has its own name put in front by the config loader).
    SECTION: ClassVar[str] = "uncertainty"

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
        require(
            self.rudder_factor in RUDDER_FACTORS,
            "uncertainty.rudder_factor",
            self.rudder_factor,
            " or ".join(RUDDER_FACTORS),
        )
        _check_box(self.coefficient_box)

    @property
    def box(self) -> dict[str, tuple[float, float]]:
        """:attr:`coefficient_box` as ``name -> (low, high)``."""
        return {str(n): (float(lo), float(hi)) for n, lo, hi in self.coefficient_box}

    @property
    def is_nominal(self) -> bool:
        """True when every range is a single point at the nominal value (1 or no spread)."""
        return all(r[0] == r[1] for r in (self.coef_scale, self.rudder_scale, self.speed_range))

    def draw(self, coefficients: Coefficients, rng: np.random.Generator) -> PlantDraw:
        """One plant of the box, drawn uniformly.

        Draw order (fixed, for reproducibility): speed, disturbance factor, the
        :data:`HYDRO` factors in field order, the rudder factor (with
        ``rudder_factor = "each"`` one per :data:`RUDDER` coefficient, in that
        order), then one uniform value per :attr:`coefficient_box` row in its
        order (none without a box, so a config without one draws exactly as
        before). Coefficients of a wider family
        (:class:`~toolbox.plant.coefficients.ExtendedCoefficients`) are scaled by
        none of the factors; a :attr:`coefficient_box` row draws them.

        Raises
        ------
        ConfigError
            A box names a coefficient the plant's set does not have.
        """
        (v_lo, v_hi), (s_lo, s_hi) = self.speed_range, self.disturbance_scale  # (low, high)
        (c_lo, c_hi), (r_lo, r_hi) = self.coef_scale, self.rudder_scale  # by __post_init__
        speed = float(rng.uniform(v_lo, v_hi))
        scale = float(rng.uniform(s_lo, s_hi))
        hydro = rng.uniform(c_lo, c_hi, len(HYDRO))
        if self.rudder_factor == "each":
            rudder = rng.uniform(r_lo, r_hi, len(RUDDER)).tolist()
        else:
            rudder = [float(rng.uniform(r_lo, r_hi))] * len(RUDDER)
        factors = dict(zip(HYDRO, hydro.tolist(), strict=True))
        factors.update(zip(RUDDER, rudder, strict=True))
        values = {k: getattr(coefficients, k) * f for k, f in factors.items()}
        for name, (lo, hi) in self.box.items():
            require(
                hasattr(coefficients, name),
                "uncertainty.coefficient_box",
                name,
                f"coefficients of the plant's set {coefficients.name!r}",
            )
            values[name] = float(rng.uniform(lo, hi))
        return PlantDraw(replace(coefficients, **values), speed, scale)

    def coefficient_ranges(self, coefficients: Coefficients) -> dict[str, tuple[float, float]]:
        """Closed range ``(low, high)`` of every numeric coefficient over the box.

        Rigid-body values are points; a negative coefficient's range is ordered
        (``low <= high``) whatever the sign of the factor range; a coefficient of
        :attr:`coefficient_box` has its range from there.
        """
        box = self.box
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
            out[f.name] = box.get(f.name, (min(a, b), max(a, b)))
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


def _check_box(box: tuple[tuple[str | float, ...], ...]) -> None:
    """Every row ``[name, low, high]``: a coefficient's name once, finite ``low <= high``."""
    seen: set[str] = set()
    for i, row in enumerate(box):
        key = f"uncertainty.coefficient_box[{i}]"
        ok = (
            len(row) == 3
            and isinstance(row[0], str)
            and all(isinstance(v, float) and math.isfinite(v) for v in row[1:])
        )
        require(ok, key, list(row), "[name, low, high] with finite numbers")
        name, lo, hi = str(row[0]), float(row[1]), float(row[2])
        require(name not in RIGID, key, name, "a hydrodynamic coefficient (not m, Izz)")
        require(name not in seen, key, name, "each coefficient once")
        require(lo <= hi, key, [lo, hi], "low <= high")
        seen.add(name)
