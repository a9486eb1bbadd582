"""A loaded kernel library and how it is called (ctypes; the call releases the GIL).

The library's ``closed_loop_batch(n, s0, U, grp, s_out, rec)`` runs ``n`` rows
over the horizon: ``s0``/``s_out`` (n, n_state) carried vectors, ``U`` G input
matrices (each row on its own group ``grp``), ``rec`` the per-step records of a
trace kernel (see :func:`~toolbox.sim.compiled.simd.simd_source`).
"""

from __future__ import annotations

import ctypes
import itertools
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toolbox.errors import ToolboxError
from toolbox.sim.compiled.blocking import BlockingChoice

_DOUBLE_PTR = ctypes.POINTER(ctypes.c_double)
_INDEX_PTR = ctypes.POINTER(ctypes.c_longlong)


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
    n_steps : int
        Horizon N (0: not recorded).
    n_record : int
        Values a trace kernel records per step (0: none).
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
    n_steps: int = 0
    n_record: int = 0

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
        return self._run(s0, u, threads, groups, None)

    def run_records(
        self,
        s0: NDArray[np.float64],
        u: NDArray[np.float64],
        threads: int = 2,
        groups: ArrayLike | None = None,
    ) -> tuple[NDArray, NDArray]:
        """:meth:`run` of a trace kernel: the carried vectors after N steps and the
        records of every step, shape (B, n_record, N)."""
        if not self.n_record or not self.n_steps:
            raise ToolboxError(f"kernel {self.path.name} records nothing")
        blocks = -(-len(s0) // self.width)
        rec = np.empty((blocks, self.n_steps, self.n_record, self.width))
        final = self._run(s0, u, threads, groups, rec)
        rows = rec.transpose(0, 3, 2, 1).reshape(blocks * self.width, self.n_record, -1)
        return final, rows[: len(s0)]

    def _run(
        self,
        s0: NDArray[np.float64],
        u: NDArray[np.float64],
        threads: int,
        groups: ArrayLike | None,
        rec: NDArray | None,
    ) -> NDArray:
        s0 = np.ascontiguousarray(s0, dtype=float)
        stack = input_stack(u)
        grp = _group_index(groups, s0.shape[0], stack.shape[0])
        out = np.empty_like(s0)
        blocks = -(-s0.shape[0] // self.width)
        cuts = np.linspace(0, blocks, max(1, threads) + 1).astype(int) * self.width
        bounds = np.minimum(cuts, s0.shape[0])
        parts = [(a, b) for a, b in itertools.pairwise(bounds) if b > a]
        flags = [0] * len(parts)
        flat = None if rec is None else rec.reshape(-1)

        def work(i: int) -> None:
            flags[i] = self._call(s0, stack, grp, out, flat, *parts[i])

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
        self,
        s0: NDArray,
        u: NDArray,
        grp: NDArray | None,
        out: NDArray,
        rec: NDArray | None,
        start: int,
        stop: int,
    ) -> int:
        groups = None if grp is None else grp[start:stop].ctypes.data_as(_INDEX_PTR)
        records = None
        if rec is not None:  # blocks of W rows: a part starts at a block boundary
            records = rec[start * self.n_steps * self.n_record :].ctypes.data_as(_DOUBLE_PTR)
        return int(
            self.library.closed_loop_batch(
                ctypes.c_longlong(stop - start),
                s0[start:stop].ctypes.data_as(_DOUBLE_PTR),
                u.ctypes.data_as(_DOUBLE_PTR),
                groups,
                out[start:stop].ctypes.data_as(_DOUBLE_PTR),
                records,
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


def load_library(path: Path) -> ctypes.CDLL:
    """Open the shared library and declare the batch entry point."""
    lib = ctypes.CDLL(str(path))
    ptr = _DOUBLE_PTR
    lib.closed_loop_batch.argtypes = [ctypes.c_longlong, ptr, ptr, _INDEX_PTR, ptr, ptr]
    lib.closed_loop_batch.restype = ctypes.c_int
    return lib
