"""Run metadata: JSON-safe values, flattened configs, versions, code revision.

MCAP metadata values must be strings. The recorder writes them as JSON text
(``"1.5"``, ``"\\"stsmc\\""``, ``"[1, 2]"``) for config entries and metrics so
that they read back exactly, and as plain strings for names and times.
Non-finite floats are written as the strings ``"inf"``, ``"-inf"`` and
``"nan"`` so that every JSON file stays standard JSON.
"""

from __future__ import annotations

import json
import math
import platform
import re
import subprocess
from collections.abc import Mapping
from datetime import UTC, datetime
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Any

import numpy as np

from toolbox.errors import ToolboxError

_NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
_MEDIA_TYPES = {".toml": "application/toml", ".json": "application/json"}

#: Distributions whose versions each run records (missing ones are skipped).
VERSIONED_PACKAGES: tuple[str, ...] = (
    "auv-sosmc-toolbox",
    "numpy",
    "scipy",
    "pandas",
    "control",
    "casadi",
    "rerun-sdk",
    "mcap",
    "mcap-protobuf-support",
    "protobuf",
    "zstandard",
)


def _float(value: float) -> float | str:
    """A float, or its name when it is not finite."""
    if math.isfinite(value):
        return value
    return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")


def jsonable(value: Any, where: str = "value") -> Any:
    """Convert ``value`` to plain JSON types (dict, list, str, int, float, bool, None).

    Tuples become lists, numpy scalars and arrays Python values, paths strings,
    non-finite floats ``"inf"``/``"-inf"``/``"nan"``. Anything else raises a
    one-line :class:`ToolboxError` naming ``where``.
    """
    if isinstance(value, Mapping):
        return {str(k): jsonable(v, f"{where}.{k}") for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [jsonable(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return _float(value)
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, Path):
        return str(value)
    raise ToolboxError(f"{where}: cannot record a value of type {type(value).__name__}")


def to_json(value: Any) -> str:
    """Compact, key-sorted JSON text of an already :func:`jsonable` value."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def flatten(config: Mapping[str, Any], prefix: str = "") -> dict[str, str]:
    """Flatten nested tables into dotted keys with JSON-text values.

    ``{"plant": {"U": 1.5}}`` -> ``{"plant.U": "1.5"}``. An empty table is kept
    as ``"{}"`` so that it is not lost.
    """
    out: dict[str, str] = {}
    for key, value in config.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping) and value:
            out.update(flatten(value, f"{name}."))
        else:
            out[name] = to_json(value)
    return out


def package_versions() -> dict[str, str]:
    """Python and the installed versions of :data:`VERSIONED_PACKAGES`."""
    versions = {"python": platform.python_version()}
    for name in VERSIONED_PACKAGES:
        try:
            versions[name] = importlib_metadata.version(name)
        except importlib_metadata.PackageNotFoundError:
            continue
    return versions


def _git(args: list[str], cwd: Path) -> str | None:
    """Output of a git command in ``cwd``, or None when it fails."""
    try:
        done = subprocess.run(
            ["git", *args], cwd=cwd, capture_output=True, text=True, timeout=5, check=False
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def code_revision(source_root: Path | None = None) -> str | None:
    """Git commit of the toolbox's source checkout (``+dirty`` if modified), if known.

    Only a git work tree whose top folder holds the ``toolbox`` package counts,
    so an installed copy inside some other repository reports None.
    """
    root = (source_root or Path(__file__).resolve().parents[2]).resolve()
    top = _git(["rev-parse", "--show-toplevel"], root)
    if top is None or Path(top).resolve() != root:
        return None
    commit = _git(["rev-parse", "HEAD"], root)
    if not commit:
        return None
    status = _git(["status", "--porcelain", "--untracked-files=no"], root)
    return f"{commit}+dirty" if status else commit


def iso_utc(time_ns: int) -> str:
    """ISO 8601 UTC time with microseconds, e.g. ``2026-01-05T14:15:02.123456Z``."""
    when = datetime.fromtimestamp(time_ns / 1e9, tz=UTC)
    return when.strftime("%Y-%m-%dT%H:%M:%S.%fZ")


#: Columns of the runs table before labels and metrics; metric names may not reuse them.
RUN_COLUMNS: tuple[str, ...] = (
    "run_id",
    "kind",
    "status",
    "complete",
    "controller",
    "optimizer",
    "seed",
    "start_time",
    "end_time",
    "duration_s",
    "scenarios",
    "config_hash",
    "code_revision",
    "path",
    "error",
)
#: Runs-table columns that come from the labels of the same name.
LABEL_COLUMNS: tuple[str, ...] = ("controller", "optimizer")


def check_names(kind: str, names: Mapping[str, Any], reserved: tuple[str, ...] = ()) -> None:
    """Labels and metrics need identifier names that are not runs-table columns."""
    for name in names:
        if not isinstance(name, str) or not _NAME_RE.match(name) or name in reserved:
            raise ToolboxError(
                f"invalid {kind} name {name!r} (letters, digits, '_'; not a runs-table column)"
            )


def config_attachment(path: Path | None, config: Any) -> tuple[str, str, bytes]:
    """``(name, media type, bytes)`` of the config file, or of the config as JSON."""
    if path is None:
        return "config.json", "application/json", to_json(config).encode("utf-8")
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ToolboxError(f"cannot read config file {path}: {exc.strerror}") from None
    return path.name, _MEDIA_TYPES.get(path.suffix, "text/plain"), data
