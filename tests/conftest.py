"""Shared fixtures: the default models and closed loops are built once per session, and
one kernel cache serves the whole test run.

The suite runs in parallel (``pytest-xdist``, ``-n`` in the pytest options of
pyproject.toml). :func:`kernel_cache` points ``$SOSMC_CACHE_DIR`` at one temporary
folder per run, shared by every worker (the parent of the workers' own base
temporary folders), so each compiled kernel and eq. 15 report is built once per
run and no test reads or writes the user's cache; processes the tests start
(campaign workers, command lines) inherit it. It also pins the kernels' blocking
(``$SOSMC_BLOCKING``, unless set): results are bit-identical at any blocking
(``tests/test_compiled_simd.py``), and measuring it compiles every kernel three
times; ``tests/test_compiled_blocking.py`` tests the measurement itself.

No test touches the user's folders or depends on the folder pytest starts in:
``$XDG_CACHE_HOME`` and ``$MPLCONFIGDIR`` (matplotlib's font cache) point at a
temporary folder before any test module is imported, and every test runs in its
own empty working folder (``logs/``, the commands' default, lands there).

Shared test data: :data:`SHORT` (one 3 s step of 20 deg, which keeps campaign
tasks well below a second) as a mapping, a TOML text (:data:`SHORT_TOML`) and a
:class:`Config` (``short_config``); :func:`law_config`, the one builder of the
law/plant case tables of the simulator agreement tests; :func:`vehicle_toml`, a sound
vehicle file around REMUS 100 for the bad-input tests to damage.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from dataclasses import replace
from importlib import resources
from pathlib import Path

import pytest

# Before any test module imports matplotlib (or anything else that caches under $HOME).
_HOME_CACHE = Path(tempfile.gettempdir()) / f"sosmc-test-cache-{os.getuid()}"
os.environ.setdefault("XDG_CACHE_HOME", str(_HOME_CACHE / "xdg"))
os.environ.setdefault("MPLCONFIGDIR", str(_HOME_CACHE / "matplotlib"))

from toolbox.config import Config, config_from_dict  # noqa: E402
from toolbox.config_io import dumps_toml  # noqa: E402
from toolbox.plant.coefficients import load_coefficients  # noqa: E402
from toolbox.plant.model import SwayYawModel  # noqa: E402

#: One 3 s step of 20 deg: campaign and tuning tests on it take well below a second a task.
SHORT = {
    "simulation": {
        "scenarios": ["short"],
        "custom": [{"name": "short", "kind": "step", "duration": 3.0, "command_deg": 20.0}],
    }
}
#: :data:`SHORT` as the text of a config file (other sections may be appended).
SHORT_TOML = dumps_toml(SHORT)


def law_config(
    kind: str,
    switching: str = "sat",
    rate_hz: float = 100.0,
    discretisation: str = "explicit",
    schedule: str = "none",
    feedforward: str = "none",
    prefilter: bool = False,
    **plant: float,
) -> Config:
    """The defaults with one law and its options, the controller rate and ``[plant]``
    changes: one row of the agreement, SIMD and stacked-simulator case tables.

    ``schedule`` applies to fosmc and pid, ``feedforward`` to pid, ``discretisation``
    to sosmc; ``prefilter`` turns the reference prefilter on.
    """
    cfg = Config()
    ctrl = replace(
        cfg.controller,
        kind=kind,
        rate_hz=rate_hz,
        fosmc=replace(cfg.controller.fosmc, switching=switching, schedule=schedule),
        sosmc=replace(cfg.controller.sosmc, discretisation=discretisation),
        pid=replace(cfg.controller.pid, schedule=schedule, feedforward=feedforward),
    )
    sim = replace(cfg.simulation, prefilter=replace(cfg.simulation.prefilter, enabled=prefilter))
    return replace(cfg, controller=ctrl, plant=replace(cfg.plant, **plant), simulation=sim)


@pytest.fixture(scope="session")
def remus() -> SwayYawModel:
    """REMUS 100 at 1.5 m/s with the default servo."""
    return SwayYawModel(load_coefficients("remus100"))


@pytest.fixture(scope="session")
def stable() -> SwayYawModel:
    """The open-loop stable Nomoto companion set."""
    return SwayYawModel(load_coefficients("nomoto_stable"))


@pytest.fixture(scope="session")
def default_config() -> Config:
    """The built-in default configuration."""
    return Config()


@pytest.fixture(scope="session")
def short_config() -> Config:
    """The defaults with :data:`SHORT`'s one 3 s step."""
    return config_from_dict(SHORT)


@pytest.fixture(autouse=True)
def own_working_folder(
    tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Every test runs in its own empty folder (beside its ``tmp_path``, not in it): none
    depends on the folder pytest was started in, and output a command writes by
    default (``logs/``) lands there."""
    monkeypatch.chdir(tmp_path_factory.mktemp("cwd"))


#: Blocking the test run pins (vectors per block).
TEST_BLOCKING = "2"


@pytest.fixture(scope="session", autouse=True)
def kernel_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """``$SOSMC_CACHE_DIR`` for the whole run: one folder shared by the xdist workers."""
    base = tmp_path_factory.getbasetemp()
    root = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    cache = root / "sosmc-cache"
    cache.mkdir(exist_ok=True)
    saved = {k: os.environ.get(k) for k in ("SOSMC_CACHE_DIR", "SOSMC_BLOCKING")}
    os.environ["SOSMC_CACHE_DIR"] = str(cache)
    os.environ.setdefault("SOSMC_BLOCKING", TEST_BLOCKING)
    yield cache
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


#: A vehicle file (the layout ``sosmc identify --out`` writes); see :func:`vehicle_toml`.
_VEHICLE = """[vehicle]
format = 1
structure = "prestero"
terms = {terms}
trials = ["trial"]
speed_range = [1.0, 2.0]
level = 0.95
given = ["m", "Izz"]

[coefficients]
{coefficients}

[servo]
time_constant = 0.1
rate_max_deg_s = inf
rudder_max_deg = 15.0

[normalised]

[uncertainty]
speed_range = [1.0, 2.0]

[uncertainty.coefficients]
{box}
[uncertainty.normalised]

[uncertainty.servo]
time_constant = [0.09, 0.11]
"""


def vehicle_toml(terms: tuple[str, ...] = ("Uv", "Ur", "Ud"), box: str = "") -> str:
    """A sound vehicle file around REMUS 100's coefficients (1.0-2.0 m/s).

    ``terms`` are the model terms it names; ``box`` the lines of its
    ``[uncertainty.coefficients]`` table (none: the box holds the servo only).
    """
    remus = resources.files("toolbox.plant.data").joinpath("remus100.toml").read_text()
    table = "\n".join(line for line in remus.splitlines() if line and not line.startswith("#"))
    names = "[" + ", ".join(f'"{t}"' for t in terms) + "]"
    return _VEHICLE.format(terms=names, coefficients=table, box=box + "\n" if box else "")
