#!/usr/bin/env python3
"""Side-by-side check of vscpid against a SciPy implementation of the same closed loop.

What it does, in one invocation:

1. implements the paper-model closed loop the way a Python user would: the plant of
   `crates/vscpid-plant/src/paper.rs` (eq. (3) with Kq and Kc evaluated at the current pL and u,
   the extension and retraction branches of eq. (1), the 1 % floor on the margin ps - pL), the
   load of `crates/vscpid-sim/src/disturbance.rs` (2000 N step at 1 s with a 1 ms ramp, FL and FL'
   evaluated continuously inside the right-hand side), the reference x1d = 0.05 sin(2 pi t), and
   the controller of `crates/vscpid-control/src/vscpid.rs` (eq. (8), u in mm of spool, the
   project's default reading), sampled at 10 kHz with a zero-order hold on u; the plant is
   integrated by `scipy.integrate.solve_ivp` (RK45, tight rtol/atol) over each sample interval;
2. writes the same scenario as a TOML file and runs it in vscpid
   (`vscpid run SCENARIO.toml --out DIR`), reading back the per-controller CSV;
3. compares the two position trajectories sample by sample and prints max |dy| (m); exits 1
   when it exceeds the tolerance (`--tolerance-m`, default 1e-6 m);
4. times both over the SAME simulated duration and prints the time ratio. The vscpid time is
   taken in-process with `vscpid bench --scenario SCENARIO.toml --json` (thread CPU time on
   Linux, else best wall time) and compared with the SciPy loop's time on the same clock
   (process CPU time, or wall); also, more conservatively, as the best wall time of the whole
   `vscpid run` process (start-up, scenario parsing, CSVs, plots and report included).
5. equal accuracy (unless `--no-equal`): SciPy at `--equal-rtol` (default 1e-3, solve_ivp's
   default) and vscpid at 1, 2, 3, ... 16 RK4 substeps are BOTH compared with the tight
   SciPy run of step 1 as the reference; vscpid gets the fewest substeps whose max |dy| is no
   larger than SciPy's; prints both max |dy|, both times (same clock) and the ratio.
   `--accuracy-sweep` also reruns SciPy at rtol 1e-2..1e-8 against the same reference.

The SciPy side is slow (about a millisecond of Python per 100 us sample); `--duration` shortens
BOTH sides equally (default: the full 2 s dynamic experiment).

Usage: python3 bench/compare_scipy.py [--duration 2.0] [--rtol 1e-10] [--tolerance-m 1e-6]
numpy and scipy go into a temporary venv (`$TMPDIR/vscpid-compare-venv`) when missing.
"""

from __future__ import annotations

import argparse
import csv
import glob
import importlib.util
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time


VENV = os.path.join(tempfile.gettempdir(), "vscpid-compare-venv")


def ensure_scipy():
    """numpy and scipy: when missing, re-run this script inside a temporary venv (nothing is
    installed outside it); imported by another script, that script must provide them."""
    if importlib.util.find_spec("numpy") and importlib.util.find_spec("scipy"):
        return
    if __name__ != "__main__" or os.environ.get("VSCPID_COMPARE_IN_VENV"):
        raise SystemExit(
            "compare_scipy: numpy and scipy are needed "
            "(`python3 bench/compare_scipy.py` puts them into a temporary venv)"
        )
    py = os.path.join(VENV, "bin", "python")
    if not os.path.exists(py):
        print(f"numpy/scipy missing: creating {VENV} ...", file=sys.stderr)
        subprocess.check_call([sys.executable, "-m", "venv", VENV])
    subprocess.check_call([py, "-m", "pip", "install", "-q", "numpy", "scipy"])
    env = dict(os.environ, VSCPID_COMPARE_IN_VENV="1")
    os.execve(py, [py, os.path.abspath(__file__)] + sys.argv[1:], env)


ensure_scipy()
import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# ---------------------------------------------------------------------------------------------
# The plant: crates/vscpid-plant/src/paper.rs, eq. (23) parameters, p0 = 0.
# ---------------------------------------------------------------------------------------------
PS = 7.0e6  # supply pressure (Pa)
P0 = 0.0  # return pressure (Pa)
A1 = 1.96e-3  # cap-side area (m^2)
A2 = 1.47e-3  # rod-side area (m^2)
V1 = 2.0e-4  # cap-side volume (m^3)
V2 = 1.5e-4  # rod-side volume (m^3)
BETA = 1.4e9  # bulk modulus (Pa)
M = 100.0  # mass (kg)
B = 340.0  # viscous damping (N s/m)
K = 1000.0  # stiffness (N/m)
CD = 0.62  # discharge coefficient
W = 0.008  # area gradient (m)
RHO = 870.0  # oil density (kg/m^3)
FLOOR_FRACTION = 0.01  # PRESSURE_MARGIN_FLOOR_FRACTION

N = A2 / A1
N3 = N * N * N
CDW = CD * W
# Per direction: (effective supply, gain factor in the root, Vt, driving area)
EXT = (PS - N * P0, 1.0, V1 / (1.0 + N3), A1)
RET = (PS - P0 / N, N3, N3 * V2 / (1.0 + N3), A2)


def paper_rhs(x, u, fl, dfl):
    """dx of eq. (3) (extension) or its retraction counterpart, exactly as PaperModel."""
    y, v, a = x
    force = M * a + B * v + K * y + fl
    if u < 0.0:
        ps_eff, gain, vt, area = RET
        pl = -force / A2
    else:
        ps_eff, gain, vt, area = EXT
        pl = force / A1
    floor = FLOOR_FRACTION * ps_eff
    margin = max(ps_eff - pl, floor)
    if margin != margin:  # NaN guard, as in the Rust code
        margin = floor
    root = math.sqrt(2.0 * gain / (RHO * (1.0 + N3)))
    kq = CDW * root * math.sqrt(margin)
    kc = 0.5 * CDW * abs(u) * root / math.sqrt(margin)
    g = BETA / (M * vt)
    jerk = (
        -g * kc * K * y
        - (g * kc * B + g * area * area + K / M) * v
        - (g * kc * M + B / M) * a
        + g * area * kq * u
        - g * kc * fl
        - dfl / M
    )
    return v, a, jerk


# ---------------------------------------------------------------------------------------------
# Load (crates/vscpid-sim/src/disturbance.rs, LoadStep) and reference (Sinusoid).
# ---------------------------------------------------------------------------------------------
LOAD_TIME_S, LOAD_FORCE_N, LOAD_RAMP_S = 1.0, 2000.0, 1.0e-3
AMPLITUDE_M, FREQUENCY_HZ = 0.05, 1.0


def load(t):
    if t >= LOAD_TIME_S:
        if LOAD_RAMP_S > 0.0 and t < LOAD_TIME_S + LOAD_RAMP_S:
            return LOAD_FORCE_N * (t - LOAD_TIME_S) / LOAD_RAMP_S, LOAD_FORCE_N / LOAD_RAMP_S
        return LOAD_FORCE_N, 0.0
    return 0.0, 0.0


def reference(t):
    w = 2.0 * math.pi * FREQUENCY_HZ
    s, c = math.sin(w * t), math.cos(w * t)
    return AMPLITUDE_M * s, AMPLITUDE_M * w * c, -AMPLITUDE_M * w * w * s


# ---------------------------------------------------------------------------------------------
# Controller: VSCPID, eq. (8), paper gains (24)-(25), u in mm of spool, sign(s).
# ---------------------------------------------------------------------------------------------
KP, KD, LAMBDA1, LAMBDA2, H = 1000.0, 80.0, 200.0, 1.0, 2.0
SPOOL_M_PER_UNIT = 1.0e-3  # "mm"


def sign(s):
    return 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)


def vscpid(x, ref):
    e1, e2, e3 = x[0] - ref[0], x[1] - ref[1], x[2] - ref[2]
    s = LAMBDA1 * e1 + LAMBDA2 * e2 + e3
    return -(KP * e1 + KD * e2) - H * sign(s)


def simulate_scipy(duration_s, rate_hz, rtol, atol):
    """The closed loop: at each t_k, control from the state, then solve_ivp over [t_k, t_k+1]."""
    ts = 1.0 / rate_hz
    last = max(0, math.ceil(duration_s * rate_hz - 1e-9))
    x = np.zeros(3)
    ys = np.empty(last + 1)
    nfev = 0
    for k in range(last + 1):
        t = k * ts
        u_mm = vscpid(x, reference(t))
        ys[k] = x[0]
        if k == last:
            break
        spool = u_mm * SPOOL_M_PER_UNIT

        def rhs(tt, xx, spool=spool):
            fl, dfl = load(tt)
            return paper_rhs(xx, spool, fl, dfl)

        sol = solve_ivp(rhs, (t, (k + 1) * ts), x, method="RK45", rtol=rtol, atol=atol)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed at t = {t}: {sol.message}")
        nfev += sol.nfev
        x = sol.y[:, -1]
    return ys, nfev


# ---------------------------------------------------------------------------------------------
# vscpid side.
# ---------------------------------------------------------------------------------------------
def scenario_toml(duration_s, rate_hz, substeps):
    return f"""# Generated by bench/compare_scipy.py: the paper's dynamic experiment, VSCPID only.
name = "scipy-compare"
description = "paper-dynamic, VSCPID (mm), for the SciPy comparison"
duration_s = {duration_s!r}
initial_position_m = 0.0

[sample]
rate_hz = {rate_hz!r}
substeps = {substeps}

[plant]
model = "paper"

[sensing]
kind = "ideal"

[reference]
kind = "sinusoid"
offset_m = 0.0
amplitude_m = {AMPLITUDE_M!r}
frequency_hz = {FREQUENCY_HZ!r}
phase_rad = 0.0

[[disturbance]]
kind = "load_step"
time_s = {LOAD_TIME_S!r}
force_n = {LOAD_FORCE_N!r}
ramp_s = {LOAD_RAMP_S!r}

[controller]
output_unit = "mm"
min_u = -1e6
max_u = 1e6

[[controllers]]
kind = "vscpid"
name = "VSCPID"
kp = {KP!r}
kd = {KD!r}
lambda1 = {LAMBDA1!r}
lambda2 = {LAMBDA2!r}
h = {H!r}
switching = "sign"
"""


def vscpid_binary(args):
    if args.vscpid_bin:
        return args.vscpid_bin
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(REPO, "target"))
    print("building vscpid (release) ...", file=sys.stderr)
    subprocess.check_call(
        ["cargo", "build", "--release", "-q", "-p", "vscpid"], cwd=REPO, stdout=sys.stderr
    )
    return os.path.join(target, "release", "vscpid")


def read_positions(out_dir):
    files = sorted(glob.glob(os.path.join(out_dir, "**", "*.csv"), recursive=True))
    files = [f for f in files if "vscpid" in os.path.basename(f).lower()] or files
    if not files:
        raise RuntimeError(f"vscpid run wrote no CSV into {out_dir}")
    with open(files[0], newline="") as fh:
        rows = list(csv.DictReader(fh))
    return np.array([float(r["time_s"]) for r in rows]), np.array(
        [float(r["position_m"]) for r in rows]
    ), files[0]


def vscpid_at(exe, tmp, args, substeps):
    """Runs vscpid with `substeps` RK4 substeps: (positions, in-process time (s), clock)."""
    scen = os.path.join(tmp, f"scenario-x{substeps}.toml")
    with open(scen, "w") as fh:
        fh.write(scenario_toml(args.duration, args.rate, substeps))
    out_dir = os.path.join(tmp, f"out-x{substeps}")
    subprocess.check_call([exe, "run", scen, "--out", out_dir, "-q"], stdout=subprocess.DEVNULL)
    _, y, _ = read_positions(out_dir)
    res = subprocess.run(
        [exe, "bench", "--scenario", scen, "--repeats", str(args.repeats), "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    rec = json.loads(res.stdout.strip().splitlines()[-1])
    return y, float(rec["best_run_s"]), rec.get("clock", "wall time")


def equal_accuracy(exe, tmp, args, atol, y_ref):
    """Equal accuracy, stated: both sides are compared with the SAME tight-tolerance SciPy
    reference `y_ref`. SciPy runs at `--equal-rtol` (default 1e-3, solve_ivp's default); vscpid
    gets the fewest RK4 substeps (1..16) whose max |dy| against the reference is no larger than
    SciPy's. Prints both errors, both times (same clock) and the ratio."""
    rtol = args.equal_rtol
    t0, c0 = time.perf_counter(), time.process_time()
    y_sp, nfev = simulate_scipy(args.duration, args.rate, rtol, atol * (rtol / args.rtol))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    err_sp = float(np.max(np.abs(y_sp - y_ref)))
    print()
    print(f"### Equal accuracy (reference: SciPy rtol {args.rtol:g}; both sides' max |dy| "
          "against it)")
    print()
    print(f"- SciPy RK45 rtol {rtol:g}: max |dy| = {err_sp:.3e} m, CPU {cpu:.3f} s "
          f"(wall {wall:.3f} s, {nfev} RHS evaluations)")
    print("| vscpid substeps | max abs dy vs reference (m) | vscpid time (s) | ratio |")
    print("|---:|---:|---:|---:|")
    for k in (1, 2, 3, 4, 5, 6, 8, 12, 16):
        try:
            y_k, t_k, clock = vscpid_at(exe, tmp, args, k)
            err_k = float(np.max(np.abs(y_k - y_ref))) if len(y_k) == len(y_ref) else math.inf
        except subprocess.CalledProcessError:
            print(f"| {k} | diverged | | |")
            continue
        if not math.isfinite(err_k):
            print(f"| {k} | diverged | | |")
            continue
        same = cpu if clock != "wall time" else wall
        print(f"| {k} | {err_k:.3e} | {t_k:.5f} | {same / t_k:.0f}x |")
        if err_k <= err_sp:
            print(f"\n- **equal accuracy**: vscpid with {k} substeps (max |dy| {err_k:.3e} m <= "
                  f"SciPy's {err_sp:.3e} m): {t_k * 1e3:.3f} ms vs SciPy {same:.3f} s ({clock}): "
                  f"**ratio {same / t_k:.0f}x**")
            return
    print("\n- equal accuracy: vscpid does not reach SciPy's error within 16 substeps "
          "(the remaining difference is not integration error)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=2.0, help="simulated seconds, both sides")
    ap.add_argument("--rate", type=float, default=10_000.0, help="controller sample rate (Hz)")
    ap.add_argument("--substeps", type=int, default=4, help="vscpid RK4 substeps per sample")
    ap.add_argument("--rtol", type=float, default=1e-10, help="solve_ivp rtol")
    ap.add_argument("--atol", type=float, default=1e-13, help="solve_ivp atol (scaled per state)")
    ap.add_argument("--tolerance-m", type=float, default=1e-6, help="max allowed |dy| (m)")
    ap.add_argument("--repeats", type=int, default=5, help="vscpid timing repeats (best of)")
    ap.add_argument("--vscpid-bin", help="path of a built vscpid binary (default: cargo build)")
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder")
    ap.add_argument("--equal-rtol", type=float, default=1e-3,
                    help="SciPy rtol of the equal-accuracy comparison (default: solve_ivp's)")
    ap.add_argument("--no-equal", action="store_true", help="skip the equal-accuracy comparison")
    ap.add_argument(
        "--accuracy-sweep",
        action="store_true",
        help="also rerun SciPy at rtol 1e-2..1e-8 and time it at the accuracy vscpid reaches",
    )
    args = ap.parse_args()

    # atol per state: y (m), y' (m/s), y'' (m/s^2) have typical sizes 0.05, 0.3, 2.
    atol = args.atol * np.array([1.0, 10.0, 100.0])
    tmp = tempfile.mkdtemp(prefix="vscpid-scipy-")
    try:
        scen = os.path.join(tmp, "scenario.toml")
        with open(scen, "w") as fh:
            fh.write(scenario_toml(args.duration, args.rate, args.substeps))
        exe = vscpid_binary(args)

        out_dir = os.path.join(tmp, "out")
        t0 = time.perf_counter()
        subprocess.check_call([exe, "run", scen, "--out", out_dir], stdout=subprocess.DEVNULL)
        process_s = time.perf_counter() - t0
        for _ in range(max(0, args.repeats - 1)):
            d = os.path.join(tmp, "out-again")
            shutil.rmtree(d, ignore_errors=True)
            t0 = time.perf_counter()
            subprocess.check_call([exe, "run", scen, "--out", d], stdout=subprocess.DEVNULL)
            process_s = min(process_s, time.perf_counter() - t0)
        t_rs, y_rs, csv_path = read_positions(out_dir)

        inproc_s = None
        inproc_clock = "wall time"
        try:
            res = subprocess.run(
                [exe, "bench", "--scenario", scen, "--repeats", str(args.repeats), "--json"],
                capture_output=True,
                text=True,
                check=True,
            )
            rec = json.loads(res.stdout.strip().splitlines()[-1])
            inproc_s = float(rec["best_run_s"])
            inproc_clock = rec.get("clock", "wall time")
        except (subprocess.CalledProcessError, ValueError, KeyError, IndexError) as e:
            print(f"(in-process timing unavailable: {e})", file=sys.stderr)

        print(
            f"SciPy: solve_ivp RK45 rtol={args.rtol:g} atol={args.atol:g}*[1,10,100], "
            f"{args.duration:g} s at {args.rate:g} Hz ...",
            file=sys.stderr,
        )
        t0, c0 = time.perf_counter(), time.process_time()
        y_py, nfev = simulate_scipy(args.duration, args.rate, args.rtol, atol)
        scipy_s, scipy_cpu_s = time.perf_counter() - t0, time.process_time() - c0

        if len(y_py) != len(y_rs):
            raise RuntimeError(f"sample counts differ: SciPy {len(y_py)}, vscpid {len(y_rs)}")
        dy = np.abs(y_py - y_rs)
        worst = int(np.argmax(dy))
        print("## vscpid vs SciPy: paper-dynamic, VSCPID (u in mm), paper model")
        print()
        print(f"- simulated: {args.duration:g} s at {args.rate:g} Hz ({len(y_py)} samples), both sides")
        print(f"- vscpid: RK4, {args.substeps} substeps per sample; CSV {os.path.basename(csv_path)}")
        print(f"- SciPy: solve_ivp RK45 per sample, rtol {args.rtol:g}, {nfev} RHS evaluations")
        print(f"- max |dy| = {dy[worst]:.3e} m at t = {t_rs[worst]:.4f} s "
              f"(tolerance {args.tolerance_m:g} m); max |y| = {np.max(np.abs(y_rs)):.4f} m")
        print(f"- SciPy wall: {scipy_s:.3f} s (CPU {scipy_cpu_s:.3f} s)")
        print(f"- vscpid `run` process wall (start-up + CSV): {process_s * 1e3:.2f} ms, "
              f"ratio {scipy_s / process_s:.0f}x")
        if inproc_s is not None:
            same = scipy_cpu_s if inproc_clock != "wall time" else scipy_s
            print(f"- vscpid in-process simulation ({inproc_clock}): {inproc_s * 1e3:.3f} ms; "
                  f"ratio on the same clock: {same / inproc_s:.0f}x")
        if args.accuracy_sweep:
            # "Equal accuracy": the tight run above is the reference; each looser SciPy run's
            # own error against it is compared with vscpid's (= max |dy| above).
            print()
            print("| SciPy rtol | max abs error vs tight SciPy (m) | SciPy wall (s) | SciPy CPU (s) "
                  "| ratio to vscpid (same clock) |")
            print("|---:|---:|---:|---:|---:|")
            equal = None
            for rtol in (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8):
                t0, c0 = time.perf_counter(), time.process_time()
                y_l, _ = simulate_scipy(args.duration, args.rate, rtol, atol * (rtol / args.rtol))
                wall, cpu = time.perf_counter() - t0, time.process_time() - c0
                err = float(np.max(np.abs(y_l - y_py)))
                same = cpu if inproc_clock != "wall time" else wall
                ratio = same / inproc_s if inproc_s else float("nan")
                print(f"| {rtol:g} | {err:.2e} | {wall:.3f} | {cpu:.3f} | {ratio:.0f}x |")
                if equal is None and err <= dy[worst]:
                    equal = (rtol, cpu, ratio)
            print(f"| vscpid RK4 x{args.substeps} | {dy[worst]:.2e} | "
                  f"{(inproc_s or float('nan')):.4f} | | 1x |")
            if equal:
                print(f"\n- equal accuracy: SciPy needs rtol {equal[0]:g} to be as accurate as "
                      f"vscpid: {equal[1]:.3f} s CPU, {equal[2]:.0f}x the vscpid in-process time "
                      "(same clock)")
            else:
                print("\n- equal accuracy: no swept SciPy rtol is as accurate as vscpid; the "
                      "tight run above is the fair comparison")
        if not args.no_equal:
            equal_accuracy(exe, tmp, args, atol, y_py)
        ok = bool(dy[worst] <= args.tolerance_m)
        print(f"- agreement: {'PASS' if ok else 'FAIL'}")
        return 0 if ok else 1
    finally:
        if args.keep:
            print(f"kept {tmp}", file=sys.stderr)
        else:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
