"""The exported controller's C: a header and a source file for one designed controller.

The arithmetic is generated (:mod:`toolbox.export.emit`) from the very functions the
step API runs: one sample (:func:`toolbox.control.sample.sample_function`: the
nominal model scaled to the measured speed, the law with its discretisation and its
speed schedule or feed-forward, the command-side limits) and the prefilter step
(:func:`toolbox.sim.scenarios.prefilter_step`). Around them a fixed C shell, the
same for every law, holds the state, checks the inputs against
:data:`~toolbox.control.sample.INPUT_RANGES` and holds the last command on a bad
sample, as :class:`~toolbox.sim.controller.HeadingController` does. The
design's numbers are ``static const`` tables, printed so that they parse back
to the same doubles.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca

from toolbox.control.sample import (
    INPUT_RANGES,
    INPUT_UNITS,
    INPUTS,
    parameter_names,
    parameter_values,
    sample_function,
)
from toolbox.export.emit import c_function, literal
from toolbox.sim.controller import LAW_FAULT, HeadingController
from toolbox.sim.scenarios import prefilter_step

#: ``<prefix>_fault()`` bit i is fault ``FAULT_NAMES[i]`` (``HeadingController.fault``'s names).
FAULT_NAMES: tuple[str, ...] = (*INPUTS, LAW_FAULT, "psi_cmd")
LAW_BIT, COMMAND_BIT = FAULT_NAMES.index(LAW_FAULT), FAULT_NAMES.index("psi_cmd")


@dataclass(frozen=True)
class CFiles:
    """The text of ``<prefix>.h`` and ``<prefix>.c``."""

    header: str
    source: str


def _table(name: str, values: Sequence[float], notes: Sequence[str]) -> list[str]:
    """A ``static const double`` table with one commented line per value."""
    rows = [f"  {literal(v)}, /* {note} */" for v, note in zip(values, notes, strict=True)]
    return [f"static const double {name}[{len(values)}] = {{", *rows, "};"]


def prefilter_function(limited: bool = False) -> ca.Function:
    """``(x[3], cmd[1], m[12]) -> x_next[3]``: :func:`prefilter_step` with ``m`` the
    entries of ``Ad`` (row by row) and ``Bd``; ``limited``: ``m[14]``, its last two
    the rate and acceleration limits."""
    from toolbox.ops.symbolic import CASADI

    x, cmd, m = ca.SX.sym("x", 3), ca.SX.sym("cmd", 1), ca.SX.sym("m", 14 if limited else 12)
    Ad = [[m[3 * i + j] for j in range(3)] for i in range(3)]
    Bd = [m[9 + i] for i in range(3)]
    limits = (m[12], m[13]) if limited else None
    nxt = prefilter_step(Ad, Bd, [x[0], x[1], x[2]], cmd[0], limits, CASADI)
    return ca.Function("prefilter", [x, cmd, m], [ca.vertcat(*nxt)])


def _struct(p: str, nz: int) -> list[str]:
    """The state's definition: in the header, so a caller can allocate it statically."""
    return [
        f"/* One controller's state. Allocate it (static {p}_state s; or malloc({p}_state_size()))",
        "   and leave its fields to the functions. */",
        f"#define {p.upper()}_NZ {nz} /* the law's states (one unused for a law without) */",
        f"struct {p}_state {{",
        f"  double z[{p.upper()}_NZ]; /* the law's states */",
        "  double previous;    /* the last output, rad: the command a bad sample holds */",
        "  double raw;         /* the law's last command, rad */",
        "  double ref[3];      /* prefilter: psi_d rad, psi_d_dot rad/s, psi_d_ddot rad/s^2 */",
        "  double command;     /* the last good heading command, rad */",
        f"  unsigned int fault; /* {p.upper()}_FAULT_* */",
        "  unsigned long held; /* samples held since init (wraps) */",
        "};",
        f"typedef struct {p}_state {p}_state;",
    ]


def header_text(prefix: str, comment: str, nz: int) -> str:
    """``<prefix>.h``: the API (see ``docs/export.md``)."""
    up = prefix.upper()
    bits = [f"#define {up}_FAULT_{n.upper()} (1u << {i}) /* {n}, {u} */" for i, (n, u) in
            enumerate(zip(INPUTS, INPUT_UNITS, strict=True))]  # fmt: skip
    bits += [
        f"#define {up}_FAULT_LAW (1u << {LAW_BIT}) /* the law returned a non-finite value */",
        f"#define {up}_FAULT_PSI_CMD (1u << {COMMAND_BIT}) /* {prefix}_reference: bad psi_cmd */",
    ]
    return "\n".join([
        comment,
        f"#ifndef {up}_H",
        f"#define {up}_H",
        "",
        "#include <stddef.h>",
        "",
        f"/* Bits of {prefix}_fault(): an input of the last {prefix}_step that was NaN, infinite",
        "   or out of range (that sample returned the previous command), a non-finite",
        f"   result of the law, or a bad command to the last {prefix}_reference. */",
        *bits,
        "",
        *_struct(prefix, nz),
        "",
        f"size_t {prefix}_state_size(void); /* bytes a caller allocates for one controller */",
        f"void {prefix}_init({prefix}_state *s); /* state of a fresh controller */",
        f"double {prefix}_step({prefix}_state *s, double psi, double r, double beta, "
        "double psi_d,",
        "               double psi_d_dot, double psi_d_ddot, double speed); /* rudder, rad */",
        f"void {prefix}_reference({prefix}_state *s, double psi_cmd, double out[3]);"
        " /* psi_d, dot, ddot */",
        f"void {prefix}_reference_reset({prefix}_state *s, double psi0); /* at rest on psi0 */",
        f"unsigned int {prefix}_fault(const {prefix}_state *s); /* {up}_FAULT_* bits */",
        f"unsigned long {prefix}_held(const {prefix}_state *s); /* samples held since init */",
        f"double {prefix}_raw(const {prefix}_state *s); /* the law's last command, rad */",
        "",
        f"#endif /* {up}_H */",
        "",
    ])  # fmt: skip


def c_files(
    ctrl: HeadingController, prefix: str, header_comment: str, source_comment: str
) -> CFiles:
    """``<prefix>.h`` and ``<prefix>.c`` of ``ctrl``, each opened by its comment."""
    law, scaled, parts = ctrl.law, ctrl.nominal_speed is not None, ctrl.speed_parts is not None
    nz = max(1, law.n_states)
    fn = sample_function(law, ctrl.actuator, scaled, parts)
    names = parameter_names(law, scaled, parts)
    values = parameter_values(law, list(ctrl.gains.values()), ctrl.nominal_speed, ctrl.speed_parts)
    read = sum(1 << i for i, used in enumerate(ctrl.reads) if used)
    p = prefix
    lines = [
        source_comment,
        "#include <math.h>",
        "#include <stddef.h>",
        "",
        f'#include "{p}.h"',
        "",
        f"#define NZ {p.upper()}_NZ",
        f"#define NRES {2 + nz} /* sample()'s results: output, raw command, states */",
        "",
        "/* The design's numbers (generated; in the order sample() reads them). */",
        *_table("param", values, names),
        "/* Inputs of a good sample: low <= value <= high (NaN fails). */",
        *_table("low", [lo for lo, _ in INPUT_RANGES], INPUTS),
        *_table("high", [hi for _, hi in INPUT_RANGES], INPUTS),
        f"static const unsigned int reads = {read}u; /* bit i: the law reads input i */",
        "",
        "/* One sample of the controller, generated from the toolbox's own law code. */",
        c_function(fn, "sample", ["u", "z", "prev", "p"], "res"),
        "",
        *_prefilter(ctrl),
        *_shell(p),
        *_reference_shell(p, ctrl.reference_model is not None),
        *_accessors(p),
    ]
    return CFiles(header_text(p, header_comment, nz), "\n".join(lines))


def _prefilter(ctrl: HeadingController) -> list[str]:
    """The prefilter's matrices and its generated step (nothing without a prefilter)."""
    ref = ctrl.reference_model
    if ref is None:
        return []
    Ad, Bd = ref.matrices
    notes = [f"Ad[{i}][{j}]" for i in range(3) for j in range(3)] + [f"Bd[{i}]" for i in range(3)]
    values = [v for row in Ad for v in row] + list(Bd)
    head = (
        f"/* Prefilter: omega = {ref.prefilter.omega!r} rad/s, zeta = {ref.prefilter.zeta!r}, "
        f"exact for a command held over {ref.dt!r} s"
    )
    if ref.limits is not None:
        values += list(ref.limits)
        notes += ["rate limit, rad/s", "acceleration limit, rad/s^2"]
        head += ", rate and acceleration saturated"
    return [
        f"{head}. */",
        *_table("matrices", values, notes),
        c_function(prefilter_function(ref.limits is not None), "prefilter", ["x", "cmd", "m"],
                   "res"),
        "",
    ]  # fmt: skip


def _shell(p: str) -> list[str]:
    """The hand-written state handling, the same for every law (``p`` the prefix)."""
    up = p.upper()
    return [
        f"size_t {p}_state_size(void) {{ return sizeof(struct {p}_state); }}",
        "",
        f"void {p}_init({p}_state *s)",
        "{",
        "  int i;",
        "  for (i = 0; i < NZ; ++i) s->z[i] = 0.0;",
        "  s->previous = 0.0;",
        "  s->raw = 0.0;",
        "  s->fault = 0u;",
        "  s->held = 0ul;",
        f"  {p}_reference_reset(s, 0.0);",
        "}",
        "",
        f"void {p}_reference_reset({p}_state *s, double psi0)",
        "{",
        "  s->ref[0] = psi0;",
        "  s->ref[1] = 0.0;",
        "  s->ref[2] = 0.0;",
        "  s->command = psi0;",
        "}",
        "",
        f"double {p}_step({p}_state *s, double psi, double r, double beta, double psi_d,",
        "               double psi_d_dot, double psi_d_ddot, double speed)",
        "{",
        "  double u[7];",
        "  double res[NRES];",
        "  unsigned int bad = 0u;",
        "  int i;",
        "  u[0] = psi; u[1] = r; u[2] = beta; u[3] = psi_d;",
        "  u[4] = psi_d_dot; u[5] = psi_d_ddot; u[6] = speed;",
        "  for (i = 0; i < 7; ++i) {",
        "    if (!((reads >> i) & 1u)) u[i] = 0.0; /* not read: cannot make a sample bad */",
        "    else if (!(u[i] >= low[i] && u[i] <= high[i])) bad |= 1u << i;",
        "  }",
        "  if (!bad) {",
        "    sample(u, s->z, &s->previous, param, res);",
        f"    for (i = 0; i < NRES; ++i) if (!isfinite(res[i])) bad = {up}_FAULT_LAW;",
        "  }",
        f"  s->fault = (s->fault & {up}_FAULT_PSI_CMD) | bad;",
        "  if (bad) {",
        "    ++s->held;",
        "    return s->previous; /* held: the state does not move */",
        "  }",
        "  s->previous = res[0];",
        "  s->raw = res[1];",
        "  for (i = 0; i < NZ; ++i) s->z[i] = res[2 + i];",
        "  return res[0];",
        "}",
        "",
    ]


def _reference_shell(p: str, prefilter: bool) -> list[str]:
    """``<p>_reference``: the last good command through the prefilter (or as it is)."""
    bit = f"{p.upper()}_FAULT_PSI_CMD"
    i = INPUTS.index("psi_d")
    if prefilter:
        body = [
            "  double next[3];",
            *_good_command(i, bit),
            "  out[0] = s->ref[0];",
            "  out[1] = s->ref[1];",
            "  out[2] = s->ref[2];",
            "  prefilter(s->ref, &s->command, matrices, next);",
            "  s->ref[0] = next[0];",
            "  s->ref[1] = next[1];",
            "  s->ref[2] = next[2];",
        ]
    else:
        body = [*_good_command(i, bit), "  out[0] = s->command;", "  out[1] = 0.0;",
                "  out[2] = 0.0;"]  # fmt: skip
    return [f"void {p}_reference({p}_state *s, double psi_cmd, double out[3])", "{", *body, "}", ""]


def _good_command(i: int, bit: str) -> list[str]:
    """Keep ``psi_cmd`` if it is within the heading range ``low[i]..high[i]``; flag it if not."""
    return [
        f"  const int good = psi_cmd >= low[{i}] && psi_cmd <= high[{i}];",
        f"  s->fault = (s->fault & ~{bit}) | (good ? 0u : {bit});",
        "  if (good) s->command = psi_cmd; /* else: the last good command */",
    ]


def _accessors(p: str) -> list[str]:
    """The read-only accessors of the state."""
    return [
        f"unsigned int {p}_fault(const {p}_state *s) {{ return s->fault; }}",
        f"unsigned long {p}_held(const {p}_state *s) {{ return s->held; }}",
        f"double {p}_raw(const {p}_state *s) {{ return s->raw; }}",
        "",
    ]
