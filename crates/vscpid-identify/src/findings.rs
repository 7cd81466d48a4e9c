//! The identifiability report: what the fit cannot tell, in words a user can act on.

use crate::record::{Record, Signal};
use crate::report::{Finding, FindingKind, ParameterEstimate, RecordComparison, SignalFit};
use crate::stats::Covariance;

/// Correlation beyond which a pair is reported.
pub const CORRELATION_LIMIT: f64 = 0.95;
/// Relative standard error beyond which a parameter is reported.
pub const RELATIVE_ERROR_LIMIT: f64 = 0.5;
/// Fraction of a record with the spool at its stop beyond which it is reported.
pub const SATURATION_LIMIT: f64 = 0.02;
/// Fraction of a record with a chamber at the pressure floor beyond which it is reported.
pub const FLOOR_LIMIT: f64 = 0.01;

pub(crate) struct Inputs<'a> {
    pub parameters: &'a [ParameterEstimate],
    pub correlation: &'a [Vec<f64>],
    pub cov: &'a Covariance,
    pub fits: &'a [SignalFit],
    pub comparisons: &'a [RecordComparison],
    pub records: &'a [&'a Record],
    pub model_signals: &'a [Signal],
}

fn last(key: &str) -> &str {
    key.rsplit('.').next().unwrap_or(key)
}

/// What would separate two correlated parameters.
pub fn separation_advice(a: &str, b: &str, pressures_measured: bool) -> String {
    let (a, b) = (last(a), last(b));
    let pair =
        |x: &str, y: &str| (a.contains(x) && b.contains(y)) || (a.contains(y) && b.contains(x));
    if pair("bulk_modulus", "volume") {
        return "only the ratio of bulk modulus to chamber volume enters the pressure dynamics: take the volumes from the cylinder drawing (bore, stroke, dead volumes of ports and hoses) and fit the bulk modulus alone".into();
    }
    if pair("discharge_coefficient", "area_gradient") {
        return "only the product Cd·w enters the orifice flow: fix one of them (the area gradient from the valve datasheet's rated flow) and fit the other".into();
    }
    if pair("coulomb_friction", "static_friction") {
        return "breakaway and sliding friction are told apart only by slow motion through velocity reversals: add a record with slow reversing moves (below the Stribeck velocity)".into();
    }
    if pair("viscous_damping", "friction") {
        return "viscous and Coulomb friction are told apart by moves at several constant velocities: add a record of constant-velocity strokes at two or more speeds".into();
    }
    if pair("mass", "bulk_modulus") || pair("mass", "volume") {
        return "mass and hydraulic stiffness both set the natural frequency: weigh the moving mass, or log p1 and p2 so that the force balance separates them".into();
    }
    if !pressures_measured {
        return "log the chamber pressures p1 and p2: they observe the flows and forces separately, which position alone does not".into();
    }
    "fix one of them from a datasheet or a separate test, or add a record whose input excites them differently".into()
}

pub(crate) fn findings(x: &Inputs<'_>) -> Vec<Finding> {
    let mut out = Vec::new();
    let names: Vec<&str> = x.parameters.iter().map(|p| p.key.as_str()).collect();
    let pressures_measured = x.records.iter().any(|r| {
        r.output(Signal::CapPressure).is_some() || r.output(Signal::RodPressure).is_some()
    });
    // Zero columns.
    let jac = &x.cov.jacobian;
    let col_norm: Vec<f64> = (0..jac.ncols())
        .map(|j| jac.column(j).norm() * x.parameters[j].estimate.abs().max(f64::MIN_POSITIVE))
        .collect();
    let largest = col_norm.iter().fold(0.0f64, |a, b| a.max(*b));
    for (j, n) in col_norm.iter().enumerate() {
        if *n <= 1e-8 * largest || *n == 0.0 {
            out.push(Finding {
                kind: FindingKind::NotExcited,
                parameters: vec![names[j].into()],
                message: format!(
                    "{} is not excited: the residuals do not change with it, so the record says nothing about it. Fix it from a datasheet, or record an input that exercises it.",
                    names[j]
                ),
            });
        }
    }
    if x.cov.covariance.is_none() {
        let w = &x.cov.weakest_direction;
        let mut idx: Vec<usize> = (0..w.len()).collect();
        idx.sort_by(|a, b| w[*b].abs().total_cmp(&w[*a].abs()));
        let involved: Vec<String> = idx
            .iter()
            .take_while(|&&i| w[i].abs() > 0.2)
            .map(|&i| names[i].to_string())
            .collect();
        let advice = if involved.len() >= 2 {
            format!(
                " {}",
                separation_advice(&involved[0], &involved[1], pressures_measured)
            )
        } else {
            String::new()
        };
        out.push(Finding {
            kind: FindingKind::Singular,
            parameters: involved.clone(),
            message: format!(
                "the data cannot separate {}: JᵀJ is singular (conditioning {:.1e}), so no standard errors are given.{advice}",
                if involved.is_empty() { "the parameters".to_string() } else { involved.join(" and ") },
                x.cov.conditioning
            ),
        });
    }
    for i in 0..names.len() {
        for j in i + 1..names.len() {
            let r = x.correlation[i][j];
            if r.abs() > CORRELATION_LIMIT {
                out.push(Finding {
                    kind: FindingKind::Correlated,
                    parameters: vec![names[i].into(), names[j].into()],
                    message: format!(
                        "{} and {} are correlated (r = {:+.3}): the data determine a combination of them, not each. {}.",
                        names[i],
                        names[j],
                        r,
                        separation_advice(names[i], names[j], pressures_measured)
                    ),
                });
            }
        }
    }
    for p in x.parameters {
        let rel = p.relative_std_error();
        if rel.is_finite() && rel > RELATIVE_ERROR_LIMIT {
            out.push(Finding {
                kind: FindingKind::Uncertain,
                parameters: vec![p.key.clone()],
                message: format!(
                    "{} is poorly determined: its standard error is {:.0} % of the estimate. Treat the value as a guess; a longer or richer record narrows it.",
                    p.key,
                    100.0 * rel
                ),
            });
        }
        if p.at_bound {
            out.push(Finding {
                kind: FindingKind::AtBound,
                parameters: vec![p.key.clone()],
                message: format!(
                    "{} = {} sits at its bound [{}, {}]: the interval is not valid there. Widen --bounds if the bound is not physical, otherwise the model structure may be wrong.",
                    p.key, p.estimate, p.bounds.0, p.bounds.1
                ),
            });
        }
    }
    for c in x.comparisons {
        if c.spool_saturated_fraction > SATURATION_LIMIT {
            out.push(Finding {
                kind: FindingKind::SpoolSaturated,
                parameters: Vec::new(),
                message: format!(
                    "{}: the spool input is at its stop for {:.1} % of the record; at the stop the flow carries no information about the valve's gain. Use a smaller excitation amplitude.",
                    c.record,
                    100.0 * c.spool_saturated_fraction
                ),
            });
        }
        if c.pressure_floor_fraction > FLOOR_LIMIT {
            out.push(Finding {
                kind: FindingKind::PressureFloor,
                parameters: Vec::new(),
                message: format!(
                    "{}: a chamber of the model is within 1 % of the supply pressure above the pressure floor for {:.1} % of the record (cavitation): the bulk modulus is not observed there. Reduce the amplitude or the load.",
                    c.record,
                    100.0 * c.pressure_floor_fraction
                ),
            });
        }
    }
    for f in x.fits.iter().filter(|f| !f.validation) {
        if !f.whiteness.is_white() {
            out.push(Finding {
                kind: FindingKind::ResidualsNotWhite,
                parameters: Vec::new(),
                message: format!(
                    "{}: the {} residuals are not white (Ljung–Box p = {:.1e} over lags 1–25, lag-1 autocorrelation {:+.2}): the model leaves dynamics unexplained, the fit sits in a local minimum (try --starts 8, or a start closer to the truth), or the sensor noise is coloured; the intervals are then narrower than the truth warrants.",
                    f.record,
                    f.signal.column(),
                    f.whiteness.ljung_box_p,
                    f.whiteness.lag1
                ),
            });
        }
    }
    for r in x.records {
        let ignored: Vec<&str> = r
            .outputs
            .iter()
            .map(|(s, _)| *s)
            .filter(|s| !x.model_signals.contains(s))
            .map(Signal::column)
            .collect();
        if !ignored.is_empty() {
            out.push(Finding {
                kind: FindingKind::SignalIgnored,
                parameters: Vec::new(),
                message: format!(
                    "{}: {} not compared: the paper model has no chamber pressures (use the two-chamber model to fit them).",
                    r.name,
                    ignored.join(", ")
                ),
            });
        }
    }
    out
}
