//! Ctrl-C during a long call: the work runs on a worker thread with the GIL released while the
//! calling thread checks Python's signals (`PyErr_CheckSignals`, which acts on the main thread
//! only) every [`POLL`]. A `KeyboardInterrupt` (or any exception a signal handler raises) sets
//! the flag the work observes through the library's own stop hooks
//! (`vscpid_sim::Observer::interrupted`, `vscpid_study::Evaluator::interrupted`, the cancel
//! flags of `vscpid_identify::identify_with_cancel` and `vscpid_tune::tune_with_cancel`); the
//! call waits for the work to stop (within one check interval of the simulator: 1024 samples,
//! one group of study runs, one model replay of an identification, one plant run of a
//! tuning), its temporaries removed by the output writer, and raises the exception.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use pyo3::prelude::*;

use crate::errors::runtime_error;

/// How often the calling thread checks for signals.
pub const POLL: Duration = Duration::from_millis(50);

/// Runs `work` (given the stop flag) on a worker thread, the GIL released, honouring Ctrl-C.
///
/// # Errors
/// The signal handler's exception (`KeyboardInterrupt`) once `work` has stopped; a
/// `RuntimeError` when `work` panicked.
pub fn run<T: Send>(py: Python<'_>, work: impl FnOnce(&AtomicBool) -> T + Send) -> PyResult<T> {
    let stop = AtomicBool::new(false);
    let mut raised: Option<PyErr> = None;
    let result = py.detach(|| {
        std::thread::scope(|scope| {
            let caller = std::thread::current();
            let stop = &stop;
            let handle = scope.spawn(move || {
                let out = work(stop);
                caller.unpark();
                out
            });
            while !handle.is_finished() {
                std::thread::park_timeout(POLL);
                if raised.is_none() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        raised = Some(e);
                        stop.store(true, Ordering::SeqCst);
                    }
                }
            }
            handle.join()
        })
    });
    if let Some(e) = raised {
        return Err(e);
    }
    result.map_err(|_| runtime_error("internal: the worker thread panicked"))
}

/// A `vscpid_sim` observer that asks the run to stop once `flag` is set.
pub struct StopObserver<'a>(pub &'a AtomicBool);

impl vscpid_sim::Observer for StopObserver<'_> {
    fn on_sample(&mut self, _: &vscpid_sim::SampleRecord) {}

    fn interrupted(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// A study evaluator that stops the study once `flag` is set.
pub struct StopEvaluator<'a, E> {
    /// The evaluator doing the work.
    pub inner: &'a E,
    /// The stop flag.
    pub flag: &'a AtomicBool,
}

impl<E: vscpid_study::Evaluator> vscpid_study::Evaluator for StopEvaluator<'_, E> {
    fn controllers(&self) -> Vec<String> {
        self.inner.controllers()
    }
    fn metrics(&self) -> Vec<String> {
        self.inner.metrics()
    }
    fn evaluate(
        &self,
        sample: &vscpid_study::Sample,
    ) -> Vec<vscpid_study::runs::ControllerOutcome> {
        self.inner.evaluate(sample)
    }
    fn evaluate_many(
        &self,
        samples: &[vscpid_study::Sample],
    ) -> Vec<Vec<vscpid_study::runs::ControllerOutcome>> {
        self.inner.evaluate_many(samples)
    }
    fn interrupted(&self) -> bool {
        self.flag.load(Ordering::Relaxed) || self.inner.interrupted()
    }
}
