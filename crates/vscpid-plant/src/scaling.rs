//! Multiplicative parameter perturbations for uncertainty and robustness studies.

/// Multiplicative factors applied to a parameter spec by `scaled` (e.g.
/// [`PaperParamsSpec::scaled`](crate::PaperParamsSpec::scaled),
/// [`TwoChamberSpec::scaled`](crate::TwoChamberSpec::scaled)). Every factor is dimensionless and
/// defaults to 1.0 (no change). The result is a plain spec: re-validate it with `try_new`, which
/// rejects e.g. a negative factor on a positive-only field.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct ParameterScaling {
    /// Factor on the effective bulk modulus `βe`.
    pub bulk_modulus: f64,
    /// Factor on the supply pressure `ps` (the return/tank pressure is not scaled).
    pub supply_pressure: f64,
    /// Factor on the moving mass `M`.
    pub mass: f64,
    /// Factor on the viscous damping `B`.
    pub viscous_damping: f64,
    /// Factor on the load stiffness `K`.
    pub stiffness: f64,
    /// Factor on the internal and external leakage coefficients (two-chamber model only; the
    /// paper's model has no leakage and ignores it).
    pub leakage: f64,
    /// Factor on the whole Stribeck curve, i.e. on both the Coulomb and the static friction force
    /// (two-chamber model only; the paper's model has no Coulomb friction and ignores it).
    pub coulomb_friction: f64,
}

impl Default for ParameterScaling {
    fn default() -> Self {
        Self {
            bulk_modulus: 1.0,
            supply_pressure: 1.0,
            mass: 1.0,
            viscous_damping: 1.0,
            stiffness: 1.0,
            leakage: 1.0,
            coulomb_friction: 1.0,
        }
    }
}

impl ParameterScaling {
    /// No change (all factors 1.0); the same as `Default`.
    pub fn identity() -> Self {
        Self::default()
    }
}
