"""docs/export.md's worked examples, run as the page says: export, build, run, same output;
the API block is the header's, and the designs docs/design.md lists are exportable gains."""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
from pathlib import Path

import pytest

from toolbox.cli import main
from toolbox.control.gains import check_gain_range
from toolbox.control.settings import LAWS

DOC = Path(__file__).resolve().parents[1] / "docs" / "export.md"

pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler")


def blocks(kind: str) -> list[str]:
    """The fenced blocks of one language in the page, in order."""
    return re.findall(rf"```{kind}\n(.*?)```", DOC.read_text(), re.S)


def examples() -> list[tuple[str, str, str, str]]:
    """The page's worked examples in order: (export command, C program, build command,
    printed text), each program named by its first comment (``/* vehicle.c: ...``)."""
    shell = [b.strip() for b in blocks("sh")]
    exports = [b for b in shell if b.startswith("sosmc export") and "nomoto_stable" in b]
    builds = [b for b in shell if b.startswith("cc ")]
    programs = [b for b in blocks("c") if "int main(void)" in b]
    printed = blocks("text")
    assert len(exports) == len(builds) == len(programs) == len(printed) == 2
    return list(zip(exports, programs, builds, printed, strict=True))


@pytest.mark.parametrize("index", [0, 1], ids=["vehicle", "slowdown"])
def test_the_worked_examples_export_build_and_print_what_the_page_says(
    index: int,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    export, source, build, printed = examples()[index]
    monkeypatch.chdir(tmp_path)
    argv = shlex.split(export)
    assert argv[:2] == ["sosmc", "export"]
    assert main(argv[1:]) == 0
    capsys.readouterr()
    name = re.match(r"/\* (\w+\.c):", source)
    assert name is not None and name.group(1) in build
    (tmp_path / name.group(1)).write_text(source)
    proc = subprocess.run(build, shell=True, capture_output=True, text=True, check=False)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    assert proc.stdout == printed


def test_every_design_docs_design_md_lists_is_in_the_gain_range() -> None:
    """The gains ``docs/design.md`` reports (tuned designs, e.g. a PID ``ki`` of 4.5e-7
    where the search met its bound 0) are gains the toolbox accepts, so each can be
    simulated, stepped and exported: the rule and the page agree."""
    text = (DOC.parent / "design.md").read_text()
    rows = re.findall(r"((?:[a-z0-9]+ = [-+.e0-9]+(?:, )?){3,4})", text)
    laws = {tuple(n for n, _ in (kv.split(" = ") for kv in row.split(", "))): row for row in rows}
    assert len(rows) >= 5 and ("kp", "ki", "kd") in laws
    by_names = {LAWS[k].gain_names: LAWS[k] for k in LAWS}
    for row in rows:
        gains = dict(kv.split(" = ") for kv in row.split(", "))
        law = by_names[tuple(gains)]
        check_gain_range(law, [float(v) for v in gains.values()], "docs/design.md")


def _declarations(text: str) -> set[str]:
    """The C statements of ``text``, comments dropped and white space folded."""
    code = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    code = "\n".join(line for line in code.splitlines() if not line.startswith("#"))
    return {" ".join(part.split()) for part in code.split(";") if part.strip()}


def test_the_api_block_is_the_generated_header(tmp_path: Path) -> None:
    """Every declaration the page lists is the export's header's, word for word."""
    assert main(["export", "--out", str(tmp_path)]) == 0
    header = _declarations((tmp_path / "hc.h").read_text())
    api = next(b for b in blocks("c") if "hc_state_size" in b and "int main" not in b)
    listed = _declarations(api)
    assert len(listed) == 9 and listed <= header, listed - header
