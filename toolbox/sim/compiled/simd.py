"""C for a closed-loop step vectorised across candidates, from its SX algorithm.

:func:`simd_source` walks the instructions of an SX step function ``step(s, u)
-> s_next`` (CasADi's ``n_instructions`` / ``instruction_*``) and writes C that
runs candidates in blocks of ``W`` lanes (structure of arrays: the carried
vectors of a block are ``st[entry][lane]``), the whole horizon in C. A step is
a few loops over the lanes, each holding a run of instructions as scalar C
statements, which the compiler vectorises (one vector register per value); the
runs are cut only where an operation must call the C library lane by lane, and
values crossing a cut live in lane arrays of ``W`` doubles. Identical
subexpressions (the SX graph repeats some) are computed once.

Each value falls in one of four classes, by what it depends on:

* constants only: a scalar, computed once per block;
* constants and the shared entries of ``u`` (the same for every row of a call):
  a scalar, computed once per step;
* constants and the carried entries that pass through unchanged (gains,
  parameters): a lane array, computed once per block;
* anything else: per lane, every step, inside the lane loops. The ``grouped``
  entries of ``u`` (those that differ between the scenarios and noise
  realisations of one call) are gathered per lane at every step from each
  row's own input matrix.

The lane loops hold at most :data:`~toolbox.sim.compiled.simd_plan.LOOP_NODES`
operations each and stay loops (``#pragma GCC unroll 1``), so that gcc turns
each whole loop into vector code on AVX2 as on AVX-512. A step with a second
output (``rec``, the trace kernels) writes it at every step.

Every operation is the IEEE operation CasADi's own code generator emits for it
(the scalar reference, :func:`toolbox.sim.compiled.source.kernel_source` with
width 1), in the same order, so each candidate's results are bit-identical to
the reference: ``casadi_sign`` and ``if_else_zero`` are the same selects,
comparisons and logic give the same 0/1 doubles, ``sqrt``, ``fabs``, ``floor``
and ``copysign`` are exact in any width. Three operations are written
differently, with the same results:

* ``fmin``/``fmax`` on x86-64 as the selects ``x < y || y != y ? x : y`` (and
  ``>``), which is what the C library's ``minsd``/``maxsd`` implementation
  returns for every input, signed zeros and NaNs included; elsewhere the C
  library is called lane by lane;
* ``fmod`` (exact in IEEE arithmetic): for ``|x| < 2|y|`` it is ``x`` or
  ``copysign(|x| - |y|, x)``, the subtraction being exact by Sterbenz' lemma;
  lanes outside that range (and NaN, infinities, ``y = 0``) call the C library;
* the other transcendental functions (``sin``, ``tanh``, ...) call the C
  library lane by lane (its vector variants round differently).
"""

from __future__ import annotations

import casadi as ca

from toolbox.errors import ToolboxError
from toolbox.sim.compiled.simd_plan import LIBM, Node, Plan, Value, expression, make_plan

_PRELUDE = """#include <float.h>
#include <math.h>
#define W {width}
#define NS {n_s}
#define NU {n_u}
#define NSTEPS {n_steps}
#define LANES _Pragma("GCC unroll 1") for (int i = 0; i < W; ++i)
typedef double lane[W] __attribute__((aligned({align})));
"""

_DRIVER = """
int closed_loop_batch(long long n, const double* s0, const double* u, const long long* grp,
                      double* s_out, double* rec) {
  for (long long b0 = 0; b0 < n; b0 += W) {
    lane st[NS];
    long long go[W] __attribute__((aligned(__alignof__(lane))));
    for (int i = 0; i < W; ++i) {
      const long long row = b0 + i < n ? b0 + i : n - 1;  /* pad: repeat the last */
      const double* src = s0 + row * NS;
      for (int j = 0; j < NS; ++j) st[j][i] = src[j];
      go[i] = grp ? grp[row] * (long long)(NSTEPS * NU) : 0;
    }
    closed_loop_block(st, u, go{rec_arg});
    for (int i = 0; i < W && b0 + i < n; ++i)
      for (int j = 0; j < NS; ++j) s_out[(b0 + i) * NS + j] = st[j][i];
  }
  return 0;
}
"""


def _call(node: Node) -> str:
    """The C library call of ``node`` in lane ``i``."""
    name = LIBM.get(node.op)
    if name is None:
        raise ToolboxError(f"SIMD kernel: CasADi operation {node.op} is not supported")
    return f"{name}({', '.join(a.at() for a in node.args)})"


def _fmod_ok(node: Node) -> str:
    """True in the lanes where the fast ``fmod`` is exact (``0 < |y|``, ``|x| < 2|y|``)."""
    x, y = (a.at() for a in node.args)
    return f"((fabs({y}) > 0) & (fabs({x}) <= DBL_MAX) & (fabs({x}) < 2. * fabs({y})))"


def _statement(node: Node, select_minmax: bool) -> str:
    """C computing ``node.out`` in lane ``i`` (or as a scalar)."""
    out = node.out
    lhs = f"{out.name}[i]" if out.array else f"const double {out.name}"
    if node.op == ca.OP_FMOD and out.per_lane:  # both arms computed, then a select
        x, y = (a.at() for a in node.args)
        near = f"{out.name}_near"
        return (
            f"const double {near} = copysign(fabs({x}) - fabs({y}), {x}); "
            f"{lhs} = fabs({x}) < fabs({y}) ? {x} : {near};"
        )
    expr = expression(node, select_minmax)
    return f"{lhs} = {expr if expr is not None else _call(node)};"


def _block_lines(nodes: list[Node], select_minmax: bool) -> list[str]:
    """Once-per-block code: scalars, and lane arrays each in its own loop."""
    lines = []
    for node in nodes:
        if node.out.per_lane:
            expr = expression(node, select_minmax)
            lines += [f"lane {node.out.name};", f"LANES {node.out.name}[i] = "
                      f"{expr if expr is not None else _call(node)};"]  # fmt: skip
        else:
            lines.append(_statement(node, select_minmax))
    return lines


def _step_lines(plan: Plan) -> list[str]:
    """One step: the uniform scalars, then the lane loops and cuts, then the writes."""
    nodes = [n for p in plan.pieces for n in (p if isinstance(p, list) else [p])]
    arrays = dict.fromkeys(n.out.name for n in nodes if n.out.array)
    lines = [f"lane ug{j}; LANES ug{j}[i] = u[go[i] + k * NU + {j}];" for j in sorted(plan.gathers)]
    lines += [_statement(n, plan.select_minmax) for n in plan.uniform]
    lines += [f"lane {name};" for name in arrays]
    for piece in plan.pieces[:-1]:
        if isinstance(piece, Node):
            lines.append(_cut_line(piece))
        elif piece:
            lines += _loop(piece, plan.select_minmax, [])
    tail = [f"rec[(k * NREC + {j}) * W + i] = {v.at()};" for j, v in sorted(plan.records.items())]
    last = plan.pieces[-1]
    assert isinstance(last, list)  # a plan ends with a lane loop (a cut opens a new one)
    return lines + _loop(last, plan.select_minmax, tail + _writes(plan.outputs))


def _cut_line(node: Node) -> str:
    """A node run lane by lane: the C library call (for ``fmod`` only in its slow lanes).

    The ``fmod`` test is a branch per lane rather than a flag set in the lane loop
    (an integer reduction there keeps the compiler from using 512-bit vectors).
    """
    if node.op == ca.OP_FMOD:
        return f"LANES if (!{_fmod_ok(node)}) {node.out.name}[i] = {_call(node)};"
    return f"LANES {node.out.name}[i] = {_call(node)};"


def _loop(nodes: list[Node], select_minmax: bool, tail: list[str]) -> list[str]:
    """One lane loop of ``nodes`` then ``tail``."""
    body = [_statement(n, select_minmax) for n in nodes] + tail
    return ["LANES {", *(f"  {line}" for line in body), "}"]


def _writes(outputs: dict[int, Value]) -> list[str]:
    """The carried entries the step changes, read first and then written."""
    changed = {j: v for j, v in sorted(outputs.items()) if v.at() != f"st[{j}][i]"}
    reads = [f"const double o{j} = {v.at()};" for j, v in changed.items()]
    return reads + [f"st[{j}][i] = o{j};" for j in changed]


def _alignment(width: int) -> int:
    """Bytes a lane array is aligned to: the largest power of two dividing its size, at
    most a cache line (an array's alignment may not exceed its size)."""
    size = 8 * width
    return min(64, size & -size)


def simd_source(
    step: ca.Function,
    n_steps: int,
    width: int,
    select_minmax: bool,
    grouped: frozenset[int] = frozenset(),
) -> str:
    """C of ``closed_loop_batch`` running ``step`` over ``n_steps`` steps, ``width`` lanes.

    Parameters
    ----------
    step : casadi.Function
        SX function ``(s, u) -> s_next`` or ``(s, u) -> (s_next, rec)``, dense
        column vectors; ``s_next`` has the length of ``s``, ``rec`` (NREC entries)
        is written at every step.
    n_steps : int
        Horizon N (steps).
    width : int
        Lanes W (candidates per block).
    select_minmax : bool
        Write ``fmin``/``fmax`` as selects (exact for the x86-64 C library).
    grouped : frozenset of int
        Entries of ``u`` that each row takes from its own group's inputs (the
        others are shared by every row and read from group 0).

    Returns
    -------
    str
        C source. ``closed_loop_batch(n, s0, U, grp, s_out, rec)``: ``s0`` and
        ``s_out`` are (n, n_s) row-major; ``U`` holds G input matrices one after
        the other, each (n_u, N) column-major (one column per step); ``grp`` (n,)
        gives each row's group (NULL: every row on group 0); ``rec`` (a step with
        records only, else ignored) receives them block by block, shape
        (ceil(n / W), N, NREC, W): room for the padded last block is needed.
    """
    if not step.is_a("SXFunction"):
        raise ToolboxError("SIMD kernel: the step must be an SX function")
    n_s, n_u = step.nnz_in(0), step.nnz_in(1)
    if step.nnz_out(0) != n_s or step.n_in() != 2 or step.n_out() not in (1, 2):
        raise ToolboxError("SIMD kernel: the step must map (s, u) to s_next of the size of s")
    n_rec = step.nnz_out(1) if step.n_out() == 2 else 0
    plan = make_plan(step, select_minmax, grouped)
    rec_param = ", double* restrict rec" if n_rec else ""
    rec_arg = ", rec + b0 * (long long)(NSTEPS * NREC)" if n_rec else ""
    prelude = _PRELUDE.format(
        width=width, n_s=n_s, n_u=n_u, n_steps=n_steps, align=_alignment(width)
    )
    lines = [
        prelude + f"#define NREC {n_rec}\n",
        "static void closed_loop_block(lane* restrict st, const double* restrict u,",
        f"                              const long long* restrict go{rec_param}) {{",
        *(f"  {line}" for line in _block_lines(plan.block, select_minmax)),
        "  for (long k = 0; k < NSTEPS; ++k) {",
        "    const double* uk = u + k * NU;",
        *(f"    {line}" for line in _step_lines(plan)),
        "  }",
        "}",
        _DRIVER.replace("{rec_arg}", rec_arg),
    ]
    return "\n".join(lines)
