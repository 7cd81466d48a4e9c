//! # vscpid-stability
//!
//! Theorem 1 of the paper as a tool: the constants `ρ1..ρ4` of eq. (10), `q, g, p` of eq. (14),
//! and the three conditions of (10) evaluated at the worst case over an operating envelope of
//! load pressure and spool opening, for both directions of motion. See `docs/stability.md`.
//!
//! * [`rho_at`] — [`Rho`] (the control crate's type): `ρ1 = γKcK`, `ρ2 = γKcB + γA² + K/M`,
//!   `ρ3 = γKcM + B/M`, `ρ4 = γAKq` (the seed's `ρ4 = γA1Kp` is read as `Kq`: `ρ4` is the input
//!   gain of (3)), with `ρ4` scaled to the controller's unit of `u` by `spool_m_per_unit`;
//!   the gains are [`VsGains`], checked against Theorem 1's hypotheses by [`validate_gains`];
//! * [`Qgp::new`] — eq. (14), and the Lyapunov function (16) [`Qgp::lyapunov`];
//! * [`Alphas`] — the bounds of Assumption A (9), with helpers for sinusoids, constants, sampled
//!   references and the disturbance bound [`disturbance_bound`];
//! * [`evaluate`] — the conditions over an [`Envelope`] for a [`PlantCoefficientModel`],
//!   returning a [`StabilityReport`] whose `Display` is a readable table;
//! * [`vdot_exact`] / [`vdot_paper`] — the exact derivative of `V` along the frozen-coefficient
//!   closed loop and the paper's expression for it, which differ by `p (e1 e3 − e2²)`: the
//!   paper's proof treats the non-symmetric Φ as symmetric (see `docs/stability.md`).

mod alphas;
mod conditions;
mod envelope;
mod error;
mod paper;
mod rho;

pub use alphas::{disturbance_bound, ramp_rate_n_per_s, Alphas};
pub use conditions::{
    evaluate, ConditionResult, DirectionReport, OperatingPoint, StabilityInputs, StabilityReport,
    CONDITION_NAMES,
};
pub use envelope::{Envelope, PlantCoefficientModel};
pub use error::StabilityError;
pub use rho::{rho_at, sign, sliding_variable, validate_gains, vdot_exact, vdot_paper, Qgp};
/// The shared types of `vscpid-control`: one direction, one `ρ`, one set of VS gains.
pub use vscpid_control::{Direction, Mechanics, PointCoefficients, Rho, VsGains};
