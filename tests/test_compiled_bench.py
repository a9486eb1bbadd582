"""``sosmc bench`` on a tiny problem: JSON keys, table, one-line errors.

The JSON run compiles two kernels and times three simulators (several seconds):
it is marked ``slow`` (``pytest -m slow`` runs it).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from toolbox.bench.bound import bound_command, bound_rate, build_bound
from toolbox.cli import main
from toolbox.sim.compiled import find_compiler

TINY = ("--candidates", "3", "--steps", "40", "--repeats", "1")
TINY_PC = ("--pc-candidates", "1", "--pc-steps", "20")

#: A stand-in bound: reports 2 B N candidate-steps/s.
FAKE_BOUND = """/* A stand-in for a hand-written bound.
   gcc -O2 -DSCALE=2 fake_bound.c -lm */
#include <stdio.h>
#include <stdlib.h>
int main(int argc, char **argv) {
  double b = atof(argv[1]), n = atof(argv[2]);
  printf("{\\"candidate_steps_per_s\\": %.6g, \\"checksum\\": 1}\\n", b * n * SCALE);
  return 0;
}
"""


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(["bench", *argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.slow
@pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
def test_bench_json(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    bound = tmp_path / "fake_bound.c"
    bound.write_text(FAKE_BOUND, encoding="utf-8")
    code, out, _ = _run(capsys, *TINY, *TINY_PC, "--bound", str(bound), "--json")
    rep = json.loads(out)
    assert code == 0
    assert rep["bound_candidate_steps_per_s"] == 2 * 3 * 40 and rep["bound_source"] == bound.name
    one = rep["compiled_one_thread_candidate_steps_per_s"]
    assert rep["one_thread_over_bound"] == pytest.approx(one / 240)
    for key in (
        "compiled_candidate_steps_per_s",
        "compiled_ensemble_candidate_steps_per_s",
        "numpy_candidate_steps_per_s",
        "python_control_steps_per_s",
        "compiled_over_python_control",
        "compiled_one_thread_candidate_steps_per_s",
        "vector_width",
        "first_compile_s",
        "cached_load_s",
    ):
        assert rep[key] > 0, key
    assert rep["candidates"] == 3 and rep["steps"] == 40
    assert rep["compiled_kernels"] == 1  # the nominal plant and the ensemble share it


@pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
def test_bench_table(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(capsys, *TINY, *TINY_PC)
    assert code == 0 and "python-control loop" in out and "first compile" in out
    assert "a plant per candidate" in out


def test_bench_rejects_bad_sizes(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _run(capsys, "--candidates", "0")
    assert code == 2 and err.count("\n") == 1 and "--candidates" in err


@pytest.mark.skipif(shutil.which("gcc") is None, reason="no gcc")
def test_bound_is_built_with_its_header_line_and_run_with_b_and_n(tmp_path: Path) -> None:
    source = tmp_path / "fake_bound.c"
    source.write_text(FAKE_BOUND, encoding="utf-8")
    assert bound_command(source) == ["gcc", "-O2", "-DSCALE=2", str(source), "-lm"]
    exe = build_bound(source, tmp_path)
    assert bound_rate(exe, 8, 100) == 1600.0


def test_bench_rejects_a_bound_without_gcc_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    source = tmp_path / "plain.c"
    source.write_text("/* no build line */\nint main(void) { return 0; }\n", encoding="utf-8")
    code, _, err = _run(capsys, "--bound", str(source))
    assert code == 2 and err.count("\n") == 1 and "gcc" in err and "plain.c" in err
    code, _, err = _run(capsys, "--bound", str(tmp_path / "missing.c"))
    assert code == 2 and err.count("\n") == 1 and "missing.c" in err
