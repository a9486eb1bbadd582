"""Generate C for the closed-loop kernel, compile it once and cache it on disk.

The cache key is what the library is made of: the SHA-256 of the generated C source
itself (so any change to the plant's equations, the laws, the divergence rule or a
constant they bake in gives a new key, with no list of modules to keep up to date;
the plant's numbers and the controller's nominal model are run-time inputs, so they
do not enter it: one library per law and structure), the compiler's path and version
string and the flags. Because the flags include ``-march=native`` and the cache may
sit in a home folder shared by hosts with other CPUs, the library's name also
records a fingerprint of this host's CPU (:func:`cpu_id`): a library built for
another CPU is never loaded, it is rebuilt under its own name. Libraries are written
to a temporary file in the cache directory and renamed into place, so concurrent
builds never leave a half-written library and a second process simply loads it.

Generating the C source takes tens of milliseconds, so the source of each ``(plant
structure, law structure, dt, hold, N)`` is memoised in the process (code does not
change within a process; :func:`~toolbox.sim.compiled.source.clear_source_memo`
empties it).

Cache directory: the ``cache_dir`` argument, else ``$SOSMC_CACHE_DIR``, else
``$XDG_CACHE_HOME/auv-sosmc-toolbox``, else ``~/.cache/auv-sosmc-toolbox``.
"""

from __future__ import annotations

import contextlib
import functools
import os
import shutil
import subprocess
import tempfile
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toolbox import APP_ID
from toolbox.control.base import HeadingLaw
from toolbox.errors import ToolboxError
from toolbox.plant.model import SwayYawModel
from toolbox.sim.compiled.blocking import (
    BLOCKINGS,
    DEFAULT_VECTORS,
    SAMPLE_ROWS,
    BlockingChoice,
    choice_path,
    choose,
    fastest,
    pinned_vectors,
    read_choice,
    sample_repeats,
    write_choice,
)
from toolbox.sim.compiled.kernel import RECORDS, state_size
from toolbox.sim.compiled.library import Kernel, input_stack, load_library
from toolbox.sim.compiled.plants import PlantStructure
from toolbox.sim.compiled.source import (
    FUNCTION_NAME,
    SOURCE_NAME,
    compiler_version,
    kernel_key,
    kernel_source,
)
from toolbox.sim.compiled.targets import SimdTarget, cpu_id, isa_target, target_for

#: Default compiler flags. No ``-ffast-math``: it would reorder floating point and
#: break agreement with the numpy reference; ``-ffp-contract=off`` forbids fused
#: multiply-adds for the same reason.
DEFAULT_FLAGS: tuple[str, ...] = ("-O3", "-march=native", "-ffp-contract=off")


class CompilerNotFoundError(ToolboxError):
    """No C compiler (``$CC``, ``gcc`` or ``cc``) is available."""


def find_compiler() -> str | None:
    """Path of the C compiler: ``$CC`` if set and found, else ``gcc``, else ``cc``."""
    env = os.environ.get("CC", "").split()
    candidates = ([env[0]] if env else []) + ["gcc", "cc"]
    for name in candidates:
        path = shutil.which(name)
        if path:
            return path
    return None


def cache_directory(cache_dir: str | os.PathLike[str] | None = None) -> Path:
    """The kernel cache directory (created if missing); see the module docstring."""
    if cache_dir is None:
        env = os.environ.get("SOSMC_CACHE_DIR")
        xdg = os.environ.get("XDG_CACHE_HOME")
        base = Path(xdg) if xdg else Path.home() / ".cache"
        cache_dir = env if env else base / APP_ID
    path = Path(cache_dir)
    path.mkdir(parents=True, exist_ok=True)
    return path


def kernel_path(cache: Path, law_name: str, key: str, cpu: str) -> Path:
    """``<cache>/closed_loop_<law>_<key>_<cpu>.so``: the library of ``key`` built on ``cpu``."""
    return cache / f"{FUNCTION_NAME}_{law_name}_{key}_{cpu}.so"


@contextlib.contextmanager
def build_lock(path: Path) -> Iterator[None]:
    """Hold an exclusive lock on ``.<name>.lock`` beside ``path`` (where ``fcntl`` exists).

    Processes that need the same library at once (test workers, campaign workers)
    then compile it once: the others wait and load it. Without ``fcntl`` (Windows)
    each compiles, and the atomic rename keeps the result whole.
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    with open(path.with_name(f".{path.name}.lock"), "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _compile(source: str, target: Path, compiler: str, flags: tuple[str, ...]) -> None:
    """Compile ``source`` to ``target`` atomically (temporary folder, then rename)."""
    with tempfile.TemporaryDirectory(dir=target.parent, prefix=".build-") as tmp:
        src = Path(tmp) / SOURCE_NAME
        src.write_text(source, encoding="utf-8")
        so = Path(tmp) / target.name
        cmd = [compiler, *flags, "-fPIC", "-shared", str(src), "-o", str(so)]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            raise ToolboxError(f"compiling the kernel failed: {proc.stderr.strip()[:300]}")
        os.replace(so, target)


def build_kernel(
    plant: SwayYawModel | PlantStructure,
    law: HeadingLaw,
    dt: float,
    hold: int,
    n_steps: int,
    cache_dir: str | os.PathLike[str] | None = None,
    flags: tuple[str, ...] = DEFAULT_FLAGS,
    width: int | None = None,
    isa: str = "native",
    sample: Sample | None = None,
    trace: bool = False,
) -> Kernel:
    """Load the kernel for these settings, compiling it first on a cache miss.

    Parameters
    ----------
    plant : SwayYawModel or PlantStructure
        A plant of the structure to compile (rate limit and current present or
        not); its numbers are run-time inputs and do not matter.
    law : HeadingLaw
        Controller law; its kind and discrete settings are compiled in, its
        nominal model and rudder limit are run-time inputs.
    dt : float
        Integration step, s.
    hold : int
        Integration steps per controller sample.
    n_steps : int
        Horizon N (steps).
    cache_dir : path, optional
        Cache directory (default: see :func:`cache_directory`).
    flags : tuple of str
        Compiler flags; the vectorised kernel adds those of its
        :class:`~toolbox.sim.compiled.targets.SimdTarget` (and an instruction
        set other than ``native`` replaces ``-march=native``).
    width : int, optional
        Candidates per block: None takes the vector lanes of ``isa`` times the
        blocking of this CPU (:mod:`toolbox.sim.compiled.blocking`: measured on
        ``sample`` at the first build, then recorded), 1 builds the scalar
        CasADi reference; any width gives bit-identical results.
    isa : str
        ``native`` (this CPU), ``avx2`` or ``avx512``
        (:data:`~toolbox.sim.compiled.targets.ISAS`).
    sample : tuple (s0, u, groups), optional
        A batch of the kind the kernel will run (arguments of :meth:`Kernel.run`);
        without it and without a recorded choice the blocking is
        :data:`~toolbox.sim.compiled.blocking.DEFAULT_VECTORS`.
    trace : bool
        Build the trace kernel (:meth:`Kernel.run_records`: the
        :data:`~toolbox.sim.compiled.kernel.RECORDS` of every step), one vector
        per block (it runs a few rows: one candidate's scenarios).

    Raises
    ------
    CompilerNotFoundError
        When no C compiler is available.
    """
    build = functools.partial(_build_one, plant, law, dt, hold, n_steps, cache_dir, flags, trace)
    if width is not None:
        return build(target_for(width, isa))
    base = isa_target(isa)
    if trace:
        return build(base)
    vectors = pinned_vectors()
    if vectors is None:
        one = kernel_source(plant, law, dt, hold, n_steps, base.width)
        record = choice_path(_locate(one, law.name, cache_dir, flags, base)[0])
        choice = read_choice(record)
        if choice is None and sample is not None:
            with build_lock(record):  # one process measures, the others read its choice
                choice = read_choice(record)
                if choice is None:
                    return _measure(build, base, sample, record)
        if choice is not None:
            return replace(build(base.blocked(choice.vectors)), choice=choice)
    return build(base.blocked(DEFAULT_VECTORS if vectors is None else vectors))


#: A batch to time a kernel on: ``(s0, u, groups)`` as :meth:`Kernel.run` takes them.
Sample = tuple[NDArray[np.float64], NDArray[np.float64], ArrayLike | None]


def _build_one(
    plant: SwayYawModel | PlantStructure,
    law: HeadingLaw,
    dt: float,
    hold: int,
    n_steps: int,
    cache_dir: str | os.PathLike[str] | None,
    flags: tuple[str, ...],
    trace: bool,
    target: SimdTarget,
) -> Kernel:
    """The kernel of one target (width and flags)."""
    t0 = time.perf_counter()
    source = kernel_source(plant, law, dt, hold, n_steps, target.width, trace)
    seconds = time.perf_counter() - t0
    name = f"{law.name}_trace" if trace else law.name
    kernel = load_source(source, name, state_size(law), cache_dir, flags, target)
    n_record = len(RECORDS) if trace else 0
    return replace(kernel, source_seconds=seconds, n_steps=n_steps, n_record=n_record)


def _measure(
    build: Callable[[SimdTarget], Kernel],
    base: SimdTarget,
    sample: Sample,
    record: Path,
) -> Kernel:
    """Build every blocking (compiles in parallel), time each on ``sample``, record the
    fastest in ``record`` and return its kernel."""
    targets = [base.blocked(v) for v in BLOCKINGS]
    with ThreadPoolExecutor(max_workers=len(targets)) as pool:  # the compilers run at once
        kernels = dict(zip(BLOCKINGS, pool.map(build, targets), strict=True))
    s0, u, groups = sample
    rows = np.resize(np.arange(len(s0)), SAMPLE_ROWS)  # the same rows for every blocking
    view = input_stack(u).transpose(0, 2, 1)  # converted once, not per timed run
    part = None if groups is None else np.asarray(groups)[rows]
    runs = {v: functools.partial(k.run, s0[rows], view, 1, part) for v, k in kernels.items()}
    seconds = fastest(runs, sample_repeats(SAMPLE_ROWS * view.shape[2]))
    choice = BlockingChoice(choose(seconds), seconds, SAMPLE_ROWS, view.shape[2], 1)
    write_choice(record, choice)
    for vectors, kernel in kernels.items():  # only the chosen library stays in the cache
        if vectors != choice.vectors:
            kernel.path.unlink(missing_ok=True)
    return replace(kernels[choice.vectors], choice=choice)


def load_source(
    source: str,
    name: str,
    n_state: int,
    cache_dir: str | os.PathLike[str] | None = None,
    flags: tuple[str, ...] = DEFAULT_FLAGS,
    target: SimdTarget | None = None,
) -> Kernel:
    """Load the library of ``source`` (a ``closed_loop_batch``), compiling it on a cache miss.

    ``name`` enters the library's name, ``n_state`` is the carried vector's length,
    ``target`` the vector width the source was generated for and its flags (default
    the scalar reference). Raises :class:`CompilerNotFoundError` without a compiler.
    """
    target = target or target_for(1)
    path, compiler, full = _locate(source, name, cache_dir, flags, target)
    hit = path.exists()
    t1 = time.perf_counter()
    if not hit:
        with build_lock(path):  # another process building the same library: wait for it
            hit = path.exists()
            if not hit:
                _compile(source, path, compiler, full)
    t2 = time.perf_counter()
    lib = load_library(path)
    seconds = 0.0 if hit else t2 - t1
    return Kernel(
        path, n_state, hit, seconds, time.perf_counter() - t2, lib, 0.0, target.width, target.lanes
    )


#: Flags added when the compiler is GCC: ``-fno-code-hoisting`` keeps its code
#: hoisting (GVN-PRE) from moving arithmetic between the arms of the selects in a
#: way its if-conversion then refuses (a lane loop of the implicit law stayed
#: scalar on AVX2 and AVX-512). Pure code motion: no value changes.
GCC_FLAGS: tuple[str, ...] = ("-fno-code-hoisting",)


def compile_flags(target: SimdTarget, flags: tuple[str, ...], compiler: str) -> tuple[str, ...]:
    """Every flag a kernel of ``target`` is compiled with by ``compiler``: ``flags`` with
    the target's (:meth:`SimdTarget.build_flags`), and :data:`GCC_FLAGS` for a
    vectorised kernel when the compiler is GCC."""
    full = target.build_flags(flags)
    gcc = "gcc" in compiler_version(compiler).lower() or "GCC" in compiler_version(compiler)
    return (*full, *GCC_FLAGS) if target.width > 1 and gcc else full


def _locate(
    source: str,
    name: str,
    cache_dir: str | os.PathLike[str] | None,
    flags: tuple[str, ...],
    target: SimdTarget,
) -> tuple[Path, str, tuple[str, ...]]:
    """The library path of ``source`` built for ``target``, the compiler and the full flags.

    Raises :class:`CompilerNotFoundError` without a compiler.
    """
    compiler = find_compiler()
    if compiler is None:
        raise CompilerNotFoundError("no C compiler found (set CC or install gcc)")
    full = compile_flags(target, flags, compiler)
    key = kernel_key(source, compiler, full)
    return kernel_path(cache_directory(cache_dir), name, key, cpu_id()), compiler, full
