"""The machine a benchmark ran on, for its report: the processor and the vector instruction
sets its libraries may choose code paths by (glibc's maths, numpy's and OpenBLAS's kernels
pick FMA, AVX2 or AVX-512 variants at run time, and their rounding differs, so a replay is
bit for bit the same only on processors with the same sets)."""

from __future__ import annotations

import os
import platform
from pathlib import Path

#: The instruction sets named in the report, as /proc/cpuinfo spells them.
VECTOR_SETS = ("fma", "avx2", "avx512f")
CPUINFO = Path("/proc/cpuinfo")


def describe(cpuinfo: Path = CPUINFO) -> str:
    """``"<processor model>, <n> cores, fma avx2 avx512f"`` (the sets it has of
    :data:`VECTOR_SETS`, or "none of fma avx2 avx512f"); the model is ``platform.processor()``
    where ``cpuinfo`` cannot be read (not Linux)."""
    model, flags = "", set()
    try:
        for line in cpuinfo.read_text(errors="replace").splitlines():
            key, _, value = line.partition(":")
            key = key.strip()
            if key == "model name" and not model:
                model = value.strip()
            elif key == "flags" and not flags:
                flags = set(value.split())
    except OSError:
        pass
    model = model or platform.processor() or platform.machine() or "unknown processor"
    present = [name for name in VECTOR_SETS if name in flags]
    sets = " ".join(present) if present else f"none of {' '.join(VECTOR_SETS)}"
    return f"{model}, {os.cpu_count()} cores, {sets}"
