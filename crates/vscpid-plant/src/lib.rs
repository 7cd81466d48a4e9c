//! # vscpid-plant
//!
//! Plant models of a valve-controlled asymmetrical (differential) hydraulic cylinder, behind one
//! [`Plant`] trait that the simulator and the controllers share:
//!
//! * [`PaperModel`]: the third-order model of eq. (1)–(4) of the paper, states `(y, y', y'')`,
//!   with `Kq` and `Kc` from eq. (2) evaluated at the current `pL` and `xv`, and the retraction
//!   (`xv < 0`) coefficients derived from eq. (1) (see `docs/model.md`);
//! * [`TwoChamberModel`]: the "truth" plant, states `(y, y', p1, p2, xv, xv')`;
//! * [`PlantLanes`] ([`PaperLanes`], [`TwoChamberLanes`]): `L` models of one kind evaluated
//!   together in structure-of-arrays form for lockstep studies, each lane with the bits of its
//!   scalar model.
//!
//! Parameters are plain `*Spec` structs in SI units (unit in each field name) that only become
//! usable through a validating `try_new`, which returns a [`ParamError`] naming the field, the
//! value and the allowed range. [`ParameterScaling`] perturbs either spec for uncertainty studies.
//!
//! ## Examples
//! The paper's model with the eq. (23) parameters: at rest with the valve closed and no load it
//! stays at rest, and opening the spool (extension) starts a positive jerk, eq. (3).
//! ```
//! use vscpid_plant::{PaperModel, PaperParams, PaperParamsSpec, Plant, PlantInput};
//!
//! let model = PaperModel::new(PaperParams::try_new(PaperParamsSpec::default())?);
//! let x = model.rest_state(0.0, 0.0);
//! let mut dx = [f64::NAN; 3];
//! model.derivatives(0.0, &x, &PlantInput::default(), &mut dx);
//! assert_eq!(dx, [0.0, 0.0, 0.0]);
//! let open = PlantInput { spool_command_m: 1e-4, ..PlantInput::default() };
//! model.derivatives(0.0, &x, &open, &mut dx);
//! assert!(dx[2] > 0.0);
//! # Ok::<(), vscpid_plant::ParamError>(())
//! ```
//!
//! The two-chamber model at rest holding a 2 kN load: its chamber pressures balance the load,
//! so the piston does not accelerate (force balance `p1·A1 − p2·A2 = FL` at `y = 0`).
//! ```
//! use vscpid_plant::{Plant, PlantInput, TwoChamberModel, TwoChamberParams, TwoChamberSpec};
//!
//! let spec = TwoChamberSpec::default();
//! let model = TwoChamberModel::new(TwoChamberParams::try_new(spec)?);
//! let x = model.rest_state(0.0, 2000.0);
//! let (p1, p2) = model.chamber_pressures_pa(&x); // x[2], x[3] are oil states
//! let net_n = p1 * spec.cap_area_m2 - p2 * spec.rod_side_area_m2;
//! assert!((net_n - 2000.0).abs() < 1e-6, "{net_n}");
//! let mut dx = [f64::NAN; 6];
//! let load = PlantInput { load_force_n: 2000.0, ..PlantInput::default() };
//! model.derivatives(0.0, &x, &load, &mut dx);
//! assert!(dx[1].abs() < 1e-6, "acceleration {} m/s²", dx[1]);
//! # Ok::<(), vscpid_plant::ParamError>(())
//! ```
//!
//! The crate is `no_std` without its default `std` feature (for a microcontroller): its math
//! comes from `libm` in both builds (the same bits on every machine and with or without `std`;
//! `sqrt` is correctly rounded everywhere), and nothing
//! allocates: the messages of [`ParamError::Inconsistent`] go into a fixed buffer
//! ([`FixedText`]), so a firmware needs no heap.
#![cfg_attr(not(feature = "std"), no_std)]
// Without `std` a `ParamError` holds its message in a 320-byte `FixedText`; errors are only
// returned by the constructors, at start-up, so their size does not matter.
#![cfg_attr(
    not(feature = "std"),
    allow(clippy::result_large_err, clippy::large_enum_variant)
)]

/// Without `std`, `format!` in this crate formats into a [`FixedText`] instead of a `String`.
#[cfg(not(feature = "std"))]
macro_rules! format {
    ($($arg:tt)*) => {
        $crate::error::FixedText::from_args(format_args!($($arg)*))
    };
}

mod error;
mod lanes;
mod math;
mod orifice;
mod paper;
mod paper_lanes;
mod plant;
mod scaling;
mod two_chamber;

pub use error::{FixedText, ParamError, Reason};
pub use lanes::PlantLanes;
pub use paper::{
    Direction, DirectionCoefficients, PaperModel, PaperParams, PaperParamsSpec,
    PRESSURE_MARGIN_FLOOR_FRACTION,
};
pub use paper_lanes::PaperLanes;
pub use plant::{Plant, PlantInput, PlantOutputs};
pub use scaling::{ParameterScaling, ScalingFactor};
pub use two_chamber::{
    TwoChamberLanes, TwoChamberModel, TwoChamberParams, TwoChamberSpec, ValveDynamics,
    MIN_VOLUME_FRACTION_OF_DEAD, PRESSURE_FLOOR_BAND_PA,
};
