"""Hostile input and interruptions from Python: the same guards as the CLI, a Python exception
instead of a crash, Ctrl-C honoured within seconds with no temporaries left. The cases that
crashed the interpreter, and the Ctrl-C cases, run in a subprocess."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

import vscpid


def python(code: str, timeout: float = 120) -> subprocess.CompletedProcess:
    """Runs ``code`` in a fresh interpreter; a crash shows as a negative return code."""
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=timeout
    )


def test_from_dict_refuses_a_dict_that_contains_itself_or_nests_too_deep():
    p = python(
        """
        import vscpid
        d = vscpid.Scenario.builtin("paper-dynamic").to_dict()
        d["plant"]["loop"] = d
        try:
            vscpid.Scenario.from_dict(d)
        except ValueError as e:
            print("self:", e)
        deep = {}
        x = deep
        for _ in range(20000):
            x["a"] = {}
            x = x["a"]
        try:
            vscpid.Scenario.from_dict(deep)
        except ValueError as e:
            print("deep:", e)
        """
    )
    assert p.returncode == 0, (p.returncode, p.stderr)
    lines = p.stdout.splitlines()
    assert lines[0].startswith("self: the scenario dict is nested deeper than 32 levels at `plant.loop.plant.loop"), lines
    assert "does the dict contain itself?" in lines[0]
    assert lines[1].startswith("deep: the scenario dict is nested deeper than 32 levels at `a.a.a"), lines


def test_a_run_above_the_row_guard_is_a_value_error_before_it_starts():
    d = vscpid.Scenario.builtin("paper-dynamic").to_dict()
    d["duration_s"] = 3600.0
    start = time.monotonic()
    with pytest.raises(ValueError, match=r"would record 36000001 samples per controller .* limit of 10000000"):
        vscpid.run(vscpid.Scenario.from_dict(d))
    assert time.monotonic() - start < 5


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs fifos")
def test_study_files_that_are_devices_or_fifos_are_value_errors_at_once(tmp_path):
    fifo = tmp_path / "study.fifo"
    os.mkfifo(fifo)
    for path, kind in [("/dev/zero", "character device"), (fifo, "fifo")]:
        start = time.monotonic()
        with pytest.raises(ValueError, match=f"cannot read the scenario file {path}: it is a {kind}"):
            vscpid.montecarlo(path, runs=1, out_dir=tmp_path / "o")
        assert time.monotonic() - start < 5
        assert not (tmp_path / "o").exists()


def test_merge_refuses_a_foreign_non_empty_folder(tmp_path):
    shard = tmp_path / "shard"
    vscpid.montecarlo("robustness", runs=2, seed=1, out_dir=shard)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "summary.md").write_text("my notes")
    with pytest.raises(FileExistsError, match="not empty"):
        vscpid.merge([shard], mine)
    assert [p.name for p in mine.iterdir()] == ["summary.md"]
    assert (mine / "summary.md").read_text() == "my notes"


def interrupted(code: str, out_dir: Path | None = None) -> tuple[float, str]:
    """Starts ``code`` (which prints ``started`` before its long call), sends SIGINT two
    seconds later, and returns how long the interpreter took to end after it and its output.
    The code must print ``KeyboardInterrupt`` when the call raises it."""
    proc = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(code)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout.readline().strip() == "started"
    time.sleep(2.0)
    assert proc.poll() is None, "the call ended before the interrupt"
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    took = time.monotonic() - sent
    assert proc.returncode == 0, (proc.returncode, out, err)
    return took, out


def test_ctrl_c_stops_a_long_montecarlo_within_seconds_and_leaves_no_temporaries(tmp_path):
    out_dir = tmp_path / "study"
    took, out = interrupted(
        f"""
        import vscpid
        print("started", flush=True)
        try:
            vscpid.montecarlo("robustness", runs=200000, threads=1, out_dir={str(out_dir)!r})
        except KeyboardInterrupt:
            print("KeyboardInterrupt")
        """
    )
    assert "KeyboardInterrupt" in out
    assert took < 5, f"{took:.1f} s after SIGINT"
    names = sorted(p.name for p in out_dir.iterdir())
    assert names == [".vscpid-lock", ".vscpid-manifest.toml"], names
    assert "complete = false" in (out_dir / ".vscpid-manifest.toml").read_text()


def test_ctrl_c_stops_a_long_run_within_seconds():
    took, out = interrupted(
        """
        import vscpid
        d = vscpid.Scenario.builtin("paper-dynamic").to_dict()
        d["duration_s"] = 900.0
        s = vscpid.Scenario.from_dict(d)
        print("started", flush=True)
        try:
            vscpid.run(s)
        except KeyboardInterrupt:
            print("KeyboardInterrupt")
        """
    )
    assert "KeyboardInterrupt" in out
    assert took < 5, f"{took:.1f} s after SIGINT"


def test_ctrl_c_ends_a_long_tune_at_once():
    """Tuning has no stop hook of its own: the call raises KeyboardInterrupt at once and the
    tuning ends in the background (it writes no files)."""
    took, out = interrupted(
        """
        import vscpid
        s = vscpid.Scenario.builtin("paper-dynamic")
        print("started", flush=True)
        try:
            vscpid.tune(s, ["kp", "kd"], controller="PID", plants=64, evaluations=2000)
        except KeyboardInterrupt:
            print("KeyboardInterrupt")
        """
    )
    assert "KeyboardInterrupt" in out
    assert took < 5, f"{took:.1f} s after SIGINT"
