//! Ctrl-C during a long call: the work runs on a thread of its own while the calling thread,
//! taking the GIL for a moment every 50 ms, asks Python for pending signals; on one (a
//! `KeyboardInterrupt` in a notebook or a terminal) the work is told to stop, and the signal's
//! exception is raised once it has.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use pyo3::prelude::*;

/// How often the calling thread asks Python for signals.
const POLL: Duration = Duration::from_millis(50);

/// Whether the work should stop, set when Python has a signal pending.
#[derive(Debug, Default)]
pub struct Interrupt {
    stop: AtomicBool,
}

impl Interrupt {
    /// `Err` once a signal asked the work to stop: the error the work returns to stop with.
    pub fn check(&self) -> anyhow::Result<()> {
        if self.stop.load(Ordering::Relaxed) {
            anyhow::bail!("interrupted");
        }
        Ok(())
    }

    /// Runs `work` (which calls [`check`](Self::check) as it goes) on a thread of its own,
    /// with the GIL released, and returns its result; a signal's exception (`KeyboardInterrupt`)
    /// instead where one arrived while it ran.
    pub fn run<T: Send>(&self, py: Python<'_>, work: impl FnOnce() -> T + Send) -> PyResult<T> {
        let mut signal: Option<PyErr> = None;
        let result = std::thread::scope(|scope| {
            let worker = scope.spawn(work);
            while !worker.is_finished() {
                py.detach(|| std::thread::park_timeout(POLL));
                if signal.is_none()
                    && let Err(e) = py.check_signals()
                {
                    self.stop.store(true, Ordering::Relaxed);
                    signal = Some(e);
                }
            }
            worker.join()
        });
        match (signal, result) {
            (Some(e), _) => Err(e),
            (None, Ok(value)) => Ok(value),
            (None, Err(panic)) => std::panic::resume_unwind(panic),
        }
    }
}
