"""CSV files into trials: one row per sample, columns named in the mapping's ``[csv]``.

A column whose name ends in a unit suffix (``_rad``, ``_deg``, ``_rad_s``,
``_deg_s``, ``_m_s``, ``_s``) must agree with the unit the mapping gives it, so
a ``psi_deg`` column read as radians is an error, not a silent factor of 57.
A CSV carries no frame names: ``auto`` frames mean NED / FRD (the toolbox's).
Columns the mapping does not name are kept when numeric (``phi_rad`` becomes
``phi``, converted to SI when the suffix says how).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from toolbox.errors import ConfigError, first_line
from toolbox.trials.frames import body_sign, heading_to_ned
from toolbox.trials.mapping import SIGNALS, TO_SI, TrialMapping
from toolbox.trials.trial import Trial, check_stamps, finish_frame

#: Unit suffixes of column names, longest first.
SUFFIXES: tuple[tuple[str, str], ...] = (
    ("_rad_s", "rad/s"),
    ("_deg_s", "deg/s"),
    ("_m_s", "m/s"),
    ("_rad", "rad"),
    ("_deg", "deg"),
    ("_s", "s"),
    ("_m", "m"),
)
BODY_AXIS = {"u": 0, "v": 1, "r": 2}


def suffix_unit(column: str) -> tuple[str, str] | None:
    """``(stem, unit)`` named by a column's suffix, or None."""
    for suffix, unit in SUFFIXES:
        if column.endswith(suffix) and len(column) > len(suffix):
            return column[: -len(suffix)], unit
    return None


def read_csv(path: str | Path, mapping: TrialMapping, name: str | None = None) -> Trial:
    """One trial from a CSV file under ``mapping``."""
    src = Path(path)
    try:
        data = pd.read_csv(src)
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        raise ConfigError(f"{src}: not a readable CSV file ({first_line(exc)})") from None
    world = "ned" if mapping.world_frame == "auto" else mapping.world_frame
    body = "frd" if mapping.body_frame == "auto" else mapping.body_frame
    columns: dict[str, np.ndarray] = {}
    origin: dict[str, str] = {}
    for s in ("t", *SIGNALS):
        sig = getattr(mapping.csv, s)
        if not sig.column or sig.column not in data.columns:
            if sig.column and sig.required:
                raise ConfigError(
                    f"{src}: no column '{sig.column}' (for {s}; columns: {', '.join(data.columns)})"
                )
            continue
        named = suffix_unit(sig.column)
        if named is not None and named[1] != sig.unit and sig.unit != "quaternion":
            raise ConfigError(
                f"{src}: column '{sig.column}' is named in {named[1]} but the mapping "
                f"says csv.{s}.unit = '{sig.unit}'"
            )
        x = _numeric(data[sig.column], src, sig.column) * TO_SI[sig.unit] * sig.sign
        if s in BODY_AXIS:
            x = body_sign(body, BODY_AXIS[s]) * x
        elif s == "psi":
            x = heading_to_ned(x, world)
        columns[s], origin[s] = x, f"column {sig.column}"
    if "t" not in columns:
        raise ConfigError(f"{src}: the mapping gives no time column")
    check_stamps(columns["t"], f"{src}: column {mapping.csv.t.column}", mapping.gap_factor)
    used = {getattr(mapping.csv, s).column for s in ("t", *SIGNALS)}
    for col in data.columns:
        named = suffix_unit(col)
        if col in used or named is None or named[0] in columns:
            continue
        if pd.api.types.is_numeric_dtype(data[col]) and named[1] in TO_SI:
            columns[named[0]] = data[col].to_numpy(dtype=float) * TO_SI[named[1]]
        elif pd.api.types.is_numeric_dtype(data[col]) and named[1] == "m":
            columns[named[0]] = data[col].to_numpy(dtype=float)
        origin.setdefault(named[0], f"column {col}")
    meta = {
        "source": str(src),
        "format": "csv",
        "frames": {"world": world, "body": body},
        "mapping": mapping.source or "default",
    }
    return finish_frame(columns, name or src.stem, str(src), origin, meta)


def _numeric(column: pd.Series, src: Path, name: str) -> np.ndarray:
    """A column as floats; text in it is an error naming the row."""
    values = pd.to_numeric(column, errors="coerce")
    bad = values.isna() & column.notna()
    if bad.any():
        row = int(np.flatnonzero(bad.to_numpy())[0])
        raise ConfigError(
            f"{src}: column '{name}' row {row + 2}: {column.iloc[row]!r} is not a number"
        )
    return values.to_numpy(dtype=float)
