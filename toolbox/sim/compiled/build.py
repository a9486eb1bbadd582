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

import ctypes
import functools
import itertools
import os
import shutil
import subprocess
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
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
from toolbox.sim.compiled.kernel import state_size
from toolbox.sim.compiled.plants import PlantStructure
from toolbox.sim.compiled.source import FUNCTION_NAME, SOURCE_NAME, kernel_key, kernel_source
from toolbox.sim.compiled.targets import SimdTarget, cpu_id, isa_target, target_for

#: Default compiler flags. No ``-ffast-math``: it would reorder floating point and
#: break agreement with the numpy reference; ``-ffp-contract=off`` forbids fused
#: multiply-adds for the same reason.
DEFAULT_FLAGS: tuple[str, ...] = ("-O3", "-march=native", "-ffp-contract=off")


class CompilerNotFoundError(ToolboxError):
    """No C compiler (``$CC``, ``gcc`` or ``cc``) is available."""


@dataclass(frozen=True)
class Kernel:
    """A loaded compiled kernel.

    Attributes
    ----------
    path : Path
        The shared library.
    n_state : int
        Length of the carried vector of one candidate.
    cache_hit : bool
        True when the library was found in the cache (nothing compiled).
    build_seconds : float
        Wall time of compilation, s (0 on a cache hit).
    load_seconds : float
        Wall time of loading the library, s.
    library : ctypes.CDLL
        The loaded library; its ``closed_loop_batch`` runs candidates in a C loop.
    source_seconds : float
        Wall time of generating (or recalling from the memo) the C source, s.
    width : int
        Candidates per vector block W (1: the scalar CasADi reference).
    lanes : int
        float64 lanes of one vector register (W / lanes vectors per block).
    choice : BlockingChoice, optional
        The recorded blocking measurement the width comes from (None: pinned,
        given or the default).
    """

    path: Path
    n_state: int
    cache_hit: bool
    build_seconds: float
    load_seconds: float
    library: ctypes.CDLL
    source_seconds: float = 0.0
    width: int = 1
    lanes: int = 1
    choice: BlockingChoice | None = None

    @property
    def vectors(self) -> int:
        """Vectors per block."""
        return max(1, self.width // self.lanes)

    def run(
        self,
        s0: NDArray[np.float64],
        u: NDArray[np.float64],
        threads: int = 2,
        groups: ArrayLike | None = None,
    ) -> NDArray:
        """Carried vectors after N steps, shape (B, n_state), from ``s0`` (B, n_state).

        Parameters
        ----------
        s0 : ndarray, shape (B, n_state)
            Carried vectors at t_0.
        u : ndarray, shape (n_u, N) or (G, n_u, N)
            The per-step input matrix, or G of them (one per group of rows: a
            scenario on a noise realisation); see :func:`input_stack`.
        threads : int
            The batch is split into this many contiguous parts run concurrently
            (the C call releases the GIL), cut at multiples of :attr:`width` so
            that only the last block is padded.
        groups : array_like of int, shape (B,), optional
            The group of each row (default: every row on group 0).
        """
        s0 = np.ascontiguousarray(s0, dtype=float)
        stack = input_stack(u)
        grp = _group_index(groups, s0.shape[0], stack.shape[0])
        out = np.empty_like(s0)
        blocks = -(-s0.shape[0] // self.width)
        cuts = np.linspace(0, blocks, max(1, threads) + 1).astype(int) * self.width
        bounds = np.minimum(cuts, s0.shape[0])
        parts = [(a, b) for a, b in itertools.pairwise(bounds) if b > a]
        flags = [0] * len(parts)

        def work(i: int) -> None:
            flags[i] = self._call(s0, stack, grp, out, *parts[i])

        others = [threading.Thread(target=work, args=(i,)) for i in range(1, len(parts))]
        for thread in others:
            thread.start()
        work(0)  # the first part on this thread: no pool to start
        for thread in others:
            thread.join()
        if any(flags):
            raise ToolboxError(f"compiled kernel {self.path.name} failed (flag {max(flags)})")
        return out

    def _call(
        self, s0: NDArray, u: NDArray, grp: NDArray | None, out: NDArray, start: int, stop: int
    ) -> int:
        fn = self.library.closed_loop_batch
        ptr = ctypes.POINTER(ctypes.c_double)
        groups = None if grp is None else grp[start:stop].ctypes.data_as(_INDEX_PTR)
        return int(
            fn(
                ctypes.c_longlong(stop - start),
                s0[start:stop].ctypes.data_as(ptr),
                u.ctypes.data_as(ptr),
                groups,
                out[start:stop].ctypes.data_as(ptr),
            )
        )


_INDEX_PTR = ctypes.POINTER(ctypes.c_longlong)


def input_stack(u: ArrayLike) -> NDArray[np.float64]:
    """The kernel's input memory: G matrices (n_u, N) column-major, shape (G, N, n_u).

    ``u`` is one input matrix (n_u, N) or G of them (G, n_u, N); an array that is
    already a transposed view of a C-contiguous (G, N, n_u) block is not copied
    (build one with :func:`stack_inputs` once and pass it to every call).
    """
    arr = np.asarray(u, dtype=float)
    if arr.ndim == 2:
        arr = arr[None]
    if arr.ndim != 3:
        raise ToolboxError(f"kernel inputs of shape {arr.shape}: need (n_u, N) or (G, n_u, N)")
    return np.ascontiguousarray(arr.transpose(0, 2, 1))


def stack_inputs(matrices: Sequence[NDArray[np.float64]]) -> NDArray[np.float64]:
    """G input matrices (n_u, N) as one (G, n_u, N) view of the kernel's memory layout."""
    block = np.empty((len(matrices), *matrices[0].shape[::-1]))
    for g, m in enumerate(matrices):
        block[g] = m.T
    return block.transpose(0, 2, 1)


def _group_index(groups: ArrayLike | None, rows: int, count: int) -> NDArray[np.int64] | None:
    """Each row's group as int64 (rows,), checked against the ``count`` groups; None: all 0."""
    if groups is None:
        return None
    grp = np.ascontiguousarray(groups, dtype=np.int64)
    if grp.shape != (rows,):
        raise ToolboxError(f"kernel groups of shape {grp.shape}: need one per row ({rows},)")
    if grp.size and (grp.min() < 0 or grp.max() >= count):
        raise ToolboxError(f"kernel groups must lie in 0..{count - 1} (the input matrices)")
    return grp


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
    Raises
    ------
    CompilerNotFoundError
        When no C compiler is available.
    """
    build = functools.partial(_build_one, plant, law, dt, hold, n_steps, cache_dir, flags)
    if width is not None:
        return build(target_for(width, isa))
    base = isa_target(isa)
    vectors = pinned_vectors()
    if vectors is None:
        one = kernel_source(plant, law, dt, hold, n_steps, base.width)
        record = choice_path(_locate(one, law.name, cache_dir, flags, base)[0])
        choice = read_choice(record)
        if choice is None and sample is not None:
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
    target: SimdTarget,
) -> Kernel:
    """The kernel of one target (width and flags)."""
    t0 = time.perf_counter()
    source = kernel_source(plant, law, dt, hold, n_steps, target.width)
    seconds = time.perf_counter() - t0
    kernel = load_source(source, law.name, state_size(law), cache_dir, flags, target)
    return replace(kernel, source_seconds=seconds)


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
        _compile(source, path, compiler, full)
    t2 = time.perf_counter()
    lib = _load(path)
    seconds = 0.0 if hit else t2 - t1
    return Kernel(
        path, n_state, hit, seconds, time.perf_counter() - t2, lib, 0.0, target.width, target.lanes
    )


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
    full = target.build_flags(flags)
    key = kernel_key(source, compiler, full)
    return kernel_path(cache_directory(cache_dir), name, key, cpu_id()), compiler, full


def _load(path: Path) -> ctypes.CDLL:
    """Open the shared library and declare the batch entry point."""
    lib = ctypes.CDLL(str(path))
    ptr = ctypes.POINTER(ctypes.c_double)
    lib.closed_loop_batch.argtypes = [ctypes.c_longlong, ptr, ptr, _INDEX_PTR, ptr]
    lib.closed_loop_batch.restype = ctypes.c_int
    return lib
