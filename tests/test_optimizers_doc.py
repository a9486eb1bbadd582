"""docs/optimizers.md's section on constraints: generated, and true of the code."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from toolbox.optim import OPTIMIZERS, make_optimizer

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def generator() -> ModuleType:
    """experiments/validate_optimizers.py as a module (experiments/ is not a package)."""
    spec = importlib.util.spec_from_file_location(
        "validate_optimizers", ROOT / "experiments" / "validate_optimizers.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_document_holds_the_generated_constraints_section(generator: ModuleType) -> None:
    section = "\n".join(generator.constraints_section())
    assert section in (ROOT / "docs" / "optimizers.md").read_text()
    for name in generator.NAMES:  # every optimizer and baseline is described
        assert f"- **{name}**: " in section


@pytest.mark.parametrize("name", OPTIMIZERS)
def test_order_only_algorithms_ignore_the_key_values(name: str, generator: ModuleType) -> None:
    """A strictly increasing map of the costs changes nothing but ABC's roulette."""

    def sphere(X: np.ndarray) -> np.ndarray:
        return np.sum((X - 0.3) ** 2, axis=1)

    bounds = np.array([[-1.0, 1.0]] * 3)
    runs = [
        make_optimizer(name).minimize(fun, bounds, 300, np.random.default_rng(5))
        for fun in (sphere, lambda X: np.sqrt(sphere(X)) + 5.0)
    ]
    same = np.array_equal(runs[0].candidates, runs[1].candidates)
    assert same == generator.KEY_USE[name].startswith("order only")


def test_abc_roulette_weighs_infeasible_sources_by_inverse_violation(
    generator: ModuleType,
) -> None:
    p = generator._roulette([1.0, 5.0, 9.0], [2.0, 1.0, 0.5])  # costs do not matter
    np.testing.assert_allclose(p, [1 / 7, 2 / 7, 4 / 7], rtol=1e-12)
    assert generator._roulette([12.0, 3.0], [0.0, 1e-9])[0] == 1.0  # feasible wins
