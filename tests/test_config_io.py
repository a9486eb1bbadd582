"""The TOML writer: what it writes, the config loader reads back unchanged."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from toolbox.config import load_config
from toolbox.config_io import dumps_toml, to_dict
from toolbox.errors import ConfigError
from toolbox.profiles import load_profile


def test_control_characters_are_escaped_and_read_back() -> None:
    data = {"note": 'a\x7fb\x00c\u2028"q"\\', "odd key.with dot": 1, "ü": "é"}
    text = dumps_toml(data)
    assert "\x7f" not in text and "\x00" not in text
    assert tomllib.loads(text) == data


def test_floats_numpy_paths_and_none() -> None:
    data = {
        "run": {"inf": math.inf, "ninf": -math.inf, "x": np.float64(0.1), "n": np.int64(3)},
        "arr": np.array([1.0, 2.5]),
        "path": Path("logs") / "a.mcap",
        "gone": None,
        "rows": [{"a": 1}, {"a": 2, "b": None}],
    }
    back = tomllib.loads(dumps_toml(data))
    assert back["run"]["inf"] == math.inf and back["run"]["ninf"] == -math.inf
    assert back["run"]["x"] == 0.1 and back["run"]["n"] == 3
    assert back["arr"] == [1.0, 2.5] and back["path"] == str(Path("logs") / "a.mcap")
    assert "gone" not in back and back["rows"] == [{"a": 1}, {"a": 2}]
    assert math.isnan(tomllib.loads(dumps_toml({"v": math.nan}))["v"])


@pytest.mark.parametrize(
    ("data", "culprit"),
    [({"s": {"name": "a\ud800"}}, "s.name: character 1 is a lone surrogate"),
     ({"xs": [1, None]}, "xs[1]: None cannot be written")],
)  # fmt: skip
def test_values_toml_cannot_hold_name_the_key(data: dict, culprit: str) -> None:
    with pytest.raises(ConfigError, match=culprit.replace("[", r"\[").replace("]", r"\]")):
        dumps_toml(data)


@pytest.mark.parametrize("profile", ["paper", "engineering"])
def test_profile_round_trips_through_the_writer(profile: str, tmp_path: Path) -> None:
    cfg = load_profile(profile)
    path = tmp_path / "c.toml"
    path.write_text(dumps_toml(to_dict(cfg)), encoding="utf-8")
    assert load_config(path) == cfg
