//! The metrics of `L` runs in lockstep, in structure-of-arrays form: [`MetricLanes`].

// Lane `i` of several arrays at once, in loops the compiler vectorises.
#![allow(clippy::needless_range_loop)]

use std::f64::consts::PI;

use super::{iae_step, MetricNeeds, MetricsAccumulator, MetricsConfig, Settle};

/// `Settle` of `L` lanes: whether each was pushed, its candidate instant (NaN for none).
#[derive(Clone, Copy, Debug)]
struct SettleLanes<const L: usize> {
    seen: [bool; L],
    candidate: [f64; L],
}

impl<const L: usize> SettleLanes<L> {
    fn new() -> Self {
        Self {
            seen: [false; L],
            candidate: [f64::NAN; L],
        }
    }

    /// `Settle::push` of lane `i` at `t` (never NaN), where `pushed`.
    #[inline(always)]
    fn push(&mut self, i: usize, pushed: bool, t: f64, outside: bool) {
        let candidate = self.candidate[i];
        let next = if outside {
            f64::NAN
        } else if candidate.is_nan() {
            t
        } else {
            candidate
        };
        self.candidate[i] = if pushed { next } else { candidate };
        self.seen[i] |= pushed;
    }

    fn lane(&self, i: usize) -> Settle {
        Settle {
            seen: self.seen[i],
            candidate: (!self.candidate[i].is_nan()).then_some(self.candidate[i]),
        }
    }
}

/// The reversal roughness of `L` lanes (the scalar accumulator's is one lane): the reversals,
/// the window and which samples were counted depend only on the instants and the reference, so
/// they are shared; the ring holds each lane's `|Δe|`.
#[derive(Clone, Debug)]
pub(super) struct RoughnessLanes<const L: usize> {
    ring: Vec<(u64, [f64; L])>,
    ring_head: usize,
    last_vel_sign: f64,
    count_until: u64,
    last_counted: Option<u64>,
    rough_tv: [f64; L],
    rough_n: u64,
    reversals: u64,
}

impl<const L: usize> RoughnessLanes<L> {
    /// A ring of `w` samples (the reversal window in samples; 0 when the group is off). Allocates
    /// the ring once.
    pub(super) fn new(w: usize) -> Self {
        Self {
            ring: vec![(u64::MAX, [0.0; L]); w],
            ring_head: 0,
            last_vel_sign: 0.0,
            count_until: 0,
            last_counted: None,
            rough_tv: [0.0; L],
            rough_n: 0,
            reversals: 0,
        }
    }

    /// Sample `k` at reference velocity `v` with each lane's `|Δe|` `de` (no allocation).
    #[inline(always)]
    pub(super) fn push(&mut self, k: u64, v: f64, de: &[f64; L]) {
        let w = self.ring.len() as u64;
        let sign = if v > 0.0 {
            1.0
        } else if v < 0.0 {
            -1.0
        } else {
            0.0
        };
        let reversal = sign != 0.0 && self.last_vel_sign != 0.0 && sign != self.last_vel_sign;
        if sign != 0.0 {
            self.last_vel_sign = sign;
        }
        if reversal {
            self.reversals += 1;
            // The past window: ring entries newer than what was already counted.
            for (idx, d) in &self.ring {
                let idx = *idx;
                if idx != u64::MAX && idx + w >= k && self.last_counted.is_none_or(|c| idx > c) {
                    for i in 0..L {
                        self.rough_tv[i] += d[i];
                    }
                    self.rough_n += 1;
                }
            }
            if let Some(max_idx) = self
                .ring
                .iter()
                .filter(|e| e.0 != u64::MAX)
                .map(|e| e.0)
                .max()
            {
                self.last_counted = Some(self.last_counted.map_or(max_idx, |c| c.max(max_idx)));
            }
            self.count_until = k + w;
        }
        if self.reversals > 0 && k <= self.count_until && self.last_counted.is_none_or(|c| k > c) {
            for i in 0..L {
                self.rough_tv[i] += de[i];
            }
            self.rough_n += 1;
            self.last_counted = Some(k);
        }
        if w > 0 {
            self.ring[self.ring_head] = (k, *de);
            // `(head + 1) % len` without the integer division.
            self.ring_head += 1;
            if self.ring_head == self.ring.len() {
                self.ring_head = 0;
            }
        }
    }

    /// Lane `lane`'s error variation per second (m/s) with sample period `ts`, `None` before
    /// any reversal or counted sample.
    pub(super) fn per_second(&self, lane: usize, ts: f64) -> Option<f64> {
        (self.reversals > 0 && self.rough_n > 0)
            .then(|| self.rough_tv[lane] / (self.rough_n as f64 * ts))
    }

    /// Lane `lane` alone, as the scalar accumulator's (allocates its ring).
    fn lane(&self, lane: usize) -> RoughnessLanes<1> {
        RoughnessLanes {
            ring: self.ring.iter().map(|(k, d)| (*k, [d[lane]])).collect(),
            ring_head: self.ring_head,
            last_vel_sign: self.last_vel_sign,
            count_until: self.count_until,
            last_counted: self.last_counted,
            rough_tv: [self.rough_tv[lane]],
            rough_n: self.rough_n,
            reversals: self.reversals,
        }
    }
}

/// The metrics of `L` runs sampled at the same instants against the same reference, in
/// structure-of-arrays form: what a lockstep batch (`crate::batch`) computes instead of a
/// record and an accumulator per lane. What depends only on the instant and the reference (the
/// steady-state, settling and phase windows, the DFT's `sin_cos` and the reference's own
/// coefficients, the velocity reversals and the roughness window's bookkeeping) is computed
/// once for all lanes. Lane `i` performs the operations of
/// [`MetricsAccumulator::push`] on its run's samples in the same order, for the groups `needs`
/// switches on, so [`MetricLanes::accumulator`] gives the accumulator that run's samples would
/// have built, bit for bit.
#[derive(Clone, Debug)]
pub(crate) struct MetricLanes<const L: usize> {
    needs: MetricNeeds,
    /// The steady-state window's start, `0.9 T − 1e-12` (s).
    steady_from_s: f64,
    /// The configuration the lanes share (their step, bands), and each lane's load event.
    shared: MetricsConfig,
    disturbance_time_s: [Option<f64>; L],
    /// The recovery band (m): `MetricsAccumulator::tolerance` of the shared configuration.
    recovery_tolerance_m: f64,
    n: u64,
    sum_e2: [f64; L],
    max_e: [f64; L],
    iae: [f64; L],
    ise: [f64; L],
    itae: [f64; L],
    effort2: [f64; L],
    effort1: [f64; L],
    tv_u: [f64; L],
    crossings: [u64; L],
    last_sign_u: [f64; L],
    ss_sum: [f64; L],
    ss_n: u64,
    ext_max: [f64; L],
    ret_max: [f64; L],
    /// The phase-lag window `[start, end)` (shifted by half a sample, as the accumulator's),
    /// `None` when the phase lag is not computed.
    phase: Option<(f64, f64)>,
    dft_y: [(f64, f64); L],
    dft_r: (f64, f64),
    roughness: RoughnessLanes<L>,
    settle: SettleLanes<L>,
    dev_max: [f64; L],
    dist_peak: [f64; L],
    recover: SettleLanes<L>,
    /// `|xv|` from which the spool is at its stop (m), infinite without a stroke limit.
    spool_stop_m: f64,
    spool_at_stop: [u64; L],
    spool_command_at_stop: [u64; L],
    control_at_limit: [u64; L],
    /// The previous sample's instant, errors and controls.
    prev: Option<(f64, [f64; L], [f64; L])>,
}

impl<const L: usize> MetricLanes<L> {
    /// Lanes computing the groups `configs[0].needs` for runs of the metrics configurations
    /// `configs` (lane `i` of `configs[i]`, the lanes beyond of `configs[0]`), or `None` when
    /// the runs differ in what the lanes share: everything but the load event, which each lane
    /// has of its own.
    pub(crate) fn try_new(configs: &[MetricsConfig]) -> Option<Self> {
        let first = *configs.first()?;
        let needs = first.needs;
        let same = |c: &MetricsConfig| {
            let bits = |v: Option<(f64, f64, f64)>| v.map(|(a, b, c)| [a, b, c].map(f64::to_bits));
            let equal = |a: f64, b: f64| a.to_bits() == b.to_bits();
            c.needs == needs
                && equal(c.duration_s, first.duration_s)
                && bits(c.step) == bits(first.step)
                && equal(c.settling_fraction, first.settling_fraction)
                && equal(c.tracking_band_m, first.tracking_band_m)
                && c.sinusoid_frequency_hz.map(f64::to_bits)
                    == first.sinusoid_frequency_hz.map(f64::to_bits)
                && equal(c.phase_skip_s, first.phase_skip_s)
                && equal(c.reversal_window_s, first.reversal_window_s)
                && equal(c.sample_period_s, first.sample_period_s)
                && c.spool_stroke_m.map(f64::to_bits) == first.spool_stroke_m.map(f64::to_bits)
        };
        if !configs.iter().all(same) {
            return None;
        }
        // The windows as the accumulator sizes them (its ring: allocated once, here).
        let scalar = MetricsAccumulator::new(first);
        let half = 0.5 * first.sample_period_s;
        let phase = scalar
            .phase_start
            .map(|start| (start - half, scalar.phase_end - half));
        Some(Self {
            needs,
            steady_from_s: 0.9 * first.duration_s - 1e-12,
            shared: first,
            recovery_tolerance_m: scalar.tolerance(),
            disturbance_time_s: core::array::from_fn(|i| {
                configs.get(i).unwrap_or(&first).disturbance_time_s
            }),
            n: 0,
            sum_e2: [0.0; L],
            max_e: [0.0; L],
            iae: [0.0; L],
            ise: [0.0; L],
            itae: [0.0; L],
            effort2: [0.0; L],
            effort1: [0.0; L],
            tv_u: [0.0; L],
            crossings: [0; L],
            last_sign_u: [0.0; L],
            ss_sum: [0.0; L],
            ss_n: 0,
            ext_max: [0.0; L],
            ret_max: [0.0; L],
            phase,
            dft_y: [(0.0, 0.0); L],
            dft_r: (0.0, 0.0),
            roughness: RoughnessLanes::new(scalar.roughness.ring.len()),
            settle: SettleLanes::new(),
            dev_max: [f64::NEG_INFINITY; L],
            dist_peak: [0.0; L],
            recover: SettleLanes::new(),
            spool_stop_m: first.spool_stroke_m.unwrap_or(f64::INFINITY)
                * super::SPOOL_STOP_FRACTION,
            spool_at_stop: [0; L],
            spool_command_at_stop: [0; L],
            control_at_limit: [0; L],
            prev: None,
        })
    }

    /// One sample of every lane: the instant, each lane's true position, the reference's
    /// position and velocity, each lane's control output `u`, spool position and command
    /// (`valve`, read only by the saturation group) and whether its controller's limits
    /// clipped `u`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn push(
        &mut self,
        time_s: f64,
        position_m: &[f64; L],
        reference_m: f64,
        reference_velocity_m_s: f64,
        control: &[f64; L],
        valve: (&[f64; L], &[f64; L]),
        control_at_limit: &[bool; L],
    ) {
        let needs = self.needs;
        let mut e = [0.0; L];
        for i in 0..L {
            e[i] = position_m[i] - reference_m;
        }
        let k = self.n;
        self.n += 1;
        for i in 0..L {
            self.sum_e2[i] += e[i] * e[i];
            self.max_e[i] = self.max_e[i].max(e[i].abs());
        }
        // `|e_k − e_{k−1}|`, 0 at the first sample (the reversal roughness).
        let mut de = [0.0; L];
        if let Some((t_prev, pe, pu)) = self.prev {
            let dt = time_s - t_prev;
            for i in 0..L {
                self.iae[i] += iae_step(pe[i], e[i].abs(), dt);
            }
            if needs.reversal_roughness {
                for i in 0..L {
                    de[i] = (e[i] - pe[i]).abs();
                }
            }
            if needs.error_integrals {
                for i in 0..L {
                    let (pe, e) = (pe[i], e[i]);
                    self.ise[i] += 0.5 * (pe * pe + e * e) * dt;
                    self.itae[i] += 0.5 * (t_prev * pe.abs() + time_s * e.abs()) * dt;
                }
            }
            if needs.control {
                for i in 0..L {
                    let (pu, u) = (pu[i], control[i]);
                    self.effort2[i] += pu * pu * dt;
                    self.effort1[i] += pu.abs() * dt;
                    self.tv_u[i] += (u - pu).abs();
                }
            }
        }
        if needs.control {
            for i in 0..L {
                let u = control[i];
                // The sign of `u`, 0 for 0 and NaN; a zero keeps the last sign.
                let su = if u > 0.0 {
                    1.0
                } else if u < 0.0 {
                    -1.0
                } else {
                    0.0
                };
                let last = self.last_sign_u[i];
                let crossed = su != 0.0 && last != 0.0 && su != last;
                self.crossings[i] += u64::from(crossed);
                self.last_sign_u[i] = if su != 0.0 { su } else { last };
            }
        }
        if needs.steady_state && time_s >= self.steady_from_s {
            for i in 0..L {
                self.ss_sum[i] += e[i];
            }
            self.ss_n += 1;
        }
        if needs.direction {
            if reference_velocity_m_s > 0.0 {
                for i in 0..L {
                    self.ext_max[i] = self.ext_max[i].max(e[i].abs());
                }
            } else if reference_velocity_m_s < 0.0 {
                for i in 0..L {
                    self.ret_max[i] = self.ret_max[i].max(e[i].abs());
                }
            }
        }
        if needs.settling {
            self.push_settling(time_s, position_m, &e);
        }
        if needs.disturbance {
            let tolerance = self.recovery_tolerance_m;
            for i in 0..L {
                let after = self.disturbance_time_s[i].is_some_and(|td| time_s >= td);
                let ae = e[i].abs();
                let peak = self.dist_peak[i].max(ae);
                self.dist_peak[i] = if after { peak } else { self.dist_peak[i] };
                self.recover.push(i, after, time_s, ae >= tolerance);
            }
        }
        if let (Some((start, end)), Some(f)) = (self.phase, self.shared.sinusoid_frequency_hz) {
            if time_s >= start && time_s < end {
                let (sn, cs) = libm::sincos(2.0 * PI * f * time_s);
                for i in 0..L {
                    self.dft_y[i].0 += position_m[i] * cs;
                    self.dft_y[i].1 -= position_m[i] * sn;
                }
                self.dft_r.0 += reference_m * cs;
                self.dft_r.1 -= reference_m * sn;
            }
        }
        if needs.reversal_roughness {
            self.roughness.push(k, reference_velocity_m_s, &de);
        }
        if needs.saturation {
            let (spool_position_m, spool_command_m) = valve;
            let stop = self.spool_stop_m;
            for i in 0..L {
                self.spool_at_stop[i] += u64::from(spool_position_m[i].abs() >= stop);
                self.spool_command_at_stop[i] += u64::from(spool_command_m[i].abs() >= stop);
                self.control_at_limit[i] += u64::from(control_at_limit[i]);
            }
        }
        self.prev = Some((time_s, e, *control));
    }

    /// The settling group of `MetricsAccumulator::push`: on `[t_start, t_d)`.
    #[inline(always)]
    fn push_settling(&mut self, time_s: f64, position_m: &[f64; L], e: &[f64; L]) {
        let cfg = &self.shared;
        for i in 0..L {
            let before_event = self.disturbance_time_s[i].is_none_or(|td| time_s < td);
            match cfg.step {
                Some((t0, r0, r1)) => {
                    let pushed = time_s >= t0 && before_event;
                    let h = r1 - r0;
                    let y = position_m[i];
                    let outside = (y - r1).abs() >= cfg.settling_fraction * h.abs();
                    self.settle.push(i, pushed, time_s, outside);
                    let dev = self.dev_max[i].max((y - r0) * h.signum());
                    self.dev_max[i] = if pushed { dev } else { self.dev_max[i] };
                }
                None => {
                    let outside = e[i].abs() >= cfg.tracking_band_m;
                    self.settle.push(i, before_event, time_s, outside);
                }
            }
        }
    }

    /// Lane `lane`'s accumulator, as [`MetricsAccumulator::push`] would have left it for its
    /// configuration `cfg` (the one given to [`Self::try_new`] for that lane).
    pub(crate) fn accumulator(&self, lane: usize, cfg: MetricsConfig) -> MetricsAccumulator {
        debug_assert_eq!(cfg.needs, self.needs);
        debug_assert_eq!(cfg.disturbance_time_s, self.disturbance_time_s[lane]);
        let mut acc = MetricsAccumulator::new(cfg);
        acc.n = self.n;
        acc.sum_e2 = self.sum_e2[lane];
        acc.max_e = self.max_e[lane];
        acc.iae = self.iae[lane];
        acc.ise = self.ise[lane];
        acc.itae = self.itae[lane];
        acc.effort2 = self.effort2[lane];
        acc.effort1 = self.effort1[lane];
        acc.tv_u = self.tv_u[lane];
        acc.crossings = self.crossings[lane];
        acc.last_sign_u = self.last_sign_u[lane];
        acc.ss_sum = self.ss_sum[lane];
        acc.ss_n = self.ss_n;
        acc.ext_max = self.ext_max[lane];
        acc.ret_max = self.ret_max[lane];
        acc.dft_y = self.dft_y[lane];
        acc.dft_r = self.dft_r;
        acc.roughness = self.roughness.lane(lane);
        acc.settle = self.settle.lane(lane);
        acc.dev_max = self.dev_max[lane];
        acc.dist_peak = self.dist_peak[lane];
        acc.recover = self.recover.lane(lane);
        acc.spool_at_stop = self.spool_at_stop[lane];
        acc.spool_command_at_stop = self.spool_command_at_stop[lane];
        acc.control_at_limit = self.control_at_limit[lane];
        acc
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::MetricsSample;
    use proptest::prelude::*;

    /// The spool stroke of the tests' valve (m).
    const STROKE_M: f64 = 1.5e-3;

    /// A small deterministic generator (xorshift64*), uniform in `[-1, 1)`.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let v = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
            (v >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    /// The optional groups of bit `0..9` of `mask` (`error_integrals` … `saturation`).
    fn needs_of(mask: u16) -> MetricNeeds {
        MetricNeeds {
            error_integrals: mask & 1 != 0,
            control: mask & 2 != 0,
            steady_state: mask & 4 != 0,
            direction: mask & 8 != 0,
            settling: mask & 16 != 0,
            disturbance: mask & 32 != 0,
            phase_lag: mask & 64 != 0,
            reversal_roughness: mask & 128 != 0,
            saturation: mask & 256 != 0,
        }
    }

    /// One sample at `t` into the lanes and into each lane's scalar accumulator: positions `y`,
    /// the reference's position and velocity, controls `u`; the spool commands are `u` in mm,
    /// the spool positions three quarters of it clipped to the stroke; `u` counts as clipped
    /// where `|u| > 2`.
    fn push_both<const L: usize>(
        lanes: &mut MetricLanes<L>,
        scalar: &mut [MetricsAccumulator; L],
        t: f64,
        y: &[f64; L],
        (r, rv): (f64, f64),
        u: &[f64; L],
    ) {
        let cmd: [f64; L] = core::array::from_fn(|i| 1e-3 * u[i]);
        let xv: [f64; L] = core::array::from_fn(|i| (0.75 * cmd[i]).clamp(-STROKE_M, STROKE_M));
        let limited: [bool; L] = core::array::from_fn(|i| u[i].abs() > 2.0);
        lanes.push(t, y, r, rv, u, (&xv, &cmd), &limited);
        for (i, acc) in scalar.iter_mut().enumerate() {
            acc.push(&MetricsSample {
                time_s: t,
                reference_m: r,
                reference_velocity_m_s: rv,
                position_m: y[i],
                control: u[i],
                spool_position_m: xv[i],
                spool_command_m: cmd[i],
                control_at_limit: limited[i],
            });
        }
    }

    /// Every lane's metrics equal a scalar accumulator's fed the same samples, bit for bit
    /// (`Debug` of `Metrics`: shortest round-trip digits, the sign of zero), for every subset of
    /// the optional groups, a tracking reference (with its phase-lag window) and a step, a load
    /// event at its own instant in each lane (none in one, one after the end), over samples
    /// with control outputs that are zero, NaN or change sign, reference velocities of both
    /// signs and zero (reversals close together and farther apart than the roughness window),
    /// NaN positions, errors that leave and re-enter the bands, and the steady-state window.
    #[test]
    fn lanes_equal_scalar_accumulators_for_every_subset_of_their_groups() {
        let (duration, dt) = (0.2, 1e-3);
        for step in [None, Some((0.02, 0.0, 0.01))] {
            for mask in 0..=511u16 {
                check(needs_of(mask), step, duration, dt);
            }
        }
    }

    fn check(needs: MetricNeeds, step: Option<(f64, f64, f64)>, duration: f64, dt: f64) {
        const L: usize = 5;
        let configs: [MetricsConfig; L] = core::array::from_fn(|i| {
            let mut cfg = MetricsConfig::new(duration, dt);
            cfg.needs = needs;
            cfg.step = step;
            // A sinusoid of two periods in the run (the phase lag), for the tracking reference.
            cfg.sinusoid_frequency_hz = step.is_none().then_some(10.0);
            cfg.phase_skip_s = 0.05;
            cfg.spool_stroke_m = Some(STROKE_M);
            // Load events at sample instants (the `>=` of the window), lane 1's before the
            // step (no settling sample: no overshoot), lane 3 without one, lane 4's after the
            // end (no disturbance sample).
            cfg.disturbance_time_s = match i {
                0 => Some(50.0 * dt),
                1 => Some(10.0 * dt),
                2 => Some(110.0 * dt),
                3 => None,
                _ => Some(duration + 1.0),
            };
            cfg
        });
        let mut lanes = MetricLanes::<L>::try_new(&configs).expect("supported");
        let mut scalar = configs.map(MetricsAccumulator::new);
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15 ^ u64::from(needs.settling));
        let samples = (duration / dt).round() as u64;
        for k in 0..=samples {
            let t = k as f64 * dt;
            let r = match step {
                Some((t0, r0, r1)) => {
                    if t < t0 {
                        r0
                    } else {
                        r1
                    }
                }
                None => 0.01 * (2.0 * PI * 10.0 * t).sin(),
            };
            // Reference velocities of both signs and zero: reversals every few samples in
            // the first half, then every 50 (more than twice the roughness window apart).
            let rv = if k < samples / 2 {
                match k % 7 {
                    0 => 0.0,
                    1..=3 => 0.2 * (20.0 * t).cos(),
                    _ => -0.1 * rng.next().abs(),
                }
            } else if k % 9 == 0 {
                0.0
            } else if (k / 50) % 2 == 0 {
                0.1
            } else {
                -0.1
            };
            let mut y = [0.0; L];
            let mut u = [0.0; L];
            for i in 0..L {
                // Errors below the bands (1e-4 m, 2 % of 1 cm) with bursts out of them.
                // Lane 4 never inside them (an offset of 2 mm).
                let burst = (k / 20 + i as u64).is_multiple_of(3);
                let scale = if burst { 1e-3 } else { 5e-5 };
                let offset = if i == 4 { 2e-3 } else { 0.0 };
                y[i] = r + offset + scale * rng.next();
                u[i] = match (k + i as u64) % 9 {
                    0 => 0.0,
                    1 => -0.0,
                    _ => 3.0 * rng.next(),
                };
            }
            if k == 37 {
                y[1] = f64::NAN;
                u[2] = f64::NAN;
            }
            if k == 50 {
                // A spike at lane 0's load event: in its disturbance window, not in its
                // settling window.
                y[0] += 5e-3;
            }
            push_both(&mut lanes, &mut scalar, t, &y, (r, rv), &u);
        }
        let (mut settled, mut recovered) = (0, 0);
        let cases = scalar[0].finish();
        if needs.phase_lag && step.is_none() {
            assert!(cases.phase_lag_deg.is_some());
        }
        if needs.reversal_roughness {
            assert!(cases.reversal_roughness_m_per_s.is_some_and(|r| r > 0.0));
        }
        if needs.saturation {
            let at_stop = cases.spool_at_stop_fraction.unwrap();
            let command = cases.spool_command_at_stop_fraction.unwrap();
            assert!(
                at_stop > 0.0 && at_stop < command && command < 1.0,
                "{at_stop} {command}"
            );
            assert!(cases.control_at_limit_fraction > 0.0 && cases.control_at_limit_fraction < 1.0);
        }
        for i in 0..L {
            let got = lanes.accumulator(i, configs[i]).finish();
            let want = scalar[i].finish();
            assert_eq!(
                format!("{got:?}"),
                format!("{want:?}"),
                "{needs:?}, step {step:?}, lane {i}"
            );
            // The cases are there.
            if needs.control && i != 2 {
                assert!(want.zero_crossings_per_s > 0.0 && want.effort_u2_s.is_finite());
            }
            settled += usize::from(want.settling_time_s.is_some());
            recovered += usize::from(want.recovery_time_s.is_some());
            if needs.disturbance {
                assert_eq!(want.disturbance_peak_error_m.is_some(), i < 3, "lane {i}");
            }
            if needs.settling && step.is_some() {
                assert_eq!(want.overshoot_percent.is_some(), i != 1, "lane {i}");
            }
        }
        if needs.settling {
            assert!(settled > 0 && settled < L, "{settled} of {L} lanes settled");
        }
        if needs.disturbance {
            assert!(
                recovered > 0 && recovered < L,
                "{recovered} of {L} lanes recovered"
            );
        }
    }

    /// A value of an error or a control: mostly small, with zeros of both signs and NaN.
    fn value() -> impl Strategy<Value = f64> {
        prop_oneof![
            8 => -2e-3..2e-3f64,
            2 => -5e-5..5e-5f64,
            1 => Just(0.0),
            1 => Just(-0.0),
            1 => Just(f64::NAN),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(96))]

        /// On random sample streams (errors and controls per lane, reference velocities with
        /// reversals and zeros), random subsets of the optional groups, a tracking reference
        /// with its phase window or a random step, and a random load event per lane (or none):
        /// every lane's metrics are its scalar accumulator's, bit for bit.
        #[test]
        fn lanes_equal_scalar_accumulators_on_random_streams(
            mask in 0u16..=511,
            step in prop::option::of((0.0..0.06f64, -0.01..0.01f64, -0.01..0.01f64)),
            events in prop::array::uniform4(prop::option::of(0u64..130)),
            stream in prop::collection::vec(
                (
                    prop_oneof![2 => Just(0.0), 5 => -0.3..0.3f64],
                    prop::array::uniform4((value(), value())),
                ),
                1..130,
            ),
        ) {
            const L: usize = 4;
            let dt = 1e-3;
            let duration = (stream.len() - 1) as f64 * dt;
            let needs = needs_of(mask);
            let configs: [MetricsConfig; L] = core::array::from_fn(|i| {
                let mut cfg = MetricsConfig::new(duration, dt);
                cfg.needs = needs;
                cfg.step = step;
                cfg.sinusoid_frequency_hz = step.is_none().then_some(50.0);
                cfg.reversal_window_s = 0.01;
                cfg.disturbance_time_s = events[i].map(|k| k as f64 * dt);
                cfg.spool_stroke_m = step.is_some().then_some(STROKE_M);
                cfg
            });
            let mut lanes = MetricLanes::<L>::try_new(&configs).expect("shared configuration");
            let mut scalar = configs.map(MetricsAccumulator::new);
            for (k, (rv, lanes_in)) in stream.iter().enumerate() {
                let t = k as f64 * dt;
                let r = match step {
                    Some((t0, r0, r1)) => if t < t0 { r0 } else { r1 },
                    None => 0.01 * (2.0 * PI * 50.0 * t).sin(),
                };
                let y: [f64; L] = core::array::from_fn(|i| r + lanes_in[i].0);
                let u: [f64; L] = core::array::from_fn(|i| 1e3 * lanes_in[i].1);
                push_both(&mut lanes, &mut scalar, t, &y, (r, *rv), &u);
            }
            for i in 0..L {
                let got = lanes.accumulator(i, configs[i]).finish();
                let want = scalar[i].finish();
                prop_assert_eq!(format!("{:?}", got), format!("{:?}", want), "lane {}", i);
            }
        }
    }

    /// What the lanes do not share leaves the batch to the records.
    #[test]
    fn differing_configurations_are_refused() {
        let cfg = MetricsConfig::new(1.0, 1e-3);
        assert!(MetricLanes::<4>::try_new(&[cfg, cfg]).is_some());
        let others = [
            MetricsConfig {
                duration_s: 2.0,
                ..cfg
            },
            MetricsConfig {
                tracking_band_m: 2e-4,
                ..cfg
            },
            MetricsConfig {
                settling_fraction: 0.05,
                ..cfg
            },
            MetricsConfig {
                step: Some((0.1, 0.0, 0.01)),
                ..cfg
            },
            MetricsConfig {
                needs: MetricNeeds::CORE,
                ..cfg
            },
            MetricsConfig {
                sinusoid_frequency_hz: Some(1.0),
                ..cfg
            },
            MetricsConfig {
                phase_skip_s: 0.5,
                ..cfg
            },
            MetricsConfig {
                reversal_window_s: 0.01,
                ..cfg
            },
            MetricsConfig {
                sample_period_s: 2e-3,
                ..cfg
            },
            MetricsConfig {
                spool_stroke_m: Some(STROKE_M),
                ..cfg
            },
        ];
        for other in others {
            assert!(
                MetricLanes::<4>::try_new(&[cfg, other]).is_none(),
                "{other:?}"
            );
        }
        // Each lane its own load event.
        let own = MetricsConfig {
            disturbance_time_s: Some(0.5),
            ..cfg
        };
        assert!(MetricLanes::<4>::try_new(&[cfg, own]).is_some());
    }
}
