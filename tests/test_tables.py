"""One cell rule for every table, on the terminal and in the markdown reports."""

from __future__ import annotations

import math

import numpy as np
import pytest

from toolbox.commands.campaign import PhaseProgress
from toolbox.tables import cell, md_table, text_table

CASES = [
    (None, "-"), (math.nan, "-"), (np.float32("nan"), "-"), (True, "yes"), (np.bool_(False), "no"),
    (math.inf, "inf"), (-np.inf, "-inf"), (0.123456, "0.1235"), (np.float32(2.5), "2.5"),
    (3, "3"), (np.int64(7), "7"), ("sar", "sar"),
]  # fmt: skip


@pytest.mark.parametrize(("value", "text"), CASES)
def test_one_cell_rule_in_both_tables(value: object, text: str) -> None:
    assert cell(value) == text
    assert md_table(["x"], [[value]]).splitlines()[2] == f"| {text} |"
    assert text_table(["x"], [[value]]).splitlines()[2].strip() == text


def test_text_table_aligns_columns() -> None:
    lines = text_table(["name", "J"], [["sar", 11.88], ["gso", None]]).splitlines()
    assert lines == ["name      J", "----  -----", " sar  11.88", " gso      -"]


def test_campaign_progress_is_a_tqdm_bar_per_phase(capsys: pytest.CaptureFixture[str]) -> None:
    progress = PhaseProgress()
    for done in range(3):
        progress("tuning", done, 2)
    progress("robustness", 1, 4)
    progress.close()
    err = capsys.readouterr().err
    assert "tuning: 100%" in err and "2/2" in err and "robustness:  25%" in err
    assert "\r" in err and progress.bar is None
