"""The designed controller as dependency-free C for the vehicle (``sosmc export``).

:func:`export_design` writes ``<prefix>.h``, ``<prefix>.c`` and ``README.md`` for
one :class:`~toolbox.sim.design.Design` (a profile or config with gains, or a
recorded ``tune`` or ``simulate`` run): the controller
:meth:`Design.controller <toolbox.sim.design.Design.controller>` builds, its
arithmetic generated from the same law code the simulator runs
(:mod:`toolbox.export.source`), its provenance in the header comment
(:mod:`toolbox.export.describe`). :mod:`toolbox.export.native` compiles an
export and runs it through ``ctypes``. See ``docs/export.md``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace
from pathlib import Path

from toolbox.errors import ConfigError
from toolbox.export.describe import ExportInfo, header_comment, readme_text
from toolbox.export.source import c_files
from toolbox.jsonio import write_text_atomic
from toolbox.paths import as_path, check_output_dir
from toolbox.sim.controller import HeadingController
from toolbox.sim.design import Design

#: A prefix is a short lower-case C identifier (it names the functions and the files).
PREFIX_RE = re.compile(r"^[a-z][a-z0-9_]{0,23}$")
#: C keywords and names of the standard headers a prefix must not shadow.
_RESERVED = {"auto", "break", "case", "char", "const", "continue", "default", "do", "double",
             "else", "enum", "extern", "float", "for", "goto", "if", "inline", "int", "long",
             "register", "restrict", "return", "short", "signed", "sizeof", "static", "struct",
             "switch", "typedef", "union", "unsigned", "void", "volatile", "while", "math",
             "stddef"}  # fmt: skip

__all__ = ["ExportResult", "check_prefix", "export_controller", "export_design"]


@dataclass(frozen=True)
class ExportResult:
    """The files of one export and what they hold."""

    header: Path
    source: Path
    readme: Path
    info: ExportInfo

    def to_dict(self) -> dict[str, object]:
        """What ``sosmc export --json`` prints."""
        d, c = self.info.design, self.info.controller
        return {
            "header": str(self.header), "source": str(self.source), "readme": str(self.readme),
            "prefix": self.info.prefix, "source_of_design": d.source, "run_id": d.run_id,
            "config_digest": d.digest, "verdict": d.verdict, "controller": d.kind,
            "gains": c.gains, "dt": c.dt, "speed_parts": c.speed_parts,
            "nominal_speed": c.nominal_speed, "reads": dict(zip(_inputs(), c.reads, strict=True)),
        }  # fmt: skip


def _inputs() -> tuple[str, ...]:
    from toolbox.control.sample import INPUTS

    return INPUTS


def check_prefix(prefix: str) -> str:
    """``prefix`` if it is a usable C prefix (lower case, <= 24 characters, no keyword)."""
    if not isinstance(prefix, str) or not PREFIX_RE.match(prefix) or prefix in _RESERVED:
        raise ConfigError(
            f"--prefix {prefix!r}: must be a lower-case C identifier of 1 to 24 characters "
            "(letters, digits, _; starting with a letter; not a C keyword)"
        )
    return prefix


def export_controller(
    ctrl: HeadingController, design: Design, out: str | Path, prefix: str = "hc"
) -> ExportResult:
    """Write the export of ``ctrl`` (built from ``design``) into the folder ``out``.

    Every file's text is made before the first is written; each is written
    atomically (a reader never sees half a file), existing files of the same
    names are replaced.
    """
    check_prefix(prefix)
    if not isinstance(ctrl, HeadingController):
        raise ConfigError(f"export: ctrl = {ctrl!r:.40} must be a toolbox.HeadingController")
    if not isinstance(design, Design):
        raise ConfigError(f"export: design = {design!r:.40} must be a Design")
    folder = as_path(out, "export: out")
    check_output_dir(folder, "export: out")
    if ctrl.actuator is None:
        raise ConfigError("export: the controller needs an actuator (its rudder limit)")
    info = ExportInfo(ctrl, design, prefix)
    comments = (header_comment(info, f"{prefix}.h"), header_comment(info, f"{prefix}.c"))
    files = c_files(ctrl, prefix, *comments)
    texts = {
        f"{prefix}.h": files.header,
        f"{prefix}.c": files.source,
        "README.md": readme_text(info),
    }
    for name, text in texts.items():
        write_text_atomic(folder / name, text)
    return ExportResult(folder / f"{prefix}.h", folder / f"{prefix}.c", folder / "README.md", info)


def export_design(
    design: Design,
    out: str | Path,
    prefix: str = "hc",
    command_rate_max: float | None = None,
) -> ExportResult:
    """Write the C of ``design`` into ``out`` (see the module docstring).

    Parameters
    ----------
    design : Design
        The design (:meth:`Design.from_config`, :meth:`Design.from_run`).
    out : str or Path
        Folder of the three files (created if missing).
    prefix : str
        Prefix of the files and of every exported C name (default ``hc``).
    command_rate_max : float, optional
        A rate limit on the command itself, rad/s (the fin's command side); default
        none, as the design was tuned (its servo's rate limit is the servo's own).
    """
    check_prefix(prefix)
    if not isinstance(design, Design):
        raise ConfigError(
            f"export_design: design = {design!r:.40} must be a Design "
            "(Design.from_config or Design.from_run)"
        )
    ctrl = design.controller()
    if command_rate_max is not None:
        ok = isinstance(command_rate_max, (int, float)) and not isinstance(command_rate_max, bool)
        if not (ok and 0 < command_rate_max <= math.radians(1e6)):  # --command-rate-max's range
            raise ConfigError(
                f"command_rate_max = {command_rate_max!r} is out of range (allowed: "
                "0 < rate <= 17453 rad/s, i.e. 1e6 deg/s; none = no limit)"
            )
        act = replace(ctrl.actuator, command_rate_max=float(command_rate_max))
        ctrl = HeadingController(
            ctrl.law, ctrl.gains, act, nominal_speed=ctrl.nominal_speed,
            reference=ctrl.reference_model, speed_parts=ctrl.speed_parts,
        )  # fmt: skip
    return export_controller(ctrl, design, out, prefix)
