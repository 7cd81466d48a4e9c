//! The standard normal distribution as the study's samplers and checks use it: the probability
//! mass of a truncation interval and a truncated draw by inverse CDF.

use statrs::distribution::{ContinuousCDF, Normal};

fn std_normal() -> Normal {
    Normal::new(0.0, 1.0).expect("N(0,1) is valid")
}

/// `(Φ(a), Φ(b))` for standardised truncation bounds (`None` = unbounded).
pub(crate) fn normal_mass(a: Option<f64>, b: Option<f64>) -> (f64, f64) {
    let n = std_normal();
    (a.map_or(0.0, |a| n.cdf(a)), b.map_or(1.0, |b| n.cdf(b)))
}

/// A truncated standard-normal draw by inverse CDF: `Φ⁻¹(Φ(a) + u·(Φ(b) − Φ(a)))`.
/// For an upper-tail interval the mirrored form is used so that `Φ` stays far from 1.
pub(crate) fn truncated_std_normal(u: f64, a: Option<f64>, b: Option<f64>) -> f64 {
    let n = std_normal();
    let upper_tail = a.is_some_and(|a| a > 0.0);
    if upper_tail {
        // Z in [a, b]  <=>  -Z in [-b, -a]; draw -Z from the lower tail.
        let (pa, pb) = normal_mass(b.map(|b| -b), a.map(|a| -a));
        -n.inverse_cdf(pa + u * (pb - pa))
    } else {
        let (pa, pb) = normal_mass(a, b);
        n.inverse_cdf(pa + u * (pb - pa))
    }
}
