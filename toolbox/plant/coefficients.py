"""Hydrodynamic coefficient sets (data files in ``toolbox/plant/data``).

A coefficient set is plain data: a TOML file with the 16 Prestero-style
coefficients of the sway-yaw model (SPEC section 1). Two sets ship:
``remus100`` (Prestero 2001, the default, open-loop unstable) and
``nomoto_stable`` (first-order Nomoto yaw, open-loop stable). Users may pass the
path of their own TOML file anywhere a set name is accepted, including a
vehicle file written by ``sosmc identify`` (its ``[coefficients]`` table).

The model family is wider than Prestero's terms: :class:`ExtendedCoefficients`
adds linear damping independent of the speed (``Yv v``, ``Yr r``, ``Nv v``,
``Nr r``) and the cross-flow couplings ``|v| r`` and ``|r| v``
(docs/identification.md). A file that names any of them loads as
:class:`ExtendedCoefficients`; the shipped sets are plain :class:`Coefficients`.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from toolbox.config_io import from_dict, read_toml
from toolbox.errors import ConfigError

DATA_PACKAGE = "toolbox.plant.data"


#: Longest name of a coefficient set (it labels runs and reports).
NAME_MAX = 96


def check_set_name(name: object, where: str) -> None:
    """A coefficient set's name: one printable line of 1 to :data:`NAME_MAX` characters."""
    ok = isinstance(name, str) and 0 < len(name) <= NAME_MAX and name.isprintable()
    if not ok:
        raise ConfigError(
            f"{where} = {name!r:.60} must be 1 to {NAME_MAX} printable characters on one line"
        )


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
        check_set_name(self.name, "coefficients: name")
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
        allowed = numeric_names(self)
        unknown = sorted(set(factors) - set(allowed))
        if unknown:
            raise ConfigError(f"unknown coefficient '{unknown[0]}' (allowed: {', '.join(allowed)})")
        return dataclasses.replace(self, **{k: getattr(self, k) * v for k, v in factors.items()})


@dataclass(frozen=True)
class ExtendedCoefficients(Coefficients):
    """:class:`Coefficients` with the wider family's terms (each 0 = absent).

    In the sway force ``Y`` and the yaw moment ``N`` (same sign convention as
    :class:`Coefficients`)::

        Y += Yv v + Yr r + Yvr |v| r + Yrv |r| v
        N += Nv v + Nr r + Nvr |v| r + Nrv |r| v

    Units: ``Yv`` kg/s, ``Yr`` kg m/(s rad), ``Nv`` kg m/s, ``Nr`` kg m^2/(s rad);
    ``Yvr`` kg/rad, ``Yrv`` kg/rad, ``Nvr`` kg m/rad, ``Nrv`` kg m/rad. The linear
    damping is ``Yuv U + Yv`` (one part proportional to the speed, one not: skin
    friction and fin lift do not scale alike).
    """

    Yv: float = 0.0
    Yr: float = 0.0
    Nv: float = 0.0
    Nr: float = 0.0
    Yvr: float = 0.0
    Yrv: float = 0.0
    Nvr: float = 0.0
    Nrv: float = 0.0


#: Names of the numeric coefficients (everything but ``name`` and ``description``).
HYDRO_NAMES: tuple[str, ...] = tuple(
    f.name for f in dataclasses.fields(Coefficients) if f.name not in ("name", "description")
)
#: The wider family's coefficients (:class:`ExtendedCoefficients`), in field order.
EXTENDED_NAMES: tuple[str, ...] = tuple(
    f.name
    for f in dataclasses.fields(ExtendedCoefficients)
    if f.name not in ("name", "description", *HYDRO_NAMES)
)


def numeric_names(coefficients: Coefficients) -> tuple[str, ...]:
    """The numeric coefficient names of ``coefficients`` (extended ones included)."""
    return tuple(
        f.name for f in dataclasses.fields(coefficients) if f.name not in ("name", "description")
    )


def coefficients_from_dict(data: dict[str, Any], where: str) -> Coefficients:
    """A coefficient table: :class:`ExtendedCoefficients` when it names an extended term."""
    cls = ExtendedCoefficients if set(data) & set(EXTENDED_NAMES) else Coefficients
    if cls is Coefficients and not set(data) <= {f.name for f in dataclasses.fields(cls)}:
        cls = ExtendedCoefficients  # unknown keys: the error lists every allowed name
    fields = dataclasses.fields(cls)
    if set(data) <= {f.name for f in fields}:  # (an unknown key is from_dict's error)
        missing = [
            f.name for f in fields if f.default is dataclasses.MISSING and f.name not in data
        ]
        if missing:
            raise ConfigError(f"{where}: missing key '{missing[0]}'")
    return from_dict(cls, data, where)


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
    """Load a shipped set by name (``remus100``) or a user TOML file by path.

    A vehicle file (``sosmc identify --out``) is read through its
    ``[coefficients]`` table.
    """
    path = Path(name_or_path)
    if path.suffix == ".toml" or _exists(path):
        data = read_toml(path, "coefficient file")
        where = str(path)
        if isinstance(data.get("coefficients"), dict) and "vehicle" in data:
            data, where = data["coefficients"], f"{path}: coefficients"
    else:
        if name_or_path not in available_sets():
            raise ConfigError(
                f"unknown coefficient set '{name_or_path}' "
                f"(allowed: {', '.join(available_sets())} or a .toml file)"
            )
        text = resources.files(DATA_PACKAGE).joinpath(f"{name_or_path}.toml").read_text()
        data = tomllib.loads(text)
        where = f"coefficient set '{name_or_path}'"
    return coefficients_from_dict(data, where)
