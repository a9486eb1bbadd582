"""Write the table of every config key into docs/configuration.md.

The table (between its ``config_docs.py: begin`` and ``end`` markers) comes from
the settings dataclasses (types, defaults) and ``toolbox.config_docs.KEYS``
(units, ranges, meanings)::

    python experiments/config_docs.py          # rewrite the table
    python experiments/config_docs.py --check  # exit 1 if the page is not current
"""

from __future__ import annotations

import argparse
from pathlib import Path

from toolbox.config_docs import render

PAGE = Path(__file__).resolve().parents[1] / "docs" / "configuration.md"
BEGIN, END = "<!-- config_docs.py: begin -->", "<!-- config_docs.py: end -->"


def updated(text: str) -> str:
    """``text`` with the generated table between the markers replaced."""
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return f"{head}{BEGIN}\n{render()}\n{END}{tail}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only check, write nothing")
    args = parser.parse_args()
    text = PAGE.read_text(encoding="utf-8")
    new = updated(text)
    if args.check:
        return 0 if new == text else 1
    PAGE.write_text(new, encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
