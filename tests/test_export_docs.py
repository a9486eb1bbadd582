"""docs/export.md's worked example, run as the page says: export, build, run, same output."""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
from pathlib import Path

import pytest

from toolbox.cli import main

DOC = Path(__file__).resolve().parents[1] / "docs" / "export.md"

pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler")


def blocks(kind: str) -> list[str]:
    """The fenced blocks of one language in the page, in order."""
    return re.findall(rf"```{kind}\n(.*?)```", DOC.read_text(), re.S)


def test_the_worked_example_exports_builds_and_prints_what_the_page_says(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    shell = [b.strip() for b in blocks("sh") if "vehicle" in b or "nomoto_stable" in b]
    export, build = shell
    argv = shlex.split(export)
    assert argv[:2] == ["sosmc", "export"]
    assert main(argv[1:]) == 0
    capsys.readouterr()
    source = next(b for b in blocks("c") if "int main(void)" in b)
    (tmp_path / "vehicle.c").write_text(source)
    proc = subprocess.run(build, shell=True, capture_output=True, text=True, check=False)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    printed = blocks("text")[-1]
    assert proc.stdout == printed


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
