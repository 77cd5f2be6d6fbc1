"""The machine line of the benchmark reports: processor model and vector instruction sets."""

from __future__ import annotations

import os

from rung.bench.machine import describe

CPUINFO = """processor\t: 0
model name\t: Example CPU 9000
flags\t\t: fpu sse2 avx fma avx2 avx512f avx512dq
processor\t: 1
model name\t: Example CPU 9000
flags\t\t: fpu sse2 avx fma avx2 avx512f avx512dq
"""


def test_the_model_and_the_vector_sets_are_read_from_cpuinfo(tmp_path):
    path = tmp_path / "cpuinfo"
    path.write_text(CPUINFO)
    assert describe(path) == f"Example CPU 9000, {os.cpu_count()} cores, fma avx2 avx512f"


def test_a_processor_without_the_sets_says_so(tmp_path):
    path = tmp_path / "cpuinfo"
    path.write_text(CPUINFO.replace(" fma avx2 avx512f", ""))
    assert describe(path).endswith("cores, none of fma avx2 avx512f")


def test_without_cpuinfo_the_model_comes_from_platform(tmp_path):
    text = describe(tmp_path / "missing")
    assert text.endswith("cores, none of fma avx2 avx512f") and not text.startswith(",")
