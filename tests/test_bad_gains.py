"""Gains handed in wrongly: a bool is not a gain, and an empty ``--gains`` item is not skipped."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import toolbox
from toolbox.commands.common import parse_floats
from toolbox.errors import ConfigError

NOMINAL = {"dt": 0.01, "delta_max": 0.26, "C1": -0.5, "C2": -6.8, "C3": 1.6}


@pytest.mark.parametrize(
    "gains",
    [[True, 0.5, 1.5, 1.0], [0.5, np.True_, 1.5, 1.0], (1.0, 0.5, 1.5, False)],
    ids=["bool", "numpy-bool", "tuple"],
)
def test_a_bool_among_the_gains_is_refused_not_read_as_one(gains: list) -> None:
    with pytest.raises(ConfigError, match=r"^HeadingController: gains .* must be real numbers$"):
        toolbox.HeadingController.from_nominal("sosmc", gains, **NOMINAL)
    with pytest.raises(ConfigError, match=r"^simulate: .*must be real numbers$"):
        toolbox.simulate(gains=gains, scenarios="setpoint1")


def test_numbers_of_every_kind_are_still_gains() -> None:
    for gains in (
        [1, 0.5, 1.5, 1.0],
        np.array([1.0, 0.5, 1.5, 1.0]),
        [np.float32(1.0), 0.5, 1.5, 1],
    ):
        ctrl = toolbox.HeadingController.from_nominal("sosmc", gains, **NOMINAL)
        assert ctrl.gains["lam"] == 1.0


@pytest.mark.parametrize("text", ["0.5,,1", "0.5,1,", ",0.5", ","])
def test_an_empty_item_in_a_number_list_is_an_error(text: str) -> None:
    with pytest.raises(ConfigError, match=r"--gains .*: empty item \d"):
        parse_floats(text, "--gains")


@pytest.mark.parametrize("text", ["0.5,1,2", "0.5, 1, 2", "0.5 1 2", " 0.5,1,2 "])
def test_commas_and_spaces_separate_numbers(text: str) -> None:
    assert parse_floats(text, "--gains").tolist() == [0.5, 1.0, 2.0]


@pytest.mark.parametrize("gains", ["0.328,0.439,1.962,0.221,", "0.328,,0.439,1.962,0.221"])
def test_the_command_line_refuses_an_empty_gain_before_running(gains: str, tmp_path: Path) -> None:
    logs = tmp_path / "logs"
    cmd = [sys.executable, "-m", "toolbox", "certify", "--profile", "engineering", "--gains"]
    done = subprocess.run(
        [*cmd, gains, "--plants", "0", "--logs", str(logs)],
        cwd=tmp_path, capture_output=True, text=True, check=False, timeout=120,
    )  # fmt: skip
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "--gains" in lines[0] and "empty item" in lines[0]
    assert not logs.exists() and done.stdout == ""
