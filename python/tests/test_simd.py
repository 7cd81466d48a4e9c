"""`vscpid.simd_path`: the lockstep batches' instruction set, the same results on every path."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import vscpid


def cpu_flags() -> set:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return set()
    for line in text.splitlines():
        if line.startswith("flags"):
            return set(line.split(":", 1)[1].split())
    return set()


X86_64_V3 = {"avx", "avx2", "bmi1", "bmi2", "f16c", "fma", "abm", "movbe"}


def in_child(code: str, simd: str | None) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env.pop("VSCPID_SIMD", None)
    if simd is not None:
        env["VSCPID_SIMD"] = simd
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=600)


def test_the_default_path_is_the_best_this_cpu_has():
    info = vscpid.simd_info()
    assert info["path"] == vscpid.simd_path()
    assert info["available"][0] == "portable"
    assert set(info["available"]) <= {"portable", "avx2"}
    # The kernel's view of the CPU, independent of the library's detection.
    flags = cpu_flags()
    if flags:
        assert ("avx2" in info["available"]) == X86_64_V3.issubset(flags)
    if "VSCPID_SIMD" not in os.environ:
        assert info["path"] == info["available"][-1]
    assert info["lanes"] == {"portable": 8, "avx2": 16}[info["path"]]


def test_a_study_writes_the_same_bytes_on_every_path(tmp_path):
    paths = vscpid.simd_info()["available"]
    code = ("import sys, vscpid; print(vscpid.simd_path()); "
            "vscpid.montecarlo('robustness', runs=20, seed=5, threads=2, out_dir=sys.argv[-1])")
    written = {}
    for path in paths:
        out = tmp_path / path
        p = in_child(code.replace("sys.argv[-1]", repr(str(out))), path)
        assert p.returncode == 0, p.stderr
        assert p.stdout.split() == [path]
        written[path] = {f: (out / f).read_bytes() for f in ("runs.csv", "summary.csv",
                                                              "pairwise.csv")}
    for path in paths[1:]:
        for f, data in written[path].items():
            assert data == written[paths[0]][f], f"{path}: {f} differs from {paths[0]}"


def test_a_bad_simd_value_raises_value_error_naming_it():
    p = in_child("import vscpid\ntry:\n    vscpid.simd_path()\nexcept ValueError as e:\n"
                 "    print('ValueError', e)\n", "sse9")
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("ValueError") and 'VSCPID_SIMD="sse9"' in p.stdout, p.stdout
    assert "portable, avx2 or native" in p.stdout
