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

REPO = Path(__file__).resolve().parents[2]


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


# After the KeyboardInterrupt the subprocess measures the CPU time its process uses over 1.5 s:
# work still running in a background thread would use about as much (or more) as the time.
AFTER_INTERRUPT = """
        except KeyboardInterrupt:
            import time
            c0 = time.process_time()
            time.sleep(1.5)
            print("KeyboardInterrupt", time.process_time() - c0)
"""


def _idle_cpu_after(out: str) -> float:
    line = next(l for l in out.splitlines() if l.startswith("KeyboardInterrupt"))
    return float(line.split()[1])


def test_ctrl_c_stops_a_long_tune_within_a_second():
    """Ctrl-C during `tune` raises KeyboardInterrupt within seconds and the tuning has stopped
    (the library's cancel flag, asked before every plant run): the process is idle after it."""
    took, out = interrupted(
        """
        import vscpid
        d = vscpid.Scenario.builtin("paper-dynamic").to_dict()
        d["duration_s"] = 40.0  # each evaluation about 40 runs of the built-in's 2 s
        s = vscpid.Scenario.from_dict(d)
        print("started", flush=True)
        try:
            vscpid.tune(s, ["kp", "kd"], controller="PID", evaluations=2000, ignore=["margins"])
        """
        + AFTER_INTERRUPT
    )
    assert "KeyboardInterrupt" in out
    assert took < 5, f"{took:.1f} s after SIGINT"
    idle = _idle_cpu_after(out)
    assert idle < 0.3, f"{idle:.2f} CPU-s used in the 1.5 s after the interrupt"


def test_ctrl_c_stops_a_long_identify_within_a_second():
    """Ctrl-C during `identify` raises KeyboardInterrupt within seconds and the fit has
    stopped (the library's cancel flag, asked before every model replay)."""
    took, out = interrupted(
        f"""
        import vscpid
        truth = vscpid.Scenario.from_file({str(REPO / "examples" / "twochamber-dynamic.toml")!r})
        ex = vscpid.excite(truth, seed=11)
        t = truth.to_dict()["plant"]["twochamber"]
        keys = ["plant.twochamber.bulk_modulus_pa", "plant.twochamber.viscous_damping_n_s_per_m",
                "plant.twochamber.discharge_coefficient"]
        start = {{k: t[k.rsplit(".", 1)[1]] * f for k, f in zip(keys, [1.5, 0.5, 1.5])}}
        print("started", flush=True)
        try:
            vscpid.identify(truth, ex.record, fit=keys, start=start, starts=64)
        """
        + AFTER_INTERRUPT
    )
    assert "KeyboardInterrupt" in out
    assert took < 5, f"{took:.1f} s after SIGINT"
    idle = _idle_cpu_after(out)
    assert idle < 0.3, f"{idle:.2f} CPU-s used in the 1.5 s after the interrupt"


NAN, INF = float("nan"), float("inf")


def _float_cases():
    P, T = vscpid.plant.PaperModel(), vscpid.plant.TwoChamberModel()
    s = vscpid.Scenario.builtin("paper-dynamic")
    return {
        "rest_state position_m": (lambda: P.rest_state(position_m=NAN), "`position_m` = NaN"),
        "rest_state load_force_n": (lambda: T.rest_state(load_force_n=INF), "`load_force_n` = inf"),
        "derivatives t": (lambda: P.derivatives(NAN, [0, 0, 0], 0.0), "`t` = NaN"),
        "derivatives x": (lambda: P.derivatives(0.0, [0, NAN, 0], 0.0), "`x[1]` = NaN"),
        "derivatives spool": (lambda: P.derivatives(0.0, [0, 0, 0], -INF), "`spool_command_m` = -inf"),
        "outputs load": (lambda: T.outputs(T.rest_state(), load_force_n=NAN), "`load_force_n` = NaN"),
        "step dt": (lambda: P.step([0, 0, 0], NAN, 1e-4), "`dt` = NaN"),
        "step rate": (lambda: P.step([0, 0, 0], 1e-4, 0.0, load_force_rate_n_per_s=INF),
                      "`load_force_rate_n_per_s` = inf"),
        "step t_s": (lambda: T.step(T.rest_state(), 1e-4, 0.0, t_s=NAN), "`t_s` = NaN"),
        "reference times": (lambda: s.reference([0.0, NAN]), "`times_s[1]` = NaN"),
        # The library's range checks name the option as the CLI spells it.
        "reproduce duration": (lambda: vscpid.reproduce(duration_s=NAN), "duration_s = NaN"),
        "excite duration": (lambda: vscpid.excite(s, duration_s=NAN), "--duration = NaN"),
        "excite amplitude": (lambda: vscpid.excite(s, amplitude=INF), "--amplitude = inf"),
        "tune required_fraction": (lambda: vscpid.tune(s, ["kp"], controller="PID",
                                                       required_fraction=NAN),
                                   "--required-fraction = NaN"),
    }


@pytest.mark.parametrize("case", list(_float_cases()))
def test_non_finite_floats_are_value_errors_naming_the_argument(case):
    """Every float a Python entry takes is checked: NaN or an infinity raises ValueError naming
    the argument (the plant methods, Scenario.reference; the study, identification and tuning
    options through the library's own range checks), never a NaN result. The controllers'
    ``update`` answers a non-finite signal with ``fault == "NonFiniteInput"`` and ``u = 0``
    (the firmware's behaviour; test_control.py)."""
    call, needle = _float_cases()[case]
    with pytest.raises(ValueError) as e:
        call()
    assert needle in str(e.value), str(e.value)


def test_montecarlo_into_a_device_names_it_not_file_exists():
    with pytest.raises(OSError) as e:
        vscpid.montecarlo("robustness", runs=2, out_dir="/dev/full")
    text = str(e.value)
    assert "/dev/full" in text and "character device" in text and "not a directory" in text, text
    assert "File exists" not in text, text
    assert not isinstance(e.value, FileExistsError), type(e.value)
