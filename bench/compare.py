#!/usr/bin/env python3
"""One run of the paper's dynamic experiment in vscpid, a plain C loop, numba and SciPy.

In one invocation (extends bench/compare_scipy.py, whose SciPy loop and vscpid scenario it reuses):

1. writes a plain C loop of the same closed loop: the paper model of
   `crates/vscpid-plant/src/paper.rs` (eq. (3) term by term, the branch constants precomputed as
   `PaperModel::new` does), the ramped 2000 N load step at 1 s evaluated at every RK4 stage, the
   sinusoidal reference, VSCPID of eq. (8) with the paper's gains (u in mm), 10 kHz zero-order
   hold, 4 RK4 substeps per sample whose boundaries are `t0 + k (t1 - t0)/n` as in
   `crates/vscpid-ode/src/rk4.rs`; no outputs besides the position per sample, no metrics.
   Compiled as `cc -O3 -march=native` (what a user writes, the reference of the ratios) and with
   `-ffp-contract=off`; then the same loop with eq. (3) in vscpid's evaluation order
   (`-DVSCPID_ORDER`, `PaperModel::derivatives`: the same equation, a shorter dependency chain)
   with and without `-ffp-contract=off`. The `-ffp-contract=off` build of vscpid's order does
   the same IEEE operations as vscpid but for the reference's `sin` and `cos` (vscpid takes
   them from the `libm` crate, the same bits on every machine; the C loop from the C library,
   which may differ in the last bit): its trajectory must agree to within 1e-16 m (about 15 ulps
   of the 0.05 m amplitude). The others round differently (GCC contracts `a*b + c` into FMA
   instructions by default), so they agree to a tolerance;
2. the same loop in Python with numba `@njit` (numba, numpy and scipy are installed into a
   temporary virtual environment when missing; without network the numba row is skipped with a
   message);
3. the SciPy `solve_ivp`-per-sample loop of compare_scipy.py (RK45, `--scipy-rtol`, default
   solve_ivp's 1e-3);
4. vscpid: `vscpid run` for the trajectory, `vscpid bench --scenario FILE --json` for the
   per-run time (thread CPU time; metrics on) and the per-run time of the same run in a
   lockstep batch (16 lanes on the AVX2 path, 8 portable; `batched_run_s`, what a Monte Carlo study of it pays per run);
5. checks that every trajectory agrees with vscpid's (max |dy| <= `--tolerance-m`; the C loop
   in vscpid's order built with `-ffp-contract=off` to 1e-16 m), prints per-run times and ratios;
   exits 1 on disagreement.

Every time is CPU time of the timing thread/process (best of `--repeats`), measured one after the
other in this invocation: on a shared machine read the ratios, and note the load it prints.

Usage: python3 bench/compare.py [--vscpid-bin target/release/vscpid] [--duration 2.0]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VENV = os.path.join(tempfile.gettempdir(), "vscpid-compare-venv")


def ensure_packages():
    """numpy, scipy and numba: if missing, re-run this script inside a temporary venv."""
    if all(importlib.util.find_spec(m) for m in ("numpy", "scipy", "numba")):
        return True
    py = os.path.join(VENV, "bin", "python")
    if os.environ.get("VSCPID_COMPARE_IN_VENV"):
        return importlib.util.find_spec("numba") is not None
    try:
        if not os.path.exists(py):
            print(f"numpy/scipy/numba missing: creating {VENV} ...", file=sys.stderr)
            subprocess.check_call([sys.executable, "-m", "venv", VENV])
        subprocess.check_call([py, "-m", "pip", "install", "-q", "numpy", "scipy", "numba"])
    except (subprocess.CalledProcessError, OSError) as e:
        print(f"cannot install numba ({e}); its row is skipped", file=sys.stderr)
        return False
    env = dict(os.environ, VSCPID_COMPARE_IN_VENV="1")
    os.execve(py, [py, os.path.abspath(__file__)] + sys.argv[1:], env)
    return True  # not reached


HAVE_NUMBA = ensure_packages()
sys.path.insert(0, os.path.join(REPO, "bench"))
import compare_scipy as cs  # noqa: E402  (numpy/scipy present now)
import numpy as np  # noqa: E402

C_SOURCE = r"""
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

/* eq. (23) */
static const double PS = 7.0e6, P0 = 0.0, A1 = 1.96e-3, A2 = 1.47e-3, V1 = 2.0e-4, V2 = 1.5e-4;
static const double BETA = 1.4e9, M = 100.0, B = 340.0, K = 1000.0, CD = 0.62, W = 0.008;
static const double RHO = 870.0;
static const double LOAD_T = 1.0, LOAD_F = 2000.0, LOAD_RAMP = 1.0e-3;
static const double AMP = 0.05, FREQ = 1.0;
static const double KP = 1000.0, KD = 80.0, L1 = 200.0, L2 = 1.0, H = 2.0;

typedef struct {
    double ps_eff, floor, cdw_root, half_cdw, root, gamma, area, inv_area, gacr, ga2k;
} Branch;
static Branch br[2];
static double k_over_m, b_over_m;

static void setup(void) {
    double n = A2 / A1, n3 = n * n * n, cdw = CD * W;
    k_over_m = K / M;
    b_over_m = B / M;
    for (int d = 0; d < 2; d++) {
        double ps_eff = d == 0 ? PS - n * P0 : PS - P0 / n;
        double gain = d == 0 ? 1.0 : n3;
        double volume = d == 0 ? V1 / (1.0 + n3) : n3 * V2 / (1.0 + n3);
        double root = sqrt(2.0 * gain / (RHO * (1.0 + n3)));
        br[d].ps_eff = ps_eff;
        br[d].floor = 0.01 * ps_eff;
        br[d].cdw_root = cdw * root;
        br[d].half_cdw = 0.5 * cdw;
        br[d].root = root;
        br[d].gamma = BETA / (M * volume);
        br[d].area = d == 0 ? A1 : A2;
        br[d].inv_area = d == 0 ? 1.0 / A1 : -1.0 / A2;
        br[d].gacr = br[d].gamma * br[d].area * (cdw * root);
        br[d].ga2k = br[d].gamma * br[d].area * br[d].area + k_over_m;
    }
}

/* A kink at the end `seg` of the interval being integrated is taken from the left, as the
   simulator does (LoadContext::segment_end_s). */
static void load(double t, double seg, double *f, double *df) {
    *f = 0.0; *df = 0.0;
    double lo = seg - 1e-12 * fmax(fabs(seg), 1.0);
    int at_end = t >= lo;
    int reached = at_end ? LOAD_T < lo : t >= LOAD_T;
    int before = at_end ? LOAD_T + LOAD_RAMP >= lo : t < LOAD_T + LOAD_RAMP;
    if (reached) {
        if (LOAD_RAMP > 0.0 && before) {
            *f += LOAD_F * (t - LOAD_T) / LOAD_RAMP;
            *df += LOAD_F / LOAD_RAMP;
        } else {
            *f += LOAD_F;
        }
    }
}

#ifdef VSCPID_ORDER
/* vscpid's evaluation order of the same eq. (3) (PaperModel::derivatives): the force F
   (= A1 pL extending, -A2 pL retracting) factored out of the Kc terms, pL = F (1/A1) or
   F (-1/A2), Kc = (c/margin) sqrt(margin); a shorter dependency chain and one division fewer. */
static void rhs(double t, double seg, const double *x, double u, double *dx) {
    double fl, dfl;
    load(t, seg, &fl, &dfl);
    double f = (M * x[2] + B * x[1]) + (K * x[0] + fl);
    const Branch *b = u < 0.0 ? &br[1] : &br[0];
    double pl = f * b->inv_area;
    double d = b->ps_eff - pl;
    double margin = d > b->floor ? d : b->floor;
    double sq = sqrt(margin);
    double kc = b->half_cdw * fabs(u) * b->root / margin * sq;
    double linear = -b->ga2k * x[1] - b_over_m * x[2] - dfl / M;
    dx[0] = x[1];
    dx[1] = x[2];
    dx[2] = (linear + b->gacr * u * sq) - b->gamma * f * kc;
}
#else
/* Eq. (3) term by term, as a user writes it from the paper. */
static void rhs(double t, double seg, const double *x, double u, double *dx) {
    double fl, dfl;
    load(t, seg, &fl, &dfl);
    double f = M * x[2] + B * x[1] + K * x[0] + fl;
    const Branch *b;
    double pl;
    if (u < 0.0) { b = &br[1]; pl = -f / A2; } else { b = &br[0]; pl = f / A1; }
    double margin = fmax(b->ps_eff - pl, b->floor);
    if (isnan(margin)) margin = b->floor;
    double sq = sqrt(margin);
    double kq = b->cdw_root * sq;
    double kc = b->half_cdw * fabs(u) * b->root / sq;
    double g = b->gamma, a = b->area;
    dx[0] = x[1];
    dx[1] = x[2];
    dx[2] = -g * kc * K * x[0] - (g * kc * B + g * a * a + k_over_m) * x[1]
            - (g * kc * M + b_over_m) * x[2] + g * a * kq * u - g * kc * fl - dfl / M;
}
#endif

static void rk4(double t, double h, double seg, double *x, double u) {
    double k1[3], k2[3], k3[3], k4[3], tmp[3], half = 0.5 * h;
    rhs(t, seg, x, u, k1);
    for (int i = 0; i < 3; i++) tmp[i] = x[i] + half * k1[i];
    rhs(t + half, seg, tmp, u, k2);
    for (int i = 0; i < 3; i++) tmp[i] = x[i] + half * k2[i];
    rhs(t + half, seg, tmp, u, k3);
    for (int i = 0; i < 3; i++) tmp[i] = x[i] + h * k3[i];
    rhs(t + h, seg, tmp, u, k4);
    double sixth = h / 6.0;
    for (int i = 0; i < 3; i++) x[i] += sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

static double sign(double s) { return s > 0.0 ? 1.0 : (s < 0.0 ? -1.0 : 0.0); }

static void run(double duration, double rate, int substeps, double *ys, long last) {
    double ts = 1.0 / rate, x[3] = {0.0, 0.0, 0.0}, spool = 0.0;
    for (long k = 0; k <= last; k++) {
        double t = (double)k * ts;
        if (k > 0) {
            double t0 = (double)(k - 1) * ts, span = t - t0, n = (double)substeps, tt = t0;
            for (int j = 1; j <= substeps; j++) {
                double tn = j == substeps ? t : t0 + (double)j * span / n;
                rk4(tt, tn - tt, t, x, spool);
                tt = tn;
            }
        }
        double w = 2.0 * M_PI * FREQ, s = sin(w * t), c = cos(w * t);
        double rp = 0.0 + AMP * s, rv = AMP * w * c, ra = -AMP * w * w * s;
        double e1 = x[0] - rp, e2 = x[1] - rv, e3 = x[2] - ra;
        double sl = L1 * e1 + L2 * e2 + e3;
        double v = -(KP * e1 + KD * e2) + -(H * sign(sl));
        double u = v > 1e6 ? 1e6 : (v < -1e6 ? -1e6 : v);
        spool = u * 1e-3;
        ys[k] = x[0];
    }
    (void)duration;
}

static double cpu_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char **argv) {
    double duration = atof(argv[1]), rate = atof(argv[2]);
    int substeps = atoi(argv[3]), repeats = atoi(argv[4]);
    long last = (long)ceil(duration * rate - 1e-9);
    double *ys = malloc(sizeof(double) * (last + 1));
    setup();
    double best = 1e300, total = 0.0;
    for (int r = 0; r < repeats; r++) {
        double c0 = cpu_s();
        run(duration, rate, substeps, ys, last);
        double c = cpu_s() - c0;
        total += c;
        if (c < best) best = c;
    }
    FILE *out = fopen(argv[5], "wb");
    fwrite(ys, sizeof(double), last + 1, out);
    fclose(out);
    printf("{\"best_run_s\": %.9g, \"mean_run_s\": %.9g}\n", best, total / repeats);
    return 0;
}
"""


def c_loop(tmp, args, flags, tag):
    src = os.path.join(tmp, "loop.c")
    with open(src, "w") as fh:
        fh.write(C_SOURCE)
    exe = os.path.join(tmp, f"loop-{tag}")
    subprocess.check_call([args.cc, "-O3", "-march=native", *flags, src, "-o", exe, "-lm"])
    traj = os.path.join(tmp, f"traj-{tag}.bin")
    res = subprocess.run(
        [exe, repr(args.duration), repr(args.rate), "4", str(args.c_repeats), traj],
        capture_output=True, text=True, check=True,
    )
    rec = json.loads(res.stdout)
    return np.fromfile(traj, dtype=np.float64), rec["best_run_s"]


def numba_model():
    """The paper model's right-hand side and VSCPID under numba @njit: `rhs(t, seg, x, u, dx)`
    and `spool(t, x)`, the spool command (m) VSCPID (eq. (8), u in mm) holds from sample `t`."""
    from numba import njit

    n = cs.N
    n3 = n * n * n
    cdw = cs.CD * cs.W
    consts = []
    for d in range(2):
        ps_eff = cs.PS - n * cs.P0 if d == 0 else cs.PS - cs.P0 / n
        gain = 1.0 if d == 0 else n3
        volume = cs.V1 / (1.0 + n3) if d == 0 else n3 * cs.V2 / (1.0 + n3)
        root = math.sqrt(2.0 * gain / (cs.RHO * (1.0 + n3)))
        consts.append([ps_eff, 0.01 * ps_eff, cdw * root, 0.5 * cdw, root,
                       cs.BETA / (cs.M * volume), cs.A1 if d == 0 else cs.A2])
    br = np.array(consts)
    M, B, K = cs.M, cs.B, cs.K
    kom, bom = K / M, B / M
    A1, A2 = cs.A1, cs.A2
    LT, LF, LR = cs.LOAD_TIME_S, cs.LOAD_FORCE_N, cs.LOAD_RAMP_S
    AMP, FREQ = cs.AMPLITUDE_M, cs.FREQUENCY_HZ
    KP, KD, L1, L2, H = cs.KP, cs.KD, cs.LAMBDA1, cs.LAMBDA2, cs.H

    @njit(cache=False)
    def rhs(t, seg, x, u, dx):
        # A kink at the interval's end `seg` from the left, as the simulator takes it.
        fl, dfl = 0.0, 0.0
        lo = seg - 1e-12 * max(abs(seg), 1.0)
        at_end = t >= lo
        reached = LT < lo if at_end else t >= LT
        before = LT + LR >= lo if at_end else t < LT + LR
        if reached:
            if LR > 0.0 and before:
                fl += LF * (t - LT) / LR
                dfl += LF / LR
            else:
                fl += LF
        f = M * x[2] + B * x[1] + K * x[0] + fl
        if u < 0.0:
            d = 1
            pl = -f / A2
        else:
            d = 0
            pl = f / A1
        margin = max(br[d, 0] - pl, br[d, 1])
        if margin != margin:
            margin = br[d, 1]
        sq = math.sqrt(margin)
        kq = br[d, 2] * sq
        kc = br[d, 3] * abs(u) * br[d, 4] / sq
        g, a = br[d, 5], br[d, 6]
        dx[0] = x[1]
        dx[1] = x[2]
        dx[2] = (-g * kc * K * x[0] - (g * kc * B + g * a * a + kom) * x[1]
                 - (g * kc * M + bom) * x[2] + g * a * kq * u - g * kc * fl - dfl / M)

    @njit(cache=False)
    def spool(t, x):
        w = 2.0 * math.pi * FREQ
        s, c = math.sin(w * t), math.cos(w * t)
        e1 = x[0] - (0.0 + AMP * s)
        e2 = x[1] - AMP * w * c
        e3 = x[2] - (-AMP * w * w * s)
        sl = L1 * e1 + L2 * e2 + e3
        sg = 1.0 if sl > 0.0 else (-1.0 if sl < 0.0 else 0.0)
        v = -(KP * e1 + KD * e2) + -(H * sg)
        u = 1e6 if v > 1e6 else (-1e6 if v < -1e6 else v)
        return u * 1e-3

    return rhs, spool


def numba_loop(args):
    """The same loop in Python under numba @njit (compiled once, then timed)."""
    from numba import njit

    rhs, control = numba_model()

    @njit(cache=False)
    def run(rate, substeps, last, ys):
        ts = 1.0 / rate
        x = np.zeros(3)
        k1, k2, k3, k4, tmp = np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3)
        spool = 0.0
        for k in range(last + 1):
            t = k * ts
            if k > 0:
                t0 = (k - 1) * ts
                span = t - t0
                tt = t0
                for j in range(1, substeps + 1):
                    tn = t if j == substeps else t0 + j * span / substeps
                    h = tn - tt
                    half = 0.5 * h
                    rhs(tt, t, x, spool, k1)
                    for i in range(3):
                        tmp[i] = x[i] + half * k1[i]
                    rhs(tt + half, t, tmp, spool, k2)
                    for i in range(3):
                        tmp[i] = x[i] + half * k2[i]
                    rhs(tt + half, t, tmp, spool, k3)
                    for i in range(3):
                        tmp[i] = x[i] + h * k3[i]
                    rhs(tt + h, t, tmp, spool, k4)
                    sixth = h / 6.0
                    for i in range(3):
                        x[i] += sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                    tt = tn
            spool = control(t, x)
            ys[k] = x[0]

    last = max(0, math.ceil(args.duration * args.rate - 1e-9))
    ys = np.empty(last + 1)
    run(args.rate, 4, last, ys)  # compile
    best = math.inf
    for _ in range(args.c_repeats):
        c0 = time.thread_time()
        run(args.rate, 4, last, ys)
        best = min(best, time.thread_time() - c0)
    return ys.copy(), best


# Explicit Runge-Kutta methods for `--integrators`: (name, A, b, c); Butcher (2016),
# *Numerical Methods for Ordinary Differential Equations*, and Hairer, Norsett & Wanner,
# *Solving ODEs I*, Table II.1.1 (RK4), II.5.2 (Dormand-Prince 5); SSPRK3 is Shu & Osher's.
def _tableaus():
    dp = [[0] * 6 for _ in range(6)]
    dp[1][:1] = [1 / 5]
    dp[2][:2] = [3 / 40, 9 / 40]
    dp[3][:3] = [44 / 45, -56 / 15, 32 / 9]
    dp[4][:4] = [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729]
    dp[5][:5] = [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]
    return [
        ("Heun 3 (3 stages, order 3)", [[0, 0, 0], [1 / 3, 0, 0], [0, 2 / 3, 0]],
         [1 / 4, 0, 3 / 4], [0, 1 / 3, 2 / 3]),
        ("SSPRK3 (3 stages, order 3)", [[0, 0, 0], [1, 0, 0], [1 / 4, 1 / 4, 0]],
         [1 / 6, 1 / 6, 2 / 3], [0, 1, 1 / 2]),
        ("classic RK4 (4 stages, order 4)", [[0, 0, 0, 0], [1 / 2, 0, 0, 0], [0, 1 / 2, 0, 0],
                                             [0, 0, 1, 0]],
         [1 / 6, 1 / 3, 1 / 3, 1 / 6], [0, 1 / 2, 1 / 2, 1]),
        ("Dormand-Prince 5 (6 stages, order 5)", dp,
         [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
         [0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1]),
    ]


def integrator_sweep(args):
    """Equal accuracy: which fixed-step explicit RK method reaches the accuracy of vscpid's
    4 RK4 substeps per sample with the fewest right-hand sides (numba, the same closed loop)."""
    from numba import njit

    rhs, control = numba_model()

    @njit(cache=False)
    def run(a, b, c, substeps, rate, last, ys):
        ts = 1.0 / rate
        s = len(b)
        x = np.zeros(3)
        kk = np.zeros((s, 3))
        tmp = np.zeros(3)
        spool = 0.0
        for k in range(last + 1):
            t = k * ts
            if k > 0:
                t0 = (k - 1) * ts
                tt = t0
                for j in range(1, substeps + 1):
                    tn = t if j == substeps else t0 + j * (t - t0) / substeps
                    h = tn - tt
                    for st in range(s):
                        for i in range(3):
                            acc = x[i]
                            for q in range(st):
                                acc += h * a[st, q] * kk[q, i]
                            tmp[i] = acc
                        rhs(tt + c[st] * h, t, tmp, spool, kk[st])
                    for i in range(3):
                        acc = 0.0
                        for st in range(s):
                            acc += b[st] * kk[st, i]
                        x[i] += h * acc
                    tt = tn
            spool = control(t, x)
            ys[k] = x[0]

    last = max(0, math.ceil(args.duration * args.rate - 1e-9))
    methods = [(n, np.array(a, float), np.array(b, float), np.array(c, float))
               for n, a, b, c in _tableaus()]
    _, a4, b4, c4 = methods[2]
    ref = np.empty(last + 1)
    run(a4, b4, c4, 256, args.rate, last, ref)
    base = np.empty(last + 1)
    run(a4, b4, c4, 4, args.rate, last, base)
    target = float(np.max(np.abs(base - ref)))
    print(f"## Equal accuracy: fixed-step explicit Runge-Kutta methods on `paper-dynamic` "
          f"({args.duration:g} s at {args.rate:g} Hz, VSCPID)")
    print()
    print("Reference: classic RK4 with 256 substeps per sample. Target: the error of vscpid's "
          f"4 RK4 substeps, max |dy| = {target:.3e} m. Same closed loop under numba; "
          "time per run is CPU time, best of 3.")
    print()
    print("| method | substeps | right-hand sides per sample | max abs dy vs reference (m) "
          "| as accurate as RK4 x4 | ms per run |")
    print("|---|---:|---:|---:|---|---:|")
    best = None
    for name, a, b, c in methods:
        for sub in range(1, 7):
            ys = np.empty(last + 1)
            times = []
            for _ in range(3):
                c0 = time.thread_time()
                run(a, b, c, sub, args.rate, last, ys)
                times.append(time.thread_time() - c0)
            err = float(np.max(np.abs(ys - ref))) if np.all(np.isfinite(ys)) else math.inf
            ok = err <= target
            nrhs = len(b) * sub
            if ok and (best is None or nrhs < best[0]):
                best = (nrhs, name, sub)
            e = "diverged" if err == math.inf else f"{err:.3e}"
            print(f"| {name} | {sub} | {nrhs} | {e} | {'yes' if ok else 'no'} | "
                  f"{min(times) * 1e3:.2f} |")
    print()
    print(f"- fewest right-hand sides at RK4 x4's accuracy: {best[0]} per sample "
          f"({best[1]}, {best[2]} substeps), against RK4 x4's 16")
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=2.0, help="simulated seconds, every side")
    ap.add_argument("--rate", type=float, default=10_000.0, help="controller sample rate (Hz)")
    ap.add_argument("--scipy-rtol", type=float, default=1e-3, help="solve_ivp rtol")
    ap.add_argument("--tolerance-m", type=float, default=1e-6, help="max allowed |dy| (m)")
    ap.add_argument("--repeats", type=int, default=5, help="vscpid timing repeats")
    ap.add_argument("--c-repeats", type=int, default=20, help="C and numba runs (best of)")
    ap.add_argument("--cc", default=os.environ.get("CC", "cc"), help="C compiler")
    ap.add_argument("--vscpid-bin", help="path of a built vscpid binary (default: cargo build)")
    ap.add_argument("--no-scipy", action="store_true", help="skip the (slow) SciPy loop")
    ap.add_argument("--integrators", action="store_true",
                    help="only the equal-accuracy sweep of fixed-step RK methods (numba)")
    args = ap.parse_args()
    if args.integrators:
        if not HAVE_NUMBA:
            print("--integrators needs numba", file=sys.stderr)
            return 2
        return integrator_sweep(args)
    with open("/proc/loadavg") as fh:
        load = fh.read().split()[0]
    tmp = tempfile.mkdtemp(prefix="vscpid-compare-")
    try:
        scen = os.path.join(tmp, "scenario.toml")
        with open(scen, "w") as fh:
            fh.write(cs.scenario_toml(args.duration, args.rate, 4))
        exe = cs.vscpid_binary(args)
        out_dir = os.path.join(tmp, "out")
        subprocess.check_call([exe, "run", scen, "--out", out_dir, "-q"], stdout=subprocess.DEVNULL)
        _, y_rs, _ = cs.read_positions(out_dir)
        res = subprocess.run(
            [exe, "bench", "--scenario", scen, "--repeats", str(args.repeats), "--json"],
            capture_output=True, text=True, check=True,
        )
        rec = json.loads(res.stdout.strip().splitlines()[-1])
        rows = [("vscpid, one run (metrics on)", y_rs, float(rec["best_run_s"]), "exact")]
        if rec.get("batched_run_s") is not None:
            rows.append((f"vscpid, per run in a lockstep batch of {rec['lanes']}", y_rs,
                         float(rec["batched_run_s"]), "exact"))
        y_c, t_c = c_loop(tmp, args, [], "native")
        rows.append(("plain C loop, cc -O3 -march=native", y_c, t_c, "tol"))
        y_c0, t_c0 = c_loop(tmp, args, ["-ffp-contract=off"], "nofma")
        rows.append(("plain C loop, -O3 -march=native -ffp-contract=off", y_c0, t_c0, "tol"))
        y_v, t_v = c_loop(tmp, args, ["-DVSCPID_ORDER"], "order")
        rows.append(("C loop in vscpid's evaluation order, -O3 -march=native", y_v, t_v, "tol"))
        y_v0, t_v0 = c_loop(tmp, args, ["-DVSCPID_ORDER", "-ffp-contract=off"], "order-nofma")
        rows.append(("C loop in vscpid's evaluation order, -ffp-contract=off", y_v0, t_v0,
                     "ulps"))
        if HAVE_NUMBA:
            y_nb, t_nb = numba_loop(args)
            rows.append(("numba @njit loop", y_nb, t_nb, "tol"))
        else:
            print("numba unavailable: its row is skipped", file=sys.stderr)
        if not args.no_scipy:
            c0 = time.process_time()
            atol = 1e-13 * np.array([1.0, 10.0, 100.0]) * (args.scipy_rtol / 1e-10)
            y_sp, _ = cs.simulate_scipy(args.duration, args.rate, args.scipy_rtol, atol)
            rows.append((f"SciPy solve_ivp per sample (RK45, rtol {args.scipy_rtol:g})", y_sp,
                         time.process_time() - c0, "tol"))
        c_ref = t_c
        print(f"## One `paper-dynamic` run ({args.duration:g} s at {args.rate:g} Hz, VSCPID, "
              f"4 RK4 substeps): vscpid, C, numba, SciPy")
        print()
        print(f"load average at start {load}; CPU time, best of repeats; ratios against the "
              "`-O3 -march=native` C loop")
        print()
        print("| implementation | ms per run | vs C loop | max abs dy vs vscpid (m) | agreement |")
        print("|---|---:|---:|---:|---|")
        ok = True
        for name, y, t, kind in rows:
            if len(y) != len(y_rs):
                err, good = math.inf, False
            else:
                d = np.abs(y - y_rs)
                err = float(np.max(d))
                bound = {"exact": 0.0, "ulps": 1e-16}.get(kind, args.tolerance_m)
                good = err <= bound
            ok &= good
            verdict = ("FAIL" if not good else "bit-identical" if kind == "exact"
                       else f"<= {bound:g} m")
            print(f"| {name} | {t * 1e3:.3f} | {t / c_ref:.2f}× | {err:.2e} | {verdict} |")
        print()
        print(f"- agreement: {'PASS' if ok else 'FAIL'}")
        return 0 if ok else 1
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
