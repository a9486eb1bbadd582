"""The plan of a vectorised kernel: every operation of an SX step sorted by where it runs.

:func:`make_plan` walks the instructions of ``step(s, u) -> s_next`` (CasADi's
``n_instructions`` / ``instruction_*``) once, names every value, computes each
identical subexpression once and puts every operation in one of four places by
what it depends on (see :mod:`toolbox.sim.compiled.simd`): once per block, once
per step as a scalar, or per lane inside one of the step's lane loops, which are
cut where an operation must call the C library lane by lane and kept to at most
:data:`LOOP_NODES` operations. :func:`expression` is how an operation that is
exact in any vector width is written in C.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field

import casadi as ca

#: Binary operations written as C infix expressions of operands ``x`` and ``y``.
BINARY: dict[int, str] = {
    ca.OP_ADD: "({x}+{y})", ca.OP_SUB: "({x}-{y})", ca.OP_MUL: "({x}*{y})",
    ca.OP_DIV: "({x}/{y})", ca.OP_LT: "(double)({x}<{y})", ca.OP_LE: "(double)({x}<={y})",
    ca.OP_EQ: "(double)({x}=={y})", ca.OP_NE: "(double)({x}!={y})",
    ca.OP_AND: "({x}!=0?(double)({y}!=0):0.)", ca.OP_OR: "({x}!=0?1.:(double)({y}!=0))",
    ca.OP_IF_ELSE_ZERO: "({x}!=0?{y}:0.)", ca.OP_COPYSIGN: "copysign({x},{y})",
}  # fmt: skip
#: Unary operations that are exact in any vector width.
UNARY: dict[int, str] = {
    ca.OP_ASSIGN: "{x}", ca.OP_NEG: "(-{x})", ca.OP_SQ: "({x}*{x})", ca.OP_TWICE: "(2.*{x})",
    ca.OP_INV: "(1./{x})", ca.OP_NOT: "(double)({x}==0)", ca.OP_FABS: "fabs({x})",
    ca.OP_SQRT: "sqrt({x})", ca.OP_FLOOR: "floor({x})", ca.OP_CEIL: "ceil({x})",
    ca.OP_SIGN: "({x}<0?-1.:({x}>0?1.:{x}))",
}  # fmt: skip
#: Selects equal to the x86-64 C library's ``fmin``/``fmax`` (see the module docstring).
MINMAX_SELECT: dict[int, str] = {
    ca.OP_FMIN: "(({x}<{y})|({y}!={y})?{x}:{y})",
    ca.OP_FMAX: "(({x}>{y})|({y}!={y})?{x}:{y})",
}
#: Operations left to the C library, lane by lane (``fmin``/``fmax`` off x86-64).
LIBM: dict[int, str] = {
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
class Plan:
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
        elif expression(node, self.select_minmax) is None and op != ca.OP_FMOD:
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


def make_plan(step: ca.Function, select_minmax: bool, grouped: frozenset[int]) -> Plan:
    """Walk the algorithm once (work slots renamed to one C name per value)."""
    slots: dict[int, Value]  # work slot -> its value
    plan, slots, fixed = Plan(select_minmax), {}, _pass_through(step)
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


def expression(node: Node, select_minmax: bool) -> str | None:
    """Infix C of an operation exact in any width, lane ``i``; None for the others."""
    ops = [a.at() for a in node.args]
    if node.op in UNARY:
        return UNARY[node.op].format(x=ops[0])
    if node.op in BINARY:
        return BINARY[node.op].format(x=ops[0], y=ops[1])
    if select_minmax and node.op in MINMAX_SELECT:
        return MINMAX_SELECT[node.op].format(x=ops[0], y=ops[1])
    return None
