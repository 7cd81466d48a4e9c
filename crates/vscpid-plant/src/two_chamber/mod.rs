//! The two-chamber "truth" model: states `[y, y', s1, s2, xv, xv']`.
//!
//! `s1`, `s2` are the chambers' *oil states* (Pa): `s = βe ln(m / (ρ0 V))`, the pressure the
//! chamber's oil mass `m` would have if it filled the chamber volume `V`. Without cavitation
//! (always, with the pressure floor off) the chamber pressure is `p = s`; with the floor on,
//! `p = f(s) >= pressure_floor_pa` and the oil that does not fill the chamber is the cavitated
//! volume ([`TwoChamberModel::cavitated_volume_m3`]), see `docs/model.md`.
//!
//! Critically centred 4/3 valve with regularised orifices, position-dependent chamber volumes
//! with dead volume, laminar internal/external leakage, a cavitating pressure floor, Stribeck + Coulomb +
//! viscous friction, penalty end stops and first/second-order spool dynamics with a stroke limit
//! (after Hopsan's `HydraulicCylinderC` and `Hydraulic43Valve`; see `docs/model.md`). Every
//! effect beyond the paper's model can be switched off ([`TwoChamberSpec::all_effects_off`]).

#[cfg(not(feature = "std"))]
use crate::math::FloatExt;
use crate::orifice::signed_root_with;
use crate::plant::{Plant, PlantInput, PlantOutputs};

/// Half-width (Pa) of the C² transition of the chamber pressure law around the pressure floor:
/// with the floor on, the chamber pressure is `p = s` for an oil state `s >= floor + band`,
/// `p = floor` for `s <= floor - band`, and a quartic blend in between
/// ([`TwoChamberModel::chamber_pressure_pa`]).
pub const PRESSURE_FLOOR_BAND_PA: f64 = 1.0e4;

/// Chamber volumes are never taken below this fraction of the chamber's dead volume (only
/// reachable beyond the stroke, i.e. inside an end stop or with end stops off); keeps `βe/V`
/// finite for any finite state.
pub const MIN_VOLUME_FRACTION_OF_DEAD: f64 = 0.5;

mod lanes;
mod spec;
pub use lanes::TwoChamberLanes;
pub use spec::{TwoChamberParams, TwoChamberSpec, ValveDynamics};

/// The two-chamber model. States `[y, y', p1, p2, xv, xv']`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoChamberModel {
    params: TwoChamberParams,
    /// State-independent constants, computed once by [`TwoChamberModel::new`].
    c: Constants,
}

/// The state-independent factors of [`Plant::derivatives`], computed once with the same
/// expressions as the straightforward form, so every product below has the same bits as before
/// (`crates/vscpid-bench/tests/fast_paths.rs` checks the derivatives against the straightforward
/// form; the only non-bit-equal change is the orifice's `sqrt(p_lam² + Δp²)`, see
/// `orifice::signed_root_with`).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Constants {
    /// `MIN_VOLUME_FRACTION_OF_DEAD` × the cap-side / rod-side dead volume (m³).
    min_v1: f64,
    min_v2: f64,
    /// `Cd w` (m).
    cdw: f64,
    /// `sqrt(2/ρ)`.
    orifice_k: f64,
    /// `p_lam²` (Pa²).
    laminar_sq: f64,
    /// `Fs - Fc` (N).
    stribeck_rise_n: f64,
    /// `ω²` and `2 ζ ω` of second-order spool dynamics (0 otherwise).
    w_sq: f64,
    two_zeta_w: f64,
    /// `L/2` (m).
    half_stroke_m: f64,
    /// `A2/A1`.
    area_ratio: f64,
    /// Above this `(v/vs)²` the Stribeck term `(Fs - Fc) exp(-(v/vs)²)` is below a quarter ulp
    /// of `Fc` (or `exp` underflows to 0), so `Fc + (Fs - Fc) exp(…)` rounds to `Fc` exactly
    /// and `exp` is skipped.
    stribeck_skip: f64,
}

/// The liquid flows of one right-hand side (m³/s): valve `Q1` into chamber 1 and `Q2` out of
/// chamber 2, internal leakage `QLi` (1 → 2), external leakage `QLe1`, `QLe2`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ChamberFlows {
    pub(crate) q1: f64,
    pub(crate) q2: f64,
    pub(crate) qli: f64,
    pub(crate) qle1: f64,
    pub(crate) qle2: f64,
}

/// `|x|` from which every `tanh` in use returns `±1` exactly (glibc's own cut-off; the true
/// value differs from 1 by less than 2^-60 there).
pub(crate) const TANH_SATURATED: f64 = 22.0;

/// `tanh(x)`, without the libm call where the result is `±1` exactly.
#[inline]
pub(crate) fn tanh_fast(x: f64) -> f64 {
    if x.abs() >= TANH_SATURATED {
        1.0f64.copysign(x)
    } else {
        crate::math::tanh(x)
    }
}

/// See [`Constants::stribeck_skip`]: `exp(-750)` is 0 in `f64`; otherwise the smallest `s` with
/// `rise·e^-s <= ulp(Fc)/4`, plus a margin of 1.
fn stribeck_skip(coulomb_n: f64, rise_n: f64) -> f64 {
    const UNDERFLOW: f64 = 750.0;
    if coulomb_n > 0.0 && coulomb_n.is_finite() && rise_n > 0.0 {
        let ulp = f64::from_bits(coulomb_n.to_bits() + 1) - coulomb_n;
        (crate::math::ln(rise_n / (0.25 * ulp)) + 1.0).min(UNDERFLOW)
    } else {
        UNDERFLOW
    }
}

impl TwoChamberModel {
    /// A model with validated parameters.
    pub fn new(params: TwoChamberParams) -> Self {
        let s = &params.spec;
        let (w_sq, two_zeta_w) = match s.valve_dynamics {
            ValveDynamics::SecondOrder {
                natural_frequency_rad_s: w,
                damping_ratio: z,
            } => (w * w, 2.0 * z * w),
            _ => (0.0, 0.0),
        };
        let c = Constants {
            min_v1: MIN_VOLUME_FRACTION_OF_DEAD * params.cap_dead_volume_m3(),
            min_v2: MIN_VOLUME_FRACTION_OF_DEAD * params.rod_side_dead_volume_m3(),
            cdw: s.discharge_coefficient * s.area_gradient_m,
            orifice_k: (2.0 / s.oil_density_kg_per_m3).sqrt(),
            laminar_sq: s.laminar_pressure_pa * s.laminar_pressure_pa,
            stribeck_rise_n: s.static_friction_n - s.coulomb_friction_n,
            w_sq,
            two_zeta_w,
            half_stroke_m: s.stroke_m / 2.0,
            area_ratio: params.area_ratio(),
            stribeck_skip: stribeck_skip(
                s.coulomb_friction_n,
                s.static_friction_n - s.coulomb_friction_n,
            ),
        };
        Self { params, c }
    }

    /// Its parameters.
    pub fn params(&self) -> &TwoChamberParams {
        &self.params
    }

    /// Chamber volumes `(V1, V2)` (m³) used at position `position_m`: `V1 + A1 y` and
    /// `V2 - A2 y` (or frozen), each floored at [`MIN_VOLUME_FRACTION_OF_DEAD`] × dead volume.
    #[inline]
    pub fn chamber_volumes_m3(&self, position_m: f64) -> (f64, f64) {
        let s = &self.params.spec;
        let y = if s.variable_volumes {
            position_m
        } else {
            s.volume_freeze_position_m
        };
        let v1 = s.cap_volume_m3 + s.cap_area_m2 * y;
        let v2 = s.rod_side_volume_m3 - s.rod_side_area_m2 * y;
        // `max` also maps a NaN volume (NaN position) to the floor.
        (v1.max(self.c.min_v1), v2.max(self.c.min_v2))
    }

    /// The command after the spool saturation (if on).
    #[inline]
    fn limit(&self, spool_m: f64) -> f64 {
        let s = &self.params.spec;
        if s.spool_saturation {
            spool_m.clamp(-s.spool_stroke_m, s.spool_stroke_m)
        } else {
            spool_m
        }
    }

    /// The spool displacement acting on the ports at state `x` under `input` (m).
    #[inline]
    pub fn spool_position_m(&self, x: &[f64; 6], input: &PlantInput) -> f64 {
        match self.params.spec.valve_dynamics {
            ValveDynamics::None => self.limit(input.spool_command_m),
            _ => self.limit(x[4]),
        }
    }

    /// Valve flows `(Q1 into chamber 1, Q2 out of chamber 2)` (m³/s) at spool `xv` (m) and
    /// chamber pressures `p1`, `p2` (Pa), critically centred 4/3 valve.
    #[inline]
    pub fn valve_flows_m3_s(&self, xv: f64, p1: f64, p2: f64) -> (f64, f64) {
        let s = &self.params.spec;
        let (ps, pt, pl) = (
            s.supply_pressure_pa,
            s.tank_pressure_pa,
            s.laminar_pressure_pa,
        );
        let (pl2, ko) = (self.c.laminar_sq, self.c.orifice_k);
        let sq = |dp: f64| signed_root_with(dp, pl, pl2, ko);
        let k = self.c.cdw * xv;
        if xv >= 0.0 {
            (k * sq(ps - p1), k * sq(p2 - pt))
        } else {
            (k * sq(p1 - pt), k * sq(ps - p2))
        }
    }

    /// Friction force (N) opposing velocity `v`: viscous `B v` plus the smooth Stribeck +
    /// Coulomb curve `(Fc + (Fs - Fc) exp(-(v/vs)²)) tanh(v/v_eps)`.
    #[inline]
    pub fn friction_force_n(&self, velocity_m_s: f64) -> f64 {
        let s = &self.params.spec;
        let v = velocity_m_s;
        let stribeck = (v / s.stribeck_velocity_m_s).powi(2);
        // Same bits as `Fc + (Fs - Fc) * exp(-stribeck)` (see `Constants::stribeck_skip`).
        let level = if stribeck > self.c.stribeck_skip {
            s.coulomb_friction_n
        } else {
            s.coulomb_friction_n + self.c.stribeck_rise_n * crate::math::exp(-stribeck)
        };
        s.viscous_damping_n_s_per_m * v + level * tanh_fast(v / s.friction_smoothing_velocity_m_s)
    }

    /// End-stop force (N) at `(y, y')`: a spring-damper beyond `±L/2` that only pushes back.
    #[inline]
    pub fn end_stop_force_n(&self, position_m: f64, velocity_m_s: f64) -> f64 {
        let s = &self.params.spec;
        if !s.end_stops {
            return 0.0;
        }
        let (k, c) = (s.end_stop_stiffness_n_per_m, s.end_stop_damping_n_s_per_m);
        let half = self.c.half_stroke_m;
        if position_m > half {
            -(k * (position_m - half) + c * velocity_m_s).max(0.0)
        } else if position_m < -half {
            (k * (-half - position_m) - c * velocity_m_s).max(0.0)
        } else {
            0.0
        }
    }

    /// Piston acceleration (m/s²) at state `x` under `input`.
    #[inline]
    pub fn acceleration_m_s2(&self, x: &[f64; 6], input: &PlantInput) -> f64 {
        let s = &self.params.spec;
        let (y, v) = (x[0], x[1]);
        let (p1, p2) = self.chamber_pressures_pa(x);
        let force = p1 * s.cap_area_m2
            - p2 * s.rod_side_area_m2
            - self.friction_force_n(v)
            - s.stiffness_n_per_m * y
            - input.load_force_n
            + self.end_stop_force_n(y, v);
        force / s.mass_kg
    }

    /// Hydraulic natural frequency `ωh(y) = sqrt(A1²/M (βe/V1(y) + n² βe/V2(y)))` (rad/s)
    /// (Jelali & Kroll eq. 4.247), with this model's volumes. Useful to choose a step size.
    pub fn hydraulic_natural_frequency_rad_s(&self, position_m: f64) -> f64 {
        let s = &self.params.spec;
        let (v1, v2) = self.chamber_volumes_m3(position_m);
        let n = self.params.area_ratio();
        (s.cap_area_m2.powi(2) / s.mass_kg
            * (s.bulk_modulus_pa / v1 + n * n * s.bulk_modulus_pa / v2))
            .sqrt()
    }

    /// Upper bound (1/s) of the pressure-mode eigenvalue due to the laminar orifice slope
    /// near `Δp = 0`: `βe/V_min · Cd w x_max sqrt(2/(ρ p_lam))` with `V_min` the smaller dead
    /// volume; `∞` for the plain root. Explicit RK4 needs `h·λ <~ 2.8`.
    pub fn orifice_stiffness_bound_per_s(&self) -> f64 {
        let s = &self.params.spec;
        if s.laminar_pressure_pa <= 0.0 {
            return f64::INFINITY;
        }
        let vmin = self
            .params
            .cap_dead_volume_m3()
            .min(self.params.rod_side_dead_volume_m3());
        s.bulk_modulus_pa / vmin
            * s.discharge_coefficient
            * s.area_gradient_m
            * s.spool_stroke_m
            * (2.0 / (s.oil_density_kg_per_m3 * s.laminar_pressure_pa)).sqrt()
    }

    /// Chamber pressure (Pa) of oil state `s` (Pa): `p = s` with the floor off or for
    /// `s >= floor + band`; `p = floor` for `s <= floor - band`; in between
    /// `p = floor + band · u³ (2 − u)` with `u = (s − floor + band)/(2 band)`, whose slope
    /// `dp/ds = smoothstep(u)` runs from 0 to 1 (the law is C², monotone, `p >= s` and
    /// `p >= floor` everywhere). `band` = [`PRESSURE_FLOOR_BAND_PA`]. A NaN state gives NaN.
    #[inline]
    pub fn chamber_pressure_pa(&self, oil_state_pa: f64) -> f64 {
        let s = &self.params.spec;
        if !s.pressure_floor {
            return oil_state_pa;
        }
        let above = oil_state_pa - s.pressure_floor_pa;
        if above >= PRESSURE_FLOOR_BAND_PA {
            oil_state_pa
        } else if above <= -PRESSURE_FLOOR_BAND_PA {
            s.pressure_floor_pa
        } else {
            let u = 0.5 * (above / PRESSURE_FLOOR_BAND_PA + 1.0);
            s.pressure_floor_pa + PRESSURE_FLOOR_BAND_PA * u * u * u * (2.0 - u)
        }
    }

    /// The oil state (Pa) whose [`Self::chamber_pressure_pa`] is `pressure_pa`: the inverse of
    /// the pressure law on `p > floor` (bisection inside the band, to the last bit); a pressure
    /// at or below the floor maps to `floor - band` (the edge of cavitation) when the floor is
    /// on. With the floor off, `s = p`.
    pub fn oil_state_for_pressure_pa(&self, pressure_pa: f64) -> f64 {
        let s = &self.params.spec;
        let floor = s.pressure_floor_pa;
        if !s.pressure_floor
            || pressure_pa - floor >= PRESSURE_FLOOR_BAND_PA
            || pressure_pa.is_nan()
        {
            return pressure_pa;
        }
        if pressure_pa <= floor {
            return floor - PRESSURE_FLOOR_BAND_PA;
        }
        let (mut lo, mut hi) = (
            floor - PRESSURE_FLOOR_BAND_PA,
            floor + PRESSURE_FLOOR_BAND_PA,
        );
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if self.chamber_pressure_pa(mid) < pressure_pa {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    }

    /// Chamber pressures `(p1, p2)` (Pa) at state `x` (from the oil states `x[2]`, `x[3]`).
    #[inline]
    pub fn chamber_pressures_pa(&self, x: &[f64; 6]) -> (f64, f64) {
        (
            self.chamber_pressure_pa(x[2]),
            self.chamber_pressure_pa(x[3]),
        )
    }

    /// The oil of a chamber as its volume at zero gauge pressure, `m/ρ0 = V(y) exp(s/βe)` (m³),
    /// for chamber volume `chamber_volume_m3` and oil state `s` (density law
    /// `ρ = ρ0 exp(p/βe)`). Its rate is [`Self::oil_inflow_m3_s`] (exactly, in the model).
    pub fn oil_reference_volume_m3(&self, chamber_volume_m3: f64, oil_state_pa: f64) -> f64 {
        chamber_volume_m3 * crate::math::exp(oil_state_pa / self.params.spec.bulk_modulus_pa)
    }

    /// The part (m³) of a chamber of volume `chamber_volume_m3` that its oil does not fill at
    /// its pressure `p = f(s)`: `V (1 − exp((s − p)/βe))`, `>= 0`, zero above the floor band.
    pub fn cavitated_volume_m3(&self, chamber_volume_m3: f64, oil_state_pa: f64) -> f64 {
        let p = self.chamber_pressure_pa(oil_state_pa);
        -chamber_volume_m3
            * crate::math::exp_m1((oil_state_pa - p) / self.params.spec.bulk_modulus_pa)
    }

    /// Net oil inflows `(into chamber 1, into chamber 2)` as volume at zero gauge pressure per
    /// second (m³/s) at state `x` under `input`: the liquid flows (valve, internal and external
    /// leakage, at the chamber pressures) times `ρ(p)/ρ0 = exp(p/βe)`. With these,
    /// `d/dt [V_i(y) exp(s_i/βe)] = inflow_i` holds exactly for the model's `s_i'` (as long as
    /// `V_i(y)` is not at its [`MIN_VOLUME_FRACTION_OF_DEAD`] floor).
    pub fn oil_inflow_m3_s(&self, x: &[f64; 6], input: &PlantInput) -> (f64, f64) {
        let s = &self.params.spec;
        let (p1, p2) = self.chamber_pressures_pa(x);
        let (n1, n2) = self.liquid_inflows_m3_s(self.spool_position_m(x, input), p1, p2);
        let be = s.bulk_modulus_pa;
        (
            n1 * crate::math::exp(p1 / be),
            n2 * crate::math::exp(p2 / be),
        )
    }

    /// Net liquid inflows `(Q1 − QLi − QLe1, −Q2 + QLi − QLe2)` (m³/s) at spool `xv`, `p1`, `p2`.
    #[inline]
    fn liquid_inflows_m3_s(&self, xv: f64, p1: f64, p2: f64) -> (f64, f64) {
        let s = &self.params.spec;
        let (q1, q2) = self.valve_flows_m3_s(xv, p1, p2);
        let qli = s.internal_leakage_m3_per_s_pa * (p1 - p2);
        (
            q1 - qli - s.external_leakage_m3_per_s_pa * p1,
            -q2 + qli - s.external_leakage_m3_per_s_pa * p2,
        )
    }

    /// `(s1', s2')` (Pa/s) at state `x` with chamber pressures `p`, volumes `v` (m³) and the
    /// liquid flows `f`: oil mass `m = ρ0 V e^{s/βe}` with inflowing liquid at
    /// `ρ(p) = ρ0 e^{p/βe}` gives `s' = βe/V (e^{(p−s)/βe} Q_net − V')`. Where `p = s` (no
    /// cavitation, always with the floor off) the factor is 1 and the form is the textbook
    /// `p' = βe/V (Q_net − V')`.
    #[inline]
    pub(crate) fn oil_state_rates(
        &self,
        x: &[f64; 6],
        (p1, p2): (f64, f64),
        (v1, v2): (f64, f64),
        f: &ChamberFlows,
    ) -> (f64, f64) {
        let s = &self.params.spec;
        let v = x[1];
        let (a1, a2, be) = (s.cap_area_m2, s.rod_side_area_m2, s.bulk_modulus_pa);
        let ds1 = if p1 == x[2] {
            be / v1 * (f.q1 - a1 * v - f.qli - f.qle1)
        } else {
            be / v1 * (crate::math::exp((p1 - x[2]) / be) * (f.q1 - f.qli - f.qle1) - a1 * v)
        };
        let ds2 = if p2 == x[3] {
            be / v2 * (-f.q2 + a2 * v + f.qli - f.qle2)
        } else {
            be / v2 * (crate::math::exp((p2 - x[3]) / be) * (-f.q2 + f.qli - f.qle2) + a2 * v)
        };
        (ds1, ds2)
    }

    /// Load pressure of eq. (1) for spool `xv`: `p1 - n p2` (`xv >= 0`), `p2 - p1/n` (`xv < 0`).
    #[inline]
    pub fn load_pressure_pa(&self, xv: f64, p1: f64, p2: f64) -> f64 {
        let n = self.c.area_ratio;
        if xv >= 0.0 {
            p1 - n * p2
        } else {
            p2 - p1 / n
        }
    }
}

impl TwoChamberModel {
    /// The chamber pressures `(p1, p2)` of [`Plant::rest_state`]: the zero-velocity limit of
    /// steady extension holding `K y + FL`, `pL = (K y + FL)/A1`,
    /// `p1 = (pL + n pT + n³ ps)/(1+n³)`, `p2 = pT + n²(ps - p1)`.
    pub fn rest_pressures_pa(&self, position_m: f64, load_force_n: f64) -> (f64, f64) {
        let s = &self.params.spec;
        let n = self.params.area_ratio();
        let (n2, n3) = (n * n, n * n * n);
        let (ps, pt) = (s.supply_pressure_pa, s.tank_pressure_pa);
        let pl = (s.stiffness_n_per_m * position_m + load_force_n) / s.cap_area_m2;
        let p1 = (pl + n * pt + n3 * ps) / (1.0 + n3);
        (p1, pt + n2 * (ps - p1))
    }

    /// The loads `[min, max]` (N) the closed valve can hold at rest at `position_m` with both
    /// chamber pressures of [`TwoChamberModel::rest_pressures_pa`] inside
    /// `[pressure_floor_pa, supply_pressure_pa]`; with `pT = 0` and a floor of 0 the upper end
    /// is `ps A1 - K y` (the supply on the cap side, the rod side empty).
    pub fn rest_load_range_n(&self, position_m: f64) -> (f64, f64) {
        let s = &self.params.spec;
        let n = self.params.area_ratio();
        let (n2, n3) = (n * n, n * n * n);
        let (ps, pt, floor) = (
            s.supply_pressure_pa,
            s.tank_pressure_pa,
            s.pressure_floor_pa,
        );
        // p1 in [floor, ps] and p2 = pT + n²(ps - p1) in [floor, ps].
        let lo = floor.max(ps - (ps - pt) / n2);
        let hi = ps.min(ps - (floor - pt) / n2);
        let load = |p1: f64| {
            (p1 * (1.0 + n3) - n * pt - n3 * ps) * s.cap_area_m2 - s.stiffness_n_per_m * position_m
        };
        (load(lo), load(hi))
    }
}

impl Plant<6> for TwoChamberModel {
    fn name(&self) -> &'static str {
        "twochamber"
    }

    /// `p1`, `p2` name the oil states `s1`, `s2`, which equal the chamber pressures except in
    /// cavitation (see the module docs).
    fn state_names(&self) -> [&'static str; 6] {
        ["y", "y_dot", "p1", "p2", "xv", "xv_dot"]
    }

    /// Valve closed, at rest, with the pressures of the zero-velocity limit of steady
    /// extension: `pL = (K y + FL)/A1`, `p1 = (pL + n pT + n³ ps)/(1+n³)`, `p2 = pT + n²(ps - p1)`
    /// (so `p1 A1 - p2 A2 = K y + FL`). The oil states are those of these pressures
    /// ([`TwoChamberModel::oil_state_for_pressure_pa`]).
    fn rest_state(&self, position_m: f64, load_force_n: f64) -> [f64; 6] {
        let (p1, p2) = self.rest_pressures_pa(position_m, load_force_n);
        [
            position_m,
            0.0,
            self.oil_state_for_pressure_pa(p1),
            self.oil_state_for_pressure_pa(p2),
            0.0,
            0.0,
        ]
    }

    #[inline]
    fn derivatives(&self, _t_s: f64, x: &[f64; 6], input: &PlantInput, dx: &mut [f64; 6]) {
        let s = &self.params.spec;
        let (y, v) = (x[0], x[1]);

        // Spool.
        let command = self.limit(input.spool_command_m);
        let (dxv, dxv_dot) = match s.valve_dynamics {
            ValveDynamics::None => (0.0, 0.0),
            ValveDynamics::FirstOrder { time_constant_s } => {
                ((command - x[4]) / time_constant_s, 0.0)
            }
            ValveDynamics::SecondOrder {
                natural_frequency_rad_s: w,
                ..
            } => {
                let accel = self.c.w_sq * (command - x[4]) - self.c.two_zeta_w * x[5];
                let xmax = s.spool_stroke_m;
                let pinned_up = s.spool_saturation && x[4] >= xmax && x[5] > 0.0;
                let pinned_down = s.spool_saturation && x[4] <= -xmax && x[5] < 0.0;
                if pinned_up {
                    // Held at the stop: the position stops, the velocity decays at rate ω and
                    // only an inward acceleration is passed on.
                    (0.0, -w * x[5] + accel.min(0.0))
                } else if pinned_down {
                    (0.0, -w * x[5] + accel.max(0.0))
                } else {
                    (x[5], accel)
                }
            }
        };
        let xv = self.spool_position_m(x, input);

        // Valve, leakage, chambers.
        let (p1, p2) = self.chamber_pressures_pa(x);
        let (q1, q2) = self.valve_flows_m3_s(xv, p1, p2);
        let qli = s.internal_leakage_m3_per_s_pa * (p1 - p2);
        let qle1 = s.external_leakage_m3_per_s_pa * p1;
        let qle2 = s.external_leakage_m3_per_s_pa * p2;
        let (v1, v2) = self.chamber_volumes_m3(y);
        let flows = ChamberFlows {
            q1,
            q2,
            qli,
            qle1,
            qle2,
        };
        (dx[2], dx[3]) = self.oil_state_rates(x, (p1, p2), (v1, v2), &flows);
        dx[0] = v;
        dx[1] = self.acceleration_m_s2(x, input);
        dx[4] = dxv;
        dx[5] = dxv_dot;
    }

    /// Chamber pressures `f(s1)`, `f(s2)` of the oil states; `pL` is eq. (1) for the actual
    /// spool position.
    #[inline]
    fn outputs(&self, x: &[f64; 6], input: &PlantInput) -> PlantOutputs {
        let xv = self.spool_position_m(x, input);
        let (p1, p2) = self.chamber_pressures_pa(x);
        PlantOutputs {
            position_m: x[0],
            velocity_m_s: x[1],
            acceleration_m_s2: self.acceleration_m_s2(x, input),
            load_pressure_pa: self.load_pressure_pa(xv, p1, p2),
            cap_pressure_pa: Some(p1),
            rod_pressure_pa: Some(p2),
            spool_position_m: xv,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(floor: f64, on: bool) -> TwoChamberModel {
        let spec = TwoChamberSpec {
            tank_pressure_pa: 1.0e5,
            pressure_floor_pa: floor,
            pressure_floor: on,
            ..TwoChamberSpec::paper_defaults()
        };
        TwoChamberModel::new(TwoChamberParams::try_new(spec).unwrap())
    }

    /// The pressure law: identity above the band (bit for bit) and with the floor off, the
    /// floor below it, bounded below, above the oil state, monotone, and C¹ with slope
    /// `smoothstep(u)` (compared with a central difference of the law itself).
    #[test]
    fn pressure_law_is_a_smooth_monotone_floor() {
        let band = PRESSURE_FLOOR_BAND_PA;
        for floor in [0.0, -2.0e5, 1.0e5] {
            let m = model(floor, true);
            let off = model(floor, false);
            for q in [floor + band, floor + 1.5 * band, 7.0e6, 1.0e300, -1.0e300] {
                assert_eq!(off.chamber_pressure_pa(q).to_bits(), q.to_bits());
            }
            for q in [floor + band, floor + band * 1.0001, 7.0e6, 1.0e300] {
                assert_eq!(m.chamber_pressure_pa(q).to_bits(), q.to_bits());
            }
            for q in [
                floor - band,
                floor - 5.0e4,
                -1.0e9,
                -1.0e300,
                f64::NEG_INFINITY,
            ] {
                assert_eq!(m.chamber_pressure_pa(q), floor, "s = {q}");
            }
            assert!(m.chamber_pressure_pa(f64::NAN).is_nan());
            let mut prev = f64::NEG_INFINITY;
            let mut q = floor - 1.5 * band;
            while q < floor + 1.5 * band {
                let p = m.chamber_pressure_pa(q);
                assert!(p >= floor && p >= q && p >= prev, "s = {q}: p = {p}");
                prev = p;
                let d = 1.0;
                let slope =
                    (m.chamber_pressure_pa(q + d) - m.chamber_pressure_pa(q - d)) / (2.0 * d);
                let u = (0.5 * ((q - floor) / band + 1.0)).clamp(0.0, 1.0);
                let expected = u * u * (3.0 - 2.0 * u);
                assert!(
                    (slope - expected).abs() < 1e-6,
                    "s = {q}: {slope} vs {expected}"
                );
                q += 13.7;
            }
        }
    }

    /// The inverse law maps every pressure above the floor back to an oil state with that
    /// pressure (to rounding), and is the identity where the law is.
    #[test]
    fn oil_state_inverts_the_pressure_law() {
        let band = PRESSURE_FLOOR_BAND_PA;
        for floor in [0.0, -2.0e5] {
            let m = model(floor, true);
            let mut p = floor + 1.0e-3;
            while p < floor + 2.0 * band {
                let s = m.oil_state_for_pressure_pa(p);
                let back = m.chamber_pressure_pa(s);
                assert!(
                    (back - p).abs() <= 1e-9 * band,
                    "p = {p}: s = {s}, back {back}"
                );
                p += 37.1;
            }
            assert_eq!(m.oil_state_for_pressure_pa(3.0e6), 3.0e6);
            assert_eq!(m.oil_state_for_pressure_pa(floor - 1.0), floor - band);
            assert_eq!(
                model(floor, false).oil_state_for_pressure_pa(-5.0e5),
                -5.0e5
            );
        }
    }
}
