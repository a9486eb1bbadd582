"""The kernel's C source and the identity of the build: what the cache key hashes.

:func:`kernel_source` is the generated C: with ``width`` 1 the scalar reference
(CasADi's code for the folded closed-loop step plus a batch driver), with more
the step vectorised across ``width`` candidates
(:func:`~toolbox.sim.compiled.simd.simd_source`; the width and its flags come
from :mod:`toolbox.sim.compiled.targets`); :func:`kernel_key` hashes the source
with the compiler (path and version) and the flags. See
:mod:`toolbox.sim.compiled.build`.
"""

from __future__ import annotations

import functools
import hashlib
import platform
import subprocess

import casadi as ca

from toolbox.control.base import HeadingLaw
from toolbox.errors import ToolboxError
from toolbox.plant.model import SwayYawModel
from toolbox.sim.compiled.kernel import grouped_inputs, step_function, trace_function
from toolbox.sim.compiled.plants import PlantStructure, law_structure
from toolbox.sim.compiled.simd import simd_source
from toolbox.sim.compiled.targets import X86_64

#: Exported name of the folded kernel function.
FUNCTION_NAME = "closed_loop"
#: Name of the generated C file (it prefixes the internal symbols, so it is fixed).
SOURCE_NAME = "closed_loop_kernel.c"
#: Most sources kept by the in-process memo of :func:`kernel_source`.
SOURCE_MEMO_SIZE = 64
#: C entry point appended to the generated code: runs ``n`` candidates in a loop.
_DRIVER = """
#include <stdlib.h>
CASADI_SYMBOL_EXPORT int closed_loop_batch(casadi_int n, const casadi_real* s0,
                                           const casadi_real* u, const long long* grp,
                                           casadi_real* s_out, casadi_real* rec) {
  (void)rec;  /* records: the vectorised trace kernels only */
  casadi_int sz_arg, sz_res, sz_iw, sz_w, b, ns = closed_loop_sparsity_in(0)[0];
  const casadi_int nu = closed_loop_sparsity_in(1)[0] * closed_loop_sparsity_in(1)[1];
  int flag = 0;
  closed_loop_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  const casadi_real** arg = malloc((sz_arg + 1) * sizeof(casadi_real*));
  casadi_real** res = malloc((sz_res + 1) * sizeof(casadi_real*));
  casadi_int* iw = malloc((sz_iw + 1) * sizeof(casadi_int));
  casadi_real* w = malloc((sz_w + 1) * sizeof(casadi_real));
  if (!arg || !res || !iw || !w) flag = 2;
  for (b = 0; b < n && !flag; ++b) {
    arg[0] = s0 + b * ns;
    arg[1] = u + (grp ? grp[b] : 0) * nu;
    res[0] = s_out + b * ns;
    flag = closed_loop(arg, res, iw, w, 0);
  }
  free(arg); free(res); free(iw); free(w);
  return flag;
}
"""


@functools.cache
def compiler_version(compiler: str) -> str:
    """First line of ``compiler --version`` (``"unknown"`` if it cannot be run or is silent)."""
    try:
        proc = subprocess.run([compiler, "--version"], capture_output=True, text=True, check=False)
    except OSError:
        return "unknown"
    lines = (proc.stdout or proc.stderr).strip().splitlines()
    return lines[0].strip() if lines else "unknown"


_SOURCE_MEMO: dict[tuple[str, ...], str] = {}


def kernel_source(
    plant: SwayYawModel | PlantStructure,
    law: HeadingLaw,
    dt: float,
    hold: int,
    n_steps: int,
    width: int = 1,
    trace: bool = False,
) -> str:
    """C source of the kernel, memoised.

    Parameters as for :func:`~toolbox.sim.compiled.build.build_kernel`; only the
    structure of ``plant`` and ``law`` enters (their numbers are run-time inputs),
    so every plant of one structure gives the same source. ``width`` 1 is
    CasADi's code plus the batch driver (the scalar reference), more is the
    vectorised kernel of that many lanes; ``trace`` (vectorised only) also
    records :data:`~toolbox.sim.compiled.kernel.RECORDS` at every step. The memo
    is keyed by ``(structure, law structure, dt, hold, n_steps, width, trace)``.
    """
    structure = plant if isinstance(plant, PlantStructure) else PlantStructure.of(plant)
    template = law_structure(law)
    memo_key = (
        repr(structure), repr(template), repr(float(dt)), str(hold), str(n_steps), str(width),
        str(trace),
    )  # fmt: skip
    source = _SOURCE_MEMO.get(memo_key)
    if source is None:
        if trace and width == 1:
            raise ToolboxError("trace kernels are vectorised: width must be > 1")
        make = trace_function if trace else step_function
        step = make(structure, law, dt, hold)
        source = step_source(step, n_steps, width, grouped_inputs())
        if len(_SOURCE_MEMO) >= SOURCE_MEMO_SIZE:
            _SOURCE_MEMO.pop(next(iter(_SOURCE_MEMO)))
        _SOURCE_MEMO[memo_key] = source
    return source


def step_source(
    step: ca.Function, n_steps: int, width: int = 1, grouped: frozenset[int] = frozenset()
) -> str:
    """C of ``closed_loop_batch`` for any SX step ``(s, u) -> s_next`` over ``n_steps``.

    ``width`` 1: CasADi's code of ``step.fold(n_steps)`` and a driver looping over
    candidates (the scalar reference); more: the vectorised kernel of that many
    lanes (:func:`~toolbox.sim.compiled.simd.simd_source`), bit-identical to it.
    Both take G input matrices and each row's group (see
    :func:`~toolbox.sim.compiled.simd.simd_source`); the scalar reference reads
    every entry of ``u`` from the row's group, the vectorised kernel only the
    ``grouped`` entries (the others from group 0).
    """
    if width == 1:
        gen = ca.CodeGenerator(SOURCE_NAME, {"with_header": False})
        gen.add(_named(step.fold(n_steps)))
        return gen.dump() + _DRIVER
    return simd_source(step, n_steps, width, platform.machine() in X86_64, grouped)


def clear_source_memo() -> None:
    """Forget the memoised sources of :func:`kernel_source`."""
    _SOURCE_MEMO.clear()


def kernel_key(source: str, compiler: str, flags: tuple[str, ...]) -> str:
    """Hex digest (16 chars) of the C source, the compiler (path, version) and the flags."""
    h = hashlib.sha256(source.encode())
    for part in (compiler, compiler_version(compiler), " ".join(flags)):
        h.update(b"\0" + part.encode())
    return h.hexdigest()[:16]


def _named(fold: ca.Function) -> ca.Function:
    """The folded kernel under the exported name :data:`FUNCTION_NAME`."""
    s0 = ca.MX.sym("s0", fold.sparsity_in(0))
    u = ca.MX.sym("U", fold.sparsity_in(1))
    return ca.Function(FUNCTION_NAME, [s0, u], [fold(s0, u)], ["s0", "U"], ["s_N"])
