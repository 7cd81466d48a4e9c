//! External load force `FL(t)` and its rate `FL'(t)` (the disturbance `d` of eq. (3)).
//!
//! **Timing.** The load force is evaluated *continuously* inside the plant's right-hand side (at
//! every RK4 stage), not held at the samples, so a load event between two samples acts at its own
//! instant. The value recorded for a sample is the one at the sample instant.
//!
//! **Steps and the rate term.** The paper model's `d = -γ*Kc*FL - FL'/M` needs `FL'`; an ideal
//! step (`ramp_s = 0`) has a Dirac rate `ΔF·δ(t - time_s)`, which no integrator step can see. The
//! simulator stops its integrator at the step's instant ([`Disturbance::next_jump`]) and applies
//! the jump that the Dirac part causes ([`vscpid_plant::Plant::apply_load_jump`]: the paper
//! model's `y''` drops by `ΔF/M`, as the force balance `M y'' = A pL - B y' - K y - FL` with a
//! continuous `pL` requires). A ramped step (`ramp_s > 0`, the built-in scenarios use 1 ms) has a
//! finite rate, resolved by the substeps. The two-chamber model takes `FL` directly in its force
//! balance and needs no jump.
//!
//! **Friction change.** A `friction_change` scales the Coulomb friction from `time_s` on. For
//! the two-chamber model the runner switches to a plant whose `coulomb_friction` is scaled (at
//! the first sample instant `>= time_s`). The paper model has no Coulomb friction, so there it is
//! an *equivalent force* `(factor - 1) * coulomb_friction_n * tanh(y'/velocity_scale_m_s)` added
//! to `FL` (with its rate from `y''`).

use std::f64::consts::PI;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::check::{finite, invalid, non_neg, pos};
use crate::error::ScenarioError;

/// A load contribution `FL(t)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
#[non_exhaustive]
pub enum DisturbanceSpec {
    /// `kind = "load_step"`: 0 before `time_s`, rising linearly to `force_n` over `ramp_s`.
    LoadStep {
        /// Start of the step (s), `>= 0`.
        time_s: f64,
        /// Final force (N), positive opposes extension.
        force_n: f64,
        /// Rise time (s), `>= 0`; 0 (the default) is an ideal step (see the module docs).
        #[serde(default)]
        ramp_s: f64,
    },
    /// `kind = "ramp"`: `rate_n_per_s * (t - start_s)` on `[start_s, end_s]`, held after.
    Ramp {
        /// Start (s), `>= 0`.
        start_s: f64,
        /// End (s), `>= start_s`.
        end_s: f64,
        /// Rate (N/s).
        rate_n_per_s: f64,
    },
    /// `kind = "sinusoid"`: `amplitude_n * sin(2π f (t - start_s) + phase_rad)` from `start_s`.
    Sinusoid {
        /// Start (s), `>= 0`; default 0.
        #[serde(default)]
        start_s: f64,
        /// Amplitude (N).
        amplitude_n: f64,
        /// Frequency (Hz), `>= 0`.
        frequency_hz: f64,
        /// Phase (rad); default 0.
        #[serde(default)]
        phase_rad: f64,
    },
    /// `kind = "random"`: band-limited, seeded noise from `start_s` on, realised as a random-phase
    /// multisine of `components` sinusoids with frequencies uniform in `(0, bandwidth_hz]` and
    /// equal amplitudes `std_n * sqrt(2/components)` (so the standard deviation is `std_n`).
    /// Smooth, with an analytic rate, and the same for a given seed.
    Random {
        /// Start (s), `>= 0`; default 0.
        #[serde(default)]
        start_s: f64,
        /// Standard deviation (N), `>= 0`.
        std_n: f64,
        /// Upper band edge (Hz), `> 0`.
        bandwidth_hz: f64,
        /// Number of sinusoids, 1 to 1024; default 32.
        #[serde(default = "default_components")]
        components: u32,
        /// Seed of the ChaCha8 generator; default 0.
        #[serde(default)]
        seed: u64,
    },
    /// `kind = "friction_change"`: Coulomb friction times `factor` from `time_s` on.
    FrictionChange {
        /// Instant (s), `>= 0`.
        time_s: f64,
        /// Scale factor on the Coulomb friction, `>= 0`.
        factor: f64,
        /// Nominal Coulomb friction (N) used for the paper model's equivalent force, `>= 0`;
        /// default 100 (the two-chamber default).
        #[serde(default = "default_coulomb")]
        coulomb_friction_n: f64,
        /// Velocity scale of the `tanh` regularisation (m/s), `> 0` (paper model only);
        /// default 0.01.
        #[serde(default = "default_v_scale")]
        velocity_scale_m_s: f64,
    },
}

impl DisturbanceSpec {
    /// Checks the values of `[[disturbance]]` entry `index`; the plant-dependent check of a
    /// `friction_change` (the scaled two-chamber parameters) is the scenario's.
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] naming `disturbance[index].<key>`.
    pub fn validate_values(&self, index: usize) -> Result<(), ScenarioError> {
        let p = |k: &str| format!("disturbance[{index}].{k}");
        match *self {
            Self::LoadStep {
                time_s,
                force_n,
                ramp_s,
            } => {
                non_neg(&p("time_s"), time_s)?;
                finite(&p("force_n"), force_n)?;
                non_neg(&p("ramp_s"), ramp_s)?;
            }
            Self::Ramp {
                start_s,
                end_s,
                rate_n_per_s,
            } => {
                non_neg(&p("start_s"), start_s)?;
                finite(&p("end_s"), end_s)?;
                if end_s < start_s {
                    return Err(invalid(&p("end_s"), end_s, "finite and >= start_s"));
                }
                finite(&p("rate_n_per_s"), rate_n_per_s)?;
            }
            Self::Sinusoid {
                start_s,
                amplitude_n,
                frequency_hz,
                phase_rad,
            } => {
                non_neg(&p("start_s"), start_s)?;
                finite(&p("amplitude_n"), amplitude_n)?;
                non_neg(&p("frequency_hz"), frequency_hz)?;
                finite(&p("phase_rad"), phase_rad)?;
            }
            Self::Random {
                start_s,
                std_n,
                bandwidth_hz,
                components,
                ..
            } => {
                non_neg(&p("start_s"), start_s)?;
                non_neg(&p("std_n"), std_n)?;
                pos(&p("bandwidth_hz"), bandwidth_hz)?;
                if !(1..=1024).contains(&components) {
                    return Err(invalid(&p("components"), components, "in [1, 1024]"));
                }
            }
            Self::FrictionChange {
                time_s,
                factor,
                coulomb_friction_n,
                velocity_scale_m_s,
            } => {
                non_neg(&p("time_s"), time_s)?;
                non_neg(&p("factor"), factor)?;
                non_neg(&p("coulomb_friction_n"), coulomb_friction_n)?;
                pos(&p("velocity_scale_m_s"), velocity_scale_m_s)?;
            }
        }
        Ok(())
    }

    /// The instant the contribution starts to act (s).
    pub fn start_time_s(&self) -> f64 {
        match *self {
            Self::LoadStep { time_s, .. } => time_s,
            Self::Ramp { start_s, .. } => start_s,
            Self::Sinusoid { start_s, .. } => start_s,
            Self::Random { start_s, .. } => start_s,
            Self::FrictionChange { time_s, .. } => time_s,
        }
    }
}

fn default_components() -> u32 {
    32
}

fn default_coulomb() -> f64 {
    100.0
}

fn default_v_scale() -> f64 {
    0.01
}

/// Where and in what state a load is evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadContext {
    /// Time (s).
    pub time_s: f64,
    /// Piston velocity (m/s).
    pub velocity_m_s: f64,
    /// Piston acceleration (m/s²).
    pub acceleration_m_s2: f64,
    /// The end of the integration segment the evaluation belongs to (s; `∞` when none): at it
    /// (within `1e-12` relative, the last RK4 stage), a kink of the load (a ramp's start or end)
    /// lying exactly there is taken from the left, so that a segment ending at a kink integrates
    /// the load as it is before the kink and the next segment as it is after.
    pub segment_end_s: f64,
}

impl Default for LoadContext {
    fn default() -> Self {
        Self {
            time_s: 0.0,
            velocity_m_s: 0.0,
            acceleration_m_s2: 0.0,
            segment_end_s: f64::INFINITY,
        }
    }
}

/// The time of an evaluation and, at a segment's end, that end: how a kink at `k` compares.
#[derive(Clone, Copy, Debug)]
pub(crate) struct At {
    t: f64,
    /// At a segment's end: `end - tol`, below which a kink counts as passed (a kink within
    /// `tol` of the end, e.g. `0.03` against the sample instant `300 * 1e-4`, is at the end).
    end_lo: Option<f64>,
}

impl At {
    /// `t` inside a segment that ends at `segment_end_s`.
    #[inline(always)]
    pub(crate) fn new(t: f64, segment_end_s: f64) -> Self {
        let tol = 1e-12 * segment_end_s.abs().max(1.0);
        // ∞ - ∞ is NaN: no segment end, never at it.
        let lo = segment_end_s - tol;
        Self {
            t,
            end_lo: (t >= lo).then_some(lo),
        }
    }

    /// The evaluation's time (s).
    #[inline(always)]
    pub(crate) fn time_s(self) -> f64 {
        self.t
    }

    /// Whether the kink at `k` is passed: `t >= k`; at a segment's end, only a kink before the
    /// end (one at the end belongs to the next segment).
    #[inline(always)]
    pub(crate) fn reached(self, k: f64) -> bool {
        match self.end_lo {
            Some(lo) => k < lo,
            None => self.t >= k,
        }
    }

    /// Whether the kink at `k` is still ahead: `t < k`; at a segment's end, a kink at or after
    /// the end.
    #[inline(always)]
    pub(crate) fn before(self, k: f64) -> bool {
        match self.end_lo {
            Some(lo) => k >= lo,
            None => self.t < k,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Term {
    Step {
        time_s: f64,
        force_n: f64,
        ramp_s: f64,
    },
    Ramp {
        start_s: f64,
        end_s: f64,
        rate: f64,
    },
    Sine {
        start_s: f64,
        amp: f64,
        w: f64,
        phase: f64,
    },
    Multisine {
        start_s: f64,
        amp: f64,
        w: Vec<f64>,
        phase: Vec<f64>,
    },
    FrictionEquivalent {
        time_s: f64,
        delta_n: f64,
        v_scale: f64,
    },
}

/// The sum of a list of load contributions, ready to evaluate (allocation only at build time).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Disturbance {
    terms: Vec<Term>,
    needs_motion: bool,
    /// The common cases, evaluated inline without the loop over `terms`.
    shape: Shape,
    /// The ideal steps (`ramp_s = 0`, `time_s > 0`, `force_n != 0`) as `(time_s, ΔF)`, sorted by
    /// time, steps at one instant summed: the instants the simulator stops its integrator at.
    jumps: Vec<(f64, f64)>,
}

/// What [`Disturbance::evaluate`] does: the evaluation runs at every RK4 stage, and nearly every
/// scenario has no load or a single load step, so those two are evaluated inline; anything else
/// goes through the general loop (out of line). All three give the same bits as the loop.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
enum Shape {
    /// No terms: `(0, 0)`.
    #[default]
    Zero,
    /// Exactly one `Term::Step`.
    Step {
        time_s: f64,
        force_n: f64,
        ramp_s: f64,
    },
    /// Anything else.
    General,
}

/// Adds a load step's `(FL, FL')` at `at` to `(f, df)`.
#[inline(always)]
pub(crate) fn add_step(at: At, time_s: f64, force_n: f64, ramp_s: f64, f: &mut f64, df: &mut f64) {
    let t = at.t;
    if at.reached(time_s) {
        if ramp_s > 0.0 && at.before(time_s + ramp_s) {
            *f += force_n * (t - time_s) / ramp_s;
            *df += force_n / ramp_s;
        } else {
            *f += force_n;
        }
    }
}

/// A friction change the runner applies to the plant's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrictionEvent {
    /// Instant (s).
    pub time_s: f64,
    /// Scale factor on the Coulomb friction (relative to the nominal, not cumulative).
    pub factor: f64,
}

impl Disturbance {
    /// No load.
    pub fn none() -> Self {
        Self::default()
    }

    /// Builds the sum. `friction_as_force` selects the paper-model treatment of friction changes
    /// (an equivalent force); otherwise friction changes are left to [`Self::friction_events`].
    pub fn from_specs(specs: &[DisturbanceSpec], friction_as_force: bool) -> Self {
        let mut terms = Vec::with_capacity(specs.len());
        let mut needs_motion = false;
        for spec in specs {
            match *spec {
                DisturbanceSpec::LoadStep {
                    time_s,
                    force_n,
                    ramp_s,
                } => terms.push(Term::Step {
                    time_s,
                    force_n,
                    ramp_s,
                }),
                DisturbanceSpec::Ramp {
                    start_s,
                    end_s,
                    rate_n_per_s,
                } => terms.push(Term::Ramp {
                    start_s,
                    end_s,
                    rate: rate_n_per_s,
                }),
                DisturbanceSpec::Sinusoid {
                    start_s,
                    amplitude_n,
                    frequency_hz,
                    phase_rad,
                } => terms.push(Term::Sine {
                    start_s,
                    amp: amplitude_n,
                    w: 2.0 * PI * frequency_hz,
                    phase: phase_rad,
                }),
                DisturbanceSpec::Random {
                    start_s,
                    std_n,
                    bandwidth_hz,
                    components,
                    seed,
                } => {
                    let k = components.clamp(1, 1024) as usize;
                    let mut rng = ChaCha8Rng::seed_from_u64(seed);
                    let mut w = Vec::with_capacity(k);
                    let mut phase = Vec::with_capacity(k);
                    for _ in 0..k {
                        // (0, 1]: 1 - [0, 1).
                        let u: f64 = 1.0 - rng.gen::<f64>();
                        w.push(2.0 * PI * bandwidth_hz * u);
                        phase.push(2.0 * PI * rng.gen::<f64>());
                    }
                    let amp = std_n * (2.0 / k as f64).sqrt();
                    terms.push(Term::Multisine {
                        start_s,
                        amp,
                        w,
                        phase,
                    });
                }
                DisturbanceSpec::FrictionChange {
                    time_s,
                    factor,
                    coulomb_friction_n,
                    velocity_scale_m_s,
                } => {
                    if friction_as_force {
                        needs_motion = true;
                        terms.push(Term::FrictionEquivalent {
                            time_s,
                            delta_n: (factor - 1.0) * coulomb_friction_n,
                            v_scale: velocity_scale_m_s,
                        });
                    }
                }
            }
        }
        let shape = match terms.as_slice() {
            [] => Shape::Zero,
            [Term::Step {
                time_s,
                force_n,
                ramp_s,
            }] => Shape::Step {
                time_s: *time_s,
                force_n: *force_n,
                ramp_s: *ramp_s,
            },
            _ => Shape::General,
        };
        let mut jumps: Vec<(f64, f64)> = Vec::new();
        for term in &terms {
            if let Term::Step {
                time_s,
                force_n,
                ramp_s,
            } = *term
            {
                if ramp_s == 0.0 && time_s > 0.0 && force_n != 0.0 {
                    jumps.push((time_s, force_n));
                }
            }
        }
        jumps.sort_by(|a, b| a.0.total_cmp(&b.0));
        jumps.dedup_by(|later, earlier| {
            if later.0 == earlier.0 {
                earlier.1 += later.1;
                true
            } else {
                false
            }
        });
        Self {
            terms,
            needs_motion,
            shape,
            jumps,
        }
    }

    /// The first ideal load step (`ramp_s = 0`) with `after_s < time_s <= up_to_s`, as
    /// `(time_s, ΔF)` (N). The load `FL` jumps by `ΔF` there, so its rate has a Dirac part that
    /// the simulator applies as a state jump ([`vscpid_plant::Plant::apply_load_jump`]) with its
    /// integrator stopped at `time_s`. A step at `time_s <= 0` is part of the initial load and
    /// causes no jump.
    pub fn next_jump(&self, after_s: f64, up_to_s: f64) -> Option<(f64, f64)> {
        self.jumps
            .iter()
            .copied()
            .find(|&(t, _)| t > after_s && t <= up_to_s)
    }

    /// The friction changes among `specs`, sorted by time (for plants with Coulomb friction).
    pub fn friction_events(specs: &[DisturbanceSpec]) -> Vec<FrictionEvent> {
        let mut events: Vec<FrictionEvent> = specs
            .iter()
            .filter_map(|s| match *s {
                DisturbanceSpec::FrictionChange { time_s, factor, .. } => {
                    Some(FrictionEvent { time_s, factor })
                }
                _ => None,
            })
            .collect();
        events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        events
    }

    /// For a lockstep batch ([`crate::batch`]): `(time_s, force_n, ramp_s)` when this load is a
    /// single load step without an integrator stop (ramped, or at `t <= 0`), `(+inf, 0, 0)` when
    /// there is no load (both evaluate as [`Disturbance::evaluate`] does), `None` otherwise.
    pub(crate) fn single_step(&self) -> Option<(f64, f64, f64)> {
        if self.needs_motion || !self.jumps.is_empty() {
            return None;
        }
        match self.shape {
            Shape::Zero => Some((f64::INFINITY, 0.0, 0.0)),
            Shape::Step {
                time_s,
                force_n,
                ramp_s,
            } => Some((time_s, force_n, ramp_s)),
            Shape::General => None,
        }
    }

    /// `true` when the load depends on the motion (so the runner must pass velocity and
    /// acceleration in the [`LoadContext`]).
    pub fn needs_motion(&self) -> bool {
        self.needs_motion
    }

    /// `(FL, FL')` in N and N/s at `ctx`.
    #[inline]
    pub fn evaluate(&self, ctx: &LoadContext) -> (f64, f64) {
        match self.shape {
            Shape::Zero => (0.0, 0.0),
            Shape::Step {
                time_s,
                force_n,
                ramp_s,
            } => {
                // The same operations as the general loop, starting from the same `+0.0`.
                let (mut f, mut df) = (0.0, 0.0);
                let at = At::new(ctx.time_s, ctx.segment_end_s);
                add_step(at, time_s, force_n, ramp_s, &mut f, &mut df);
                (f, df)
            }
            Shape::General => self.evaluate_general(ctx),
        }
    }

    /// The general sum over every term.
    #[inline(never)]
    fn evaluate_general(&self, ctx: &LoadContext) -> (f64, f64) {
        let t = ctx.time_s;
        let at = At::new(t, ctx.segment_end_s);
        let (mut f, mut df) = (0.0, 0.0);
        for term in &self.terms {
            match term {
                Term::Step {
                    time_s,
                    force_n,
                    ramp_s,
                } => add_step(at, *time_s, *force_n, *ramp_s, &mut f, &mut df),
                Term::Ramp {
                    start_s,
                    end_s,
                    rate,
                } => {
                    if at.reached(*start_s) {
                        if at.before(*end_s) {
                            f += rate * (t - start_s);
                            df += rate;
                        } else {
                            f += rate * (end_s - start_s);
                        }
                    }
                }
                Term::Sine {
                    start_s,
                    amp,
                    w,
                    phase,
                } => {
                    if at.reached(*start_s) {
                        let (s, c) = libm::sincos(w * (t - start_s) + phase);
                        f += amp * s;
                        df += amp * w * c;
                    }
                }
                Term::Multisine {
                    start_s,
                    amp,
                    w,
                    phase,
                } => {
                    if at.reached(*start_s) {
                        let tau = t - start_s;
                        for (wi, pi) in w.iter().zip(phase) {
                            let (s, c) = libm::sincos(wi * tau + pi);
                            f += amp * s;
                            df += amp * wi * c;
                        }
                    }
                }
                Term::FrictionEquivalent {
                    time_s,
                    delta_n,
                    v_scale,
                } => {
                    if at.reached(*time_s) {
                        let th = libm::tanh(ctx.velocity_m_s / v_scale);
                        f += delta_n * th;
                        df += delta_n * (1.0 - th * th) * ctx.acceleration_m_s2 / v_scale;
                    }
                }
            }
        }
        (f, df)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(t: f64) -> LoadContext {
        LoadContext {
            time_s: t,
            ..LoadContext::default()
        }
    }

    /// The inline shapes (no load, one load step) give the same bits as the general loop,
    /// at, around and between the step's corners, for both signs and an ideal step.
    #[test]
    fn fast_shapes_equal_the_general_loop_bit_for_bit() {
        let none = Disturbance::from_specs(&[], true);
        assert_eq!(none.shape, Shape::Zero);
        assert_eq!(none.evaluate(&at(0.3)), none.evaluate_general(&at(0.3)));
        for (force_n, ramp_s) in [(2000.0, 1e-3), (-1234.5, 1e-3), (700.0, 0.0), (0.0, 0.1)] {
            let d = Disturbance::from_specs(
                &[DisturbanceSpec::LoadStep {
                    time_s: 1.0,
                    force_n,
                    ramp_s,
                }],
                true,
            );
            assert!(matches!(d.shape, Shape::Step { .. }));
            for k in 0..=40_000 {
                let t = 0.99 + k as f64 * 0.5e-6;
                let (f, df) = d.evaluate(&at(t));
                let (g, dg) = d.evaluate_general(&at(t));
                assert_eq!(
                    (f.to_bits(), df.to_bits()),
                    (g.to_bits(), dg.to_bits()),
                    "t = {t}"
                );
            }
        }
        let two = Disturbance::from_specs(
            &[
                DisturbanceSpec::LoadStep {
                    time_s: 1.0,
                    force_n: 1.0,
                    ramp_s: 0.0,
                },
                DisturbanceSpec::LoadStep {
                    time_s: 2.0,
                    force_n: 1.0,
                    ramp_s: 0.0,
                },
            ],
            true,
        );
        assert_eq!(two.shape, Shape::General);
        assert_eq!(two.evaluate(&at(2.5)), (2.0, 0.0));
    }

    #[test]
    fn ramped_step_values_and_rate() {
        let d = Disturbance::from_specs(
            &[DisturbanceSpec::LoadStep {
                time_s: 1.0,
                force_n: 2000.0,
                ramp_s: 0.01,
            }],
            true,
        );
        assert_eq!(d.evaluate(&at(0.999)), (0.0, 0.0));
        let (f, df) = d.evaluate(&at(1.005));
        assert!((f - 1000.0).abs() < 1e-6 && (df - 2e5).abs() < 1e-6);
        assert_eq!(d.evaluate(&at(1.5)), (2000.0, 0.0));
    }

    #[test]
    fn sum_of_ramp_and_sine() {
        let d = Disturbance::from_specs(
            &[
                DisturbanceSpec::Ramp {
                    start_s: 0.0,
                    end_s: 1.0,
                    rate_n_per_s: 10.0,
                },
                DisturbanceSpec::Sinusoid {
                    start_s: 0.0,
                    amplitude_n: 3.0,
                    frequency_hz: 0.25,
                    phase_rad: 0.0,
                },
            ],
            true,
        );
        // t = 1: ramp held at 10 N, rate 0; sine at quarter period: 3 N, rate 0.
        let (f, df) = d.evaluate(&at(1.0));
        assert!((f - 13.0).abs() < 1e-12 && df.abs() < 1e-12);
    }

    #[test]
    fn random_is_seeded_and_has_the_stated_std() {
        let spec = [DisturbanceSpec::Random {
            start_s: 0.0,
            std_n: 100.0,
            bandwidth_hz: 50.0,
            components: 64,
            seed: 7,
        }];
        let a = Disturbance::from_specs(&spec, true);
        let b = Disturbance::from_specs(&spec, true);
        assert_eq!(a, b);
        // Time average of FL² over a long window → amplitude² * K / 2 = std².
        let n = 200_000;
        let dt = 1e-3;
        let ms = (0..n)
            .map(|k| a.evaluate(&at(k as f64 * dt)).0.powi(2))
            .sum::<f64>()
            / n as f64;
        assert!((ms.sqrt() - 100.0).abs() < 5.0, "rms {}", ms.sqrt());
        // Rate consistent with a central difference.
        let (f1, _) = a.evaluate(&at(0.3 - 1e-6));
        let (f2, _) = a.evaluate(&at(0.3 + 1e-6));
        let (_, df) = a.evaluate(&at(0.3));
        assert!(((f2 - f1) / 2e-6 - df).abs() < 1e-3 * df.abs().max(1.0));
    }

    #[test]
    fn friction_equivalent_only_for_the_paper_treatment() {
        let spec = [DisturbanceSpec::FrictionChange {
            time_s: 0.5,
            factor: 3.0,
            coulomb_friction_n: 100.0,
            velocity_scale_m_s: 0.01,
        }];
        let paper = Disturbance::from_specs(&spec, true);
        let ctx = LoadContext {
            time_s: 1.0,
            velocity_m_s: 1.0,
            acceleration_m_s2: 0.0,
            segment_end_s: f64::INFINITY,
        };
        // tanh(100) = 1 to double precision: (3 - 1) * 100 N.
        assert!((paper.evaluate(&ctx).0 - 200.0).abs() < 1e-9);
        assert!(paper.needs_motion());
        let two = Disturbance::from_specs(&spec, false);
        assert_eq!(two.evaluate(&ctx), (0.0, 0.0));
        assert_eq!(
            Disturbance::friction_events(&spec),
            vec![FrictionEvent {
                time_s: 0.5,
                factor: 3.0
            }]
        );
    }
}
