//! Text helpers for messages: "did you mean" by edit distance, and numbers with sensible
//! precision.
//!
//! ```
//! use vscpid_output::suggest::{did_you_mean, short_num};
//! let keys = ["supply_pressure_pa", "return_pressure_pa", "cap_area_m2"];
//! assert_eq!(did_you_mean("suply_pressure_pa", keys), Some("supply_pressure_pa"));
//! assert_eq!(did_you_mean("mass_kg", keys), None);
//! assert_eq!(short_num(2.0e-3 * 1e3), "2");
//! assert_eq!(short_num(0.1 + 0.2), "0.3");
//! assert_eq!(short_num(3117.0), "3117");
//! assert_eq!(short_num(2.5e-7), "2.5e-7");
//! ```

/// The optimal-string-alignment distance between `a` and `b` (insertions, deletions,
/// substitutions and transpositions of adjacent characters, each costing 1), by character.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let (n, m) = (a.len(), b.len());
    // Three rows of the dynamic programme: i-2, i-1, i.
    let mut rows = vec![vec![0usize; m + 1]; 3];
    for (j, cell) in rows[1].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=n {
        let (cur, prev, prev2) = (i % 3, (i + 2) % 3, (i + 1) % 3);
        rows[cur][0] = i;
        for j in 1..=m {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut d = (rows[prev][j] + 1)
                .min(rows[cur][j - 1] + 1)
                .min(rows[prev][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                d = d.min(rows[prev2][j - 2] + 1);
            }
            rows[cur][j] = d;
        }
    }
    if n == 0 {
        m
    } else {
        rows[n % 3][m]
    }
}

/// The candidate nearest to `input` by [`edit_distance`] (ignoring ASCII case), if it is
/// near enough to be a slip: at most a third of the input's length, and at least 1, edits
/// away. Ties go to the first candidate.
pub fn did_you_mean<'a>(
    input: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let lower = input.to_ascii_lowercase();
    let limit = (lower.chars().count() / 3).max(1);
    let mut best: Option<(usize, &'a str)> = None;
    for c in candidates {
        let d = edit_distance(&lower, &c.to_ascii_lowercase());
        if d <= limit && best.is_none_or(|(b, _)| d < b) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c)
}

/// `value` with at most 4 significant digits and no trailing zeros: plain in
/// `[1e-3, 1e5)` (`2`, `0.3`, `3117`, `-12.35`), scientific outside (`2.5e-7`, `3.8e17`);
/// `0`, `NaN`, `inf`, `-inf` as such.
pub fn short_num(value: f64) -> String {
    if value == 0.0 {
        return "0".into();
    }
    if value.is_nan() {
        return "NaN".into();
    }
    if value.is_infinite() {
        return if value > 0.0 { "inf" } else { "-inf" }.into();
    }
    let a = value.abs();
    if (1e-3..1e5).contains(&a) {
        let digits = 3 - a.log10().floor() as i32;
        let text = format!("{value:.*}", digits.max(0) as usize);
        trim_zeros(&text).to_string()
    } else {
        let text = format!("{value:.3e}");
        match text.split_once('e') {
            Some((mantissa, exponent)) => format!("{}e{exponent}", trim_zeros(mantissa)),
            None => text,
        }
    }
}

fn trim_zeros(text: &str) -> &str {
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.')
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_by_hand() {
        assert_eq!(edit_distance("", ""), 0);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("abc", ""), 3);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        // One transposition, not two substitutions.
        assert_eq!(edit_distance("rmes", "rmse"), 1);
        assert_eq!(edit_distance("otu", "out"), 1);
        assert_eq!(edit_distance("robustnes", "robustness"), 1);
        assert_eq!(edit_distance("suply_pressure_pa", "supply_pressure_pa"), 1);
        assert_eq!(edit_distance("µm", "mm"), 1);
    }

    #[test]
    fn suggestions_are_near_or_none() {
        let metrics = ["rmse", "max_abs", "iae", "ise", "itae"];
        assert_eq!(did_you_mean("rmes", metrics), Some("rmse"));
        assert_eq!(did_you_mean("RMSE", metrics), Some("rmse"));
        assert_eq!(did_you_mean("iea", metrics), Some("iae"));
        assert_eq!(did_you_mean("overshoot", metrics), None);
        assert_eq!(did_you_mean("", metrics), None);
        assert_eq!(did_you_mean("x", std::iter::empty()), None);
    }

    #[test]
    fn numbers_are_short() {
        assert_eq!(short_num(0.0), "0");
        assert_eq!(short_num(1.0), "1");
        assert_eq!(short_num(200.0), "200");
        assert_eq!(short_num(0.30000000000000004), "0.3");
        assert_eq!(short_num(-12.3456), "-12.35");
        assert_eq!(short_num(0.0031170000000000004), "0.003117");
        assert_eq!(short_num(99999.0), "99999");
        assert_eq!(short_num(2.0e7), "2e7");
        assert_eq!(short_num(1.4e9), "1.4e9");
        assert_eq!(short_num(-2.5e-5), "-2.5e-5");
        assert_eq!(short_num(f64::NAN), "NaN");
        assert_eq!(short_num(f64::NEG_INFINITY), "-inf");
    }
}
