//! Test helpers: a tiny fixed-step RK4 (independent of `vscpid-ode`) and a numerical Jacobian.
#![allow(dead_code)]

use vscpid_plant::{Plant, PlantInput};

/// Integrates `plant` from `x` over `duration_s` with fixed step `h_s` under a constant input.
pub fn rk4<const N: usize, P: Plant<N>>(
    plant: &P,
    x: &mut [f64; N],
    input: &PlantInput,
    h_s: f64,
    duration_s: f64,
) {
    let steps = (duration_s / h_s).round() as usize;
    let mut t = 0.0;
    let (mut k1, mut k2, mut k3, mut k4) = ([0.0; N], [0.0; N], [0.0; N], [0.0; N]);
    for _ in 0..steps {
        let mut tmp = [0.0; N];
        plant.derivatives(t, x, input, &mut k1);
        for i in 0..N {
            tmp[i] = x[i] + 0.5 * h_s * k1[i];
        }
        plant.derivatives(t + 0.5 * h_s, &tmp, input, &mut k2);
        for i in 0..N {
            tmp[i] = x[i] + 0.5 * h_s * k2[i];
        }
        plant.derivatives(t + 0.5 * h_s, &tmp, input, &mut k3);
        for i in 0..N {
            tmp[i] = x[i] + h_s * k3[i];
        }
        plant.derivatives(t + h_s, &tmp, input, &mut k4);
        for i in 0..N {
            x[i] += h_s / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        t += h_s;
    }
}

/// Central-difference Jacobian `J[i][j] = ∂f_i/∂x_j` with per-state steps `steps[j]`.
pub fn jacobian<const N: usize, P: Plant<N>>(
    plant: &P,
    x: &[f64; N],
    input: &PlantInput,
    steps: &[f64; N],
) -> [[f64; N]; N] {
    let mut j = [[0.0; N]; N];
    for c in 0..N {
        let (mut xp, mut xm) = (*x, *x);
        xp[c] += steps[c];
        xm[c] -= steps[c];
        let (mut fp, mut fm) = ([0.0; N], [0.0; N]);
        plant.derivatives(0.0, &xp, input, &mut fp);
        plant.derivatives(0.0, &xm, input, &mut fm);
        for r in 0..N {
            j[r][c] = (fp[r] - fm[r]) / (2.0 * steps[c]);
        }
    }
    j
}

/// Characteristic polynomial coefficients `[c1, …, cN]` of `det(λI - A) = λᴺ + c1 λᴺ⁻¹ + … + cN`
/// by the Faddeev–LeVerrier recursion.
pub fn char_poly<const N: usize>(a: &[[f64; N]; N]) -> [f64; N] {
    let mut c = [0.0; N];
    let mut m = [[0.0; N]; N]; // M_0 = 0
    let mut ck = 1.0; // c_0
    for k in 1..=N {
        // M_k = A M_{k-1} + c_{k-1} I
        let mut am = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..N {
                am[i][j] = (0..N).map(|l| a[i][l] * m[l][j]).sum::<f64>();
            }
            am[i][i] += ck;
        }
        m = am;
        // c_k = -tr(A M_k)/k
        let mut tr = 0.0;
        for i in 0..N {
            tr += (0..N).map(|l| a[i][l] * m[l][i]).sum::<f64>();
        }
        ck = -tr / k as f64;
        c[k - 1] = ck;
    }
    c
}

/// Relative difference `|a - b| / |b|`.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}
