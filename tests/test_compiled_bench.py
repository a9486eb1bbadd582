"""``sosmc bench`` on a tiny problem: JSON keys, table, one-line errors.

The JSON run compiles two kernels and times three simulators (several seconds):
it is marked ``slow`` (``pytest -m slow`` runs it).
"""

from __future__ import annotations

import json

import pytest

from toolbox.cli import main
from toolbox.sim.compiled import find_compiler

TINY = ("--candidates", "3", "--steps", "40", "--repeats", "1")
TINY_PC = ("--pc-candidates", "1", "--pc-steps", "20")


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(["bench", *argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.slow
@pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
def test_bench_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(capsys, *TINY, *TINY_PC, "--json")
    rep = json.loads(out)
    assert code == 0
    for key in (
        "compiled_candidate_steps_per_s",
        "compiled_ensemble_candidate_steps_per_s",
        "numpy_candidate_steps_per_s",
        "python_control_steps_per_s",
        "compiled_over_python_control",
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
