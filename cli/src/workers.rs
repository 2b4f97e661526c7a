//! The run's worker threads, joined before the command returns.
//!
//! A dropped `rayon::ThreadPool` lets its threads wind down on their own, so they can still be
//! running their thread-local destructors (the sensor buffers, Mesa's per-thread state) while
//! `main` returns and the process runs its exit handlers. With lavapipe that race has aborted a
//! finished run with heap corruption. [`Workers`] spawns the threads itself and joins every one
//! of them on drop, so no worker outlives the command.

use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;

use anyhow::{Context, Result};

/// A rayon pool whose threads are joined, destructors and all, when it is dropped.
pub struct Workers {
    pool: Option<rayon::ThreadPool>,
    handles: Arc<Mutex<Vec<JoinHandle<()>>>>,
}

impl Workers {
    /// Starts `threads` workers (default: one per core).
    pub fn start(threads: Option<usize>) -> Result<Self> {
        let handles: Arc<Mutex<Vec<JoinHandle<()>>>> = Arc::default();
        let spawned = Arc::clone(&handles);
        let mut builder = rayon::ThreadPoolBuilder::new().spawn_handler(move |worker| {
            let mut thread = std::thread::Builder::new();
            if let Some(name) = worker.name() {
                thread = thread.name(name.to_owned());
            }
            if let Some(bytes) = worker.stack_size() {
                thread = thread.stack_size(bytes);
            }
            let handle = thread.spawn(move || worker.run())?;
            spawned
                .lock()
                .unwrap_or_else(PoisonError::into_inner)
                .push(handle);
            Ok(())
        });
        if let Some(n) = threads {
            builder = builder.num_threads(n);
        }
        let pool = builder.build().context("cannot start the worker threads")?;
        Ok(Self {
            pool: Some(pool),
            handles,
        })
    }

    /// The pool, to `install` work on.
    pub fn pool(&self) -> &rayon::ThreadPool {
        self.pool.as_ref().expect("only drop takes the pool out")
    }
}

impl Drop for Workers {
    fn drop(&mut self) {
        drop(self.pool.take());
        let handles =
            std::mem::take(&mut *self.handles.lock().unwrap_or_else(PoisonError::into_inner));
        for handle in handles {
            // A worker that panicked has already reported it; the run's result stands.
            let _ = handle.join();
        }
    }
}
