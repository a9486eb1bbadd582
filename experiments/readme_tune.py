"""Write the README's ``sosmc tune`` example from what the command prints.

Runs ``sosmc tune`` (the paper profile, SAR on the full space, seed 0) with its
run folder in a temporary ``logs/``, and replaces the README's block between the
markers with its output::

    <!-- readme_tune.py: begin -->
    ...
    <!-- readme_tune.py: end -->

The wall time and the run folder differ from run to run: the block keeps the
README's (a time measured on a loaded machine says nothing; ``--time`` writes the
measured one), and ``--check`` compares everything else. Usage, from any folder::

    python experiments/readme_tune.py            # rewrite the block in README.md
    python experiments/readme_tune.py --print    # print it instead
    python experiments/readme_tune.py --check    # exit 1 when README.md differs
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"
BEGIN, END = "<!-- readme_tune.py: begin -->", "<!-- readme_tune.py: end -->"
#: What changes from run to run: the wall time and the run folder's time and id.
VOLATILE = (re.compile(r"FEs in [0-9.]+ s"), re.compile(r"logs/\S+"))


def printed() -> str:
    """What ``sosmc tune`` prints, with its run folder shown as ``logs/<run id>``."""
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.run(
            [sys.executable, "-m", "toolbox", "tune", "--logs", str(Path(tmp) / "logs")],
            capture_output=True, text=True, check=False, cwd=tmp,
        )  # fmt: skip
        if proc.returncode != 0:
            raise SystemExit(f"sosmc tune failed: {proc.stderr.strip()[-500:]}")
        return proc.stdout.replace(str(Path(tmp)) + "/", "").strip()


def masked(text: str) -> str:
    """``text`` without what changes from run to run."""
    for pattern in VOLATILE:
        text = pattern.sub("<volatile>", text)
    return text


def keep_volatile(new: str, old: str) -> str:
    """``new`` with its wall time and run folder taken from ``old`` (where it has them)."""
    for pattern in VOLATILE:
        found = pattern.search(old)
        if found:
            text = found.group(0)
            new = pattern.sub(lambda _m: text, new, count=1)  # noqa: B023 (used at once)
    return new


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--print", action="store_true", help="print the block, write nothing")
    mode.add_argument("--check", action="store_true", help="exit 1 when README.md differs")
    p.add_argument("--time", action="store_true", help="write the measured wall time")
    args = p.parse_args()
    new = f"{BEGIN}\n```\n{printed()}\n```\n{END}"
    if args.print:
        print(new)
        return 0
    text = README.read_text(encoding="utf-8")
    if BEGIN not in text or END not in text:
        raise SystemExit(f"{README}: no {BEGIN} ... {END} block")
    head, rest = text.split(BEGIN, 1)
    old, tail = rest.split(END, 1)
    updated = head + (new if args.time else keep_volatile(new, old)) + tail
    if args.check:
        return int(masked(updated) != masked(text))
    README.write_text(updated, encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
