"""On-disk cache of eq. 15 reports: the certified bound is computed once per input.

The certified ``Phi`` (:mod:`toolbox.symbolic.certify`) takes one to two seconds
and the multi-start NLP before it a fraction of one; both are deterministic
functions of the sliding derivation's ``a_dot`` expression, the gains, the
nominal rudder effectiveness, the discretisation label and the envelope
(which holds the NLP's seed and the certificate's tolerance). The cache key is
the SHA-256 of those inputs, with ``a_dot`` as CasADi serialises it (every constant
exact, so the model, the nominal model and ``use_beta`` are in it) and the source text of the
modules that compute the report (so an edit of the analysis never reads a stale
entry), in the spirit of the compiled kernels' cache. Entries live beside the
kernels (:func:`toolbox.sim.compiled.build.cache_directory`:
``$SOSMC_CACHE_DIR``, ...), one JSON file each, written atomically; a missing,
unreadable or foreign entry is recomputed. A cached report is the stored one,
its ``nlp_seconds`` and ``certify_seconds`` included (the time the computation
took when it ran).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

#: Modules whose source is part of the key (what turns the inputs into a report).
SOURCES = (
    "certify", "conditions", "enclosure", "envelope", "interval", "interval_float", "lyapunov",
    "model", "report", "sx_replay",
)  # fmt: skip
#: Format tag of an entry.
FORMAT = "sosmc-conditions-1"


def default_directory() -> Path | None:
    """The kernels' cache directory, or ``None`` (no caching) when it cannot be created."""
    from toolbox.sim.compiled.build import cache_directory

    try:
        return cache_directory()
    except OSError:
        return None


def cache_key(inputs: Mapping[str, Any]) -> str:
    """24 hex digits of the SHA-256 of ``inputs`` (canonical JSON) and :data:`SOURCES`."""
    digest = hashlib.sha256(FORMAT.encode())
    digest.update(json.dumps(_encode(inputs), sort_keys=True).encode())
    here = Path(__file__).parent
    for name in SOURCES:
        digest.update((here / f"{name}.py").read_bytes())
    return digest.hexdigest()[:24]


def cached(
    inputs: Mapping[str, Any],
    compute: Callable[[], dict[str, Any]],
    cache_dir: Path | None,
) -> dict[str, Any]:
    """The report dict of ``inputs``: read from ``cache_dir``, else ``compute()`` and store.

    ``cache_dir=None`` always computes (and stores nothing).
    """
    if cache_dir is None:
        return compute()
    path = cache_dir / f"conditions_{cache_key(inputs)}.json"
    try:
        entry = json.loads(path.read_text(encoding="utf-8"), object_hook=_decode)
        if entry.get("format") == FORMAT and entry.get("inputs") == _plain_inputs(inputs):
            return dict(entry["report"])
    except (OSError, ValueError, AttributeError):
        pass
    report = compute()
    _store(path, {"format": FORMAT, "inputs": inputs, "report": report})
    return report


def _plain_inputs(inputs: Mapping[str, Any]) -> Any:
    """``inputs`` as they read back from JSON (tuples as lists)."""
    return json.loads(json.dumps(_encode(inputs)), object_hook=_decode)


def _store(path: Path, entry: Mapping[str, Any]) -> None:
    """Write ``entry`` atomically; a cache that cannot be written is skipped."""
    from toolbox.jsonio import write_json_atomic

    with contextlib.suppress(OSError):
        write_json_atomic(path, _encode(entry), indent=None)


def _encode(value: Any) -> Any:
    """JSON-ready ``value``; a non-finite float becomes ``{"__float__": "inf"}`` (or nan, -inf)."""
    if isinstance(value, Mapping):
        return {str(k): _encode(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_encode(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return {"__float__": repr(value)}
    return value


def _decode(obj: dict[str, Any]) -> Any:
    """Inverse of :func:`_encode` for one JSON object."""
    if obj.keys() == {"__float__"}:
        return float(obj["__float__"])
    return obj
