"""Hydrodynamic coefficient sets (data files in ``toolbox/plant/data``).

A coefficient set is plain data: a TOML file with the 16 Prestero-style
coefficients of the sway-yaw model (SPEC section 1). Two sets ship:
``remus100`` (Prestero 2001, the default, open-loop unstable) and
``nomoto_stable`` (first-order Nomoto yaw, open-loop stable). Users may pass the
path of their own TOML file anywhere a set name is accepted.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from toolbox.config_io import from_dict, read_toml
from toolbox.errors import ConfigError

DATA_PACKAGE = "toolbox.plant.data"


@dataclass(frozen=True)
class Coefficients:
    """Sway-yaw rigid-body and hydrodynamic coefficients (Prestero sign convention).

    Units: kg, m, rad. ``Yuu_delta`` and ``Nuu_delta`` keep Prestero's sign (a
    positive rudder gives a negative yaw moment); :mod:`toolbox.plant.model` flips
    them so that a positive rudder gives a positive yaw acceleration.
    """

    name: str
    description: str
    m: float
    Izz: float
    Yvdot: float
    Yrdot: float
    Nvdot: float
    Nrdot: float
    Yuv: float
    Yur: float
    Nuv: float
    Nur: float
    Yvv: float
    Yrr: float
    Nvv: float
    Nrr: float
    Yuu_delta: float
    Nuu_delta: float

    def __post_init__(self) -> None:
        where = f"coefficients '{self.name}'"
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            real = isinstance(value, numbers.Real) and not isinstance(value, bool)
            if f.name not in ("name", "description") and not (real and math.isfinite(value)):
                raise ConfigError(f"{where}: {f.name} = {value!r} must be a finite number")
        for key in ("m", "Izz"):  # rigid-body mass and inertia
            if getattr(self, key) <= 0:
                value = getattr(self, key)
                raise ConfigError(f"{where}: {key} = {value!r} must be > 0 (kg, kg m^2)")
        if self.m - self.Yvdot <= 0 or self.Izz - self.Nrdot <= 0:
            raise ConfigError(f"{where}: m - Yvdot and Izz - Nrdot must be positive")
        det = (self.m - self.Yvdot) * (self.Izz - self.Nrdot) - self.Yrdot * self.Nvdot
        if det <= 0:
            raise ConfigError(
                f"{where}: the mass matrix [[m - Yvdot, -Yrdot], [-Nvdot, Izz - Nrdot]] "
                f"must be positive definite (its determinant is {det:.4g})"
            )
        if self.Nuu_delta == 0:
            raise ConfigError(f"{where}: Nuu_delta = 0: the rudder must make a yaw moment")

    def scaled(self, factors: dict[str, float]) -> Coefficients:
        """A copy with some hydrodynamic coefficients multiplied by ``factors``.

        Used for robustness studies (e.g. +-30 % on ``Nuv``).
        """
        unknown = sorted(set(factors) - set(HYDRO_NAMES))
        if unknown:
            raise ConfigError(
                f"unknown coefficient '{unknown[0]}' (allowed: {', '.join(HYDRO_NAMES)})"
            )
        return dataclasses.replace(self, **{k: getattr(self, k) * v for k, v in factors.items()})


#: Names of the numeric coefficients (everything but ``name`` and ``description``).
HYDRO_NAMES: tuple[str, ...] = tuple(
    f.name for f in dataclasses.fields(Coefficients) if f.name not in ("name", "description")
)


def available_sets() -> list[str]:
    """Names of the coefficient sets shipped with the toolbox."""
    files = resources.files(DATA_PACKAGE).iterdir()
    return sorted(p.name.removesuffix(".toml") for p in files if p.name.endswith(".toml"))


def _exists(path: Path) -> bool:
    """``path.exists()``, False for a name the file system cannot hold."""
    try:
        return path.exists()
    except OSError:
        return False


def load_coefficients(name_or_path: str) -> Coefficients:
    """Load a shipped set by name (``remus100``) or a user TOML file by path."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or _exists(path):
        data = read_toml(path, "coefficient file")
        where = str(path)
    else:
        if name_or_path not in available_sets():
            raise ConfigError(
                f"unknown coefficient set '{name_or_path}' "
                f"(allowed: {', '.join(available_sets())} or a .toml file)"
            )
        text = resources.files(DATA_PACKAGE).joinpath(f"{name_or_path}.toml").read_text()
        data = tomllib.loads(text)
        where = f"coefficient set '{name_or_path}'"
    return from_dict(Coefficients, data, where)
