"""The CPU a kernel is built for: vector width, blocking, instruction set and flags.

A vectorised kernel runs candidates in blocks of ``W`` lanes: ``lanes`` float64
per vector register (2 with SSE2, 4 with AVX2, 8 with AVX-512) times a number of
vectors per block (the blocking, chosen by measurement at first build, see
:mod:`toolbox.sim.compiled.blocking`). :func:`host_target` reads this CPU's
``/proc/cpuinfo`` flags; :func:`isa_target` gives the x86-64 level of another
instruction set (``-march=x86-64-v3`` for AVX2, ``-march=x86-64-v4`` for AVX-512)
so that one machine can build (and, if its CPU has it, run) both classes.
:func:`cpu_fingerprint` identifies the CPU that ``-march=native`` compiles for.
"""

from __future__ import annotations

import functools
import hashlib
import platform
from dataclasses import dataclass, replace
from pathlib import Path

from toolbox.errors import ConfigError

#: ``/proc/cpuinfo`` fields of :func:`cpu_fingerprint` (x86 and ARM spellings).
CPU_FIELDS: tuple[str, ...] = (
    "vendor_id", "cpu family", "model", "model name", "flags",
    "CPU implementer", "CPU architecture", "CPU variant", "CPU part", "Features",
)  # fmt: skip
#: ``platform.machine()`` names of x86-64, whose C library's ``fmin``/``fmax`` the
#: vectorised kernel writes as selects (see :mod:`toolbox.sim.compiled.simd`).
X86_64: tuple[str, ...] = ("x86_64", "AMD64")
#: Lanes of the vectorised kernel where the CPU has neither AVX-512 nor AVX2.
PORTABLE_WIDTH = 2
#: Flags added for the vectorised kernel. ``-fno-math-errno`` lets ``sqrt`` vectorise
#: (it changes no result, only that ``errno`` is not set for a negative argument);
#: ``-fno-trapping-math`` lets gcc turn the selects into vector blends where it has
#: moved an operand's arithmetic into one arm (without AVX-512's masked operations
#: it would otherwise keep such lane loops scalar). It changes no value: the kernel
#: never reads the floating-point exception flags, which are all it gives up.
SIMD_FLAGS: tuple[str, ...] = ("-fno-math-errno", "-fno-trapping-math")
#: Instruction sets a kernel can be built for (``sosmc bench --target``).
ISAS: tuple[str, ...] = ("native", "avx2", "avx512")
#: The flag an instruction set other than ``native`` replaces.
NATIVE_MARCH = "-march=native"


@dataclass(frozen=True)
class Isa:
    """An x86-64 instruction set a kernel is built for instead of this CPU's own.

    Attributes
    ----------
    name : str
        ``avx2`` or ``avx512``.
    march : str
        The ``-march`` flag that replaces :data:`NATIVE_MARCH` (x86-64 levels 3, 4).
    lanes : int
        float64 lanes of one vector register.
    flags : tuple of str
        Further flags (the preferred vector width).
    cpu_flags : tuple of str
        ``/proc/cpuinfo`` flags a CPU needs to run the code.
    """

    name: str
    march: str
    lanes: int
    flags: tuple[str, ...]
    cpu_flags: tuple[str, ...]


#: ``avx2``: x86-64-v3 (AVX2, FMA, BMI1/2, F16C, LZCNT, MOVBE); ``avx512``: x86-64-v4.
X86_ISAS: dict[str, Isa] = {
    "avx2": Isa("avx2", "-march=x86-64-v3", 4, (),
                ("avx", "avx2", "fma", "bmi1", "bmi2", "f16c", "movbe", "abm")),
    "avx512": Isa("avx512", "-march=x86-64-v4", 8, ("-mprefer-vector-width=512",),
                  ("avx512f", "avx512bw", "avx512cd", "avx512dq", "avx512vl")),
}  # fmt: skip


@dataclass(frozen=True)
class SimdTarget:
    """Vector width, blocking and the compiler flags that go with them.

    Attributes
    ----------
    width : int
        Candidates per block W (lanes x vectors); 1 is the scalar CasADi reference.
    flags : tuple of str
        Flags added to the build's flags (part of the cache key).
    lanes : int
        float64 lanes of one vector register (W is a multiple of it).
    isa : str
        Instruction set (:data:`ISAS`).
    march : str
        The flag that replaces :data:`NATIVE_MARCH` in the build's flags ("" keeps it).
    """

    width: int
    flags: tuple[str, ...]
    lanes: int = 1
    isa: str = "native"
    march: str = ""

    @property
    def vectors(self) -> int:
        """Vectors per block (``width / lanes``)."""
        return max(1, self.width // self.lanes)

    def blocked(self, vectors: int) -> SimdTarget:
        """The same target with blocks of ``vectors`` vectors."""
        return replace(self, width=self.lanes * vectors)

    def build_flags(self, flags: tuple[str, ...]) -> tuple[str, ...]:
        """``flags`` with :data:`NATIVE_MARCH` replaced by :attr:`march`, then :attr:`flags`."""
        base = tuple(self.march if f == NATIVE_MARCH and self.march else f for f in flags)
        return (*base, *self.flags)


def simd_target(cpu_flags: str) -> SimdTarget:
    """The one-vector target of a CPU with these ``/proc/cpuinfo`` flags (space separated).

    ``avx512f``: 8 lanes of 512-bit vectors (``-mprefer-vector-width=512``);
    ``avx2``: 4 lanes; otherwise :data:`PORTABLE_WIDTH` lanes (any C compiler).
    """
    names = set(cpu_flags.split())
    if "avx512f" in names:
        return SimdTarget(8, (*SIMD_FLAGS, "-mprefer-vector-width=512"), 8)
    if "avx2" in names:
        return SimdTarget(4, SIMD_FLAGS, 4)
    return SimdTarget(PORTABLE_WIDTH, SIMD_FLAGS, PORTABLE_WIDTH)


def host_flags() -> str:
    """The ``flags`` of this host's first processor ("" where unknown)."""
    for line in cpu_fingerprint().splitlines():
        key, _, value = line.partition("=")
        if key == "flags":
            return value
    return ""


def host_target() -> SimdTarget:
    """:func:`simd_target` for this host (its first processor's ``flags``)."""
    return simd_target(host_flags())


def isa_target(isa: str = "native") -> SimdTarget:
    """The one-vector target of instruction set ``isa`` (:data:`ISAS`).

    Raises
    ------
    ConfigError
        For an unknown name, or ``avx2``/``avx512`` on a machine that is not x86-64.
    """
    if isa == "native":
        return host_target()
    if isa not in X86_ISAS:
        raise ConfigError(f"target {isa!r} is unknown (allowed: {', '.join(ISAS)})")
    if platform.machine() not in X86_64:
        raise ConfigError(f"target {isa!r} needs an x86-64 compiler (this is {platform.machine()})")
    spec = X86_ISAS[isa]
    return SimdTarget(spec.lanes, (*SIMD_FLAGS, *spec.flags), spec.lanes, isa, spec.march)


def host_isa() -> str:
    """This CPU's widest vector instruction set: ``avx512``, ``avx2`` or ``other``."""
    names = set(host_flags().split())
    if "avx512f" in names:
        return "avx512"
    return "avx2" if "avx2" in names else "other"


def missing_cpu_flags(isa: str) -> tuple[str, ...]:
    """The CPU flags instruction set ``isa`` needs and this host lacks (none for native)."""
    if isa == "native":
        return ()
    have = set(host_flags().split())
    return tuple(f for f in X86_ISAS[isa].cpu_flags if f not in have)


def cpu_name() -> str:
    """This host's CPU as ``/proc/cpuinfo`` names it (``model name``), else the machine type."""
    for line in cpu_fingerprint().splitlines():
        key, _, value = line.partition("=")
        if key == "model name":
            return value
    return platform.processor() or platform.machine()


def target_for(width: int | None, isa: str = "native") -> SimdTarget:
    """The target of ``width`` lanes (None: one vector of ``isa``; 1: the scalar reference)."""
    base = isa_target(isa)
    if width is None:
        return base
    if width < 1:
        raise ConfigError(f"vector width {width}: must be >= 1")
    if width == 1:
        return SimdTarget(1, (), 1, isa, base.march)
    if width % base.lanes == 0:
        return replace(base, width=width)
    return SimdTarget(width, SIMD_FLAGS, width, isa, base.march)


@functools.cache
def cpu_fingerprint() -> str:
    """This host's CPU: machine type and the :data:`CPU_FIELDS` of its first processor.

    Read from ``/proc/cpuinfo``; where that is missing, ``platform.processor()``.
    """
    try:
        text = Path("/proc/cpuinfo").read_text(encoding="utf-8", errors="replace")
    except OSError:
        text = ""
    fields: dict[str, str] = {}
    for line in text.splitlines():
        if not line.strip():
            if fields:
                break  # the first processor block is enough
            continue
        key, _, value = line.partition(":")
        if key.strip() in CPU_FIELDS:
            fields.setdefault(key.strip(), " ".join(value.split()))
    parts = [platform.machine(), *(f"{k}={fields[k]}" for k in CPU_FIELDS if k in fields)]
    if not fields:
        parts.append(platform.processor())
    return "\n".join(parts)


def cpu_id() -> str:
    """Short hex digest (12 chars) of :func:`cpu_fingerprint`, recorded in library names."""
    return hashlib.sha256(cpu_fingerprint().encode()).hexdigest()[:12]
