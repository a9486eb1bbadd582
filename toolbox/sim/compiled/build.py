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
import itertools
import os
import shutil
import subprocess
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from toolbox import APP_ID
from toolbox.control.base import HeadingLaw
from toolbox.errors import ToolboxError
from toolbox.plant.model import SwayYawModel
from toolbox.sim.compiled.kernel import state_size
from toolbox.sim.compiled.plants import PlantStructure
from toolbox.sim.compiled.source import (
    FUNCTION_NAME,
    SOURCE_NAME,
    SimdTarget,
    cpu_id,
    kernel_key,
    kernel_source,
    target_for,
)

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
        Candidates per vector block (1: the scalar CasADi reference).
    """

    path: Path
    n_state: int
    cache_hit: bool
    build_seconds: float
    load_seconds: float
    library: ctypes.CDLL
    source_seconds: float = 0.0
    width: int = 1

    def run(self, s0: NDArray[np.float64], u: NDArray[np.float64], threads: int = 2) -> NDArray:
        """Carried vectors after N steps, shape (B, n_state), from ``s0`` (B, n_state).

        ``u`` is the per-step input matrix (rows x N). The batch is split into
        ``threads`` contiguous parts run concurrently (the C call releases the GIL),
        cut at multiples of :attr:`width` so that only the last block is padded.
        """
        s0 = np.ascontiguousarray(s0, dtype=float)
        u = np.asfortranarray(u, dtype=float)
        out = np.empty_like(s0)
        blocks = -(-s0.shape[0] // self.width)
        cuts = np.linspace(0, blocks, max(1, threads) + 1).astype(int) * self.width
        bounds = np.minimum(cuts, s0.shape[0])
        parts = [(a, b) for a, b in itertools.pairwise(bounds) if b > a]
        if len(parts) == 1:  # one thread: no pool (its start-up costs more than a small batch)
            flags = [self._call(s0, u, out, *parts[0])]
        else:
            with ThreadPoolExecutor(max_workers=len(parts)) as pool:
                flags = list(pool.map(lambda ab: self._call(s0, u, out, *ab), parts))
        if any(flags):
            raise ToolboxError(f"compiled kernel {self.path.name} failed (flag {max(flags)})")
        return out

    def _call(self, s0: NDArray, u: NDArray, out: NDArray, start: int, stop: int) -> int:
        fn = self.library.closed_loop_batch
        ptr = ctypes.POINTER(ctypes.c_double)
        return int(
            fn(
                ctypes.c_longlong(stop - start),
                s0[start:stop].ctypes.data_as(ptr),
                u.ctypes.data_as(ptr),
                out[start:stop].ctypes.data_as(ptr),
            )
        )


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
        :class:`~toolbox.sim.compiled.source.SimdTarget`.
    width : int, optional
        Candidates per vector block: None picks it from this CPU
        (:func:`~toolbox.sim.compiled.source.host_target`), 1 builds the scalar
        CasADi reference (bit-identical results).

    Raises
    ------
    CompilerNotFoundError
        When no C compiler is available.
    """
    t0 = time.perf_counter()
    target = target_for(width)
    source = kernel_source(plant, law, dt, hold, n_steps, target.width)
    seconds = time.perf_counter() - t0
    kernel = load_source(source, law.name, state_size(law), cache_dir, flags, target)
    return replace(kernel, source_seconds=seconds)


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
    compiler = find_compiler()
    if compiler is None:
        raise CompilerNotFoundError("no C compiler found (set CC or install gcc)")
    target = target or target_for(1)
    flags = (*flags, *target.flags)
    path = kernel_path(
        cache_directory(cache_dir), name, kernel_key(source, compiler, flags), cpu_id()
    )
    hit = path.exists()
    t1 = time.perf_counter()
    if not hit:
        _compile(source, path, compiler, flags)
    t2 = time.perf_counter()
    lib = _load(path)
    seconds = 0.0 if hit else t2 - t1
    return Kernel(path, n_state, hit, seconds, time.perf_counter() - t2, lib, 0.0, target.width)


def _load(path: Path) -> ctypes.CDLL:
    """Open the shared library and declare the batch entry point."""
    lib = ctypes.CDLL(str(path))
    ptr = ctypes.POINTER(ctypes.c_double)
    lib.closed_loop_batch.argtypes = [ctypes.c_longlong, ptr, ptr, ptr]
    lib.closed_loop_batch.restype = ctypes.c_int
    return lib
