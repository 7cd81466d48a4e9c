//! The instruction set the lane kernels run on, chosen once per process at run time.
//!
//! A lockstep batch ([`crate::batch`]) is branch-free `[f64; L]` arithmetic over the plant
//! lanes, the RK4 lanes, the laws' and the metrics' lane forms. The portable x86-64 build may
//! use SSE2 only (two `f64` per vector); a CPU with AVX2 holds four. So the function that runs
//! one whole batch is compiled twice, once for the portable baseline with
//! [`SimdPath::Portable`]'s lane count and once with the features of x86-64-v3 (AVX, AVX2, BMI1,
//! BMI2, F16C, FMA, LZCNT, MOVBE) and [`SimdPath::Avx2`]'s, with every kernel under it inlined
//! (`#[inline(always)]`), and [`run`] calls the one the process uses ([`simd_path`]).
//!
//! **Same results.** Rust never contracts a product and a sum into a fused multiply-add unless
//! the code asks for one (`mul_add`, which the kernels do not use), so enabling FMA only lets
//! the compiler use wider registers for the same operations in the same order: every path gives
//! the same bits, and every lane the bits of its run alone ([`crate::batch`]). A test runs
//! studies under each path the CPU has and compares the written files byte for byte.
//!
//! **Choosing a path.** [`simd_path`] is the best path this CPU has (AVX2 where it has every
//! feature above, else portable) unless the environment variable `VSCPID_SIMD` names one:
//!
//! | `VSCPID_SIMD` | path |
//! |---|---|
//! | unset, empty or `native` | the best this CPU has |
//! | `portable` | [`SimdPath::Portable`] |
//! | `avx2` | [`SimdPath::Avx2`]; a CPU without it is an error |
//!
//! [`requested_path`] reads the variable and says what is wrong with it (the CLI exits with that
//! message); [`simd_path`], which library calls use, cannot fail: on a value it refuses it
//! prints the message once to standard error and uses the best path this CPU has. AVX-512 is
//! not a path: on the AMD EPYC (Zen 4) of `docs/performance.md` a build for it ran the lanes
//! slower than the AVX2 build.
//!
//! This module is the only place in the workspace with `unsafe` code: calling a function
//! compiled with `#[target_feature]` is unsafe because it must not run on a CPU without those
//! features; each call says which check guarantees they are there.

use std::fmt;
use std::sync::OnceLock;

/// The environment variable that forces a [`SimdPath`] (see the module docs).
pub const SIMD_ENV: &str = "VSCPID_SIMD";

/// An instruction set the lane kernels are compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SimdPath {
    /// The build's baseline (SSE2 on x86-64, NEON on aarch64): 8 lanes per batch.
    Portable,
    /// The features of x86-64-v3 (AVX2, FMA, BMI1/2, ...): 16 lanes per batch.
    Avx2,
}

impl SimdPath {
    /// Every path, baseline first.
    pub const ALL: [SimdPath; 2] = [SimdPath::Portable, SimdPath::Avx2];

    /// The name `VSCPID_SIMD` takes and reports print (`portable`, `avx2`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Portable => "portable",
            Self::Avx2 => "avx2",
        }
    }

    /// The vector instructions of this path, for a benchmark's machine line.
    pub fn instructions(self) -> &'static str {
        match self {
            Self::Portable if cfg!(target_feature = "avx2") => "AVX2 (this build's baseline)",
            Self::Portable if cfg!(target_arch = "x86_64") => "SSE2 (portable x86-64)",
            Self::Portable if cfg!(target_arch = "aarch64") => "NEON (portable aarch64)",
            Self::Portable => "portable",
            Self::Avx2 => "AVX2 (x86-64-v3)",
        }
    }

    /// Runs per lockstep batch on this path. With AVX2, 16 lanes were faster than 8; with SSE2
    /// they were not (`docs/performance.md`). The results do not depend on it.
    pub fn lanes(self) -> usize {
        match self {
            Self::Portable => PORTABLE_LANES,
            Self::Avx2 => AVX2_LANES,
        }
    }

    /// `true` when this CPU can run the path.
    pub fn available(self) -> bool {
        match self {
            Self::Portable => true,
            Self::Avx2 => avx2_detected(),
        }
    }

    /// The path `name` denotes (`portable`, `avx2`, or `native`: the best this CPU has).
    ///
    /// # Errors
    /// Another name, or a path this CPU cannot run.
    pub fn parse(name: &str) -> Result<Self, SimdError> {
        let path = match name.trim().to_ascii_lowercase().as_str() {
            "" | "native" => return Ok(Self::best()),
            "portable" => Self::Portable,
            "avx2" => Self::Avx2,
            _ => return Err(SimdError::Unknown(name.to_string())),
        };
        if path.available() {
            Ok(path)
        } else {
            Err(SimdError::Unavailable(path))
        }
    }

    /// The fastest path this CPU can run.
    pub fn best() -> Self {
        if Self::Avx2.available() {
            Self::Avx2
        } else {
            Self::Portable
        }
    }
}

impl fmt::Display for SimdPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Lanes per batch on [`SimdPath::Portable`].
pub const PORTABLE_LANES: usize = 8;
/// Lanes per batch on [`SimdPath::Avx2`].
pub const AVX2_LANES: usize = 16;
/// The most lanes any path batches ([`crate::batch::LANES`]).
pub const MAX_LANES: usize = AVX2_LANES;

/// A `VSCPID_SIMD` value that cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SimdError {
    /// Not a path's name.
    #[error("{SIMD_ENV}={0:?} is not a path: use portable, avx2 or native")]
    Unknown(String),
    /// A path this CPU cannot run.
    #[error(
        "{SIMD_ENV}={0} but this CPU lacks its instructions (the best it has is {best}): use \
         portable or native",
        best = SimdPath::best()
    )]
    Unavailable(SimdPath),
}

/// The path `VSCPID_SIMD` asks for (the best this CPU has when it is unset).
///
/// # Errors
/// As [`SimdPath::parse`]; a value that is not Unicode is [`SimdError::Unknown`].
pub fn requested_path() -> Result<SimdPath, SimdError> {
    match std::env::var(SIMD_ENV) {
        Ok(v) => SimdPath::parse(&v),
        Err(std::env::VarError::NotPresent) => Ok(SimdPath::best()),
        Err(std::env::VarError::NotUnicode(v)) => {
            Err(SimdError::Unknown(v.to_string_lossy().into_owned()))
        }
    }
}

/// The path this process's batches use: [`requested_path`], read once; on a value it refuses,
/// a warning on standard error (once) and the best path this CPU has.
pub fn simd_path() -> SimdPath {
    static PATH: OnceLock<SimdPath> = OnceLock::new();
    *PATH.get_or_init(|| {
        requested_path().unwrap_or_else(|e| {
            let best = SimdPath::best();
            eprintln!("warning: {e}; using {best}");
            best
        })
    })
}

/// A computation over lanes whose count is a compile-time constant: [`run`] compiles it for each
/// [`SimdPath`] with that path's lane count.
///
/// Whatever `run_lanes` calls must be inlined into it (`#[inline(always)]`) to be compiled for
/// the path's instructions: a function left as a call runs the baseline's code.
pub trait LaneKernel {
    /// What the computation returns.
    type Output;
    /// The computation over `L` lanes (must be inlined: `#[inline(always)]`).
    fn run_lanes<const L: usize>(self) -> Self::Output;
}

/// Runs `kernel` on this process's path ([`simd_path`]).
pub fn run<K: LaneKernel>(kernel: K) -> K::Output {
    run_on(simd_path(), kernel)
}

/// Runs `kernel` on `path`; a path this CPU cannot run (see [`SimdPath::available`]) runs the
/// portable one, with the same results.
pub fn run_on<K: LaneKernel>(path: SimdPath, kernel: K) -> K::Output {
    match path {
        SimdPath::Avx2 if avx2_detected() => avx2::run(kernel),
        _ => kernel.run_lanes::<PORTABLE_LANES>(),
    }
}

/// `true` when the CPU has every feature `avx2::run_enabled` is compiled with.
fn avx2_detected() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        static DETECTED: OnceLock<bool> = OnceLock::new();
        *DETECTED.get_or_init(|| {
            use std::arch::is_x86_feature_detected as has;
            has!("avx")
                && has!("avx2")
                && has!("bmi1")
                && has!("bmi2")
                && has!("f16c")
                && has!("fma")
                && has!("lzcnt")
                && has!("movbe")
        })
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{avx2_detected, LaneKernel, AVX2_LANES};

    /// `kernel` compiled with the features of x86-64-v3.
    #[target_feature(enable = "avx,avx2,bmi1,bmi2,f16c,fma,lzcnt,movbe")]
    fn run_enabled<K: LaneKernel>(kernel: K) -> K::Output {
        kernel.run_lanes::<AVX2_LANES>()
    }

    /// `kernel` on the AVX2 path; only called once [`avx2_detected`] is `true`.
    #[inline(always)]
    pub(super) fn run<K: LaneKernel>(kernel: K) -> K::Output {
        debug_assert!(avx2_detected());
        // SAFETY: `run_on` calls this only after `avx2_detected()` returned `true`, i.e.
        // `is_x86_feature_detected!` found every feature `run_enabled` is compiled with (avx,
        // avx2, bmi1, bmi2, f16c, fma, lzcnt, movbe) on this CPU.
        unsafe { run_enabled(kernel) }
    }
}

#[cfg(not(target_arch = "x86_64"))]
mod avx2 {
    use super::{LaneKernel, PORTABLE_LANES};

    /// Never called: `avx2_detected` is `false` off x86-64.
    #[inline(always)]
    pub(super) fn run<K: LaneKernel>(kernel: K) -> K::Output {
        kernel.run_lanes::<PORTABLE_LANES>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Sum(Vec<f64>);

    impl LaneKernel for Sum {
        type Output = (usize, f64);
        #[inline(always)]
        fn run_lanes<const L: usize>(self) -> (usize, f64) {
            let mut acc = [0.0; L];
            for (i, v) in self.0.iter().enumerate() {
                acc[i % L] += v;
            }
            (L, acc.iter().sum())
        }
    }

    #[test]
    fn names_parse_back_and_unknown_names_are_refused() {
        for path in SimdPath::ALL.into_iter().filter(|p| p.available()) {
            assert_eq!(SimdPath::parse(path.name()), Ok(path));
        }
        assert_eq!(SimdPath::parse("native"), Ok(SimdPath::best()));
        assert_eq!(
            SimdPath::parse(" AVX2 ").is_ok(),
            SimdPath::Avx2.available()
        );
        let err = SimdPath::parse("avx512").unwrap_err();
        assert_eq!(err, SimdError::Unknown("avx512".into()));
        assert!(
            err.to_string().contains("portable, avx2 or native"),
            "{err}"
        );
        if !SimdPath::Avx2.available() {
            let err = SimdPath::parse("avx2").unwrap_err();
            assert_eq!(err, SimdError::Unavailable(SimdPath::Avx2));
        }
    }

    #[test]
    fn each_path_runs_its_own_lane_count() {
        let values: Vec<f64> = (0..100).map(f64::from).collect();
        let (lanes, sum) = run_on(SimdPath::Portable, Sum(values.clone()));
        assert_eq!((lanes, sum), (8, 4950.0));
        let (lanes, sum) = run_on(SimdPath::Avx2, Sum(values));
        let expected = if SimdPath::Avx2.available() { 16 } else { 8 };
        assert_eq!((lanes, sum), (expected, 4950.0));
    }
}
