"""An exported controller compiled and called from Python (``ctypes``), to check it.

:func:`compile_shared` builds one or more exports into a shared library with the
flags the export promises to pass (:data:`STRICT_FLAGS`, warnings as errors);
:class:`NativeController` runs one export's functions with the interface of
:class:`~toolbox.sim.controller.HeadingController` (``step``, ``reference``,
``fault``), so tests and users can compare the C with the step API sample for
sample.
"""

from __future__ import annotations

import ctypes
import subprocess
from collections.abc import Sequence
from pathlib import Path

from toolbox.control.sample import INPUTS
from toolbox.errors import ToolboxError
from toolbox.export.source import FAULT_NAMES
from toolbox.sim.compiled.build import CompilerNotFoundError, find_compiler

#: The flags the exported C compiles cleanly with (``docs/export.md``).
STRICT_FLAGS: tuple[str, ...] = (
    "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-Wconversion",
    "-Wdouble-promotion", "-O2",
)  # fmt: skip


def compile_shared(
    sources: Sequence[Path],
    out: Path,
    compiler: str | None = None,
    flags: Sequence[str] = STRICT_FLAGS,
) -> Path:
    """Compile the C ``sources`` (each with its header beside it) into the library ``out``.

    Raises
    ------
    CompilerNotFoundError
        No C compiler (``$CC``, ``gcc``, ``cc``).
    ToolboxError
        The compiler failed or warned (the flags make warnings errors); its first
        lines are in the message.
    """
    cc = compiler or find_compiler()
    if cc is None:
        raise CompilerNotFoundError("no C compiler found (set CC, or install gcc)")
    cmd = [cc, *flags, "-shared", "-fPIC", *map(str, sources), "-o", str(out), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        first = " | ".join(proc.stderr.strip().splitlines()[:3])
        raise ToolboxError(f"{Path(cc).name} failed on the export: {first}")
    return out


class NativeController:
    """One controller of a compiled export, called through ``ctypes``.

    Parameters
    ----------
    library : Path
        The shared library (:func:`compile_shared`).
    prefix : str
        The export's prefix (``hc``): the functions are ``<prefix>_step`` ...
    """

    def __init__(self, library: Path, prefix: str = "hc") -> None:
        self._lib = ctypes.CDLL(str(library))
        f = {name: getattr(self._lib, f"{prefix}_{name}") for name in (
            "state_size", "init", "step", "reference", "reference_reset", "fault", "held", "raw",
        )}  # fmt: skip
        f["state_size"].restype = ctypes.c_size_t
        f["step"].restype = ctypes.c_double
        f["step"].argtypes = [ctypes.c_void_p, *[ctypes.c_double] * len(INPUTS)]
        f["reference"].argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_void_p]
        f["reference_reset"].argtypes = [ctypes.c_void_p, ctypes.c_double]
        f["fault"].restype = ctypes.c_uint
        f["held"].restype = ctypes.c_ulong
        f["raw"].restype = ctypes.c_double
        for name in ("init", "fault", "held", "raw"):
            f[name].argtypes = [ctypes.c_void_p]
        self._f = f
        self._state = ctypes.create_string_buffer(int(f["state_size"]()))
        self._out = (ctypes.c_double * 3)()
        self.reset()

    def reset(self) -> None:
        """``<prefix>_init``: a fresh controller."""
        self._f["init"](self._state)

    def step(self, *inputs: float) -> float:
        """``<prefix>_step`` with the seven inputs (psi ... speed), rad out."""
        return float(self._f["step"](self._state, *map(float, inputs)))

    def reference(self, psi_cmd: float) -> tuple[float, float, float]:
        """``<prefix>_reference``: ``(psi_d, psi_d_dot, psi_d_ddot)``."""
        self._f["reference"](self._state, float(psi_cmd), self._out)
        return (self._out[0], self._out[1], self._out[2])

    def reset_reference(self, psi0: float) -> None:
        """``<prefix>_reference_reset``."""
        self._f["reference_reset"](self._state, float(psi0))

    @property
    def fault_bits(self) -> int:
        """``<prefix>_fault()``."""
        return int(self._f["fault"](self._state))

    @property
    def fault(self) -> tuple[str, ...]:
        """The set bits of :attr:`fault_bits` by name (as ``HeadingController.fault``)."""
        return tuple(n for i, n in enumerate(FAULT_NAMES) if self.fault_bits >> i & 1)

    @property
    def held(self) -> int:
        """``<prefix>_held()``: samples held since the last reset."""
        return int(self._f["held"](self._state))

    @property
    def raw(self) -> float:
        """``<prefix>_raw()``: the law's last command, rad."""
        return float(self._f["raw"](self._state))
