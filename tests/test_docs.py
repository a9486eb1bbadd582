"""The docs cannot drift: every key, command and option they name exists.

``docs/configuration.md``'s key table is generated from the settings dataclasses
(``experiments/config_docs.py``) and must be current, with a row for every key;
every ``sosmc COMMAND`` README.md and docs/*.md name is a command, every option
given to it is one of its options, every other ``--option`` is one of a command
or an experiment script (or of the few other tools the pages quote), every
``[section] key`` and ``section.key = value`` is a key of the config, and every file named
by its path exists.
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import subprocess
import sys
import typing
from pathlib import Path

import pytest

from toolbox.cli import build_parser
from toolbox.config_docs import config_keys, render, undocumented
from toolbox.identification.settings import IdentificationSettings

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
#: Options of other tools the pages quote, by tool.
FOREIGN = {
    "--dist": "pytest-xdist", "--durations": "pytest", "--web-viewer": "rerun",
    "--version": "a compiler", "--host": "dask", "--port": "dask", "--nthreads": "dask",
    "--no-dashboard": "dask", "--scheduler-file": "dask",
}  # fmt: skip
#: File-name endings that look like ``section.key`` (``settings.py``).
SUFFIXES = {"py", "toml", "md", "json", "mcap", "rrd", "c", "h", "csv", "png", "so"}
#: Sections of the identification settings file (``sosmc identify --settings``).
IDENTIFICATION = {
    name
    for name, tp in typing.get_type_hints(IdentificationSettings).items()
    if dataclasses.is_dataclass(tp)
}
#: Tables of a vehicle file (``toolbox.identification.vehicle.load_vehicle``).
VEHICLE_FILE = {
    "vehicle", "coefficients", "servo", "normalised",
    "uncertainty.coefficients", "uncertainty.normalised", "uncertainty.servo",
}  # fmt: skip
OPTION = re.compile(r"(?<![\w-])(--[a-z][a-z0-9-]*)")


def _commands() -> dict[str, set[str]]:
    """Every sub-command of ``sosmc`` and its options."""
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {
        name: {o for a in cmd._actions for o in a.option_strings}
        for name, cmd in sub.choices.items()
    }


def _code(text: str) -> list[str]:
    """The inline code spans and the lines of the code blocks of a markdown page."""
    blocks = re.findall(r"```[a-z]*\n(.*?)```", text, re.S)
    spans = re.findall(r"`([^`\n]+)`", re.sub(r"```.*?```", "", text, flags=re.S))
    return spans + [line for block in blocks for line in block.splitlines()]


def test_every_config_key_has_a_row_and_every_row_a_key() -> None:
    missing, unknown = undocumented()
    assert not missing, f"keys without a row in toolbox/config_docs.py: {missing}"
    assert not unknown, f"rows naming keys the settings lack: {unknown}"


def test_configuration_page_is_the_generated_table() -> None:
    text = (ROOT / "docs" / "configuration.md").read_text(encoding="utf-8")
    inside = text.split("<!-- config_docs.py: begin -->\n", 1)[1].split("\n<!--", 1)[0]
    assert inside == render(), "run python experiments/config_docs.py"
    for key in ("coef_scale", "rudder_scale", "equivalence_margin", "budget_ladder"):
        assert f"| {key}" in inside or f", {key}" in inside


def test_every_command_and_option_the_docs_name_exists() -> None:
    commands = _commands()
    every = set().union(*commands.values())
    scripts = "".join(p.read_text(encoding="utf-8") for p in (ROOT / "experiments").rglob("*.py"))
    every |= set(re.findall(r"add_argument\(\s*\"(--[a-z0-9-]+)\"", scripts))
    bad = []
    for page in PAGES:
        for code in _code(page.read_text(encoding="utf-8")):
            for m in re.finditer(
                r"(?:^|[\s/(])sosmc\s+([a-z][a-z0-9-]*)\b(?!:)((?:\s+[^\s|;`]+)*)", code
            ):
                name, rest = m.groups()
                if name not in commands:
                    bad.append(f"{page.name}: sosmc {name}")
                    continue
                bad += [f"{page.name}: sosmc {name} {o}" for o in OPTION.findall(rest)
                        if o not in commands[name]]  # fmt: skip
            bad += [f"{page.name}: {o}" for o in OPTION.findall(code)
                    if o not in every and o not in FOREIGN]  # fmt: skip
    assert not bad, f"named in the docs, absent from the code: {sorted(set(bad))}"


def test_every_config_key_the_docs_name_exists() -> None:
    keys = {f"{s}.{k}" for s, k, _, _ in config_keys()}
    sections = {s for s, _, _, _ in config_keys()}
    sections |= {".".join(s.split(".")[:i]) for s in sections for i in range(1, s.count(".") + 1)}
    bad = []
    for page in PAGES:
        text = page.read_text(encoding="utf-8")
        named = re.findall(r"`\[([a-z_.]+)\]\s+([a-z_][a-z0-9_]*)", text)
        named += [
            (s, k)
            for s, k in re.findall(r"`([a-z_]+(?:\.[a-z_]+)*)\.([a-z_][a-z0-9_]*)\s*=[^`]*`", text)
            if s in sections and k not in SUFFIXES
        ]
        bad += [f"{page.name}: [{s}] {k}" for s, k in named
                if s in sections and f"{s}.{k}" not in keys | sections]  # fmt: skip
        bad += [f"{page.name}: [{s}]" for s in re.findall(r"`\[([a-z_.]+)\]", text)
                if s not in sections | IDENTIFICATION | VEHICLE_FILE]  # fmt: skip
    assert not bad, f"config keys named in the docs that do not exist: {sorted(set(bad))}"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_docs_cite_no_machine_paths(page: Path) -> None:
    assert "/work/" not in page.read_text(encoding="utf-8")


#: The report's provenance line (``toolbox.campaign.report_text.provenance_line``).
PROVENANCE = re.compile(
    r"^- code version: toolbox \S+, commit `[^`]+`; config digest: `(\w+)`", re.M
)


def test_the_report_writes_the_provenance_line_the_results_test_reads() -> None:
    from toolbox.campaign.report_text import provenance_line
    from toolbox.config import Config
    from toolbox.config_io import to_dict
    from toolbox.jsonio import config_hash

    digest = config_hash(to_dict(Config()))
    found = PROVENANCE.search(provenance_line({"config_hash": digest}))
    assert found and found.group(1) == digest


def test_results_page_came_from_the_current_default_config() -> None:
    from toolbox.config import Config
    from toolbox.config_io import to_dict
    from toolbox.jsonio import config_hash

    text = (ROOT / "docs" / "results.md").read_text(encoding="utf-8")
    found = PROVENANCE.search(text)
    assert found, "docs/results.md has no code version / config digest line"
    assert found.group(1) == config_hash(to_dict(Config())), (
        "docs/results.md is from another config: python experiments/reproduce_fig4.py"
    )


def test_every_file_the_docs_name_exists() -> None:
    """Scripts, configs and tests named by their path from the repository root, and the
    modules docs/architecture.md names by their path in the package."""
    bad = []
    for page in PAGES:
        text = page.read_text(encoding="utf-8")
        for path in re.findall(r"(?<![\w/.])((?:experiments|tests)/[\w/]+\.(?:py|toml))", text):
            if not (ROOT / path).exists():
                bad.append(f"{page.name}: {path}")
    architecture = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    for path in re.findall(r"`((?:toolbox/)?[a-z_]+/[a-z_/]+\.py)`", architecture):
        if not (ROOT / path).exists() and not (ROOT / "toolbox" / path).exists():
            bad.append(f"architecture.md: {path}")
    assert not bad, f"files the docs name that do not exist: {sorted(set(bad))}"


def test_the_readme_tune_block_is_what_tune_prints() -> None:
    """The README's ``sosmc tune`` example is the command's output today (all but the
    wall time and the run folder): ``experiments/readme_tune.py --check``."""
    script = ROOT / "experiments" / "readme_tune.py"
    proc = subprocess.run(
        [sys.executable, str(script), "--check"], capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
