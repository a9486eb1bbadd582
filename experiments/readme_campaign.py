"""Write the README's quick-campaign block from what ``sosmc campaign --quick`` prints.

Runs (or resumes, from ``--out``) ``sosmc campaign --quick`` in the paper
profile, takes the full space's tables exactly as the command prints them, and
the sentences under them from the campaign's own numbers (the report's
functions), and replaces the README's block between the markers::

    <!-- readme_campaign.py: begin -->
    ...
    <!-- readme_campaign.py: end -->

Usage, from the repository root::

    python experiments/readme_campaign.py            # rewrite the block in README.md
    python experiments/readme_campaign.py --print    # print it instead
    python experiments/readme_campaign.py --check    # exit 1 when README.md differs
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

from toolbox.campaign.report_claims import tally
from toolbox.campaign.report_text import feasibility_words, spread_words
from toolbox.campaign.summary import PAPER_CLAIMS

README = Path("README.md")
BEGIN, END = "<!-- readme_campaign.py: begin -->", "<!-- readme_campaign.py: end -->"
SPACE = "full"


def sosmc(args: list[str]) -> str:
    """Stdout of ``sosmc ARGS`` (this interpreter's toolbox); exits on failure."""
    proc = subprocess.run(
        [sys.executable, "-m", "toolbox", *args], capture_output=True, text=True, check=False
    )
    if proc.returncode != 0:
        raise SystemExit(f"sosmc {' '.join(args)} failed: {proc.stderr.strip()[-500:]}")
    return proc.stdout


def space_text(printed: str, space: str) -> str:
    """The lines the command printed for ``space``: from ``<space> space: winners
    ranked`` to the next space or the closing ``... tasks ran`` line."""
    lines = printed.splitlines()
    head = f"{space} space: winners ranked "
    start = next(i for i, line in enumerate(lines) if line.startswith(head))
    out: list[str] = []
    for line in lines[start:]:
        if out and (" space: winners ranked " in line or " tasks ran, " in line):
            break
        out.append(line)
    return "\n".join(out).strip()


def sentences(summary: dict[str, Any], space: str) -> str:
    """The paragraph under the tables, every sentence from the campaign's numbers."""
    summ = summary["tuning"][space]
    margin = summary["settings"]["equivalence_margin"]
    lo, hi = min(PAPER_CLAIMS.values()), max(PAPER_CLAIMS.values())
    seeds = summary["settings"]["seeds"]
    rows = [r for r in summ["improvement"] if r["paper_pct"] is not None]
    spread = spread_words(summ, margin)
    return (
        f"With {seeds} seeds in the {space} space, {feasibility_words(summ)}; the "
        f"{spread} The paper's claims (SAR {lo:g}-{hi:g} % better): {tally(rows)}."
    )


def block(out: Path) -> str:
    """The README block (markers included)."""
    printed = sosmc(["campaign", "--quick", "--out", str(out)])
    summary = json.loads(sosmc(["campaign", "--quick", "--json", "--out", str(out)]))
    return "\n".join(
        [BEGIN, "```", space_text(printed, SPACE), "```", "", sentences(summary, SPACE), END]
    )


def replace_block(text: str, new: str) -> str:
    """``text`` with its marked block replaced by ``new``."""
    if BEGIN not in text or END not in text:
        raise SystemExit(f"{README}: no {BEGIN} ... {END} block")
    head, rest = text.split(BEGIN, 1)
    return head + new + rest.split(END, 1)[1]


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("logs/campaigns/readme-quick"))
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--print", action="store_true", help="print the block, write nothing")
    mode.add_argument("--check", action="store_true", help="exit 1 when README.md differs")
    args = p.parse_args()
    new = block(args.out)
    if args.print:
        print(new)
        return 0
    text = README.read_text()
    updated = replace_block(text, new)
    if args.check:
        return int(updated != text)
    README.write_text(updated)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
