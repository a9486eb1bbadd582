"""Kernel cache (hit, key from the generated source, CPU identity, location) and the
numpy fallback without a C compiler."""

from __future__ import annotations

import platform
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from toolbox.config import Config
from toolbox.sim import closed_loop as closed_loop_module
from toolbox.sim.compiled import (
    CompilerNotFoundError,
    Kernel,
    build_kernel,
    cache_directory,
    evaluate,
    find_compiler,
)
from toolbox.sim.compiled import blocking as blocking_module
from toolbox.sim.compiled import build as build_module
from toolbox.sim.compiled import source as source_module
from toolbox.sim.compiled import targets as targets_module
from toolbox.sim.setup import ClosedLoop, build_closed_loop

GAINS = np.array([[0.5, 0.5, 1.5, 1.0], [1.0, 2.0, 2.0, 0.5]])


@pytest.fixture(scope="module")
def loop() -> ClosedLoop:
    """The default closed loop on one set point."""
    return build_closed_loop(Config(), scenarios=("setpoint2",))


def _build(cl: ClosedLoop, cache: Path, n_steps: int = 3000) -> Kernel:
    sig = cl.signals[0]
    return build_kernel(cl.model, cl.law, sig.dt, sig.hold, n_steps, cache)


@pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
def test_second_build_is_a_cache_hit(loop: ClosedLoop, tmp_path: Path) -> None:
    first = _build(loop, tmp_path)
    mtime = first.path.stat().st_mtime_ns
    second = _build(loop, tmp_path)
    assert not first.cache_hit and second.cache_hit
    assert second.path == first.path and second.path.stat().st_mtime_ns == mtime
    assert second.build_seconds == 0.0
    files = [p.name for p in tmp_path.iterdir() if not p.name.endswith(".lock")]
    assert files == [first.path.name]  # no temp files left
    assert first.path.name.endswith(f"_{build_module.cpu_id()}.so")


@pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
def test_key_follows_settings(loop: ClosedLoop, tmp_path: Path) -> None:
    base = _build(loop, tmp_path)
    other_n = _build(loop, tmp_path, n_steps=1500)
    other_law = replace(loop, law=replace(loop.law, dt=0.02))
    assert len({base.path, other_n.path, _build(other_law, tmp_path).path}) == 3


def _key(cl: ClosedLoop, compiler: str = "cc", flags: tuple[str, ...] = ("-O2",)) -> str:
    sig = cl.signals[0]
    source = source_module.kernel_source(cl.model, cl.law, sig.dt, sig.hold, sig.n_steps)
    return source_module.kernel_key(source, compiler, flags)


def test_key_follows_a_constant_baked_into_the_kernel(
    loop: ClosedLoop, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Editing the divergence rate (no settings change) gives another source and key."""
    source_module.clear_source_memo()
    base = _key(loop)
    monkeypatch.setattr(closed_loop_module, "DIVERGENCE_RATE", 25.0)
    source_module.clear_source_memo()
    edited = _key(loop)
    monkeypatch.undo()
    source_module.clear_source_memo()
    assert edited != base
    assert _key(loop) == base


def test_key_ignores_the_plant_numbers_but_not_its_structure(loop: ClosedLoop) -> None:
    """Plant and nominal model are run-time inputs; only rate limit and current are compiled."""
    base = _key(loop)
    cfg = loop.config
    other = replace(cfg.plant, speed=1.1, coefficients="nomoto_stable", rudder_max_deg=20.0)
    assert _key(build_closed_loop(replace(cfg, plant=other), scenarios=("setpoint2",))) == base
    limited = replace(cfg.plant, rudder_rate_max_deg_s=20.0)
    assert _key(build_closed_loop(replace(cfg, plant=limited), scenarios=("setpoint2",))) != base


def test_key_follows_compiler_and_flags(loop: ClosedLoop, monkeypatch: pytest.MonkeyPatch) -> None:
    base = _key(loop)
    assert _key(loop, flags=("-O3",)) != base
    assert _key(loop, compiler="/usr/bin/other-cc") != base
    monkeypatch.setattr(source_module, "compiler_version", lambda compiler: "cc 99.0")
    assert _key(loop) != base


def test_cpu_fingerprint_names_this_host() -> None:
    fingerprint = targets_module.cpu_fingerprint()
    assert fingerprint.splitlines()[0] == platform.machine()
    assert len(build_module.cpu_id()) == 12


@pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
def test_library_built_for_another_cpu_is_not_loaded(loop: ClosedLoop, tmp_path: Path) -> None:
    """A cached entry with this key but another CPU id is never loaded: it is rebuilt."""
    sig = loop.signals[0]
    target = targets_module.host_target().blocked(blocking_module.DEFAULT_VECTORS)
    source = source_module.kernel_source(loop.model, loop.law, sig.dt, sig.hold, 3000, target.width)
    compiler = find_compiler()
    assert compiler is not None
    flags = build_module.compile_flags(target, build_module.DEFAULT_FLAGS, compiler)
    key = source_module.kernel_key(source, compiler, flags)
    other_cpu = "0" * 12 if build_module.cpu_id() != "0" * 12 else "1" * 12
    foreign = build_module.kernel_path(tmp_path, loop.law.name, key, other_cpu)
    foreign.write_bytes(b"a library for another CPU, not loadable here")
    kernel = _build(loop, tmp_path)
    assert not kernel.cache_hit and kernel.path != foreign
    assert kernel.path == build_module.kernel_path(
        tmp_path, loop.law.name, key, build_module.cpu_id()
    )
    assert foreign.read_bytes().startswith(b"a library for another CPU")
    out = kernel.run(np.zeros((1, kernel.n_state)), np.zeros((14, 3000)))
    assert out.shape == (1, kernel.n_state)


def test_cache_directory_precedence(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.delenv("SOSMC_CACHE_DIR", raising=False)
    assert cache_directory() == tmp_path / "xdg" / "auv-sosmc-toolbox"
    monkeypatch.setenv("SOSMC_CACHE_DIR", str(tmp_path / "env"))
    assert cache_directory() == tmp_path / "env"
    assert cache_directory(tmp_path / "arg") == tmp_path / "arg"


def test_fallback_without_compiler(
    loop: ClosedLoop, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(build_module.shutil, "which", lambda name: None)
    assert find_compiler() is None
    results = evaluate(loop, GAINS, cache_dir=tmp_path)
    assert [res.backend for res in results] == ["numpy"]
    assert np.isfinite(results[0].metrics["hf_energy_fraction"]).all()
    with pytest.raises(CompilerNotFoundError):
        evaluate(loop, GAINS, backend="compiled", cache_dir=tmp_path)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
def test_auto_uses_the_compiled_kernel(loop: ClosedLoop, tmp_path: Path) -> None:
    fast = evaluate(loop, GAINS, cache_dir=tmp_path)
    slow = evaluate(loop, GAINS, backend="numpy")
    assert fast[0].backend == "compiled" and slow[0].backend == "numpy"
    np.testing.assert_allclose(
        fast[0].metrics["rmse_deg"], slow[0].metrics["rmse_deg"], rtol=1e-9, atol=0
    )
