"""Named gains: every law declares its gains; one conversion between names and arrays."""

from __future__ import annotations

import numpy as np
import pytest

from toolbox.config import Config
from toolbox.control.fosmc import FirstOrderSMC
from toolbox.control.gains import gain_columns, gain_names, gains_to_array, gains_to_dict
from toolbox.control.pid import PID
from toolbox.control.settings import LAWS, FoSMCGains
from toolbox.control.sosmc import SuperTwisting
from toolbox.errors import ConfigError


@pytest.mark.parametrize("law", list(LAWS.values()))
def test_gain_names_come_from_the_specs(law: type) -> None:
    assert law.gain_names == tuple(s.name for s in law.gain_specs)
    assert gain_names(law) == law.gain_names
    for spec in law.gain_specs:
        low, high = spec.bounds
        assert (low > 0 if spec.strictly_positive else low >= 0) and low < high
        assert spec.unit and spec.description


def test_names_of_each_law() -> None:
    assert SuperTwisting.gain_names == ("lam", "mu1", "mu2", "wt")
    assert FirstOrderSMC.gain_names == ("lam", "k", "phi")
    assert PID.gain_names == ("kp", "ki", "kd")


def test_conversion_goes_by_name_not_by_order() -> None:
    row = gains_to_array(PID, {"kd": 3.0, "kp": 1.0, "ki": 2.0})
    assert row.tolist() == [1.0, 2.0, 3.0]
    assert gains_to_dict(PID, row) == {"kp": 1.0, "ki": 2.0, "kd": 3.0}
    assert list(gains_to_dict(PID, row)) == ["kp", "ki", "kd"]
    cols = gain_columns(SuperTwisting, np.array([[1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 7.0, 8.0]]))
    assert cols["wt"].tolist() == [4.0, 8.0]


@pytest.mark.parametrize(
    ("gains", "culprit"),
    [
        ({"kp": 1.0, "ki": 0.1, "kd": 1.0, "lam": 0.5}, "no gain 'lam'"),
        ({"kp": 1.0, "kd": 1.0}, "'ki' is missing"),
    ],
)
def test_unknown_or_missing_names_are_rejected(gains: dict, culprit: str) -> None:
    with pytest.raises(ConfigError, match=culprit) as err:
        gains_to_array(PID, gains)
    assert "\n" not in str(err.value)


def test_wrong_length_row_is_rejected() -> None:
    with pytest.raises(ConfigError, match="takes 4 gains"):
        gains_to_dict(SuperTwisting, [1.0, 2.0])


@pytest.mark.parametrize("kind", list(LAWS))
def test_configured_gains_default_to_the_declared_ones(kind: str) -> None:
    law = LAWS[kind]
    named = Config().controller.gains(kind)
    assert named == {s.name: s.default for s in law.gain_specs}
    assert Config().controller.gain_vector(kind).tolist() == [s.default for s in law.gain_specs]


def test_one_default_switching_function() -> None:
    assert FirstOrderSMC.__dataclass_fields__["switching"].default == FoSMCGains().switching


@pytest.mark.parametrize("kind", list(LAWS))
def test_default_bounds_come_from_the_law(kind: str) -> None:
    law = LAWS[kind]
    assert Config().tuning.bounds(kind) == {s.name: s.bounds for s in law.gain_specs}


def test_the_light_option_module_knows_every_law() -> None:
    from toolbox.commands.options import CONTROLLER_NAMES

    assert tuple(LAWS) == CONTROLLER_NAMES


def test_bounds_of_an_unknown_law_are_an_error() -> None:
    with pytest.raises(ConfigError, match="controller = 'lqr'"):
        Config().tuning.bounds("lqr")
