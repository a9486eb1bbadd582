"""TOML text of a settings mapping, written by ``tomli-w``.

The recorded config of every run, ``sosmc profile`` and the identified vehicle
files are TOML written here. ``tomli-w`` does the writing (quoting, escapes of
control characters such as U+007F, ``inf``/``nan``, headers of nested tables);
this module only turns the toolbox's values into the plain ones it accepts.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import tomli_w

from toolbox.errors import ConfigError


def dumps_toml(data: Mapping[str, Any]) -> str:
    """TOML text of a nested mapping, such that :func:`tomllib.loads` gives it back.

    Scalars (bool, int, float including ``inf``/``nan``, str) and lists of them
    or of tables; sub-tables become ``[section]`` headers. ``None`` values of a
    table are left out (TOML has no null); numpy scalars and arrays are written
    as their Python values, paths and other objects as their text. A string that
    is not Unicode text (a lone surrogate) or a ``None`` inside a list cannot be
    written as TOML: :class:`~toolbox.errors.ConfigError` naming the key.
    """
    return tomli_w.dumps(_plain_table(data, ""))


def _plain_table(table: Mapping[str, Any], where: str) -> dict[str, Any]:
    """``table`` with ``None`` values left out and every value made plain."""
    return {
        str(k): _plain(v, f"{where}.{k}" if where else str(k))
        for k, v in table.items()
        if v is not None
    }


def _plain(value: Any, where: str) -> Any:
    """One value as bool, int, float, str, list or dict (what ``tomli-w`` writes)."""
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        value = value.tolist()  # numpy scalars and arrays
    if isinstance(value, Mapping):
        return _plain_table(value, where)
    if isinstance(value, (list, tuple)):
        return [_plain(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if value is None:
        raise ConfigError(f"{where}: None cannot be written as TOML (no null value)")
    if isinstance(value, (bool, int, float)):
        return value
    text = os.fspath(value) if isinstance(value, os.PathLike) else str(value)
    try:
        text.encode("utf-8")
    except UnicodeEncodeError as exc:
        raise ConfigError(
            f"{where}: character {exc.start} is a lone surrogate, not text TOML can hold"
        ) from None
    return text
