"""Output helpers shared by the recording commands (JSON records, warnings)."""

from __future__ import annotations

import sys
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import pandas as pd

from toolbox.jsonio import plain, print_json

__all__ = ["frame_records", "print_json", "warnings_to_stderr"]


def frame_records(frame: pd.DataFrame) -> list[dict[str, Any]]:
    """Rows of ``frame`` as dicts of plain Python values.

    Floats stay Python floats (``json`` writes the shortest text that reads back
    to the same float64), int64 timestamps stay integers.
    """
    columns = {name: [plain(v) for v in frame[name].tolist()] for name in frame.columns}
    names = list(columns)
    return [dict(zip(names, row, strict=True)) for row in zip(*columns.values(), strict=True)]


@contextmanager
def warnings_to_stderr() -> Iterator[None]:
    """Print warnings raised inside the block as ``warning: ...`` lines on stderr."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            yield
        finally:
            for message in dict.fromkeys(str(item.message) for item in caught):
                print(f"warning: {message}", file=sys.stderr)
