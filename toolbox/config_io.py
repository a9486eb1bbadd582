"""Strict TOML -> frozen-dataclass loading.

Every section of a config file maps onto a frozen dataclass. Unknown keys are
errors, types are checked, and each dataclass validates its own ranges in
``__post_init__`` by raising :class:`~toolbox.errors.ConfigError`.
"""

from __future__ import annotations

import dataclasses
import json
import math
import numbers
import os
import tomllib
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from toolbox.errors import ConfigError

T = TypeVar("T")


def read_toml(path: str | Path, what: str = "config file") -> dict[str, Any]:
    """Read a TOML file, turning every failure into a one-line :class:`ConfigError`.

    ``what`` names the file in messages (``config file``, ``coefficient file``,
    ``envelope file``): missing, a folder, unreadable, too long a name, not
    UTF-8 text or not valid TOML.
    """
    if not isinstance(path, (str, os.PathLike)) or isinstance(path, bytes):
        raise ConfigError(f"{what} = {_shown(path)}: expected a file name (str or path)")
    p = Path(path)
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{what} not found: {p}") from None
    except IsADirectoryError:
        raise ConfigError(f"{what} {p}: is a folder, expected a TOML file") from None
    except OSError as exc:
        raise ConfigError(f"cannot read {what} {_short(p)}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{what} {p}: not UTF-8 text (byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: invalid TOML ({exc})") from None


def _short(path: Path, width: int = 60) -> str:
    """``path`` as text, cut in the middle when long."""
    text = str(path)
    return text if len(text) <= width else f"{text[:28]}...{text[-28:]}"


def _check_value(value: Any, tp: Any, where: str) -> Any:
    """Check ``value`` against the annotation ``tp``; convert int -> float, list -> tuple."""
    origin = typing.get_origin(tp)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ConfigError(f"{where} = {_shown(value)}: expected a number")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise ConfigError(f"{where} = {_shown(value)}: expected an integer")
        return int(value)
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where} = {_shown(value)}: expected true or false")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where} = {_shown(value)}: expected a string")
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where} = {_shown(value)}: expected a list")
        (item_tp, *_rest) = typing.get_args(tp)
        return tuple(_check_value(v, item_tp, f"{where}[{i}]") for i, v in enumerate(value))
    if origin in (types.UnionType, typing.Union):
        errors = []
        for option in typing.get_args(tp):
            try:
                return _check_value(value, option, where)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(errors[0])
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ConfigError(f"{where}: expected a table")
        return from_dict(tp, value, where, nested=True)
    raise TypeError(f"unsupported config annotation {tp!r} at {where}")


def _shown(value: Any) -> str:
    """``repr(value)`` when short and on one line, else its type."""
    text = repr(value)
    return text if len(text) <= 60 and "\n" not in text else f"a {type(value).__name__}"


def override(obj: T, where: str, **changes: Any) -> T:
    """``dataclasses.replace(obj, **changes)`` with each change checked against its
    field's annotation first (as a config file's value is; ``None`` changes are left
    out), so a wrong type is a one-line :class:`ConfigError` ``where: key = value:
    expected ...`` instead of whatever the range checks would raise on it."""
    given = {k: v for k, v in changes.items() if v is not None}
    if not given:
        return obj
    hints = typing.get_type_hints(type(obj))
    checked = {k: _check_value(v, hints[k], f"{where}: {k}") for k, v in given.items()}
    return dataclasses.replace(obj, **checked)  # type: ignore[type-var]


def from_dict(cls: type[T], data: dict[str, Any], where: str = "config", nested: bool = False) -> T:
    """Build the dataclass ``cls`` from a (TOML) mapping; unknown keys are errors.

    Parameters
    ----------
    cls : type
        A dataclass whose fields carry type annotations.
    data : dict
        The mapping read from TOML (or built in Python).
    where : str
        Where the mapping comes from, for error messages: a file name at the top
        level (``default.toml``), ``file: section.sub`` inside it.
    nested : bool
        True for a table inside another (set by the recursion).

    Errors read ``default.toml: plant.speed = -1.0 is out of range (...)``.
    """
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise ConfigError(f"{where}: unknown key '{unknown[0]}' (allowed: {', '.join(names)})")
    child = (lambda k: f"{where}.{k}") if nested else (lambda k: f"{where}: {k}")
    try:
        kwargs = {k: _check_value(v, hints[k], child(k)) for k, v in data.items()}
        return cls(**kwargs)
    except ConfigError as exc:
        if nested or str(exc).startswith(f"{where}:"):
            raise
        # Range checks name the full key (``simulation.dt``); add the file once.
        raise ConfigError(f"{where}: {exc}") from None


def dumps_toml(data: Mapping[str, Any]) -> str:
    """TOML text of a nested mapping, such that :func:`tomllib.loads` gives it back.

    Scalars (bool, int, float including ``inf``/``nan``, str) and lists of them
    or of tables; sub-tables become ``[section]`` headers, lists of tables inline
    tables. ``None`` values are left out (TOML has no null); numpy scalars and
    paths are written as their Python values.
    """
    lines: list[str] = []
    _emit_table(data, (), lines)
    return "\n".join(lines).lstrip("\n") + "\n"


def _emit_table(table: Mapping[str, Any], keys: tuple[str, ...], lines: list[str]) -> None:
    """Append ``table``'s scalar keys under its header, then its sub-tables."""
    subs = {k: v for k, v in table.items() if isinstance(v, Mapping)}
    if keys and (len(subs) < len(table) or not subs):
        lines.append(f"\n[{'.'.join(_toml_key(k) for k in keys)}]")
    for k, v in table.items():
        if k not in subs and v is not None:
            lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
    for k, v in subs.items():
        _emit_table(v, (*keys, str(k)), lines)


def _toml_key(key: Any) -> str:
    """A bare key when possible, else a quoted one."""
    text = str(key)
    bare = text and all(c.isascii() and (c.isalnum() or c in "-_") for c in text)
    return text if bare else json.dumps(text)


def _toml_value(value: Any) -> str:
    """One TOML value (inline)."""
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.tolist()  # numpy scalars and arrays
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, Mapping):
        items = (f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items() if v is not None)
        return "{" + ", ".join(items) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return json.dumps(str(value), ensure_ascii=False)


def to_dict(obj: Any) -> Any:
    """Dataclass -> plain dict/list/scalars (TOML and JSON friendly; inf kept as float)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (list, tuple)):
        return [to_dict(v) for v in obj]
    return obj


def require(cond: bool, key: str, value: Any, allowed: str) -> None:
    """Raise a one-line :class:`ConfigError` unless ``cond`` holds."""
    if not cond:
        if isinstance(value, float) and math.isnan(value):
            value = "nan"
        raise ConfigError(f"{key} = {value!r} is out of range (allowed: {allowed})")


#: Largest seed: TOML's (and MCAP metadata's) largest integer, so that a run's
#: recorded config reads back with any TOML reader.
SEED_MAX = 2**63 - 1


def require_seed(key: str, value: Any) -> None:
    """:func:`require` that ``value`` is an integer seed in ``[0, SEED_MAX]``."""
    ok = isinstance(value, numbers.Integral) and not isinstance(value, bool)
    require(ok and 0 <= value <= SEED_MAX, key, value, "integer 0 <= seed <= 2**63 - 1")


def require_int(owner: str, key: str, value: Any, low: int) -> None:
    """:func:`require` that ``value`` is an integer ``>= low`` (``owner: key = ...``)."""
    ok = isinstance(value, numbers.Integral) and not isinstance(value, bool) and value >= low
    require(ok, f"{owner}: {key}", value, f"integer >= {low}")


def require_real(
    owner: str, key: str, value: Any, low: float, high: float = math.inf, open_low: bool = False
) -> None:
    """:func:`require` that ``value`` is a real number in ``[low, high]`` (``(low, high]``
    with ``open_low``)."""
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    ok = ok and (value > low if open_low else value >= low) and value <= high
    require(ok, f"{owner}: {key}", value, f"{'(' if open_low else '['}{low}, {high}]")


def require_finite(owner: str, key: str, value: Any) -> None:
    """:func:`require` that ``value`` is a finite real number (``owner: key = ...``)."""
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    require(ok and math.isfinite(value), f"{owner}: {key}", value, "a finite number")


def require_fields(obj: Any, prefix: str = "") -> None:
    """Every field of the dataclass ``obj`` against its annotation, as a config file's
    value is (:func:`from_dict`): settings built in Python with a wrong type (a string
    for a number, 2.5 for a count) are the same one-line :class:`ConfigError`
    ``prefix + key = value: expected ...``, not whatever the range checks raise on them.
    Call it first in ``__post_init__``."""
    hints = typing.get_type_hints(type(obj))
    for f in dataclasses.fields(obj):
        value, tp = getattr(obj, f.name), hints[f.name]
        if dataclasses.is_dataclass(tp) and isinstance(tp, type):
            if not isinstance(value, tp):
                raise ConfigError(f"{prefix}{f.name} = {_shown(value)}: expected a {tp.__name__}")
            continue
        _check_value(value, tp, f"{prefix}{f.name}")
