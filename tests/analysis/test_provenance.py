"""The machine and software an output records (analysis.provenance)."""

from __future__ import annotations

import platform
from pathlib import Path

from analysis.provenance import cpu_model


def test_cpu_model_reads_the_model_name(tmp_path: Path):
    cpuinfo = tmp_path / "cpuinfo"
    cpuinfo.write_text("processor\t: 0\nvendor_id\t: AuthenticAMD\n"
                       "model name\t: AMD EPYC 7B13 64-Core Processor\nflags\t: fpu\n")
    assert cpu_model(cpuinfo) == "AMD EPYC 7B13 64-Core Processor"


def test_cpu_model_without_cpuinfo_names_the_platform(tmp_path: Path):
    expected = platform.processor() or platform.machine() or "unknown CPU"
    assert cpu_model(tmp_path / "absent") == expected
    (tmp_path / "empty").write_text("processor\t: 0\n")
    assert cpu_model(tmp_path / "empty") == expected
