//! The paper's model, eq. (3), for `L` independent parameter sets at once, in
//! structure-of-arrays form: [`PaperLanes`].
//!
//! A batched study advances `L` runs in lockstep (same instants, same RK4 stages). Each lane has
//! its own [`PaperModel`] (its own drawn `βe`, `ps`, `M`, …), its own held spool command and its
//! own load. The lane loop is plain `[f64; L]` arithmetic without branches (the direction of
//! each lane is chosen once per sample interval by [`PaperLanes::hold_spool`], the pressure
//! floor is a select), so the compiler vectorises it and the independent lanes hide the latency
//! of the `pL → √(ps − pL) → Kc` chain that bounds a single run.
//!
//! **Same bits.** Lane `i` of [`PaperLanes::derivatives`] performs the operations of
//! [`PaperModel`]'s `Plant::derivatives` in the same order, with the factors that are constant
//! over a sample interval (`γ A cdw_root u`, `½ Cd w |xv| root`, the branch's constants) formed
//! once per interval by the same expressions. The outputs' retraction branch computes
//! `pL = −f/A2` as `f/(−A2)`, which IEEE 754 defines to be the same number (the quotient of
//! the magnitudes is rounded symmetrically). A test compares every lane with the scalar model
//! bit for bit.

use crate::lanes::PlantLanes;
#[cfg(not(feature = "std"))]
use crate::math::FloatExt;
use crate::paper::PaperModel;
use crate::plant::PlantOutputs;
use vscpid_control::Direction;

/// `r[i]` where `mask[i]` is all ones, `e[i]` where it is zero: a select as a bitwise blend, which
/// the compiler vectorises (`if c { r[i] } else { e[i] }` it compiled to address selects or
/// element inserts one lane at a time, ~60 instructions per lane in `hold_spool`: 7-11 % of a
/// paper study's time).
#[inline(always)]
fn blend<const L: usize>(mask: &[u64; L], e: &[f64; L], r: &[f64; L]) -> [f64; L] {
    let mut out = [0.0; L];
    for (o, ((m, e), r)) in out.iter_mut().zip(mask.iter().zip(e).zip(r)) {
        *o = f64::from_bits((r.to_bits() & m) | (e.to_bits() & !m));
    }
    out
}

/// One direction branch's constants (`PaperModel`'s `BranchConstants`, and the outputs'
/// divisor) of every lane.
#[derive(Clone, Copy, Debug)]
struct BranchLanes<const L: usize> {
    /// `A1` extending, `-A2` retracting.
    divisor: [f64; L],
    inverse_area: [f64; L],
    ps_eff: [f64; L],
    floor: [f64; L],
    half_cdw: [f64; L],
    root: [f64; L],
    gamma: [f64; L],
    gamma_area_cdw_root: [f64; L],
    gamma_area2_k_over_m: [f64; L],
}

impl<const L: usize> BranchLanes<L> {
    /// Branch `b` (0 extending, 1 retracting) of every lane of `models`.
    fn of(models: &[PaperModel; L], b: usize) -> Self {
        let br = |i: usize| &models[i].branches[b];
        let spec = |i: usize| *models[i].params().spec();
        Self {
            divisor: core::array::from_fn(|i| {
                if b == 0 {
                    spec(i).cap_area_m2
                } else {
                    -spec(i).rod_side_area_m2
                }
            }),
            inverse_area: core::array::from_fn(|i| br(i).inverse_area),
            ps_eff: core::array::from_fn(|i| br(i).ps_eff),
            floor: core::array::from_fn(|i| br(i).floor),
            half_cdw: core::array::from_fn(|i| br(i).half_cdw),
            root: core::array::from_fn(|i| br(i).root),
            gamma: core::array::from_fn(|i| br(i).gamma),
            gamma_area_cdw_root: core::array::from_fn(|i| br(i).gamma_area_cdw_root),
            gamma_area2_k_over_m: core::array::from_fn(|i| br(i).gamma_area2_k_over_m),
        }
    }
}

/// `L` paper models evaluated together (see the module docs).
#[derive(Clone, Debug)]
pub struct PaperLanes<const L: usize> {
    mass: [f64; L],
    damping: [f64; L],
    stiffness: [f64; L],
    b_over_m: [f64; L],
    // The active branch of each lane, set by `hold_spool`.
    spool: [f64; L],
    divisor: [f64; L],
    inverse_area: [f64; L],
    ps_eff: [f64; L],
    floor: [f64; L],
    kc_factor: [f64; L],
    gamma: [f64; L],
    /// `γ A cdw_root u`.
    valve_gain: [f64; L],
    /// `γ A² + K/M`.
    gamma_area2_k_over_m: [f64; L],
    /// Each lane's branch constants, extending (`[0]`) and retracting (`[1]`): `hold_spool`
    /// selects one per lane.
    branches: [BranchLanes<L>; 2],
    // For the outputs: `ps`, `p0`, `n = A2/A1`, `n²`, `n³` (as `PaperModel` forms them).
    ps: [f64; L],
    p0: [f64; L],
    n: [f64; L],
    n2: [f64; L],
    n3: [f64; L],
}

impl<const L: usize> PaperLanes<L> {
    /// The lanes of `models`, with the spool closed (`xv = 0`) in every lane.
    pub fn new(models: &[PaperModel; L]) -> Self {
        let spec = |i: usize| *models[i].params().spec();
        let mut lanes = Self {
            mass: core::array::from_fn(|i| spec(i).mass_kg),
            damping: core::array::from_fn(|i| spec(i).viscous_damping_n_s_per_m),
            stiffness: core::array::from_fn(|i| spec(i).stiffness_n_per_m),
            b_over_m: core::array::from_fn(|i| models[i].b_over_m),
            spool: [0.0; L],
            divisor: [1.0; L],
            inverse_area: [1.0; L],
            ps_eff: [0.0; L],
            floor: [0.0; L],
            kc_factor: [0.0; L],
            gamma: [0.0; L],
            valve_gain: [0.0; L],
            gamma_area2_k_over_m: [0.0; L],
            branches: [BranchLanes::of(models, 0), BranchLanes::of(models, 1)],
            ps: core::array::from_fn(|i| spec(i).supply_pressure_pa),
            p0: core::array::from_fn(|i| spec(i).return_pressure_pa),
            n: core::array::from_fn(|i| models[i].area_ratio),
            n2: core::array::from_fn(|i| models[i].area_ratio * models[i].area_ratio),
            n3: core::array::from_fn(|i| {
                models[i].area_ratio * models[i].area_ratio * models[i].area_ratio
            }),
        };
        lanes.hold_spool(&[0.0; L]);
        lanes
    }

    /// Holds spool command `spool_m[i]` (m) in lane `i` (zero-order hold over the next sample
    /// interval): selects each lane's direction branch (`Direction::from_spool`: retracting
    /// when `u < 0`) and forms its interval constants, with selects.
    #[inline(always)]
    pub fn hold_spool(&mut self, spool_m: &[f64; L]) {
        let [ext, ret] = &self.branches;
        let retract: [u64; L] = core::array::from_fn(|i| {
            u64::from(Direction::from_spool(spool_m[i]) == Direction::Retraction).wrapping_neg()
        });
        let pick = |e: &[f64; L], r: &[f64; L]| blend(&retract, e, r);
        self.spool = *spool_m;
        self.divisor = pick(&ext.divisor, &ret.divisor);
        self.inverse_area = pick(&ext.inverse_area, &ret.inverse_area);
        self.ps_eff = pick(&ext.ps_eff, &ret.ps_eff);
        self.floor = pick(&ext.floor, &ret.floor);
        let half_cdw = pick(&ext.half_cdw, &ret.half_cdw);
        let root = pick(&ext.root, &ret.root);
        self.kc_factor = core::array::from_fn(|i| half_cdw[i] * spool_m[i].abs() * root[i]);
        self.gamma = pick(&ext.gamma, &ret.gamma);
        let gain = pick(&ext.gamma_area_cdw_root, &ret.gamma_area_cdw_root);
        self.valve_gain = core::array::from_fn(|i| gain[i] * spool_m[i]);
        self.gamma_area2_k_over_m = pick(&ext.gamma_area2_k_over_m, &ret.gamma_area2_k_over_m);
    }

    /// `dx = f(x)` of every lane under the held spool commands, with load force `load_n[i]` (N)
    /// and its rate `load_rate[i]` (N/s): eq. (3) as [`PaperModel`]'s `Plant::derivatives`.
    /// `load_rate = None` means a zero rate in every lane (the usual case: a load is steady but
    /// during a ramp), for which `FL'/M = +0` exactly is not divided out (one division per lane
    /// less, the same bits: `M > 0`).
    #[inline(always)]
    pub fn derivatives(
        &self,
        x: &[[f64; L]; 3],
        load_n: &[f64; L],
        load_rate: Option<&[f64; L]>,
        dx: &mut [[f64; L]; 3],
    ) {
        match load_rate {
            Some(rate) => self.derivatives_with::<true>(x, load_n, rate, dx),
            None => self.derivatives_with::<false>(x, load_n, &[0.0; L], dx),
        }
    }

    #[inline(always)]
    fn derivatives_with<const RATE: bool>(
        &self,
        x: &[[f64; L]; 3],
        load_n: &[f64; L],
        load_rate: &[f64; L],
        dx: &mut [[f64; L]; 3],
    ) {
        for i in 0..L {
            let (m, b, k) = (self.mass[i], self.damping[i], self.stiffness[i]);
            let (x0, x1, x2) = (x[0][i], x[1][i], x[2][i]);
            let f = (m * x2 + b * x1) + (k * x0 + load_n[i]);
            let pl = f * self.inverse_area[i];
            let d = self.ps_eff[i] - pl;
            // `max(Δ, floor)` with the NaN guard of the scalar model: NaN compares false.
            let margin = if d > self.floor[i] { d } else { self.floor[i] };
            let sq = margin.sqrt();
            let kc = self.kc_factor[i] / margin * sq;
            let linear = -self.gamma_area2_k_over_m[i] * x1 - self.b_over_m[i] * x2;
            let linear = if RATE {
                linear - load_rate[i] / m
            } else {
                linear
            };
            dx[0][i] = x1;
            dx[1][i] = x2;
            dx[2][i] = (linear + self.valve_gain[i] * sq) - self.gamma[i] * f * kc;
        }
    }
}

impl<const L: usize> PaperLanes<L> {
    /// The outputs of every lane (see [`PlantLanes::outputs`]): `PaperModel`'s `Plant::outputs`
    /// (`pL` of eq. (1) for the held direction, the chamber pressures it implies): the held
    /// direction's numerator is selected, the chamber it solves for takes one division, and the
    /// other chamber's two forms are formed and the held one selected.
    #[inline(always)]
    pub fn outputs(&self, x: &[[f64; L]; 3], load_n: &[f64; L], out: &mut [PlantOutputs; L]) {
        let mut pl = [0.0; L];
        let mut p1 = [0.0; L];
        let mut p2 = [0.0; L];
        for i in 0..L {
            let (m, b, k) = (self.mass[i], self.damping[i], self.stiffness[i]);
            let f = m * x[2][i] + b * x[1][i] + k * x[0][i] + load_n[i];
            // `f/A1`, or `-f/A2` as `f/(-A2)` (the same number, see the module docs).
            let p = f / self.divisor[i];
            let (ps, p0, n, n2, n3) = (self.ps[i], self.p0[i], self.n[i], self.n2[i], self.n3[i]);
            // `implied_chamber_pressures` of the held direction: the chamber it solves for
            // (`p1` extending, `p2` retracting) by one division in either case, then the other.
            let extend = self.divisor[i] > 0.0;
            let numerator = if extend {
                p + n * p0 + n3 * ps
            } else {
                ps + n2 * p0 + n3 * p
            };
            let solved = numerator / (1.0 + n3);
            let ext2 = p0 + n2 * (ps - solved);
            let ret1 = p0 + (ps - solved) / n2;
            pl[i] = p;
            p1[i] = if extend { solved } else { ret1 };
            p2[i] = if extend { ext2 } else { solved };
        }
        for i in 0..L {
            out[i] = PlantOutputs {
                position_m: x[0][i],
                velocity_m_s: x[1][i],
                acceleration_m_s2: x[2][i],
                load_pressure_pa: pl[i],
                cap_pressure_pa: Some(p1[i]),
                rod_pressure_pa: Some(p2[i]),
                spool_position_m: self.spool[i],
            };
        }
    }
}

impl<const L: usize> PlantLanes<3, L> for PaperLanes<L> {
    type Model = PaperModel;

    /// Any paper models can share a batch.
    fn try_new(models: &[PaperModel; L]) -> Result<Self, &'static str> {
        Ok(Self::new(models))
    }

    #[inline(always)]
    fn hold_spool(&mut self, spool_m: &[f64; L]) {
        PaperLanes::hold_spool(self, spool_m);
    }

    #[inline(always)]
    fn derivatives(
        &self,
        x: &[[f64; L]; 3],
        load_n: &[f64; L],
        load_rate: Option<&[f64; L]>,
        dx: &mut [[f64; L]; 3],
    ) {
        PaperLanes::derivatives(self, x, load_n, load_rate, dx);
    }

    #[inline(always)]
    fn outputs(&self, x: &[[f64; L]; 3], load_n: &[f64; L], out: &mut [PlantOutputs; L]) {
        PaperLanes::outputs(self, x, load_n, out);
    }

    /// The state of eq. (3) is `(x1, x2, x3)`: position, velocity, acceleration.
    #[inline(always)]
    fn kinematics(&self, x: &[[f64; L]; 3], _load_n: &[f64; L], kinematics: &mut [[f64; L]; 3]) {
        *kinematics = *x;
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::{PaperParams, PaperParamsSpec, Plant, PlantInput};

    /// A small deterministic generator (xorshift) for test inputs.
    fn next(state: &mut u64) -> f64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Every field of two outputs has the same bits (or both are NaN).
    pub(crate) fn assert_same_outputs(
        got: &PlantOutputs,
        want: &PlantOutputs,
        case: usize,
        i: usize,
    ) {
        let fields = |o: &PlantOutputs| {
            [
                o.position_m,
                o.velocity_m_s,
                o.acceleration_m_s2,
                o.load_pressure_pa,
                o.cap_pressure_pa.unwrap_or(-1.0),
                o.rod_pressure_pa.unwrap_or(-1.0),
                o.spool_position_m,
            ]
        };
        assert_eq!(
            got.cap_pressure_pa.is_some(),
            want.cap_pressure_pa.is_some()
        );
        assert_eq!(
            got.rod_pressure_pa.is_some(),
            want.rod_pressure_pa.is_some()
        );
        for (f, (a, b)) in fields(got).iter().zip(fields(want)).enumerate() {
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "case {case} lane {i} output field {f}: {a:e} vs {b:e}"
            );
        }
    }

    #[test]
    fn every_lane_matches_the_scalar_model_bit_for_bit() {
        const L: usize = 5;
        let mut rng = 0x9e37_79b9_7f4a_7c15_u64;
        let models: [PaperModel; L] = core::array::from_fn(|i| {
            let f = 0.5 + i as f64 * 0.25;
            let spec = PaperParamsSpec {
                bulk_modulus_pa: 1.4e9 * f,
                mass_kg: 100.0 / f,
                supply_pressure_pa: 7e6 * (0.9 + 0.05 * i as f64),
                ..PaperParamsSpec::paper_eq23()
            };
            PaperModel::new(PaperParams::try_new(spec).unwrap())
        });
        let mut lanes = PaperLanes::new(&models);
        for case in 0..20_000 {
            let mut x = [[0.0; L]; 3];
            let mut spool = [0.0; L];
            let mut load = [0.0; L];
            let mut rate = [0.0; L];
            for i in 0..L {
                x[0][i] = (next(&mut rng) - 0.5) * 0.2;
                x[1][i] = (next(&mut rng) - 0.5) * 2.0;
                x[2][i] = (next(&mut rng) - 0.5) * 400.0;
                spool[i] = match case % 7 {
                    0 => 0.0,
                    1 => -0.0,
                    // Far past the pressure floor in both directions.
                    2 => (next(&mut rng) - 0.5) * 1e3,
                    _ => (next(&mut rng) - 0.5) * 2e-3,
                };
                load[i] = (next(&mut rng) - 0.3) * 2e4;
                rate[i] = (next(&mut rng) - 0.5) * 2e7;
            }
            if case % 11 == 0 {
                x[2][case % L] = 1e12; // pL far above ps: the floor is active
            }
            if case % 13 == 0 {
                x[1][(case + 1) % L] = f64::NAN;
            }
            if case % 3 == 0 {
                rate = [0.0; L]; // the rate-free form below
            }
            lanes.hold_spool(&spool);
            let mut dx = [[0.0; L]; 3];
            let steady = case % 3 == 0;
            lanes.derivatives(&x, &load, (!steady).then_some(&rate), &mut dx);
            let mut outs = [PlantOutputs::default(); L];
            lanes.outputs(&x, &load, &mut outs);
            let mut kin = [[0.0; L]; 3];
            PlantLanes::kinematics(&lanes, &x, &load, &mut kin);
            for i in 0..L {
                let input = PlantInput {
                    spool_command_m: spool[i],
                    load_force_n: load[i],
                    load_force_rate_n_per_s: rate[i],
                };
                let mut want = [0.0; 3];
                models[i].derivatives(0.0, &[x[0][i], x[1][i], x[2][i]], &input, &mut want);
                let o = models[i].outputs(&[x[0][i], x[1][i], x[2][i]], &input);
                assert_same_outputs(&outs[i], &o, case, i);
                let (kin_got, kin_want) = (
                    kin.map(|row| row[i].to_bits()),
                    [o.position_m, o.velocity_m_s, o.acceleration_m_s2].map(f64::to_bits),
                );
                assert_eq!(kin_got, kin_want, "case {case} lane {i}: kinematics");
                for c in 0..3 {
                    let got = dx[c][i];
                    assert!(
                        got.to_bits() == want[c].to_bits() || (got.is_nan() && want[c].is_nan()),
                        "case {case} lane {i} component {c}: {got:e} vs {:e}",
                        want[c]
                    );
                }
            }
        }
    }
}
