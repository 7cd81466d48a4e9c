//! Chunked parallel execution.
//!
//! The runs of a shard are cut into chunks of [`CHUNK`] consecutive indices (a constant, not a
//! function of the thread count). Each chunk is evaluated in parallel on the study's own rayon
//! pool, collected *in index order*, and written before the next chunk starts: memory holds one
//! chunk of records whatever the number of runs, and the output bytes do not depend on the
//! number of threads. Within a chunk, groups of [`GROUP`] consecutive runs go to
//! [`Evaluator::evaluate_many`] together (a lockstep batch of the simulator).

use std::io::Write;

use rayon::prelude::*;

use crate::runs::{ControllerOutcome, RunRecord, RunsWriter};
use crate::sampling::{Sample, Sampler};
use crate::StudyError;

/// Runs per chunk.
pub const CHUNK: u64 = 256;

/// Simulates every controller of a study on one sample. Implemented by the vscpid-sim adapter
/// ([`crate::sim`]) and by test doubles.
pub trait Evaluator: Sync {
    /// Controller names, in column order.
    fn controllers(&self) -> Vec<String>;
    /// Metric names, in column order (smaller is better).
    fn metrics(&self) -> Vec<String>;
    /// One outcome per controller for `sample`. Must be a pure function of `sample`.
    fn evaluate(&self, sample: &Sample) -> Vec<ControllerOutcome>;
    /// [`Evaluator::evaluate`] of each of `samples`, in order; an implementation may compute
    /// them together (the simulator's evaluator runs them in lockstep batches), but the
    /// results must be those of `evaluate`, so that a study's output does not depend on how its
    /// runs are grouped.
    fn evaluate_many(&self, samples: &[Sample]) -> Vec<Vec<ControllerOutcome>> {
        samples.iter().map(|s| self.evaluate(s)).collect()
    }
    /// Whether the study should stop: checked before every group of [`GROUP`] runs, so a front
    /// end (Python's Ctrl-C) stops a study within one group's time; [`execute`] then returns
    /// [`StudyError::Interrupted`] and writes nothing more. Never, by default.
    fn interrupted(&self) -> bool {
        false
    }
}

/// Consecutive runs handed to [`Evaluator::evaluate_many`] at once (one lockstep batch).
pub const GROUP: usize = vscpid_sim::batch::LANES;

/// Evaluates runs `first..end` with `threads` worker threads (0 = rayon's default) and streams
/// the rows to `out`; `progress(done)` is called after every chunk with the number of runs done.
pub fn execute<E: Evaluator + ?Sized, W: Write>(
    sampler: &Sampler,
    evaluator: &E,
    (first, end): (u64, u64),
    threads: usize,
    out: &mut RunsWriter<W>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<(), StudyError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("vscpid-study-{i}"))
        .build()
        .map_err(|e| StudyError::Setup(format!("cannot start {threads} worker threads: {e}")))?;
    let mut start = first;
    while start < end {
        let stop = end.min(start.saturating_add(CHUNK));
        let indices: Vec<u64> = (start..stop).collect();
        let chunk: Vec<RunRecord> = pool.install(|| {
            indices
                .par_chunks(GROUP)
                .flat_map_iter(|group| {
                    if evaluator.interrupted() {
                        return Vec::new();
                    }
                    let samples: Vec<Sample> = group.iter().map(|&i| sampler.sample(i)).collect();
                    let outcomes = evaluator.evaluate_many(&samples);
                    samples
                        .into_iter()
                        .zip(outcomes)
                        .map(|(sample, outcomes)| RunRecord { sample, outcomes })
                        .collect::<Vec<_>>()
                })
                .collect()
        });
        if evaluator.interrupted() {
            return Err(StudyError::Interrupted);
        }
        for r in &chunk {
            out.write(r)?;
        }
        progress(stop - first);
        start = stop;
    }
    Ok(())
}
