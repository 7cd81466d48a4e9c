//! The valve's turbulent orifice with Hopsan's laminar regularisation.

#[cfg(not(feature = "std"))]
use crate::math::FloatExt;

/// Signed orifice function `sq(Δp)` (m/s·…): the flow through a port is `Cd w xv sq(Δp)`.
///
/// With `laminar_pressure_pa = p_lam > 0`: `sq(Δp) = sqrt(2/ρ) Δp (p_lam² + Δp²)^(-1/4)`
/// (Hopsan's regularised form): linear with the finite slope `sqrt(2/(ρ p_lam))` near `Δp = 0`,
/// and `sign(Δp) sqrt(2|Δp|/ρ) (1 - ¼ (p_lam/Δp)² + …)` for `|Δp| ≫ p_lam`. Its slope is
/// largest at `Δp = 0`, which bounds the model's stiffness. With `p_lam = 0`: the plain
/// signed root `sign(Δp) sqrt(2|Δp|/ρ)` (infinite slope at 0).
#[cfg(test)]
pub(crate) fn signed_root(delta_p_pa: f64, laminar_pressure_pa: f64, density: f64) -> f64 {
    let k = (2.0 / density).sqrt();
    signed_root_with(
        delta_p_pa,
        laminar_pressure_pa,
        laminar_pressure_pa * laminar_pressure_pa,
        k,
    )
}

/// Above this magnitude (Pa) `Δp²` could overflow, so [`signed_root_with`] falls back to
/// `hypot` (never reached by a physical state: 1e150 Pa).
pub(crate) const SQUARE_SAFE_PA: f64 = 1.0e150;

/// [`signed_root`] with its state-independent parts precomputed: `laminar_sq = p_lam²` and
/// `k = sqrt(2/ρ)` (the same expressions, so the same bits).
///
/// `sqrt(p_lam² + Δp²)` replaces `hypot(p_lam, Δp)` (a libm call, ~5 % of a two-chamber run);
/// both are correctly rounded to within about one ulp, so the results agree to a few 1e-16
/// relative (tested against the `hypot` form). For `|Δp|` or `p_lam` above 1e150 Pa, where
/// `Δp²` could overflow, `hypot` is still used.
#[inline]
pub(crate) fn signed_root_with(
    delta_p_pa: f64,
    laminar_pressure_pa: f64,
    laminar_sq: f64,
    k: f64,
) -> f64 {
    if laminar_pressure_pa > 0.0 {
        let r = if delta_p_pa.abs() <= SQUARE_SAFE_PA && laminar_pressure_pa <= SQUARE_SAFE_PA {
            (laminar_sq + delta_p_pa * delta_p_pa).sqrt()
        } else {
            // hypot avoids overflow of Δp² for absurd states (and keeps NaN a NaN).
            crate::math::hypot(laminar_pressure_pa, delta_p_pa)
        };
        if r == 0.0 {
            0.0
        } else {
            k * delta_p_pa / r.sqrt()
        }
    } else {
        k * delta_p_pa.signum() * delta_p_pa.abs().sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::signed_root;

    #[test]
    fn plain_root_and_regularised_agree_far_from_zero() {
        let rho = 870.0;
        let plain = signed_root(5.0e6, 0.0, rho);
        assert!((plain - (2.0 * 5.0e6 / rho).sqrt()).abs() < 1e-12);
        let reg = signed_root(5.0e6, 1.0e5, rho);
        // Relative deviation ≈ ¼ (p_lam/Δp)² = 1e-4.
        assert!(((reg / plain) - 1.0).abs() < 1.1e-4);
        assert_eq!(signed_root(-5.0e6, 1.0e5, rho), -reg);
        assert_eq!(signed_root(0.0, 1.0e5, rho), 0.0);
        assert_eq!(signed_root(0.0, 0.0, rho), 0.0);
    }

    /// The `sqrt(p_lam² + Δp²)` form equals the `hypot` form to within a few ulps over the
    /// whole physical range and beyond, and keeps the `hypot` behaviour for absurd values.
    #[test]
    fn square_root_form_matches_hypot_form() {
        let rho = 870.0;
        let k = (2.0f64 / rho).sqrt();
        let hypot_form = |dp: f64, pl: f64| {
            let r = crate::math::hypot(pl, dp);
            if r == 0.0 {
                0.0
            } else {
                k * dp / r.sqrt()
            }
        };
        let mut worst = 0.0f64;
        for &pl in &[1.0e-3, 1.0, 1.0e5, 3.7e6] {
            let mut dp = 1.0e-9;
            while dp < 1.0e160 {
                for d in [dp, -dp, dp * 1.37, -dp * 2.91] {
                    let a = super::signed_root_with(d, pl, pl * pl, k);
                    let b = hypot_form(d, pl);
                    let rel = ((a - b) / b).abs();
                    worst = worst.max(rel);
                    assert!(rel <= 1e-12, "dp = {d}, p_lam = {pl}: {a} vs {b}");
                    assert_eq!(a, signed_root(d, pl, rho));
                }
                dp *= 1.7;
            }
        }
        assert!(worst < 1e-15, "{worst}");
        // Beyond 1e150 Pa the hypot form is used as is; NaN stays NaN, infinity gives NaN.
        assert_eq!(signed_root(1.0e200, 1.0e5, rho), hypot_form(1.0e200, 1.0e5));
        assert!(signed_root(f64::NAN, 1.0e5, rho).is_nan());
        assert!(signed_root(f64::INFINITY, 1.0e5, rho).is_nan());
    }

    #[test]
    fn regularised_slope_at_zero() {
        let (rho, pl) = (870.0, 1.0e5);
        let h = 1.0;
        let slope = (signed_root(h, pl, rho) - signed_root(-h, pl, rho)) / (2.0 * h);
        let expected = (2.0 / (rho * pl)).sqrt();
        assert!((slope / expected - 1.0).abs() < 1e-9);
    }
}
