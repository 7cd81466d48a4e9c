//! The two-chamber model for `L` independent parameter sets at once, in structure-of-arrays
//! form: [`TwoChamberLanes`].
//!
//! A batched study advances `L` runs in lockstep. Each lane has its own [`TwoChamberModel`]
//! (its own drawn `βe`, `ps`, `M`, friction, …), held spool command and load; the lanes share
//! the model's *structure* (valve dynamics kind, spool saturation, pressure floor, laminar
//! orifice, variable volumes, end stops on or off), so the switches are decided once per call.
//!
//! One right-hand side is three passes over the lanes:
//! 1. branch-free `[f64; L]` arithmetic (the compiler vectorises it; branches are selects):
//!    spool dynamics, chamber pressures, orifice flows, leakage, volumes, the oil-state rates
//!    without cavitation, the end-stop force, the friction's `(v/vs)²` and `v/v_eps`;
//! 2. per lane, what needs libm or is rare: the friction level and its `tanh` (the same skips as
//!    the scalar model), the oil-state rate of a chamber in the pressure floor's band or
//!    cavitating (its `exp`; in the robustness study 43 % of the lane evaluations have such a
//!    chamber, mostly the return chamber near the tank pressure), and, where a pressure
//!    difference is beyond the orifice's square-safe range, the scalar model's own flow and
//!    oil-rate code;
//! 3. the acceleration (vectorised).
//!
//! [`TwoChamberLanes::outputs`] takes the same passes for `Plant::outputs` (spool position,
//! pressures, end stops, friction, acceleration, the load pressure of eq. (1)).
//!
//! **Same bits.** Every lane performs the operations of [`TwoChamberModel`]'s
//! `Plant::derivatives` in the same order (the selects pick the value the scalar branch would
//! compute; the scalar code is called itself where it takes a rare branch). A test compares
//! every lane with the scalar model bit for bit over random states in every regime.

use crate::lanes::PlantLanes;
#[cfg(not(feature = "std"))]
use crate::math::FloatExt;
use crate::orifice::SQUARE_SAFE_PA;
use crate::plant::PlantOutputs;

use super::{tanh_fast, ChamberFlows, TwoChamberModel, ValveDynamics, PRESSURE_FLOOR_BAND_PA};

/// The valve dynamics kind shared by the lanes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum SpoolKind {
    None,
    FirstOrder,
    SecondOrder,
}

fn spool_kind(d: &ValveDynamics) -> SpoolKind {
    match d {
        ValveDynamics::None => SpoolKind::None,
        ValveDynamics::FirstOrder { .. } => SpoolKind::FirstOrder,
        ValveDynamics::SecondOrder { .. } => SpoolKind::SecondOrder,
    }
}

/// The structural switches of a model (equal in every lane of a batch).
fn structure(m: &TwoChamberModel) -> (SpoolKind, [bool; 5]) {
    let s = &m.params.spec;
    (
        spool_kind(&s.valve_dynamics),
        [
            s.spool_saturation,
            s.pressure_floor,
            s.laminar_pressure_pa > 0.0,
            s.variable_volumes,
            s.end_stops,
        ],
    )
}

/// `f64::clamp`'s arithmetic without its `min <= max` assertion (validated: `xmax > 0`), so
/// the lane loop stays branch-free; NaN passes through, as with `clamp`.
#[inline(always)]
fn clamp_sym(v: f64, xmax: f64) -> f64 {
    let mut r = v;
    if r < -xmax {
        r = -xmax;
    }
    if r > xmax {
        r = xmax;
    }
    r
}

/// `L` two-chamber models evaluated together (see the module docs).
#[derive(Clone, Debug)]
pub struct TwoChamberLanes<const L: usize> {
    models: [TwoChamberModel; L],
    spool_kind: SpoolKind,
    saturation: bool,
    floor_on: bool,
    laminar: bool,
    variable_volumes: bool,
    end_stops: bool,
    /// The held command after the saturation, per lane.
    command: [f64; L],
    tau: [f64; L],
    w: [f64; L],
    w_sq: [f64; L],
    two_zeta_w: [f64; L],
    xmax: [f64; L],
    floor: [f64; L],
    ps: [f64; L],
    pt: [f64; L],
    pl: [f64; L],
    pl2: [f64; L],
    ko: [f64; L],
    cdw: [f64; L],
    kli: [f64; L],
    kle: [f64; L],
    cap_v: [f64; L],
    rod_v: [f64; L],
    a1: [f64; L],
    a2: [f64; L],
    freeze: [f64; L],
    min_v1: [f64; L],
    min_v2: [f64; L],
    be: [f64; L],
    vs: [f64; L],
    eps: [f64; L],
    visc: [f64; L],
    fc: [f64; L],
    rise: [f64; L],
    skip: [f64; L],
    half: [f64; L],
    k_end: [f64; L],
    c_end: [f64; L],
    stiff: [f64; L],
    mass: [f64; L],
    /// `n = A2/A1`.
    n: [f64; L],
}

impl<const L: usize> TwoChamberLanes<L> {
    /// The lanes of `models` (spool command 0), or `None` when their structure differs.
    pub fn new(models: &[TwoChamberModel; L]) -> Option<Self> {
        let (kind, flags) = structure(&models[0]);
        if models.iter().any(|m| structure(m) != (kind, flags)) {
            return None;
        }
        let spec = |i: usize| models[i].params.spec;
        let c = |i: usize| models[i].c;
        let tau = core::array::from_fn(|i| match spec(i).valve_dynamics {
            ValveDynamics::FirstOrder { time_constant_s } => time_constant_s,
            _ => 1.0,
        });
        let w = core::array::from_fn(|i| match spec(i).valve_dynamics {
            ValveDynamics::SecondOrder {
                natural_frequency_rad_s,
                ..
            } => natural_frequency_rad_s,
            _ => 0.0,
        });
        let mut lanes = Self {
            models: *models,
            spool_kind: kind,
            saturation: flags[0],
            floor_on: flags[1],
            laminar: flags[2],
            variable_volumes: flags[3],
            end_stops: flags[4],
            command: [0.0; L],
            tau,
            w,
            w_sq: core::array::from_fn(|i| c(i).w_sq),
            two_zeta_w: core::array::from_fn(|i| c(i).two_zeta_w),
            xmax: core::array::from_fn(|i| spec(i).spool_stroke_m),
            floor: core::array::from_fn(|i| spec(i).pressure_floor_pa),
            ps: core::array::from_fn(|i| spec(i).supply_pressure_pa),
            pt: core::array::from_fn(|i| spec(i).tank_pressure_pa),
            pl: core::array::from_fn(|i| spec(i).laminar_pressure_pa),
            pl2: core::array::from_fn(|i| c(i).laminar_sq),
            ko: core::array::from_fn(|i| c(i).orifice_k),
            cdw: core::array::from_fn(|i| c(i).cdw),
            kli: core::array::from_fn(|i| spec(i).internal_leakage_m3_per_s_pa),
            kle: core::array::from_fn(|i| spec(i).external_leakage_m3_per_s_pa),
            cap_v: core::array::from_fn(|i| spec(i).cap_volume_m3),
            rod_v: core::array::from_fn(|i| spec(i).rod_side_volume_m3),
            a1: core::array::from_fn(|i| spec(i).cap_area_m2),
            a2: core::array::from_fn(|i| spec(i).rod_side_area_m2),
            freeze: core::array::from_fn(|i| spec(i).volume_freeze_position_m),
            min_v1: core::array::from_fn(|i| c(i).min_v1),
            min_v2: core::array::from_fn(|i| c(i).min_v2),
            be: core::array::from_fn(|i| spec(i).bulk_modulus_pa),
            vs: core::array::from_fn(|i| spec(i).stribeck_velocity_m_s),
            eps: core::array::from_fn(|i| spec(i).friction_smoothing_velocity_m_s),
            visc: core::array::from_fn(|i| spec(i).viscous_damping_n_s_per_m),
            fc: core::array::from_fn(|i| spec(i).coulomb_friction_n),
            rise: core::array::from_fn(|i| c(i).stribeck_rise_n),
            skip: core::array::from_fn(|i| c(i).stribeck_skip),
            half: core::array::from_fn(|i| c(i).half_stroke_m),
            k_end: core::array::from_fn(|i| spec(i).end_stop_stiffness_n_per_m),
            c_end: core::array::from_fn(|i| spec(i).end_stop_damping_n_s_per_m),
            stiff: core::array::from_fn(|i| spec(i).stiffness_n_per_m),
            mass: core::array::from_fn(|i| spec(i).mass_kg),
            n: core::array::from_fn(|i| c(i).area_ratio),
        };
        lanes.hold_spool(&[0.0; L]);
        Some(lanes)
    }

    /// Holds spool command `spool_m[i]` (m) in lane `i` over the next sample interval.
    #[inline(always)]
    pub fn hold_spool(&mut self, spool_m: &[f64; L]) {
        for (i, &u) in spool_m.iter().enumerate() {
            self.command[i] = self.models[i].limit(u);
        }
    }

    /// `dx = f(x)` of every lane under the held spool commands with load force `load_n[i]` (N):
    /// `Plant::derivatives` of each lane's model (the model does not use the load's rate).
    #[inline(always)]
    pub fn derivatives(&self, x: &[[f64; L]; 6], load_n: &[f64; L], dx: &mut [[f64; L]; 6]) {
        let mut p1 = [0.0; L];
        let mut p2 = [0.0; L];
        let mut v1 = [0.0; L];
        let mut v2 = [0.0; L];
        let mut qli = [0.0; L];
        let mut qle1 = [0.0; L];
        let mut qle2 = [0.0; L];
        let mut es = [0.0; L];
        let mut r1 = [0.0; L];
        let mut r2 = [0.0; L];

        // Pass 1a: the spool.
        let sat = self.saturation;
        let xv = self.spool_positions(&x[4]);
        match self.spool_kind {
            SpoolKind::None => {
                dx[4] = [0.0; L];
                dx[5] = [0.0; L];
            }
            SpoolKind::FirstOrder => {
                for i in 0..L {
                    dx[4][i] = (self.command[i] - x[4][i]) / self.tau[i];
                    dx[5][i] = 0.0;
                }
            }
            SpoolKind::SecondOrder => {
                for i in 0..L {
                    let (x4, x5, xmax) = (x[4][i], x[5][i], self.xmax[i]);
                    let accel = self.w_sq[i] * (self.command[i] - x4) - self.two_zeta_w[i] * x5;
                    let up = sat && x4 >= xmax && x5 > 0.0;
                    let down = sat && x4 <= -xmax && x5 < 0.0;
                    let held = -self.w[i] * x5;
                    let up_rate = held + accel.min(0.0);
                    let down_rate = held + accel.max(0.0);
                    dx[4][i] = if up || down { 0.0 } else { x5 };
                    dx[5][i] = if up {
                        up_rate
                    } else if down {
                        down_rate
                    } else {
                        accel
                    };
                }
            }
        }

        // Pass 1b: chamber pressures (`TwoChamberModel::chamber_pressure_pa`, its branches as
        // selects).
        for i in 0..L {
            p1[i] = self.pressure(i, x[2][i]);
            p2[i] = self.pressure(i, x[3][i]);
        }

        // Pass 1c: valve flows (`TwoChamberModel::valve_flows_m3_s` with
        // `orifice::signed_root_with`; where the scalar code takes `hypot`, pass 2 redoes it).
        let mut q1 = [0.0; L];
        let mut q2 = [0.0; L];
        let mut dpa = [0.0; L];
        let mut dpb = [0.0; L];
        for i in 0..L {
            let extend = xv[i] >= 0.0;
            let (ps, pt) = (self.ps[i], self.pt[i]);
            dpa[i] = if extend { ps - p1[i] } else { p1[i] - pt };
            dpb[i] = if extend { p2[i] - pt } else { ps - p2[i] };
        }
        if self.laminar {
            for i in 0..L {
                let (pl2, ko) = (self.pl2[i], self.ko[i]);
                let k = self.cdw[i] * xv[i];
                let (da, db) = (dpa[i], dpb[i]);
                let ra = (pl2 + da * da).sqrt();
                let rb = (pl2 + db * db).sqrt();
                let sa = ko * da / ra.sqrt();
                let sb = ko * db / rb.sqrt();
                q1[i] = k * if ra == 0.0 { 0.0 } else { sa };
                q2[i] = k * if rb == 0.0 { 0.0 } else { sb };
            }
        } else {
            for i in 0..L {
                let (ko, k) = (self.ko[i], self.cdw[i] * xv[i]);
                let (da, db) = (dpa[i], dpb[i]);
                q1[i] = k * (ko * da.signum() * da.abs().sqrt());
                q2[i] = k * (ko * db.signum() * db.abs().sqrt());
            }
        }

        // Pass 1d: leakage, volumes (`TwoChamberModel::chamber_volumes_m3`), the oil-state
        // rates where `p = s` (`TwoChamberModel::oil_state_rates`; pass 2 redoes the others),
        // end stops (`TwoChamberModel::end_stop_force_n`) and the friction's arguments.
        let variable = self.variable_volumes;
        for i in 0..L {
            let (pa, pb) = (p1[i], p2[i]);
            qli[i] = self.kli[i] * (pa - pb);
            qle1[i] = self.kle[i] * pa;
            qle2[i] = self.kle[i] * pb;
            let yv = if variable { x[0][i] } else { self.freeze[i] };
            v1[i] = (self.cap_v[i] + self.a1[i] * yv).max(self.min_v1[i]);
            v2[i] = (self.rod_v[i] - self.a2[i] * yv).max(self.min_v2[i]);
        }
        for i in 0..L {
            let (v, be) = (x[1][i], self.be[i]);
            (r1[i], r2[i]) = (be / v1[i], be / v2[i]);
            dx[2][i] = r1[i] * (q1[i] - self.a1[i] * v - qli[i] - qle1[i]);
            dx[3][i] = r2[i] * (-q2[i] + self.a2[i] * v + qli[i] - qle2[i]);
        }
        for i in 0..L {
            es[i] = self.end_stop(i, x[0][i], x[1][i]);
        }

        // Pass 2: friction (libm where the scalar model calls it) and the rarer branches.
        let fr = self.frictions(&x[1]);
        for i in 0..L {
            let square_safe = self.pl[i] <= SQUARE_SAFE_PA
                && dpa[i].abs() <= SQUARE_SAFE_PA
                && dpb[i].abs() <= SQUARE_SAFE_PA;
            if self.laminar && !square_safe {
                // Where the scalar orifice takes `hypot`: the scalar model's flows and rates.
                let (q1, q2) = self.models[i].valve_flows_m3_s(xv[i], p1[i], p2[i]);
                let xi = [x[0][i], x[1][i], x[2][i], x[3][i], x[4][i], x[5][i]];
                let flows = ChamberFlows {
                    q1,
                    q2,
                    qli: qli[i],
                    qle1: qle1[i],
                    qle2: qle2[i],
                };
                (dx[2][i], dx[3][i]) =
                    self.models[i].oil_state_rates(&xi, (p1[i], p2[i]), (v1[i], v2[i]), &flows);
                continue;
            }
            // A chamber in the floor's band or cavitating (`p != s`, common for the return
            // chamber near the tank pressure): `TwoChamberModel::oil_state_rates`' other form,
            // with the same `βe/V` quotient.
            let (be, v) = (self.be[i], x[1][i]);
            if p1[i] != x[2][i] {
                let factor = crate::math::exp((p1[i] - x[2][i]) / be);
                dx[2][i] = r1[i] * (factor * (q1[i] - qli[i] - qle1[i]) - self.a1[i] * v);
            }
            if p2[i] != x[3][i] {
                let factor = crate::math::exp((p2[i] - x[3][i]) / be);
                dx[3][i] = r2[i] * (factor * (-q2[i] + qli[i] - qle2[i]) + self.a2[i] * v);
            }
        }

        // Pass 3: `TwoChamberModel::acceleration_m_s2`.
        for i in 0..L {
            dx[0][i] = x[1][i];
            dx[1][i] = self.acceleration(i, x[0][i], (p1[i], p2[i]), fr[i], load_n[i], es[i]);
        }
    }

    /// The outputs of every lane (see [`PlantLanes::outputs`]): `TwoChamberModel`'s
    /// `Plant::outputs` in the passes of [`Self::derivatives`] (spool position, chamber
    /// pressures, end stops and the friction's arguments vectorised; the friction per lane; the
    /// acceleration and the load pressure of eq. (1) vectorised).
    #[inline(always)]
    pub fn outputs(&self, x: &[[f64; L]; 6], load_n: &[f64; L], out: &mut [PlantOutputs; L]) {
        let xv = self.spool_positions(&x[4]);
        let mut p1 = [0.0; L];
        let mut p2 = [0.0; L];
        let mut es = [0.0; L];
        for i in 0..L {
            p1[i] = self.pressure(i, x[2][i]);
            p2[i] = self.pressure(i, x[3][i]);
            es[i] = self.end_stop(i, x[0][i], x[1][i]);
        }
        let fr = self.frictions(&x[1]);
        for i in 0..L {
            let (pa, pb) = (p1[i], p2[i]);
            let acceleration = self.acceleration(i, x[0][i], (pa, pb), fr[i], load_n[i], es[i]);
            // `TwoChamberModel::load_pressure_pa`.
            let n = self.n[i];
            let extend = pa - n * pb;
            let retract = pb - pa / n;
            out[i] = PlantOutputs {
                position_m: x[0][i],
                velocity_m_s: x[1][i],
                acceleration_m_s2: acceleration,
                load_pressure_pa: if xv[i] >= 0.0 { extend } else { retract },
                cap_pressure_pa: Some(pa),
                rod_pressure_pa: Some(pb),
                spool_position_m: xv[i],
            };
        }
    }

    /// `TwoChamberModel::spool_position_m` of every lane, from the spool states `x4`.
    #[inline(always)]
    fn spool_positions(&self, x4: &[f64; L]) -> [f64; L] {
        if self.spool_kind == SpoolKind::None {
            return self.command;
        }
        let mut xv = *x4;
        if self.saturation {
            for i in 0..L {
                xv[i] = clamp_sym(x4[i], self.xmax[i]);
            }
        }
        xv
    }

    /// `TwoChamberModel::friction_force_n` of every lane at velocities `v`: the arguments
    /// `(v/vs)²` and `v/v_eps` vectorised, then [`Self::friction`] lane by lane.
    #[inline(always)]
    fn frictions(&self, v: &[f64; L]) -> [f64; L] {
        let mut st = [0.0; L];
        let mut z = [0.0; L];
        for i in 0..L {
            // `(v/vs).powi(2)` is `(v/vs)·(v/vs)` exactly (one rounded product).
            let r = v[i] / self.vs[i];
            st[i] = r * r;
            z[i] = v[i] / self.eps[i];
        }
        // A plain loop: as `core::array::from_fn` the compiler kept its closure a call per lane
        // (the robustness study 2-3 % faster without).
        let mut f = [0.0; L];
        for (i, f) in f.iter_mut().enumerate() {
            *f = self.friction(i, v[i], st[i], z[i]);
        }
        f
    }

    /// `TwoChamberModel::chamber_pressure_pa` of lane `i` at oil state `s`, its branches as
    /// selects.
    #[inline(always)]
    fn pressure(&self, i: usize, s: f64) -> f64 {
        let band = PRESSURE_FLOOR_BAND_PA;
        let floor = self.floor[i];
        let above = s - floor;
        let u = 0.5 * (above / band + 1.0);
        let blend = floor + band * u * u * u * (2.0 - u);
        if !self.floor_on || above >= band {
            s
        } else if above <= -band {
            floor
        } else {
            blend
        }
    }

    /// `TwoChamberModel::end_stop_force_n` of lane `i` at `(y, y')`, its branches as selects.
    #[inline(always)]
    fn end_stop(&self, i: usize, y: f64, v: f64) -> f64 {
        let half = self.half[i];
        let (ke, ce) = (self.k_end[i], self.c_end[i]);
        let beyond_up = -(ke * (y - half) + ce * v).max(0.0);
        let beyond_down = (ke * (-half - y) - ce * v).max(0.0);
        if !self.end_stops {
            0.0
        } else if y > half {
            beyond_up
        } else if y < -half {
            beyond_down
        } else {
            0.0
        }
    }

    /// `TwoChamberModel::friction_force_n` of lane `i` at velocity `v`, from its arguments
    /// `st = (v/vs)²` and `z = v/v_eps` (libm where the scalar model calls it).
    #[inline(always)]
    fn friction(&self, i: usize, v: f64, st: f64, z: f64) -> f64 {
        let level = if st > self.skip[i] {
            self.fc[i]
        } else {
            self.fc[i] + self.rise[i] * crate::math::exp(-st)
        };
        self.visc[i] * v + level * tanh_fast(z)
    }

    /// `TwoChamberModel::acceleration_m_s2` of lane `i` from its parts.
    #[inline(always)]
    fn acceleration(
        &self,
        i: usize,
        y: f64,
        (p1, p2): (f64, f64),
        friction: f64,
        load_n: f64,
        end_stop: f64,
    ) -> f64 {
        let force =
            p1 * self.a1[i] - p2 * self.a2[i] - friction - self.stiff[i] * y - load_n + end_stop;
        force / self.mass[i]
    }
}

impl<const L: usize> PlantLanes<6, L> for TwoChamberLanes<L> {
    type Model = TwoChamberModel;

    /// Models of the same structure can share a batch.
    fn try_new(models: &[TwoChamberModel; L]) -> Result<Self, &'static str> {
        Self::new(models).ok_or(
            "two-chamber models of different structure (valve dynamics, saturation, pressure \
             floor, laminar orifice, variable volumes or end stops)",
        )
    }

    #[inline(always)]
    fn hold_spool(&mut self, spool_m: &[f64; L]) {
        TwoChamberLanes::hold_spool(self, spool_m);
    }

    #[inline(always)]
    fn derivatives(
        &self,
        x: &[[f64; L]; 6],
        load_n: &[f64; L],
        _load_rate: Option<&[f64; L]>,
        dx: &mut [[f64; L]; 6],
    ) {
        TwoChamberLanes::derivatives(self, x, load_n, dx);
    }

    #[inline(always)]
    fn outputs(&self, x: &[[f64; L]; 6], load_n: &[f64; L], out: &mut [PlantOutputs; L]) {
        TwoChamberLanes::outputs(self, x, load_n, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Plant, PlantInput, TwoChamberParams, TwoChamberSpec};

    /// A small deterministic generator (xorshift) for test inputs.
    fn next(state: &mut u64) -> f64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    fn models<const L: usize>(base: TwoChamberSpec) -> [TwoChamberModel; L] {
        core::array::from_fn(|i| {
            let f = 0.6 + i as f64 * 0.15;
            let spec = TwoChamberSpec {
                bulk_modulus_pa: 1.4e9 * f,
                mass_kg: 100.0 / f,
                supply_pressure_pa: 7e6 * (0.9 + 0.05 * i as f64),
                coulomb_friction_n: base.coulomb_friction_n * f,
                static_friction_n: base.static_friction_n * f,
                internal_leakage_m3_per_s_pa: base.internal_leakage_m3_per_s_pa * f,
                external_leakage_m3_per_s_pa: 1e-14 * i as f64,
                ..base
            };
            TwoChamberModel::new(TwoChamberParams::try_new(spec).unwrap())
        })
    }

    /// Every lane equals the scalar model bit for bit, for every structure of the model (and a
    /// friction whose `tanh` band is wider than its Stribeck band) and
    /// states in every regime: both spool directions and at the stroke limit, cavitation and
    /// the pressure floor's band, both end stops, the friction near and far from `v = 0`,
    /// pressure differences past the orifice's square-safe range, NaN.
    #[test]
    fn every_lane_matches_the_scalar_model_bit_for_bit() {
        const L: usize = 5;
        let bases = [
            TwoChamberSpec::paper_defaults(),
            TwoChamberSpec::all_effects_off(),
            TwoChamberSpec {
                valve_dynamics: ValveDynamics::FirstOrder {
                    time_constant_s: 2e-3,
                },
                tank_pressure_pa: 2e5,
                pressure_floor_pa: -5e4,
                ..TwoChamberSpec::paper_defaults()
            },
            TwoChamberSpec {
                spool_saturation: false,
                variable_volumes: false,
                laminar_pressure_pa: 0.0,
                ..TwoChamberSpec::paper_defaults()
            },
            TwoChamberSpec {
                valve_dynamics: ValveDynamics::None,
                end_stops: false,
                ..TwoChamberSpec::paper_defaults()
            },
            // A `tanh` band wider than the Stribeck one: states that need the `tanh` alone.
            TwoChamberSpec {
                friction_smoothing_velocity_m_s: 0.05,
                stribeck_velocity_m_s: 1e-3,
                ..TwoChamberSpec::paper_defaults()
            },
        ];
        let mut rng = 0x9e37_79b9_7f4a_7c15_u64;
        for (b, base) in bases.into_iter().enumerate() {
            let models: [TwoChamberModel; L] = models(base);
            let mut lanes = TwoChamberLanes::new(&models).unwrap();
            for case in 0..20_000 {
                let mut x = [[0.0; L]; 6];
                let mut spool = [0.0; L];
                let mut load = [0.0; L];
                for i in 0..L {
                    let r = |rng: &mut u64, span: f64| (next(rng) - 0.5) * span;
                    x[0][i] = r(&mut rng, 0.25); // past both end stops (±0.09 m)
                    x[1][i] = match case % 4 {
                        0 => r(&mut rng, 0.02), // the Stribeck and tanh range
                        1 => r(&mut rng, 2e-4),
                        _ => r(&mut rng, 2.0),
                    };
                    // Oil states around the floor's band, in cavitation and up to past ps.
                    x[2][i] = match case % 5 {
                        0 => r(&mut rng, 4e4),
                        1 => -r(&mut rng, 1e6).abs(),
                        _ => r(&mut rng, 2e7),
                    };
                    x[3][i] = match case % 3 {
                        0 => r(&mut rng, 4e4) - 5e4,
                        _ => r(&mut rng, 2e7),
                    };
                    x[4][i] = r(&mut rng, 5e-3); // past the spool stroke (±2 mm)
                    x[5][i] = r(&mut rng, 2.0);
                    spool[i] = match case % 7 {
                        0 => 0.0,
                        1 => -0.0,
                        2 => r(&mut rng, 1e-2),
                        _ => r(&mut rng, 3e-3),
                    };
                    load[i] = (next(&mut rng) - 0.3) * 2e4;
                }
                if case % 11 == 0 {
                    x[2][case % L] = 1e160; // past the orifice's square-safe range
                }
                if case % 13 == 0 {
                    x[(case / 13) % 6][(case + 1) % L] = f64::NAN;
                }
                if case % 17 == 0 {
                    x[1][(case + 2) % L] = f64::INFINITY;
                }
                lanes.hold_spool(&spool);
                let mut dx = [[0.0; L]; 6];
                lanes.derivatives(&x, &load, &mut dx);
                let mut outs = [PlantOutputs::default(); L];
                lanes.outputs(&x, &load, &mut outs);
                for i in 0..L {
                    let input = PlantInput {
                        spool_command_m: spool[i],
                        load_force_n: load[i],
                        load_force_rate_n_per_s: 0.0,
                    };
                    let xi = core::array::from_fn(|c| x[c][i]);
                    let mut want = [0.0; 6];
                    models[i].derivatives(0.0, &xi, &input, &mut want);
                    let o = models[i].outputs(&xi, &input);
                    crate::paper_lanes::tests::assert_same_outputs(&outs[i], &o, case, i);
                    for c in 0..6 {
                        let got = dx[c][i];
                        assert!(
                            got.to_bits() == want[c].to_bits()
                                || (got.is_nan() && want[c].is_nan()),
                            "base {b} case {case} lane {i} component {c}: {got:e} vs {:e} \
                             (x = {xi:?})",
                            want[c]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn lanes_of_different_structure_are_refused() {
        let a = TwoChamberModel::new(TwoChamberParams::try_new(TwoChamberSpec::default()).unwrap());
        let spec = TwoChamberSpec {
            end_stops: false,
            ..TwoChamberSpec::default()
        };
        let b = TwoChamberModel::new(TwoChamberParams::try_new(spec).unwrap());
        assert!(TwoChamberLanes::new(&[a, a]).is_some());
        assert!(TwoChamberLanes::new(&[a, b]).is_none());
    }
}
