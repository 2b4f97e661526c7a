//! What a command says while it works: stdout that a closed pipe cannot crash, and progress
//! that is a bar on a terminal and a heartbeat line in a log.

use std::io::{IsTerminal, Write};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};

/// Set once stdout refused a write (`handeye run ... | head` closed the pipe): the reader has
/// gone, so nothing more is printed, and the command still writes its files and exits with its
/// own code.
static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// Writes `args` to stdout unless it is closed; a failed write closes it for the rest of the
/// run instead of panicking as `print!` does.
pub fn write_stdout(args: std::fmt::Arguments<'_>) {
    if STDOUT_CLOSED.load(Ordering::Relaxed) {
        return;
    }
    let mut out = std::io::stdout().lock();
    if out.write_fmt(args).and_then(|()| out.flush()).is_err() {
        STDOUT_CLOSED.store(true, Ordering::Relaxed);
    }
}

/// `print!` to stdout that survives a closed pipe (see [`write_stdout`]).
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::console::write_stdout(format_args!($($arg)*))
    };
}

/// `println!` to stdout that survives a closed pipe (see [`write_stdout`]).
macro_rules! outln {
    () => {
        $crate::console::write_stdout(format_args!("\n"))
    };
    ($($arg:tt)*) => {
        $crate::console::write_stdout(format_args!("{}\n", format_args!($($arg)*)))
    };
}

pub(crate) use {out, outln};

/// How often a log (stderr that is not a terminal) gets a progress line.
const HEARTBEAT: Duration = Duration::from_secs(5);

/// Progress of a long command: an indicatif bar on a terminal; on anything else (a CI log, a
/// batch job's output file) a line `label: done/total unit, N s` every few seconds.
pub struct Progress {
    bar: ProgressBar,
    label: String,
    unit: &'static str,
    started: Instant,
    /// When the last heartbeat line was written; `None` on a terminal.
    last_beat: Option<Mutex<Instant>>,
}

impl Progress {
    /// A progress display for `total` `unit`s of work named `label`.
    pub fn new(label: String, total: u64, unit: &'static str) -> Result<Self> {
        let terminal = std::io::stderr().is_terminal();
        let bar = if terminal {
            ProgressBar::new(total)
        } else {
            ProgressBar::hidden()
        };
        bar.set_length(total);
        bar.set_style(
            ProgressStyle::with_template(&format!(
                "{{msg}} [{{bar:40}}] {{pos}}/{{len}} {unit} ({{eta}} left)"
            ))
            .context("progress bar template")?
            .progress_chars("=> "),
        );
        bar.set_message(label.clone());
        let now = Instant::now();
        Ok(Self {
            bar,
            label,
            unit,
            started: now,
            last_beat: (!terminal).then(|| Mutex::new(now)),
        })
    }

    /// `done` of `total` units finished.
    pub fn set(&self, done: u64, total: u64) {
        self.bar.set_length(total);
        self.bar.set_position(done);
        self.beat();
    }

    /// One more unit finished.
    pub fn inc(&self) {
        self.bar.inc(1);
        self.beat();
    }

    /// Clears the bar; a log gets the final count.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
        if self.last_beat.is_some() {
            self.line();
        }
    }

    fn beat(&self) {
        let Some(last) = &self.last_beat else {
            return;
        };
        let Ok(mut last) = last.lock() else {
            return;
        };
        if last.elapsed() >= HEARTBEAT {
            *last = Instant::now();
            self.line();
        }
    }

    fn line(&self) {
        eprintln!(
            "{}: {}/{} {}, {:.0} s",
            self.label,
            self.bar.position(),
            self.bar.length().unwrap_or(0),
            self.unit,
            self.started.elapsed().as_secs_f64()
        );
    }
}
