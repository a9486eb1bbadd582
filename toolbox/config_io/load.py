"""Strict TOML -> frozen-dataclass loading.

Every section of a config file maps onto a frozen dataclass. Unknown keys are
errors and types are checked here; each dataclass validates its own ranges in
``__post_init__`` with :mod:`toolbox.config_io.checks`.
"""

from __future__ import annotations

import dataclasses
import functools
import numbers
import os
import tomllib
import types
import typing
from pathlib import Path
from typing import Any, TypeVar

from toolbox.errors import ConfigError

T = TypeVar("T")


def read_toml(path: str | os.PathLike[str], what: str = "config file") -> dict[str, Any]:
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
        return from_dict(typing.cast(type, tp), value, where, nested=True)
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
        if nested:
            raise _rerooted(exc, cls, where) from None
        if str(exc).startswith(f"{where}:"):
            raise
        # Range checks name the full key (``simulation.dt``); add the file once.
        raise ConfigError(f"{where}: {exc}") from None


def _rerooted(exc: ConfigError, cls: type, where: str) -> ConfigError:
    """A range check's error of a settings class used as a table elsewhere: its keys
    are named from the class's own ``SECTION`` (``uncertainty.speed_range``), which
    becomes the table's path (``campaign.uncertainty.speed_range``)."""
    section, text = getattr(cls, "SECTION", None), str(exc)
    path = where.rsplit(": ", 1)[-1]
    if section is None or path == section or not text.startswith(f"{section}."):
        return exc
    return ConfigError(path + text[len(section) :])


def to_dict(obj: Any) -> Any:
    """Dataclass -> plain dict/list/scalars (TOML and JSON friendly; inf kept as float)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (list, tuple)):
        return [to_dict(v) for v in obj]
    return obj


def require_fields(obj: Any, prefix: str = "") -> None:
    """Every field of the dataclass ``obj``, and of the settings inside it (a table, or
    a list of tables such as the custom scenarios), against its annotation, as a
    config file's value is (:func:`from_dict`): settings built in Python, or changed
    with ``dataclasses.replace``, with a wrong type (a string for a number, a bool
    for a speed, 2.5 for a count) are the same one-line :class:`ConfigError`
    ``prefix + key = value: expected ...`` (``plant.speed = True: expected a
    number``), not whatever the range checks raise on them. Call it first in
    ``__post_init__``; a :class:`~toolbox.config.Config` runs it on itself.

    The settings are frozen, so a table that passed is marked and not walked again:
    ``replace(cfg, plant=...)`` checks the new plant table only (a tuning or a
    certificate builds a config per plant).
    """
    if vars(obj).get(_CHECKED, False):
        return
    cls: type = type(obj)
    hints = _hints(cls)
    for f in dataclasses.fields(obj):
        value, tp, where = getattr(obj, f.name), hints[f.name], f"{prefix}{f.name}"
        table = isinstance(tp, type) and dataclasses.is_dataclass(tp)
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            if table and not isinstance(value, tp):
                raise ConfigError(f"{where} = {_shown(value)}: expected a {tp.__name__}")
            require_fields(value, f"{where}.")
        elif table:  # a dict or anything else where a table belongs
            raise ConfigError(f"{where} = {_shown(value)}: expected a {tp.__name__}")
        elif isinstance(value, tuple) and value and dataclasses.is_dataclass(value[0]):
            for i, item in enumerate(value):
                require_fields(item, f"{where}[{i}].")
        else:
            _check_value(value, tp, where)
    object.__setattr__(obj, _CHECKED, True)  # not a field: equality, repr, to_dict ignore it


#: The attribute :func:`require_fields` marks a checked (frozen) settings object with.
_CHECKED = "_types_checked"


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    """``typing.get_type_hints(cls)`` (a pure function of the class, parsed once)."""
    return typing.get_type_hints(cls)
