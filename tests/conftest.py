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
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest

from toolbox.config import Config
from toolbox.plant.coefficients import load_coefficients
from toolbox.plant.model import SwayYawModel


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
