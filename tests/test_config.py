"""Config files: the shipped default equals the built-in defaults; strict keys and types."""

from __future__ import annotations

from pathlib import Path

import pytest

from toolbox.config import Config, load_config
from toolbox.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]


def test_shipped_default_config_equals_builtin_defaults() -> None:
    assert load_config(ROOT / "experiments" / "configs" / "default.toml") == Config()


@pytest.mark.parametrize(
    ("text", "culprit"),
    [
        ("[campaign]\nseeds = 0\n", "campaign.seeds"),
        ("[campaign]\noptimizers = ['sar', 'pso']\n", "pso"),
        ("[tuning]\nbudget = 'many'\n", "tuning.budget"),
        ("[controller.sosmc]\nlam = true\n", "controller.sosmc.lam"),
        ("[nonsense]\n", "nonsense"),
        ("[controller]\nrate_hz = 30.0\n", "whole multiple"),
        ("[[simulation.custom]]\nname = 'setpoint1'\n", "simulation.custom.name"),
        ("[[simulation.custom]]\nname = 'x'\nduration = 0.001\n", "duration"),
        ("[simulation]\ndt = -0.01\n", "bad.toml: simulation.dt"),
        ("[tuning]\noptimizer = 'pso'\n", "tuning.optimizer = 'pso'"),
        ("[tuning.pid]\nkp_bounds = [0.0, 1.0]\n", "tuning.pid.kp_bounds"),
        ("[tuning.fosmc]\nk_bounds = [1.0]\n", "tuning.fosmc.k_bounds"),
        ("[tuning.pid]\nlam_bounds = [0.1, 1.0]\n", "unknown key 'lam_bounds'"),
        ("[controller.sosmc]\ndiscretisation = 'semi'\n", "controller.sosmc.discretisation"),
    ],
)
def test_bad_values_name_the_file_and_key(tmp_path: Path, text: str, culprit: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        load_config(path)
    message = str(err.value)
    assert culprit in message and "\n" not in message
