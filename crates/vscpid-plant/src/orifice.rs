//! The valve's turbulent orifice with Hopsan's laminar regularisation.

/// Signed orifice function `sq(Δp)` (m/s·…): the flow through a port is `Cd w xv sq(Δp)`.
///
/// With `laminar_pressure_pa = p_lam > 0`: `sq(Δp) = sqrt(2/ρ) Δp (p_lam² + Δp²)^(-1/4)`
/// (Hopsan's regularised form): linear with the finite slope `sqrt(2/(ρ p_lam))` near `Δp = 0`,
/// and `sign(Δp) sqrt(2|Δp|/ρ) (1 - ¼ (p_lam/Δp)² + …)` for `|Δp| ≫ p_lam`. Its slope is
/// largest at `Δp = 0`, which bounds the model's stiffness. With `p_lam = 0`: the plain
/// signed root `sign(Δp) sqrt(2|Δp|/ρ)` (infinite slope at 0).
pub(crate) fn signed_root(delta_p_pa: f64, laminar_pressure_pa: f64, density: f64) -> f64 {
    let k = (2.0 / density).sqrt();
    if laminar_pressure_pa > 0.0 {
        // hypot avoids overflow of Δp² for absurd states.
        let r = laminar_pressure_pa.hypot(delta_p_pa);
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

    #[test]
    fn regularised_slope_at_zero() {
        let (rho, pl) = (870.0, 1.0e5);
        let h = 1.0;
        let slope = (signed_root(h, pl, rho) - signed_root(-h, pl, rho)) / (2.0 * h);
        let expected = (2.0 / (rho * pl)).sqrt();
        assert!((slope / expected - 1.0).abs() < 1e-9);
    }
}
