"""What an exported controller is, in words: the header comment and the README.

Both are written from the controller and its design (:class:`ExportInfo`), so the
numbers they state are the ones the code runs.
"""

from __future__ import annotations

import math
import textwrap
from dataclasses import dataclass, fields
from typing import Any

from toolbox import __version__
from toolbox.control.needs import law_needs, needs_text
from toolbox.control.sample import INPUT_RANGES, INPUT_UNITS, INPUTS, sample_function
from toolbox.export.emit import library_calls
from toolbox.sim.controller import HeadingController
from toolbox.sim.design import Design

#: Law fields the header lists apart (or not at all): the numbers and the model.
_NOT_OPTIONS = ("nominal", "dt", "delta_max", "design_C3h")


@dataclass(frozen=True)
class ExportInfo:
    """One exported controller: the controller, its design and its file prefix."""

    controller: HeadingController
    design: Design
    prefix: str

    @property
    def law_options(self) -> str:
        """The law's settings other than its numbers, e.g. ``discretisation = 'implicit'``."""
        law = self.controller.law
        names = [f.name for f in fields(law) if f.name not in _NOT_OPTIONS]  # type: ignore[arg-type]
        return ", ".join(f"{n} = {getattr(law, n)!r}" for n in names)

    @property
    def gains_text(self) -> str:
        """``lam = 0.328, ...`` with every digit of the double."""
        return ", ".join(f"{k} = {v!r}" for k, v in self.controller.gains.items())

    def lines(self) -> list[str]:
        """The design in short lines (the header comment's body)."""
        c, d = self.controller, self.design
        act = c.actuator
        cfg = d.config
        nominal = getattr(c.law, "nominal", None)
        lines = [
            f"Design: {d.source}",
            f"Config digest: {d.digest}; toolbox {__version__}",
            *([f"Verdict of the {d.source}: {d.verdict}"] if d.verdict else []),
            f"Law: {d.kind} ({self.law_options})",
            f"Gains: {self.gains_text}",
            f"Sample period: {c.dt!r} s ({1.0 / c.dt:g} Hz): {self.prefix}_reference, then "
            f"{self.prefix}_step, once per period",
        ]
        lines.append(f"Reads: {needs_text(law_needs(c.law))}")
        if nominal is not None:
            lines.append(self._nominal_line(nominal))
        design = getattr(c.law, "design_C3h", None)
        if design is not None:
            lines.append(
                f"Speed schedule: the scheduled term times sigma = C3h_design / C3h(U), "
                f"C3h_design = {design!r} 1/s^2 (the model's C3h at the design speed "
                f"{cfg.controller.design_speed!r} m/s)"
            )
        lines.append(
            f"Output: rudder command, rad, within +-{act.delta_max!r} rad "
            f"({math.degrees(act.delta_max):.4g} deg); command rate limit: "
            + _rate(act.command_rate_max)
        )
        lines.append(
            f"Servo the design assumes: T_delta = {act.time_constant!r} s, rate limit "
            f"{_rate(act.rate_max)} (the servo's own, not applied here)"
        )
        ref = c.reference_model
        lines.append(
            "Reference: none (psi_d = the last good psi_cmd, derivatives 0)"
            if ref is None
            else f"Reference: third-order prefilter, omega = {ref.prefilter.omega!r} rad/s, "
            f"zeta = {ref.prefilter.zeta!r}" + _limits(ref.limits)
        )
        low, high = cfg.uncertainty.speed_range
        lines.append(f"Speeds of the design's plant set: {low:g} to {high:g} m/s")
        return lines

    def _nominal_line(self, nominal: Any) -> str:
        """The nominal model and how it follows the measured speed."""
        c = self.controller
        head = (
            f"Nominal model: C1h0 = {nominal.C1h!r} 1/s, C2h0 = {nominal.C2h!r} 1/s^2, "
            f"C3h0 = {nominal.C3h!r} 1/s^2"
        )
        if c.nominal_speed is None:
            return head + " (not scaled to the speed)"
        if c.speed_parts is None:
            return head + (
                f" at U0 = {c.nominal_speed!r} m/s; scaled to the measured speed U "
                "(C1h ~ U, C2h and C3h ~ U^2)"
            )
        c1, c2 = c.speed_parts
        return head + (
            f" at U0 = {c.nominal_speed!r} m/s; at the measured speed U, with rho = U / U0, "
            f"C1h = C1h0 rho + C1h_c (1 - rho), C2h = C2h0 rho^2 + C2h_c (rho - rho^2), "
            f"C3h = C3h0 rho^2, C1h_c = {c1!r} 1/s, C2h_c = {c2!r} 1/s^2 (the hull's "
            "speed-independent damping: the linearisation at U)"
        )


def _rate(value: float) -> str:
    """A rate limit in rad/s and deg/s, or ``none``."""
    if math.isinf(value):
        return "none"
    return f"{value!r} rad/s ({math.degrees(value):.4g} deg/s)"


def header_comment(info: ExportInfo, name: str) -> str:
    """The comment that opens ``name`` (the header or the source)."""
    body = [
        f" * {part}"
        for line in info.lines()
        for part in textwrap.wrap(line, 92, subsequent_indent="  ", break_on_hyphens=False)
    ]
    return "\n".join([
        f"/* {name}: one heading controller, exported by the AUV heading-control toolbox.",
        " * Generated by `sosmc export`; do not edit (export the design again).",
        " *",
        *body,
        f" * Bad inputs (NaN, inf, out of range): the previous command is held; see {info.prefix}"
        "_fault().",
        " */",
    ])  # fmt: skip


def _library_note(info: ExportInfo) -> str:
    """Which C library functions of this export may round differently elsewhere."""
    c = info.controller
    fn = sample_function(c.law, c.actuator, c.nominal_speed is not None, c.speed_parts is not None)
    calls = sorted(library_calls(fn))
    if not calls:
        return (
            "It calls no C library function whose last bit depends on the library (only "
            "`sqrt`, `fabs`, `fmin`, `fmax` and `fmod`, which are exact)."
        )
    names = ", ".join(f"`{n}`" for n in calls)
    return (
        f"It calls {names}, whose last bit depends on the C library: the toolbox's checks use "
        "glibc's; another library may differ by an ulp now and then."
    )


def readme_text(info: ExportInfo) -> str:
    """``README.md`` of the export folder."""
    p, c = info.prefix, info.controller
    ranges = [
        f"| `{n}` | {u} | {'yes' if read else 'no (ignored)'} | [{lo:g}, {hi:g}] |"
        for n, u, read, (lo, hi) in zip(INPUTS, INPUT_UNITS, c.reads, INPUT_RANGES, strict=True)
    ]
    return "\n".join([
        f"# `{p}`: an exported heading controller",
        "",
        f"`{p}.h` and `{p}.c` are one heading controller exactly as designed, generated",
        "by the AUV heading-control toolbox (`sosmc export`) from the same law code its",
        "simulator and its step API run. C99, no allocation, no global mutable state,",
        "only `<math.h>` and `<stddef.h>`. See the toolbox's `docs/export.md`.",
        "",
        "## The design",
        "",
        *[f"- {line}" for line in info.lines()],
        "",
        "## Calling it",
        "",
        "```c",
        f'#include "{p}.h"',
        "",
        f"static {p}_state controller; /* or malloc({p}_state_size()) */",
        f"{p}_state *s = &controller;",
        f"{p}_init(s);",
        f"{p}_reference_reset(s, psi_now);           /* the reference starts at rest, here */",
        f"/* every {c.dt:g} s: */",
        "double ref[3];",
        f"{p}_reference(s, psi_cmd, ref);             /* psi_d, psi_d_dot, psi_d_ddot */",
        f"double delta_c = {p}_step(s, psi, r, beta, ref[0], ref[1], ref[2], speed);",
        f"if ({p}_fault(s)) {{ /* a bad input: delta_c is the previous command */ }}",
        "```",
        "",
        "Angles in rad, rates in rad/s, speed in m/s. The output is the rudder command",
        "in rad, to the fin servo.",
        "",
        *_speed_note(info),
        "## Inputs and faults",
        "",
        f"A sample whose read inputs are all within range runs the law. Otherwise `{p}_step`",
        "returns the previous command (0 before the first good sample), leaves the law's",
        f"state as it was, counts the sample (`{p}_held`) and sets the input's bit in",
        f"`{p}_fault()` (`{p.upper()}_FAULT_PSI`, ...); the next good sample continues as if",
        f"the bad one had not happened. A NaN or out-of-range `psi_cmd` makes `{p}_reference`",
        f"keep filtering the last good command (`{p.upper()}_FAULT_PSI_CMD`). The output is",
        "never NaN.",
        "",
        "| input | unit | read by this law | good range |",
        "|---|---|---|---|",
        *ranges,
        "",
        "## Building",
        "",
        "```sh",
        f"cc -std=c99 -O2 -Wall -Wextra -Wpedantic -Wconversion -Wdouble-promotion -c {p}.c",
        "```",
        "",
        "It reproduces the toolbox's `HeadingController` bit for bit where doubles are",
        "IEEE binary64 evaluated without excess precision and without fused multiply-add",
        "(`-std=c99` keeps GCC from contracting; use `-ffp-contract=off` in GNU modes).",
        _library_note(info),
        "",
    ])  # fmt: skip


def _speed_note(info: ExportInfo) -> list[str]:
    """What the README says of the ``speed`` input (nothing for a law that ignores it)."""
    c = info.controller
    if not c.reads[INPUTS.index("speed")]:
        return ["`speed` is not read by this law (any value: it cannot make a sample bad).", ""]
    low, high = info.design.config.uncertainty.speed_range
    scheduled = getattr(c.law, "design_C3h", None) is not None
    return [
        "`speed` is the measured surge speed through the water (the speed the hull's",
        "forces scale with, not over ground): the nominal model follows it"
        + (" and so do the speed-scheduled gains (`sigma = C3h_design / C3h(U)`)." if scheduled
           else "."),
        "The design was tuned with the exact speed: low-pass a noisy one first. Within",
        f"{low:g} to {high:g} m/s it is the design that was tuned; beyond, the model is",
        "extrapolated (a speed outside the good range below holds the sample).",
        "",
    ]  # fmt: skip


def _limits(limits: tuple[float, float] | None) -> str:
    """The reference's rate and acceleration limits, for the description."""
    if limits is None:
        return ""
    return f", turn rate at most {limits[0]!r} rad/s, acceleration {limits[1]!r} rad/s^2"
