"""JSON in one place: plain values, the config digest, printing and atomic files.

One rule for every JSON the toolbox prints or writes: standard JSON (no ``NaN``
or ``Infinity`` tokens), numpy scalars and arrays as Python values, tuples and
paths as lists and strings, ``NaN`` as ``null`` and infinities as the strings
``"inf"`` and ``"-inf"`` (an infinite setting, e.g. an unlimited rudder rate,
stays distinguishable from a missing value). Importing this module is cheap
(standard library only), so command-line front ends can use it.
"""

from __future__ import annotations

import errno
import hashlib
import json
import math
import os
import sys
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TextIO

#: Hex digits of :func:`config_hash` (48 bits: collisions need ~16 M configs).
HASH_LENGTH = 12


def plain(value: Any) -> Any:
    """``value`` as plain JSON types (dict, list, str, int, float, bool, None).

    Mappings keep their order (keys become strings); numpy values become Python
    values via ``tolist()``/``item()``; NaN becomes None and +-inf ``"inf"``/``"-inf"``.
    """
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        return plain(value.tolist())  # numpy arrays and scalars
    if isinstance(value, float):
        if math.isnan(value):
            return None
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return value
    if isinstance(value, Path):
        return str(value)
    return value


def dumps(value: Any, indent: int | None = 2, sort_keys: bool = False) -> str:
    """Standard JSON text of :func:`plain` ``(value)``."""
    return json.dumps(plain(value), indent=indent, sort_keys=sort_keys, allow_nan=False)


def config_hash(config: Any) -> str:
    """:data:`HASH_LENGTH` hex digits of the SHA-256 of ``config`` as canonical JSON.

    Canonical: keys sorted, no whitespace, values through :func:`plain` (so a
    tuple and a list, or a numpy float and a float, hash alike).
    """
    text = json.dumps(plain(config), sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:HASH_LENGTH]


def print_json(value: Any, indent: int | None = 2, out: TextIO | None = None) -> None:
    """Print ``value`` as one JSON document on stdout (or ``out``).

    A reader that went away (``sosmc ... | head``) ends the process quietly.
    """
    stream = out or sys.stdout
    try:
        stream.write(dumps(value, indent=indent) + "\n")
        stream.flush()
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), stream.fileno())
        raise SystemExit(141) from None


def write_json_atomic(
    path: Path,
    value: Any,
    indent: int | None = 2,
    sort_keys: bool = False,
    *,
    in_place_when_full: bool = False,
) -> None:
    """Write ``value`` as JSON to ``path``; readers never see a half-written file.

    The text goes to a temporary file in the same folder, which is renamed over
    ``path``; on any failure the temporary file is removed and ``path`` is untouched.

    With ``in_place_when_full``, a full disk (no room for the temporary file)
    makes ``path``, when it exists, be overwritten in place instead: the new
    text fits in the blocks the old file holds when it is not much longer, and
    a last status is worth more than atomicity then.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = dumps(value, indent=indent, sort_keys=sort_keys) + "\n"
    try:
        _replace_with(path, text)
    except OSError as exc:
        if not (in_place_when_full and exc.errno in _FULL and path.is_file()):
            raise
        with path.open("r+", encoding="utf-8") as fh:
            fh.write(text)
            fh.truncate()


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` (its folder created); readers never see half a file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    _replace_with(path, text)


#: ``errno`` values of a full disk or an exhausted quota.
_FULL = (errno.ENOSPC, errno.EDQUOT)


def _replace_with(path: Path, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path`` and rename it over ``path``."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
