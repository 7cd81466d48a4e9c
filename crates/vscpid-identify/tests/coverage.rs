//! Honest intervals: over 40 noise seeds, the 95 % confidence intervals of three parameters
//! cover the truth in at least 90 % of the cases (pooled), and no parameter below 85 %.

mod common;

use common::*;
use rayon::prelude::*;
use vscpid_identify::{identify, ExcitationKind};

#[test]
fn ninety_five_percent_intervals_cover_the_truth_over_forty_noise_seeds() {
    let truth = example("twochamber-dynamic.toml");
    let values = truth_values(&truth);
    let covered: Vec<[bool; 3]> = (0..40u64)
        .into_par_iter()
        .map(|seed| {
            let fit = record(&truth, ExcitationKind::Multisine, 1000 + seed);
            // Started 20 % off: the coverage is a property of the optimum, not of the path.
            let id = identify(
                &truth,
                &[fit],
                &[],
                &options(&truth, [1.2, 0.8, 1.2], 1),
                &|_| {},
            )
            .unwrap();
            let mut c = [false; 3];
            for (i, p) in id.parameters.iter().enumerate() {
                c[i] = p.ci95.0 <= values[i] && values[i] <= p.ci95.1;
            }
            c
        })
        .collect();
    let per: Vec<usize> = (0..3)
        .map(|i| covered.iter().filter(|c| c[i]).count())
        .collect();
    let pooled: usize = per.iter().sum();
    eprintln!(
        "coverage of the 95 % intervals over 40 seeds: {} (bulk modulus, viscous damping, discharge coefficient), pooled {pooled}/120 = {:.1} %",
        per.iter().map(|n| format!("{n}/40")).collect::<Vec<_>>().join(", "),
        100.0 * pooled as f64 / 120.0
    );
    assert!(pooled as f64 >= 0.9 * 120.0, "pooled coverage {pooled}/120");
    for (k, n) in KEYS.iter().zip(&per) {
        assert!(*n >= 34, "{k}: {n}/40");
    }
}
