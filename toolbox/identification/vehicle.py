"""The vehicle file (``sosmc identify --out VEHICLE.toml``) and ``--vehicle FILE``.

Layout (every table strict; unknown keys are errors)::

    [vehicle]                  # what it is and where it came from
    format = 1
    structure = "full"         # the family member (docs/identification.md)
    terms = ["Uv", "Ur", ...]
    trials = ["A01_zigzag10_U1.0", ...]
    speed_range = [0.95, 2.05] # m/s, the measured surge speeds of the trials
    level = 0.95               # coverage of the intervals below
    given = ["m", "Izz", ...]  # not determined by the data

    [coefficients]             # a coefficient set (ExtendedCoefficients): loads
    name = "identified"        # anywhere a set does (--coefficients VEHICLE.toml)
    m = 30.48 ...

    [servo]
    time_constant = 0.0996     # s
    rate_max_deg_s = inf       # deg/s (inf = none)
    rudder_max_deg = 15.0      # deg

    [normalised]               # the mass-normalised estimates the data determine
    yUv = ...

    [uncertainty]              # the level-% intervals as closed ranges
    speed_range = [0.95, 2.05]
    [uncertainty.coefficients] # dimensional coefficient -> [low, high]
    Yuv = [..., ...]
    [uncertainty.normalised]   # normalised parameter -> [low, high]
    [uncertainty.servo]        # time_constant -> [low, high], s

``apply_vehicle(cfg, vehicle)`` sets ``[plant] coefficients`` (the file itself),
the servo settings and ``[uncertainty] speed_range``; a configured speed outside
the identified range is an error.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from toolbox.config_io import dumps_toml, read_toml
from toolbox.errors import ConfigError
from toolbox.identification.family import PARAMETERS, SERVO, STRUCTURES, TERMS
from toolbox.paths import as_path
from toolbox.plant.coefficients import Coefficients, coefficients_from_dict, numeric_names
from toolbox.plant.model import SwayYawModel
from toolbox.plant.params import SPEED_MAX, SPEED_MIN, PlantSettings
from toolbox.plant.uncertainty import RIGID

if TYPE_CHECKING:
    from toolbox.config import Config

FORMAT = 1
_VEHICLE_KEYS = ("format", "structure", "terms", "trials", "speed_range", "level", "given")
_SERVO_KEYS = ("time_constant", "rate_max_deg_s", "rudder_max_deg")
#: Servo quantities ``given`` may name besides the coefficients.
_SERVO_GIVEN = ("rudder_time_constant", "rudder_rate_max", "rudder_max")


@dataclass(frozen=True)
class VehicleModel:
    """An identified vehicle: the plant's coefficients and servo, and what backs them.

    Attributes
    ----------
    coefficients : Coefficients
        Dimensional coefficients (with the given mass properties).
    rudder_time_constant : float
        Servo time constant, s.
    rudder_rate_max : float
        Servo rate limit, rad/s (``inf`` = none).
    rudder_max : float
        Servo position limit, rad.
    speed_range : tuple of float
        Lowest and highest measured surge speed of the trials, m/s.
    structure : str
        Name of the family member (``""``: none, a vehicle built in Python).
    terms : tuple of str
    given : tuple of str
        Quantities the data do not determine (they were given).
    normalised : dict
        Mass-normalised estimates, by parameter name.
    normalised_box, coefficient_box, servo_box : dict of str to (low, high)
        The ``level`` intervals of the normalised parameters, the dimensional
        coefficients and the servo time constant (``T_delta``).
    level : float
    trials : tuple of str
    path : str
        Where it was read from (``""`` if built in Python).
    """

    coefficients: Coefficients
    rudder_time_constant: float
    rudder_rate_max: float
    rudder_max: float
    speed_range: tuple[float, float]
    structure: str = ""
    terms: tuple[str, ...] = ()
    given: tuple[str, ...] = ()
    normalised: dict[str, float] = field(default_factory=dict)
    normalised_box: dict[str, tuple[float, float]] = field(default_factory=dict)
    coefficient_box: dict[str, tuple[float, float]] = field(default_factory=dict)
    servo_box: dict[str, tuple[float, float]] = field(default_factory=dict)
    level: float = 0.95
    trials: tuple[str, ...] = ()
    path: str = ""

    def coefficient_dict(self) -> dict[str, Any]:
        """The ``[coefficients]`` table."""
        return asdict(self.coefficients)

    def uncertainty_dict(self) -> dict[str, Any]:
        """The ``[uncertainty]`` table."""
        return {
            "speed_range": list(self.speed_range),
            "coefficients": {k: list(v) for k, v in self.coefficient_box.items()},
            "normalised": {k: list(v) for k, v in self.normalised_box.items()},
            "servo": (
                {"time_constant": list(self.servo_box["T_delta"])}
                if "T_delta" in self.servo_box
                else {}
            ),
        }

    def to_toml(self) -> str:
        """The vehicle file's text."""
        data = {
            "vehicle": {
                "format": FORMAT, "structure": self.structure, "terms": list(self.terms),
                "trials": list(self.trials), "speed_range": list(self.speed_range),
                "level": self.level, "given": list(self.given),
            },
            "coefficients": self.coefficient_dict(),
            "servo": {
                "time_constant": self.rudder_time_constant,
                "rate_max_deg_s": math.degrees(self.rudder_rate_max),
                "rudder_max_deg": math.degrees(self.rudder_max),
            },
            "normalised": dict(self.normalised),
            "uncertainty": self.uncertainty_dict(),
        }  # fmt: skip
        head = (
            "# Vehicle model identified from trial logs by `sosmc identify`.\n"
            "# Use it with --vehicle FILE (or --coefficients FILE for the coefficients alone).\n"
        )
        return head + dumps_toml(data)

    def save(self, path: str | Path) -> Path:
        """Write the file (an existing one is an error)."""
        out = Path(path)
        try:
            with out.open("x", encoding="utf-8") as fh:
                fh.write(self.to_toml())
        except FileExistsError:
            raise ConfigError(f"{out} exists (choose another --out)") from None
        except OSError as exc:
            raise ConfigError(f"cannot write {out}: {exc.strerror}") from None
        return out


def _pairs(table: Any, where: str) -> dict[str, tuple[float, float]]:
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: expected a table")
    out = {}
    for k, v in table.items():
        ok = isinstance(v, list) and len(v) == 2 and all(_is_real(x) for x in v)
        if not ok or not v[0] <= v[1]:
            raise ConfigError(f"{where}.{k} = {v!r}: expected [low, high] with low <= high")
        if not all(math.isfinite(x) for x in v):
            raise ConfigError(f"{where}.{k} = {v!r}: expected finite numbers")
        out[k] = (float(v[0]), float(v[1]))
    return out


def _is_real(value: Any) -> bool:
    """A TOML number (``true`` is not one)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _names(value: Any, where: str, allowed: Sequence[str], what: str) -> tuple[str, ...]:
    """A list of distinct names, each one of ``allowed``."""
    if not isinstance(value, list) or not all(isinstance(x, str) for x in value):
        raise ConfigError(f"{where} = {value!r:.60}: expected a list of strings")
    _known(value, allowed, where, what)
    _once(value, where)
    return tuple(value)


def _known(names: Any, allowed: Sequence[str], where: str, what: str, of: str = "") -> None:
    """Every one of ``names`` is one of ``allowed`` (listed after ``of`` in the message)."""
    for name in names:
        if name not in allowed:
            listed = ", ".join(allowed) or "none"
            raise ConfigError(f"{where}: unknown {what} {name!r:.60} (allowed: {of}{listed})")


def _once(value: list[str], where: str) -> None:
    twice = sorted({x for x in value if value.count(x) > 1})
    if twice:
        raise ConfigError(f"{where}: {twice[0]!r:.60} is listed twice")


def _head(head: dict[str, Any], p: Path) -> tuple[str, tuple[str, ...], tuple[str, ...]]:
    """``[vehicle]``'s format, structure, terms and trials checked: (structure, terms, trials)."""
    fmt = head["format"]
    if type(fmt) is not int or fmt != FORMAT:
        raise ConfigError(f"{p}: vehicle.format = {fmt!r} (this toolbox reads {FORMAT})")
    structure = head["structure"]
    if not isinstance(structure, str) or structure not in ("", *STRUCTURES):
        raise ConfigError(
            f"{p}: vehicle.structure = {structure!r:.60} is not a structure of the model "
            f'family (allowed: {", ".join(STRUCTURES)}, or "" for none)'
        )
    terms = _names(head["terms"], f"{p}: vehicle.terms", TERMS, "term")
    trials = head["trials"]
    if not isinstance(trials, list) or not all(isinstance(x, str) and x for x in trials):
        raise ConfigError(f"{p}: vehicle.trials = {trials!r:.60}: expected a list of trial names")
    _once(trials, f"{p}: vehicle.trials")
    return structure, terms, tuple(trials)


def _servo_box(pairs: dict[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
    """``[uncertainty.servo]`` -> the servo box (``time_constant`` is ``T_delta``; optional)."""
    return {"T_delta": pairs["time_constant"]} if "time_constant" in pairs else {}


def _strict(table: Any, keys: tuple[str, ...], where: str) -> dict[str, Any]:
    _table(table, where)
    unknown = sorted(set(table) - set(keys))
    if unknown:
        raise ConfigError(f"{where}: unknown key '{unknown[0]}' (allowed: {', '.join(keys)})")
    missing = [k for k in keys if k not in table]
    if missing:
        raise ConfigError(f"{where}: missing key '{missing[0]}'")
    return table


def _table(table: Any, where: str) -> dict[str, Any]:
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: {'missing table' if table is None else 'expected a table'}")
    return table


def _box(
    table: Any, where: str, values: dict[str, float], what: str, of: str = ""
) -> dict[str, tuple[float, float]]:
    """An ``[uncertainty.*]`` table: ``[low, high]`` per name of ``values``, each
    containing that value (an identified interval contains its estimate); ``of``:
    where the names come from, for the message."""
    _known(table if isinstance(table, dict) else (), list(values), where, what, of)
    out = _pairs(table, where)
    for name, (lo, hi) in out.items():
        if not lo <= values[name] <= hi:
            raise ConfigError(
                f"{where}.{name} = {[lo, hi]} does not contain the {what}'s value "
                f"{name} = {values[name]!r} (an identified interval contains its estimate)"
            )
    return out


def _rudder_turns(coef: Coefficients, speed: float, p: Path) -> None:
    """The toolbox's sign convention: a positive rudder turns the vehicle to positive yaw."""
    try:
        SwayYawModel(coef, speed=speed).check_rudder_sign()
    except ConfigError as exc:
        raise ConfigError(f"{p}: {exc}") from None


def load_vehicle(path: str | Path) -> VehicleModel:
    """Read a vehicle file; every key is checked (one-line errors naming file and key).

    Besides each key's type and range: ``structure`` is one of the family's
    (:data:`~toolbox.identification.family.STRUCTURES`; ``""``: none, a vehicle
    built in Python), ``terms`` are family terms, ``given`` names coefficients or
    servo quantities, ``[normalised]`` holds the family's parameters, every interval of
    ``[uncertainty]`` names a quantity of the file and contains its value, the
    rudder turns the vehicle the toolbox's way (``C3 > 0``), and
    ``uncertainty.speed_range`` is ``vehicle.speed_range``.
    """
    p = as_path(path, "vehicle file")
    data = read_toml(p, "vehicle file")
    allowed = ("vehicle", "coefficients", "servo", "normalised", "uncertainty")
    unknown = sorted(set(data) - set(allowed))
    if unknown:
        raise ConfigError(f"{p}: unknown table '{unknown[0]}' (allowed: {', '.join(allowed)})")
    head = _strict(data.get("vehicle"), _VEHICLE_KEYS, f"{p}: vehicle")
    structure, terms, trials = _head(head, p)
    level = head["level"]
    if not _is_real(level) or not 0.5 <= level < 1:
        raise ConfigError(  # the intervals' level, as identify's settings allow it
            f"{p}: vehicle.level = {level!r} is out of range (allowed: 0.5 <= level < 1)"
        )
    servo = _strict(data.get("servo"), _SERVO_KEYS, f"{p}: servo")
    for key in _SERVO_KEYS:
        value = servo[key]
        if not _is_real(value) or not value > 0:
            raise ConfigError(f"{p}: servo.{key} = {value!r} is out of range (allowed: > 0)")
    try:  # the plant's ranges of the servo (one range per quantity)
        PlantSettings(
            rudder_time_constant=float(servo["time_constant"]),
            rudder_rate_max_deg_s=float(servo["rate_max_deg_s"]),
            rudder_max_deg=float(servo["rudder_max_deg"]),
        )
    except ConfigError as exc:
        raise ConfigError(f"{p}: servo: {exc}") from None
    speed = _pairs({"speed_range": head["speed_range"]}, f"{p}: vehicle")["speed_range"]
    if not SPEED_MIN <= speed[0] <= speed[1] <= SPEED_MAX:
        raise ConfigError(
            f"{p}: vehicle.speed_range = {list(speed)} is out of range (allowed: speeds in "
            f"[{SPEED_MIN:g}, {SPEED_MAX:g}] m/s, plant.speed's range)"
        )
    unc = data.get("uncertainty", {})
    _strict(unc, ("speed_range", "coefficients", "normalised", "servo"), f"{p}: uncertainty")
    table = _table(data.get("coefficients"), f"{p}: coefficients")
    coef = coefficients_from_dict(table, f"{p}: coefficients")
    numeric = numeric_names(coef)
    given = _names(head["given"], f"{p}: vehicle.given", (*numeric, *_SERVO_GIVEN), "quantity")
    _rudder_turns(coef, speed[0], p)
    normalised = data.get("normalised", {})
    if not isinstance(normalised, dict) or not all(_is_real(v) for v in normalised.values()):
        raise ConfigError(f"{p}: normalised: expected numbers")
    hull = [n for n in PARAMETERS if n not in SERVO]
    _known(normalised, hull, f"{p}: normalised", "parameter")
    for name, value in normalised.items():
        if not math.isfinite(value):
            raise ConfigError(f"{p}: normalised.{name} = {value!r}: expected a finite number")
    unc_speed = _pairs({"speed_range": unc["speed_range"]}, f"{p}: uncertainty")["speed_range"]
    if unc_speed != speed:
        raise ConfigError(
            f"{p}: uncertainty.speed_range = {list(unc_speed)} differs from vehicle.speed_range "
            f"= {list(speed)} (both are the trials' speeds)"
        )
    values = {k: float(getattr(coef, k)) for k in numeric if k not in RIGID}
    coefficient_box = _box(
        unc["coefficients"], f"{p}: uncertainty.coefficients", values, "coefficient",
        f"the hydrodynamic coefficients of the set '{coef.name}', ",
    )  # fmt: skip
    estimates = {k: float(v) for k, v in normalised.items()}
    normalised_box = _box(
        unc["normalised"], f"{p}: uncertainty.normalised", estimates, "parameter",
        "the estimates of [normalised], ",
    )  # fmt: skip
    servo_value = {"time_constant": float(servo["time_constant"])}
    servo_pairs = _box(unc["servo"], f"{p}: uncertainty.servo", servo_value, "servo quantity")
    for name, (lo, hi) in servo_pairs.items():
        if not lo > 0:
            raise ConfigError(
                f"{p}: uncertainty.servo.{name} = {[lo, hi]} is out of range (allowed: 0 < low)"
            )
    return VehicleModel(
        coefficients=coef,
        rudder_time_constant=float(servo["time_constant"]),
        rudder_rate_max=math.radians(float(servo["rate_max_deg_s"])),
        rudder_max=math.radians(float(servo["rudder_max_deg"])),
        speed_range=speed,
        structure=structure,
        terms=terms,
        given=given,
        normalised=estimates,
        normalised_box=normalised_box,
        coefficient_box=coefficient_box,
        servo_box=_servo_box(servo_pairs),
        level=float(level),
        trials=trials,
        path=str(p),
    )


def apply_vehicle(cfg: Config, vehicle: VehicleModel | str | Path) -> Config:
    """``cfg`` with the vehicle's plant: coefficients, servo, identified speed range.

    ``[plant] coefficients`` becomes the vehicle file's path (so the recorded
    config reproduces the run), the servo's time constant, rate limit and
    position limit replace ``[plant]``'s, and ``[uncertainty] speed_range``
    becomes the identified range. The configured ``plant.speed`` must lie in
    that range.
    """
    from toolbox.config import require_config

    cfg = require_config(cfg, "apply_vehicle")
    v = vehicle if isinstance(vehicle, VehicleModel) else load_vehicle(vehicle)
    if not v.path:
        raise ConfigError("apply_vehicle: the vehicle must be read from a file (load_vehicle)")
    lo, hi = v.speed_range
    if not lo <= cfg.plant.speed <= hi:
        raise ConfigError(
            f"plant.speed = {cfg.plant.speed!r} m/s is outside the speed range of {v.path} "
            f"({lo:.4g} to {hi:.4g} m/s, the speeds of its trials); pass --speed within it"
        )
    plant = replace(
        cfg.plant,
        coefficients=v.path,
        rudder_time_constant=v.rudder_time_constant,
        rudder_rate_max_deg_s=math.degrees(v.rudder_rate_max),
        rudder_max_deg=math.degrees(v.rudder_max),
    )
    unc = replace(cfg.uncertainty, speed_range=(lo, hi), **vehicle_box(v))
    return replace(cfg, plant=plant, uncertainty=unc)


#: Mass properties a vehicle file is given, not identified: held at their values by
#: :func:`vehicle_box` (the identified box already carries the dynamics' uncertainty).
HELD: tuple[str, ...] = ("Yvdot", "Nrdot", "Yrdot", "Nvdot")


def vehicle_box(v: VehicleModel) -> dict[str, Any]:
    """The ``[uncertainty]`` settings of the vehicle's identified box.

    ``coefficient_box``: every identified coefficient drawn in its ``level``
    interval, the given added mass held (a point range): the data determine the
    mass-normalised dynamics, and scaling the added mass by ``coef_scale`` would
    move them outside what the trials allow. ``rudder_scale``: the interval of
    ``Nuu_delta`` over its estimate (the rudder factor of the interval
    certificate). A vehicle without a box (built in Python) changes neither.
    """
    if not v.coefficient_box:
        return {}
    coef = v.coefficients
    rows: list[tuple[str | float, ...]] = [
        (name, float(lo), float(hi)) for name, (lo, hi) in v.coefficient_box.items()
    ]
    boxed = set(v.coefficient_box)
    for name in HELD:
        if name not in boxed:
            value = float(getattr(coef, name))
            rows.append((name, value, value))
    out: dict[str, Any] = {"coefficient_box": tuple(rows)}
    nominal = float(coef.Nuu_delta)
    if "Nuu_delta" in v.coefficient_box and nominal != 0.0:
        a, b = (x / nominal for x in v.coefficient_box["Nuu_delta"])
        if min(a, b) > 0.0:
            out["rudder_scale"] = (min(a, b), max(a, b))
    return out
