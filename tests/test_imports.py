"""Import structure: no cycle between the settings of the domains; a light ``--help``."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

#: Modules that a cycle between config, control, sim and tuning would break when
#: imported first in a fresh interpreter.
FIRST = (
    "toolbox.config",
    "toolbox.control",
    "toolbox.control.settings",
    "toolbox.control.factory",
    "toolbox.sim.controller",
    "toolbox.sim.settings",
    "toolbox.sim.setup",
    "toolbox.tuning.settings",
    "toolbox.tuning.run",
    "toolbox.tuning.screen",
    "toolbox.certificate.settings",
    "toolbox.certificate.run",
    "toolbox.campaign.settings",
    "toolbox.campaign.runner",
    "toolbox.requirements",
    "toolbox.profiles",
)
HEAVY = ("numpy", "scipy", "casadi", "pandas", "matplotlib", "control", "tqdm")


def _python(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=False, timeout=120
    )


@pytest.mark.parametrize("module", FIRST)
def test_each_module_imports_first_in_a_fresh_interpreter(module: str) -> None:
    proc = _python(f"import {module}; import toolbox.config; import toolbox.control.factory")
    assert proc.returncode == 0, proc.stderr


def test_building_the_parser_imports_nothing_heavy() -> None:
    proc = _python(
        "import sys\n"
        "from toolbox.cli import build_parser\n"
        "build_parser()\n"
        f"heavy = sorted(m for m in sys.modules if m.split('.')[0] in {HEAVY!r})\n"
        "print(','.join(heavy))\n"
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "", f"build_parser imported {proc.stdout.strip()}"


def test_the_layer_contracts_hold() -> None:
    """The import-linter contracts of pyproject.toml (docs/architecture.md's layer
    order): the operation bundles at the bottom, benchmarks and the command line on
    top, models and laws without the config, recording without the laws."""
    root = Path(__file__).resolve().parents[1]
    lint = Path(sys.executable).with_name("lint-imports")
    done = subprocess.run(
        [str(lint), str(root / "pyproject.toml"), "--no-cache"],
        cwd=root, capture_output=True, text=True, check=False, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-2000:]
    assert "0 broken" in done.stdout


def test_the_documented_stack_is_the_contract() -> None:
    """docs/architecture.md's list of layers is the layers contract, layer by layer."""
    root = Path(__file__).resolve().parents[1]
    contracts = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["importlinter"]
    layers = next(c for c in contracts["contracts"] if c["type"] == "layers")["layers"]
    contract = [{m.strip() for m in layer.split(":")} for layer in layers]
    text = (root / "docs" / "architecture.md").read_text()
    block = text.split("<!-- layers:", 1)[1].split("<!-- end of the layers -->", 1)[0]
    lines = [line.split(":", 1)[0] for line in block.splitlines()[1:] if line.strip()]
    documented = [{f"toolbox.{n}" for n in re.findall(r"`(\w+)`", line)} for line in lines]
    assert documented == contract
