//! `vscpid bench`: how fast the simulator runs on this machine, as a Markdown table to paste
//! into an issue; `--cost-model` adds how the time grows with simulated duration, sample rate,
//! RK4 substeps and model fidelity; `--scenario FILE` times one scenario file (used by
//! `bench/compare_scipy.py` and `bench/compare.py`), alone and as 8 copies in a lockstep batch
//! (`vscpid_sim::batch`). The default output also compares scalar and batched per-run times of
//! both models, with the batch's plant side alone (`vscpid_bench::PlantSide`) and the divider's
//! floor (`vscpid_bench::divider`): what part of a batch its per-sample work takes.
//!
//! Figures are, where Linux provides it, the thread's CPU time (`/proc/thread-self/schedstat`:
//! time spent descheduled on a loaded machine is not counted) averaged over batches of at least
//! 0.25 s; elsewhere, or with `--wall`, the best wall time of `--repeats` runs. They are measurements to read, never asserted by a
//! test; the criterion suite in
//! `crates/vscpid-bench` gives the same figures with confidence intervals (see
//! `docs/performance.md`).

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context as _, Result};
use vscpid_bench::divider::{divisions, square_roots, DIVIDER_LANES};
use vscpid_bench::{dynamic_vscpid, signal_cycle, study_plants, Held, PlantSides};
use vscpid_ode::rk4_step;
use vscpid_plant::{
    PaperModel, PaperParams, Plant, PlantInput, TwoChamberModel, TwoChamberParams, TwoChamberSpec,
};
use vscpid_sim::batch::{lockstep_unsupported, run_classified_prepared, run_lockstep, LANES};
use vscpid_sim::scenario::PlantModelKind;
use vscpid_sim::{builtin, run_scenario, MetricNeeds, PreparedScenario, Scenario};

use super::common::load_scenario;
use super::Context;

/// The long help of `vscpid bench`.
pub const LONG_ABOUT: &str =
    "Measure the simulator on this machine and print a Markdown table: for \
each plant model at the default sample rate, simulated seconds per second, nanoseconds \
per controller update and per RK4 substep, with the machine it ran on. Takes about 8 seconds. \
Times are the thread's CPU time where Linux provides it (so a loaded machine does not inflate \
them), averaged over at least 0.25 s per figure; else, or with --wall, the best wall time of \
--repeats runs.\n\n\
--cost-model adds three points each of simulated duration, sample rate, RK4 substeps and model \
fidelity, and the fitted cost per sample and per substep.\n\n\
A second table gives the per-run time of study runs (one plant per lane × the controllers), one \
by one and in lockstep batches (16 lanes on the AVX2 path, 8 on the portable one: the machine \
line names the path, VSCPID_SIMD=portable|avx2|native forces one), the batches' plant side alone \
(replayed from the recorded runs) and the divider's floor of that plant side, each the least of \
--repeats interleaved rounds.\n\n\
--scenario FILE times every controller of a scenario file instead, alone and batched (--json \
for one JSON line).";

/// Arguments of `vscpid bench`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Also measure the cost model (duration, sample rate, substeps, fidelity).
    #[arg(long)]
    pub cost_model: bool,
    /// Time the runs of this scenario file (or built-in name) instead of the default table.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Repeats per measurement; the best is reported.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub repeats: u32,
    /// With --scenario: print one JSON line (`best_run_s`, `samples`, ...) instead of Markdown.
    #[arg(long, requires = "scenario")]
    pub json: bool,
    /// Measure wall time even where the thread's CPU time is available (the default clock,
    /// which does not count time spent descheduled on a loaded machine).
    #[arg(long)]
    pub wall: bool,
}

/// Runs the command.
pub fn execute(_ctx: &Context, args: &Args) -> Result<()> {
    let repeats = args.repeats as usize;
    let clock = Clock::select(args.wall);
    CLOCK.with(|c| c.set(clock));
    if let Some(path) = &args.scenario {
        let scenario = load_scenario(path)?;
        return time_scenario(&scenario, repeats, args.json);
    }
    println!("{}", machine_info());
    println!();
    println!("{}", default_table(repeats)?);
    println!();
    println!("{}", batched_table(repeats)?);
    if args.cost_model {
        println!();
        println!("{}", cost_model(repeats)?);
    }
    Ok(())
}

/// The machine: CPU model, logical cores, OS kernel, rustc, build profile.
fn machine_info() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let kernel = std::fs::read_to_string("/proc/sys/kernel/osrelease")
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| std::env::consts::OS.into());
    let rustc = std::process::Command::new("rustc")
        .arg("--version")
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "rustc not found".into());
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "unknown".into());
    let profile = if cfg!(debug_assertions) {
        "debug (figures are meaningless: use `cargo run --release`)"
    } else {
        "release"
    };
    let path = vscpid_sim::simd::simd_path();
    let forced = match std::env::var(vscpid_sim::simd::SIMD_ENV) {
        Ok(v) if !v.trim().is_empty() => format!("{}={v}", vscpid_sim::simd::SIMD_ENV),
        _ => "the best this CPU has".into(),
    };
    format!(
        "**Machine:** {cpu}, {cores} logical cores, {} kernel {kernel}, load average {load}; \
         {rustc} (PATH); vscpid {} {profile} build; SIMD path {path} ({}, {} lanes per batch; \
         {forced}); clock: {}",
        std::env::consts::OS,
        env!("CARGO_PKG_VERSION"),
        path.instructions(),
        path.lanes(),
        CLOCK.with(|c| c.get()).name(),
    )
}

/// The thread's CPU time (s) from `/proc/thread-self/schedstat` (Linux; nanoseconds on CPU),
/// `None` where unavailable.
fn thread_cpu_s() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns as f64 * 1e-9)
}

/// Which clock [`best_of`] uses: thread CPU time where available (robust on a loaded, shared
/// machine: time spent descheduled is not counted), else wall time; `--wall` forces wall time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Clock {
    /// `/proc/thread-self/schedstat`.
    ThreadCpu,
    /// `std::time::Instant`.
    Wall,
}

impl Clock {
    fn select(force_wall: bool) -> Self {
        if !force_wall && thread_cpu_s().is_some() {
            Clock::ThreadCpu
        } else {
            Clock::Wall
        }
    }
    fn name(self) -> &'static str {
        match self {
            Clock::ThreadCpu => "thread CPU time",
            Clock::Wall => "wall time",
        }
    }
}

thread_local! {
    static CLOCK: std::cell::Cell<Clock> = const { std::cell::Cell::new(Clock::Wall) };
}

/// CPU time (s) accumulated per measurement with the CPU clock: the kernel updates a thread's
/// run time at scheduler ticks (4 ms here), so one short call cannot be timed by it; the mean
/// over calls totalling at least this much is accurate to about 2 %.
const MIN_CPU_BATCH_S: f64 = 0.25;

/// Time (s) of one call of `f` on the selected [`Clock`], and its last result: with wall time
/// the best of `repeats` calls; with thread CPU time the mean over at least `repeats` calls and
/// at least [`MIN_CPU_BATCH_S`] of CPU.
fn best_of<R>(repeats: usize, mut f: impl FnMut() -> Result<R>) -> Result<(f64, R)> {
    let clock = CLOCK.with(|c| c.get());
    let mut last = None;
    if let (Clock::ThreadCpu, Some(c0)) = (clock, thread_cpu_s()) {
        let mut n = 0usize;
        loop {
            last = Some(f()?);
            n += 1;
            let spent = thread_cpu_s().unwrap_or(c0) - c0;
            if n >= repeats.max(1) && spent >= MIN_CPU_BATCH_S {
                return Ok((spent / n as f64, last.expect("at least one call")));
            }
        }
    }
    let mut best = f64::INFINITY;
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        last = Some(f()?);
        best = best.min(t.elapsed().as_secs_f64());
    }
    Ok((best, last.expect("at least one repeat")))
}

/// Best wall time (s) of one run of controller 0 of `s`, and its sample count.
fn time_run(s: &Scenario, repeats: usize) -> Result<(f64, u64)> {
    let (t, summary) = best_of(repeats, || {
        run_scenario(s, 0, &mut []).with_context(|| format!("running {}", s.name))
    })?;
    Ok((t, summary.stats.samples))
}

/// `--scenario`: every controller of a file, sequentially; best total over `repeats`.
fn time_scenario(s: &Scenario, repeats: usize, json: bool) -> Result<()> {
    let (best, samples) = best_of(repeats, || {
        let mut samples = 0;
        for i in 0..s.controllers.len() {
            samples += run_scenario(s, i, &mut [])
                .with_context(|| format!("running {} controller {i}", s.name))?
                .stats
                .samples;
        }
        Ok(samples)
    })?;
    let simulated = s.duration_s * s.controllers.len() as f64;
    // The same runs as LANES copies in lockstep (what a study of this scenario does), per copy.
    let prepared = PreparedScenario::new(s)?;
    let copies = vec![prepared; LANES];
    let (batched, _) = best_of(repeats, || time_batched(&copies))?;
    let batched = batched / LANES as f64;
    let batched_json = match lockstep_unsupported(&copies[0]) {
        None => format!("{batched}"),
        Some(_) => "null".into(),
    };
    if json {
        println!(
            "{{\"scenario\":{:?},\"controllers\":{},\"repeats\":{repeats},\"best_run_s\":{best},\
             \"batched_run_s\":{batched_json},\"lanes\":{},\"simd_path\":\"{}\",\
             \"samples\":{samples},\"simulated_s\":{simulated},\"clock\":{:?}}}",
            s.name,
            s.controllers.len(),
            vscpid_sim::simd::simd_path().lanes(),
            vscpid_sim::simd::simd_path(),
            CLOCK.with(|c| c.get()).name()
        );
    } else {
        println!("{}", machine_info());
        println!();
        println!("| scenario | controllers | samples | best time (ms) | simulated s per s |");
        println!("|---|---:|---:|---:|---:|");
        println!(
            "| {} | {} | {samples} | {:.3} | {:.0} |",
            s.name,
            s.controllers.len(),
            best * 1e3,
            simulated / best
        );
    }
    Ok(())
}

/// Runs every controller of `lanes` in lockstep batches ([`run_lockstep`]), core metrics and
/// outcome.
fn time_batched(lanes: &[PreparedScenario]) -> Result<()> {
    let count = lanes.first().map_or(0, PreparedScenario::controller_count);
    for ci in 0..count {
        let list: Vec<(&PreparedScenario, usize)> = lanes.iter().map(|p| (p, ci)).collect();
        for r in run_lockstep(&list, MetricNeeds::CORE) {
            // A run that fails (leaves its bound) is a result, timed like any other.
            black_box(r?);
        }
    }
    Ok(())
}

/// The same runs one by one on the scalar path ([`run_classified_prepared`]).
fn time_scalar(lanes: &[PreparedScenario]) -> Result<()> {
    for p in lanes {
        for ci in 0..p.controller_count() {
            black_box(run_classified_prepared(p, ci, MetricNeeds::CORE)?);
        }
    }
    Ok(())
}

/// Scalar against lockstep-batched per-run times for both models: `paper-dynamic` (1 s, every
/// controller) with `LANES` different plants ([`study_plants`]), as in a study; then the
/// batch's plant side alone ([`PlantSides`]: the same states, replayed without sensing, law,
/// metrics), the rest (the per-sample part), and the divider's floor of the plant side
/// ([`DividerOps`](vscpid_bench::divider::DividerOps)).
fn batched_table(repeats: usize) -> Result<String> {
    let rounds = 20_000;
    let per_op = |t: f64| t / (rounds * DIVIDER_LANES) as f64;
    let (division_s, _) = best_of(repeats, || Ok(divisions(rounds)))?;
    let (root_s, _) = best_of(repeats, || Ok(square_roots(rounds)))?;
    let (division_s, root_s) = (per_op(division_s), per_op(root_s));
    let mut out = format!(
        "Study throughput: `paper-dynamic`, 1 s simulated, its {} controllers × {LANES} plants \
         (mass, bulk modulus varied), core metrics and outcome, one thread; {}. Batched: \
         {} runs in lockstep (`vscpid_sim::batch`, SIMD path {}). Plant side alone: the same \
         plants' spool hold, RK4 lanes and kinematics (what the batch reads of the outputs) in \
         batches of {LANES}, compiled for the same path, replayed \
         from the recorded runs (the same states, no sensing, law, metrics, load); per-sample \
         part: batched minus plant side (negative when the replay, compiled apart, is slower \
         than the batch's own plant side: the per-sample part is then too small to see). Divider \
         floor: the right-hand sides' divisions and square roots at {:.2} ns and {:.2} ns per \
         lane ({DIVIDER_LANES} independent lanes).\n\n",
        builtin("paper-dynamic")?.controllers.len(),
        CLOCK.with(|c| c.get()).name(),
        vscpid_sim::simd::simd_path().lanes(),
        vscpid_sim::simd::simd_path(),
        division_s * 1e9,
        root_s * 1e9,
    );
    out.push_str(
        "| model | scalar ms / run | batched ms / run | speed-up | plant side alone ms / run \
         | per-sample part ms / run | divider floor ms / run |\n\
         |---|---:|---:|---:|---:|---:|---:|\n",
    );
    for model in [PlantModelKind::Paper, PlantModelKind::Twochamber] {
        let lanes = study_plants(model, 1.0)?;
        let runs = (LANES * lanes[0].controller_count()) as f64;
        let name = match model {
            PlantModelKind::Twochamber => "two-chamber",
            _ => "paper (eq. 3)",
        };
        if let Some(why) = lockstep_unsupported(&lanes[0]) {
            let (scalar, _) = best_of(repeats, || time_scalar(&lanes))?;
            out.push_str(&format!(
                "| {name} | {:.3} | – ({why}; a study runs it on the scalar path) | – | – | – | – |\n",
                scalar / runs * 1e3
            ));
            continue;
        }
        let mut sides = PlantSides::record(&lanes).map_err(anyhow::Error::msg)?;
        // Interleaved, the least of each over `repeats` rounds: the three figures are taken in
        // the same minutes, and the difference of two is not one slow moment of the machine.
        let (mut scalar, mut batched, mut plant_side) =
            (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        for _ in 0..repeats {
            scalar = scalar.min(best_of(1, || time_scalar(&lanes))?.0);
            batched = batched.min(best_of(1, || time_batched(&lanes))?.0);
            plant_side = plant_side.min(best_of(1, || Ok(sides.replay()?))?.0);
        }
        let config = lanes[0].run_config();
        let rhs = (config.last_sample() as usize * config.substeps * 4) as f64;
        let floor = sides.divider_ops().floor_s(rhs, division_s, root_s);
        let ms = |t: f64| t / runs * 1e3;
        out.push_str(&format!(
            "| {name} | {:.3} | {:.3} | {:.2}× | {:.3} | {:.3} | {:.3} |\n",
            ms(scalar),
            ms(batched),
            scalar / batched,
            ms(plant_side),
            ms(batched - plant_side),
            floor * 1e3,
        ));
    }
    Ok(out)
}

/// Nanoseconds per update of controller `index` of `s`, as the runner calls it (boxed, `dyn`).
fn ns_per_update(s: &Scenario, index: usize, repeats: usize) -> Result<f64> {
    const N: usize = 200_000;
    let mut law = s.build_controller(index)?;
    let sig = signal_cycle::<f64>();
    let dt = 1.0 / s.sample.rate_hz;
    let (t, _) = best_of(repeats, || {
        let mut acc = 0.0;
        for k in 0..N {
            acc += law.update(black_box(&sig[k & 63]), black_box(dt)).u;
        }
        Ok(black_box(acc))
    })?;
    Ok(t / N as f64 * 1e9)
}

/// Nanoseconds per RK4 substep (4 right-hand sides) of `plant` at step `h`, from rest, with the
/// spool command alternating in sign so that both flow directions are exercised.
fn ns_per_rk4<P: Plant<N>, const N: usize>(plant: &P, h: f64, repeats: usize) -> Result<f64> {
    const STEPS: usize = 100_000;
    let x0 = plant.rest_state(0.0, 0.0);
    let (t, _) = best_of(repeats, || {
        let mut x = x0;
        for k in 0..STEPS {
            if k % 100 == 0 {
                x = x0;
            }
            let u = if k & 1 == 0 { 2.0e-4 } else { -2.0e-4 };
            let sys = Held {
                plant,
                input: PlantInput {
                    spool_command_m: u,
                    ..PlantInput::default()
                },
            };
            rk4_step(&sys, black_box(k as f64 * h), black_box(h), &mut x);
        }
        Ok(black_box(x))
    })?;
    Ok(t / STEPS as f64 * 1e9)
}

fn paper_plant(s: &Scenario) -> Result<PaperModel> {
    Ok(PaperModel::new(PaperParams::try_new(s.plant.paper_spec())?))
}

fn two_chamber_plant(spec: TwoChamberSpec) -> Result<TwoChamberModel> {
    Ok(TwoChamberModel::new(TwoChamberParams::try_new(spec)?))
}

/// The default table: both models at the default rate and substeps.
fn default_table(repeats: usize) -> Result<String> {
    let duration = 1.0;
    let mut out = String::new();
    let base = builtin("paper-dynamic")?;
    let rate = base.sample.rate_hz;
    let substeps = base.sample.substeps;
    let h = 1.0 / rate / substeps as f64;
    out.push_str(&format!(
        "Closed loop `paper-dynamic` (VSCPID, u in mm), {rate:.0} Hz, {substeps} RK4 substeps \
         ({:.1} µs), {duration} s simulated; {}.\n\n",
        h * 1e6,
        CLOCK.with(|c| c.get()).name()
    ));
    out.push_str(
        "| model | states | simulated s per s | µs / sample | ns / RK4 substep | ns / update (PID, VSPID, VSCPID) |\n",
    );
    out.push_str("|---|---:|---:|---:|---:|---|\n");
    for (model, states) in [(PlantModelKind::Paper, 3), (PlantModelKind::Twochamber, 6)] {
        let s = dynamic_vscpid(model, duration);
        let (wall, samples) = time_run(&s, repeats)?;
        let rk4 = match model {
            PlantModelKind::Twochamber => {
                ns_per_rk4(&two_chamber_plant(s.plant.twochamber)?, h, repeats)?
            }
            _ => ns_per_rk4(&paper_plant(&s)?, h, repeats)?,
        };
        let full = builtin("paper-dynamic")?;
        let mut updates = Vec::new();
        for i in 0..full.controllers.len() {
            updates.push(format!("{:.1}", ns_per_update(&full, i, repeats)?));
        }
        let name = match model {
            PlantModelKind::Twochamber => "two-chamber",
            _ => "paper (eq. 3)",
        };
        out.push_str(&format!(
            "| {name} | {states} | {:.0} | {:.2} | {rk4:.1} | {} |\n",
            s.duration_s / wall,
            wall / samples as f64 * 1e6,
            updates.join(", ")
        ));
    }
    Ok(out)
}

/// One cost-model point: wall ms of a VSCPID `paper-dynamic` run.
struct Point {
    label: String,
    samples: u64,
    substeps: usize,
    simulated_s: f64,
    wall_s: f64,
}

/// The cost model: three points each of duration, rate, substeps and fidelity.
fn cost_model(repeats: usize) -> Result<String> {
    let run = |label: String, s: &Scenario| -> Result<Point> {
        let (wall_s, samples) = time_run(s, repeats)?;
        Ok(Point {
            label,
            samples,
            substeps: s.sample.substeps,
            simulated_s: samples.saturating_sub(1) as f64 / s.sample.rate_hz,
            wall_s,
        })
    };
    let base = dynamic_vscpid(PlantModelKind::Paper, 1.0);
    let mut groups: Vec<(&str, Vec<Point>)> = Vec::new();

    let mut g = Vec::new();
    for d in [0.5, 1.0, 2.0] {
        let s = Scenario {
            duration_s: d,
            ..base.clone()
        };
        g.push(run(format!("{d} s"), &s)?);
    }
    groups.push(("simulated duration (10 kHz, 4 substeps, paper model)", g));

    let mut g = Vec::new();
    for r in [5_000.0, 10_000.0, 20_000.0] {
        let mut s = base.clone();
        s.sample.rate_hz = r;
        g.push(run(format!("{:.0} kHz", r / 1e3), &s)?);
    }
    groups.push(("sample rate (1 s, 4 substeps, paper model)", g));

    let mut g = Vec::new();
    for n in [2, 4, 8] {
        let mut s = base.clone();
        s.sample.substeps = n;
        g.push(run(format!("{n} substeps"), &s)?);
    }
    groups.push(("RK4 substeps per sample (1 s, 10 kHz, paper model)", g));

    let mut g = Vec::new();
    g.push(run("paper, 3 states".into(), &base)?);
    let mut s = dynamic_vscpid(PlantModelKind::Twochamber, 1.0);
    s.plant.twochamber = TwoChamberSpec::all_effects_off();
    g.push(run("two-chamber, effects off, 6 states".into(), &s)?);
    let s = dynamic_vscpid(PlantModelKind::Twochamber, 1.0);
    g.push(run("two-chamber, all effects, 6 states".into(), &s)?);
    groups.push(("model fidelity (1 s, 10 kHz, 4 substeps)", g));

    let mut out = String::from(
        "Cost model: `paper-dynamic`, VSCPID, one time per point. Expect \
         `time ≈ samples × (c_sample + substeps × c_rk4(model))`.\n\n",
    );
    out.push_str(
        "| varied | point | samples | RK4 steps | time (ms) | ns / sample | simulated s per s |\n",
    );
    out.push_str("|---|---|---:|---:|---:|---:|---:|\n");
    for (what, points) in &groups {
        for p in points {
            let steps = p.samples.saturating_sub(1) * p.substeps as u64;
            out.push_str(&format!(
                "| {what} | {} | {} | {steps} | {:.2} | {:.0} | {:.0} |\n",
                p.label,
                p.samples,
                p.wall_s * 1e3,
                p.wall_s / p.samples as f64 * 1e9,
                p.simulated_s / p.wall_s
            ));
        }
    }
    // Least-squares fit of ns/sample = c_sample + substeps × c_rk4 over the substeps points.
    let sub = &groups[2].1;
    let xs: Vec<f64> = sub.iter().map(|p| p.substeps as f64).collect();
    let ys: Vec<f64> = sub
        .iter()
        .map(|p| p.wall_s / p.samples as f64 * 1e9)
        .collect();
    let n = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxx: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    out.push_str(&format!(
        "\nFit over the substeps points (paper model): c_rk4 ≈ {slope:.0} ns per RK4 substep in \
         the loop, c_sample ≈ {intercept:.0} ns per sample (controller, reference, load, \
         outputs, metrics).\n"
    ));
    Ok(out)
}
