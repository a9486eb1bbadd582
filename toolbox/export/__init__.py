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
from toolbox.paths import _short, as_path, check_output_dir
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

__all__ = [
    "ExportResult",
    "check_out",
    "check_prefix",
    "export_controller",
    "export_design",
    "export_files",
]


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


def export_files(prefix: str) -> tuple[str, str, str]:
    """The names of the files an export writes: ``<prefix>.h``, ``<prefix>.c``, ``README.md``."""
    return f"{prefix}.h", f"{prefix}.c", "README.md"


def check_out(folder: Path, option: str, prefix: str, force: bool, how: str) -> None:
    """``folder`` can take the export of ``prefix``: a folder to create, or an empty one;
    with ``force`` any folder, whose files of the export's names (:func:`export_files`)
    are then replaced (they must be files) and whose other entries are left alone.

    ``option`` names the folder in the message (``--out``), ``how`` says how to force
    (``give --force``).

    Raises
    ------
    ConfigError
        One line: a folder that is not empty (without ``force``), an export's name taken
        by a folder, or a path :func:`toolbox.paths.check_output_dir` refuses.
    """
    check_output_dir(folder, option)
    if not folder.is_dir():
        return
    names = export_files(prefix)
    try:
        entries = sorted(entry.name for entry in folder.iterdir())
    except OSError as exc:
        raise ConfigError(f"{option} {_short(folder)}: cannot list it ({exc.strerror})") from None
    if entries and not force:
        shown = ", ".join(n if n.isprintable() else repr(n) for n in entries[:3])
        shown += ", ..." if len(entries) > 3 else ""
        raise ConfigError(
            f"{option} {_short(folder)}: exists and is not empty ({len(entries)} "
            f"entr{'y' if len(entries) == 1 else 'ies'}: "
            f"{shown}); choose a new or empty folder, or {how} to replace the export's "
            f"files ({', '.join(names)}) and leave the rest"
        )
    for name in names:
        if (folder / name).is_dir():
            raise ConfigError(f"{option} {_short(folder)}: {name} is a folder, not a file")


def export_controller(
    ctrl: HeadingController,
    design: Design,
    out: str | Path,
    prefix: str = "hc",
    *,
    force: bool = False,
) -> ExportResult:
    """Write the export of ``ctrl`` (built from ``design``) into the folder ``out``.

    ``out`` is created, or must be empty; with ``force`` an existing folder's files of
    the export's names are replaced and nothing else in it is touched
    (:func:`check_out`). Every file's text is made before the first is written; each is
    written atomically (a reader never sees half a file).
    """
    check_prefix(prefix)
    if not isinstance(ctrl, HeadingController):
        raise ConfigError(f"export: ctrl = {ctrl!r:.40} must be a toolbox.HeadingController")
    if not isinstance(design, Design):
        raise ConfigError(f"export: design = {design!r:.40} must be a Design")
    if not isinstance(force, bool):
        raise ConfigError(f"export: force = {force!r:.40} must be True or False")
    folder = as_path(out, "export: out")
    check_out(folder, "export: out", prefix, force, "pass force=True")
    return _write_export(ctrl, design, folder, prefix)


def _write_export(
    ctrl: HeadingController, design: Design, folder: Path, prefix: str
) -> ExportResult:
    """The three files of ``ctrl`` into ``folder`` (its arguments checked by the caller):
    every text made before the first file is written, each written atomically."""
    if ctrl.actuator is None:
        raise ConfigError("export: the controller needs an actuator (its rudder limit)")
    info = ExportInfo(ctrl, design, prefix)
    comments = (header_comment(info, f"{prefix}.h"), header_comment(info, f"{prefix}.c"))
    files = c_files(ctrl, prefix, *comments)
    names = export_files(prefix)
    texts = dict(zip(names, (files.header, files.source, readme_text(info)), strict=True))
    for name, text in texts.items():
        write_text_atomic(folder / name, text)
    header, source, readme = (folder / name for name in names)
    return ExportResult(header, source, readme, info)


def export_design(
    design: Design,
    out: str | Path,
    prefix: str = "hc",
    command_rate_max: float | None = None,
    *,
    force: bool = False,
) -> ExportResult:
    """Write the C of ``design`` into ``out`` (see the module docstring).

    Parameters
    ----------
    design : Design
        The design (:meth:`Design.from_config`, :meth:`Design.from_run`).
    out : str or Path
        Folder of the three files: created if missing, else it must be empty.
    prefix : str
        Prefix of the files and of every exported C name (default ``hc``).
    command_rate_max : float, optional
        A rate limit on the command itself, rad/s (the fin's command side); default
        none, as the design was tuned (its servo's rate limit is the servo's own).
    force : bool
        Replace the files of a previous export in ``out`` (``<prefix>.h``,
        ``<prefix>.c``, ``README.md``) when ``out`` is not empty; its other files are
        left alone. Default ``False``: a folder that is not empty is refused.

    Raises
    ------
    ConfigError
        One line, before anything is written: a bad prefix, design or rate, a
        ``force`` that is not a bool, an ``out`` that is not empty (without
        ``force``) or cannot be written.
    """
    check_prefix(prefix)
    if not isinstance(design, Design):
        raise ConfigError(
            f"export_design: design = {design!r:.40} must be a Design "
            "(Design.from_config or Design.from_run)"
        )
    if not isinstance(force, bool):
        raise ConfigError(f"export_design: force = {force!r:.40} must be True or False")
    folder = as_path(out, "export: out")
    check_out(folder, "export: out", prefix, force, "pass force=True")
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
    return _write_export(ctrl, design, folder, prefix)
