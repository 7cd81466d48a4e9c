//! Summary statistics. Every function is a deterministic function of its input slice *in the
//! order given* (sums run front to back), so the same runs in the same index order give
//! bit-identical summaries however they were computed.

use statrs::distribution::{ContinuousCDF, Normal};

/// Arithmetic mean; `NaN` for an empty slice.
pub fn mean(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// Sample standard deviation (divisor `n − 1`), two-pass; `NaN` for fewer than two values.
pub fn std_dev(xs: &[f64]) -> f64 {
    if xs.len() < 2 {
        return f64::NAN;
    }
    let m = mean(xs);
    let ss: f64 = xs.iter().map(|x| (x - m) * (x - m)).sum();
    (ss / (xs.len() - 1) as f64).sqrt()
}

/// Percentile `p ∈ [0, 100]` of *sorted* values by linear interpolation between closest ranks
/// (Hyndman & Fan type 7, the default of R's `quantile` and NumPy's `percentile`):
/// `h = (n − 1)·p/100`, `x[⌊h⌋] + (h − ⌊h⌋)·(x[⌊h⌋+1] − x[⌊h⌋])`. `NaN` when empty.
pub fn percentile_sorted(sorted: &[f64], p: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = (n - 1) as f64 * (p / 100.0).clamp(0.0, 1.0);
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
        }
    }
}

/// Sorts a copy (total order; `NaN`s must have been removed).
pub fn sorted(xs: &[f64]) -> Vec<f64> {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    v
}

/// Average ranks (1-based) of `xs`; tied values share the mean of their ranks. Returns the
/// ranks (in input order) and `Σ (t³ − t)` over the tie groups (for the variance correction).
pub fn average_ranks(xs: &[f64]) -> (Vec<f64>, f64) {
    let mut order: Vec<usize> = (0..xs.len()).collect();
    order.sort_by(|&a, &b| xs[a].total_cmp(&xs[b]).then(a.cmp(&b)));
    let mut ranks = vec![0.0; xs.len()];
    let mut ties = 0.0;
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && xs[order[j + 1]] == xs[order[i]] {
            j += 1;
        }
        let r = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            ranks[k] = r;
        }
        let t = (j - i + 1) as f64;
        ties += t * t * t - t;
        i = j + 1;
    }
    (ranks, ties)
}

/// Result of a Wilcoxon signed-rank test on paired differences `d = a − b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wilcoxon {
    /// Number of non-zero differences (zeros are dropped, Wilcoxon's convention).
    pub n: usize,
    /// Sum of the ranks of `|d|` over the positive differences.
    pub w_plus: f64,
    /// Sum over the negative differences.
    pub w_minus: f64,
    /// Normal-approximation statistic with tie and continuity corrections.
    pub z: f64,
    /// Two-sided p-value `2·(1 − Φ(|z|))`; `NaN` when `n = 0`.
    pub p_value: f64,
}

/// Wilcoxon signed-rank test of `H0: the differences are symmetric about 0`, normal
/// approximation: `E[W+] = n(n+1)/4`, `Var[W+] = n(n+1)(2n+1)/24 − Σ(t³−t)/48`,
/// `z = (W+ − E − ½·sign)/√Var`. Adequate for the `n` of a Monte Carlo study (tens and up).
pub fn wilcoxon_signed_rank(diffs: &[f64]) -> Wilcoxon {
    let nz: Vec<f64> = diffs.iter().copied().filter(|d| *d != 0.0).collect();
    let n = nz.len();
    let abs: Vec<f64> = nz.iter().map(|d| d.abs()).collect();
    let (ranks, ties) = average_ranks(&abs);
    let mut w_plus = 0.0;
    let mut w_minus = 0.0;
    for (d, r) in nz.iter().zip(&ranks) {
        if *d > 0.0 {
            w_plus += r;
        } else {
            w_minus += r;
        }
    }
    if n == 0 {
        return Wilcoxon {
            n,
            w_plus,
            w_minus,
            z: f64::NAN,
            p_value: f64::NAN,
        };
    }
    let nf = n as f64;
    let e = nf * (nf + 1.0) / 4.0;
    let var = nf * (nf + 1.0) * (2.0 * nf + 1.0) / 24.0 - ties / 48.0;
    let dev = w_plus - e;
    let z = if var <= 0.0 {
        0.0
    } else {
        let cc = if dev > 0.0 {
            0.5
        } else if dev < 0.0 {
            -0.5
        } else {
            0.0
        };
        (dev - cc) / var.sqrt()
    };
    let std_normal = Normal::new(0.0, 1.0).expect("N(0,1)");
    let p_value = (2.0 * std_normal.sf(z.abs())).min(1.0);
    Wilcoxon {
        n,
        w_plus,
        w_minus,
        z,
        p_value,
    }
}

/// Outcome counts of a paired comparison where smaller is better. A failed run (`NaN`) loses to
/// any finite value; two failures tie.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WinCount {
    /// Runs where `a` is strictly better.
    pub a_wins: u64,
    /// Runs where both are equal (or both failed).
    pub ties: u64,
    /// Runs where `b` is strictly better.
    pub b_wins: u64,
}

impl WinCount {
    /// Counts over paired values.
    pub fn count(a: &[f64], b: &[f64]) -> Self {
        let mut w = WinCount::default();
        for (&x, &y) in a.iter().zip(b) {
            match (x.is_nan(), y.is_nan()) {
                (true, true) => w.ties += 1,
                (true, false) => w.b_wins += 1,
                (false, true) => w.a_wins += 1,
                (false, false) if x < y => w.a_wins += 1,
                (false, false) if x > y => w.b_wins += 1,
                _ => w.ties += 1,
            }
        }
        w
    }

    /// `a`'s win rate, ties counted as half a win; `NaN` when there are no pairs.
    pub fn win_rate(&self) -> f64 {
        let n = self.a_wins + self.ties + self.b_wins;
        if n == 0 {
            return f64::NAN;
        }
        (self.a_wins as f64 + 0.5 * self.ties as f64) / n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_sample_std_of_a_hand_example() {
        let xs = [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0];
        assert_eq!(mean(&xs), 5.0);
        // Σ(x−5)² = 32, n − 1 = 7.
        assert!((std_dev(&xs) - (32.0f64 / 7.0).sqrt()).abs() < 1e-15);
        assert!(mean(&[]).is_nan() && std_dev(&[1.0]).is_nan());
    }

    #[test]
    fn percentile_is_type_7() {
        // numpy.percentile([1, 2, 3, 4], [0, 5, 50, 95, 100]) = [1, 1.15, 2.5, 3.85, 4]
        let s = [1.0, 2.0, 3.0, 4.0];
        for (p, want) in [
            (0.0, 1.0),
            (5.0, 1.15),
            (50.0, 2.5),
            (95.0, 3.85),
            (100.0, 4.0),
        ] {
            assert!((percentile_sorted(&s, p) - want).abs() < 1e-12, "p{p}");
        }
        // Odd count: the median is the middle value.
        assert_eq!(percentile_sorted(&[3.0, 5.0, 9.0], 50.0), 5.0);
        assert_eq!(percentile_sorted(&[7.0], 95.0), 7.0);
    }

    #[test]
    fn average_ranks_share_ties() {
        let (r, t) = average_ranks(&[10.0, 20.0, 10.0, 30.0, 20.0, 20.0]);
        assert_eq!(r, vec![1.5, 4.0, 1.5, 6.0, 4.0, 4.0]);
        assert_eq!(t, (8.0 - 2.0) + (27.0 - 3.0));
    }

    #[test]
    fn wilcoxon_hand_worked_example() {
        // The worked example of the Wikipedia article "Wilcoxon signed-rank test":
        // differences 15, −7, 5, 20, 0, −9, 17, −12, 5, −10. Dropping the zero leaves n = 9;
        // |d| ranks: 5,5 → 1.5,1.5; 7 → 3; 9 → 4; 10 → 5; 12 → 6; 15 → 7; 17 → 8; 20 → 9.
        // W+ = 7 + 1.5 + 9 + 8 + 1.5 = 27, W− = 3 + 4 + 6 + 5 = 18.
        let d = [15.0, -7.0, 5.0, 20.0, 0.0, -9.0, 17.0, -12.0, 5.0, -10.0];
        let w = wilcoxon_signed_rank(&d);
        assert_eq!(w.n, 9);
        assert_eq!(w.w_plus, 27.0);
        assert_eq!(w.w_minus, 18.0);
        // E = 22.5, Var = 9·10·19/24 − 6/48 = 71.125, z = (27 − 22.5 − 0.5)/√71.125.
        let z = 4.0 / 71.125f64.sqrt();
        assert!((w.z - z).abs() < 1e-12);
        // 2·(1 − Φ(0.474295...)) = 0.635289... (scipy.stats.wilcoxon(d, correction=True, method="approx")).
        assert!((w.p_value - 0.635_289_3).abs() < 1e-6, "{}", w.p_value);
    }

    #[test]
    fn wilcoxon_detects_a_consistent_shift() {
        let d: Vec<f64> = (1..=30).map(|i| -(i as f64)).collect();
        let w = wilcoxon_signed_rank(&d);
        assert_eq!(w.w_plus, 0.0);
        assert_eq!(w.w_minus, 465.0);
        assert!(w.p_value < 1e-5, "{}", w.p_value);
        let none = wilcoxon_signed_rank(&[0.0, 0.0]);
        assert_eq!(none.n, 0);
        assert!(none.p_value.is_nan());
    }

    #[test]
    fn win_counts_treat_failures_as_losses() {
        let a = [1.0, 2.0, 3.0, f64::NAN, f64::NAN];
        let b = [2.0, 2.0, 1.0, 1.0, f64::NAN];
        let w = WinCount::count(&a, &b);
        assert_eq!(
            w,
            WinCount {
                a_wins: 1,
                ties: 2,
                b_wins: 2
            }
        );
        assert_eq!(w.win_rate(), 0.4);
    }
}
