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
* constants and the step's inputs ``u`` (shared by all candidates): a scalar,
  computed once per step;
* constants and the carried entries that pass through unchanged (gains,
  parameters): a lane array, computed once per block;
* anything else: per lane, every step, inside the lane loops.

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

import math
from collections.abc import Iterator
from dataclasses import dataclass, field

import casadi as ca

from toolbox.errors import ToolboxError

#: Binary operations written as C infix expressions of operands ``x`` and ``y``.
_BINARY: dict[int, str] = {
    ca.OP_ADD: "({x}+{y})", ca.OP_SUB: "({x}-{y})", ca.OP_MUL: "({x}*{y})",
    ca.OP_DIV: "({x}/{y})", ca.OP_LT: "(double)({x}<{y})", ca.OP_LE: "(double)({x}<={y})",
    ca.OP_EQ: "(double)({x}=={y})", ca.OP_NE: "(double)({x}!={y})",
    ca.OP_AND: "({x}!=0?(double)({y}!=0):0.)", ca.OP_OR: "({x}!=0?1.:(double)({y}!=0))",
    ca.OP_IF_ELSE_ZERO: "({x}!=0?{y}:0.)", ca.OP_COPYSIGN: "copysign({x},{y})",
}  # fmt: skip
#: Unary operations that are exact in any vector width.
_UNARY: dict[int, str] = {
    ca.OP_ASSIGN: "{x}", ca.OP_NEG: "(-{x})", ca.OP_SQ: "({x}*{x})", ca.OP_TWICE: "(2.*{x})",
    ca.OP_INV: "(1./{x})", ca.OP_NOT: "(double)({x}==0)", ca.OP_FABS: "fabs({x})",
    ca.OP_SQRT: "sqrt({x})", ca.OP_FLOOR: "floor({x})", ca.OP_CEIL: "ceil({x})",
    ca.OP_SIGN: "({x}<0?-1.:({x}>0?1.:{x}))",
}  # fmt: skip
#: Selects equal to the x86-64 C library's ``fmin``/``fmax`` (see the module docstring).
_MINMAX_SELECT: dict[int, str] = {
    ca.OP_FMIN: "(({x}<{y})|({y}!={y})?{x}:{y})",
    ca.OP_FMAX: "(({x}>{y})|({y}!={y})?{x}:{y})",
}
#: Operations left to the C library, lane by lane (``fmin``/``fmax`` off x86-64).
_LIBM: dict[int, str] = {
    getattr(ca, f"OP_{name.upper()}"): name
    for name in ("sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "asinh",
                 "acosh", "atanh", "exp", "log", "erf", "log1p", "expm1", "pow", "atan2",
                 "hypot", "remainder", "fmin", "fmax")
} | {ca.OP_CONSTPOW: "pow", ca.OP_FMOD: "fmod"}  # fmt: skip

#: Most operations in one lane loop. gcc turns the selects of a loop into vector
#: blends only when its if-conversion accepts the whole loop body, which it stops
#: doing for long bodies after other passes have rewritten them (the engineering
#: profile's implicit law kept about a third of its step scalar on AVX2); loops of
#: at most this many operations vectorise whole, at the price of storing the values
#: that cross to the next loop in lane arrays (L1 traffic). Each lane loop is kept
#: a loop (``#pragma GCC unroll 1``: a short loop unrolled whole before the
#: vectoriser runs was left scalar) and joined to the one before when it is short.
#: 60 measured fastest of 40, 60, 120 and unbounded, by CPU time on AVX2, for the
#: paper's and the engineering profile's kernels (docs/performance.md).
LOOP_NODES = 60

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


@dataclass(eq=False)
class Value:
    """One value of the algorithm as C.

    Attributes
    ----------
    name : str
        C identifier (or literal) of the value.
    per_lane : bool
        Depends on a candidate's carried vector, else a scalar for the block.
    per_step : bool
        Changes from step to step (depends on ``u`` or on a carried entry that
        does not pass through unchanged).
    array : bool
        Held in a lane array (``name[i]``), else a scalar C variable.
    segment : int
        Lane loop of the step that computes it (-1 outside the lane loops).
    """

    name: str
    per_lane: bool
    per_step: bool
    array: bool = False
    segment: int = -1

    def at(self) -> str:
        """The value in lane ``i``."""
        return f"{self.name}[i]" if self.array else self.name


@dataclass(frozen=True)
class Node:
    """One operation: ``out = op(*args)``."""

    out: Value
    op: int
    args: tuple[Value, ...]


def _literal(value: float) -> str:
    """A C double literal that parses back to exactly ``value``."""
    if math.isnan(value):
        return "NAN"
    if math.isinf(value):
        return "INFINITY" if value > 0 else "(-INFINITY)"
    return repr(float(value))


def _instructions(step: ca.Function) -> Iterator[tuple[int, int, list[int], list[int]]]:
    """``(index, operation, inputs, outputs)`` of every instruction of ``step``, in order."""
    for k in range(step.n_instructions()):
        yield k, step.instruction_id(k), step.instruction_input(k), step.instruction_output(k)


def _pass_through(step: ca.Function) -> set[int]:
    """Carried entries the step copies unchanged (``s_next[k] = s[k]``)."""
    held: dict[int, int] = {}
    same: set[int] = set()
    for _, op, ins, outs in _instructions(step):
        if op == ca.OP_INPUT:
            held[outs[0]] = ins[1] if ins[0] == 0 else -1
        elif op == ca.OP_OUTPUT:
            if outs[0] == 0 and held.get(ins[0], -2) == outs[1]:
                same.add(outs[1])
        else:
            held[outs[0]] = -1
    return same


@dataclass
class _Plan:
    """The step's operations sorted by where they run.

    ``block``: once per block (constants, pass-through entries); ``uniform``:
    scalars once per step; ``pieces``: the step's lane loops in order, each a
    list of nodes, or a node run lane by lane through the C library (a cut).
    """

    select_minmax: bool
    block: list[Node] = field(default_factory=list)
    uniform: list[Node] = field(default_factory=list)
    pieces: list[list[Node] | Node] = field(default_factory=lambda: [[]])
    outputs: dict[int, Value] = field(default_factory=dict)
    records: dict[int, Value] = field(default_factory=dict)
    gathers: set[int] = field(default_factory=set)
    memo: dict[tuple[int, tuple[str, ...]], Value] = field(default_factory=dict)

    def add(self, k: int, op: int, args: tuple[Value, ...]) -> Value:
        """The value of ``op(*args)`` (instruction ``k``), reusing an identical one."""
        key = (op, tuple(a.name for a in args))
        if key in self.memo:
            return self.memo[key]
        per_lane, per_step = any(a.per_lane for a in args), any(a.per_step for a in args)
        out = Value(f"{'v' if per_lane else 'c'}{k}", per_lane, per_step, per_lane and not per_step)
        node = Node(out, op, args)
        if not per_step:
            self.block.append(node)
        elif not per_lane:
            self.uniform.append(node)
        elif _expression(node, self.select_minmax) is None and op != ca.OP_FMOD:
            self._cut(node)
        else:
            self._in_loop(node)
        self.memo[key] = out
        return out

    def _in_loop(self, node: Node) -> None:
        """Append to the current lane loop (a new one after :data:`LOOP_NODES`); an
        ``fmod`` then cuts for its slow lanes."""
        if len(self.pieces[-1]) >= LOOP_NODES:  # type: ignore[arg-type]
            self.pieces.append([])
        segment = len(self.pieces) - 1
        node.out.segment = segment
        for arg in node.args:
            self.use(arg, segment)
        self.pieces[-1].append(node)  # type: ignore[union-attr]
        if node.op == ca.OP_FMOD:
            self._cut(node, computed=True)

    def _cut(self, node: Node, computed: bool = False) -> None:
        """Run ``node`` lane by lane between two lane loops; its values live in arrays."""
        for value in (node.out, *node.args):
            value.array = value.array or value.per_lane
        if not computed:
            node.out.segment = len(self.pieces)
        self.pieces += [node, []]

    def use(self, value: Value, segment: int) -> None:
        """A use in lane loop ``segment``: a value from another loop must be an array."""
        if value.per_lane and value.segment != segment:
            value.array = True


def _input(entry: int, carried: bool, fixed: set[int], grouped: frozenset[int]) -> Value:
    """Entry ``entry`` of ``s`` (``carried``) or ``u``: a lane array, a shared scalar of
    the step, or a lane array gathered from each lane's group (``grouped`` entries)."""
    if carried:
        return Value(f"st[{entry}]", True, entry not in fixed, True)
    if entry in grouped:
        return Value(f"ug{entry}", True, True, True)
    return Value(f"uk[{entry}]", False, True)


def _plan(step: ca.Function, select_minmax: bool, grouped: frozenset[int]) -> _Plan:
    """Walk the algorithm once (work slots renamed to one C name per value)."""
    plan, slots, fixed = _Plan(select_minmax), {}, _pass_through(step)
    for k, op, ins, outs in _instructions(step):
        if op == ca.OP_OUTPUT:
            (plan.records if outs[0] == 1 else plan.outputs)[outs[1]] = slots[ins[0]]
        elif op == ca.OP_INPUT:
            slots[outs[0]] = _input(ins[1], ins[0] == 0, fixed, grouped)
            if ins[0] != 0 and ins[1] in grouped:
                plan.gathers.add(ins[1])
        elif op == ca.OP_CONST:
            slots[outs[0]] = Value(_literal(step.instruction_constant(k)), False, False)
        else:
            slots[outs[0]] = plan.add(k, op, tuple(slots[i] for i in ins))
    last = len(plan.pieces) - 1
    for value in (*plan.outputs.values(), *plan.records.values()):
        plan.use(value, last)
    plan.pieces = _merge_short(plan.pieces)
    return plan


def _merge_short(pieces: list[list[Node] | Node]) -> list[list[Node] | Node]:
    """Join a lane loop shorter than a quarter of :data:`LOOP_NODES` to the loop before it
    (no cut between): gcc unrolls such short loops whole and then leaves them scalar.
    Values already held in lane arrays stay there (the code stays correct)."""
    out: list[list[Node] | Node] = []
    for piece in pieces:
        prev = out[-1] if out else None
        short = isinstance(piece, list) and len(piece) < LOOP_NODES // 4
        if short and isinstance(prev, list) and prev:
            prev.extend(piece)  # type: ignore[arg-type]
        else:
            out.append(piece)
    return out


def _expression(node: Node, select_minmax: bool) -> str | None:
    """Infix C of an operation exact in any width, lane ``i``; None for the others."""
    ops = [a.at() for a in node.args]
    if node.op in _UNARY:
        return _UNARY[node.op].format(x=ops[0])
    if node.op in _BINARY:
        return _BINARY[node.op].format(x=ops[0], y=ops[1])
    if select_minmax and node.op in _MINMAX_SELECT:
        return _MINMAX_SELECT[node.op].format(x=ops[0], y=ops[1])
    return None


def _call(node: Node) -> str:
    """The C library call of ``node`` in lane ``i``."""
    name = _LIBM.get(node.op)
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
    expr = _expression(node, select_minmax)
    return f"{lhs} = {expr if expr is not None else _call(node)};"


def _block_lines(nodes: list[Node], select_minmax: bool) -> list[str]:
    """Once-per-block code: scalars, and lane arrays each in its own loop."""
    lines = []
    for node in nodes:
        if node.out.per_lane:
            expr = _expression(node, select_minmax)
            lines += [f"lane {node.out.name};", f"LANES {node.out.name}[i] = "
                      f"{expr if expr is not None else _call(node)};"]  # fmt: skip
        else:
            lines.append(_statement(node, select_minmax))
    return lines


def _step_lines(plan: _Plan) -> list[str]:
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
    return lines + _loop(plan.pieces[-1], plan.select_minmax, tail + _writes(plan.outputs))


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
    plan = _plan(step, select_minmax, grouped)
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
