//! One running process of an external method: started in a process group of its own, its
//! requests written and its answers read under one deadline, and the whole group killed when
//! it ends (a fault, a time-out, the end of the run, a panic that unwinds through it, or
//! [`end_all_processes`] on Ctrl-C).
//!
//! The pipes are served by threads of their own (a writer for stdin, a reader for stdout, a
//! logger for stderr), so no wait of the runner's is ever a blocking read or write: it waits on
//! a channel with the request's deadline, and checks every [`POLL`] whether the process has
//! exited. A process that exits while a child of its still holds its pipes therefore fails its
//! request at once instead of at the time-out, and the child dies with the group.

use std::collections::BTreeSet;
use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, TryRecvError, channel};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use super::Log;
use super::protocol::shown;

/// How often a wait checks whether the process has exited.
const POLL: Duration = Duration::from_millis(20);

/// How long output already written may take to arrive after the process has exited.
const EXIT_GRACE: Duration = Duration::from_millis(200);

/// The process groups of every external process alive in this program (their leaders' ids).
static LIVE_GROUPS: Mutex<BTreeSet<u32>> = Mutex::new(BTreeSet::new());

/// Kills every process group an external method started and that is still alive: for a
/// Ctrl-C or termination handler, or a panic hook. Safe to call at any time and more than once.
pub fn end_all_processes() {
    let groups = LIVE_GROUPS.lock().unwrap_or_else(PoisonError::into_inner);
    for &group in groups.iter() {
        kill_group(group);
    }
}

/// Sends SIGKILL to the process group `group` (gone already: nothing to do).
fn kill_group(group: u32) {
    #[cfg(unix)]
    if let Ok(pid) = i32::try_from(group) {
        use nix::sys::signal::{Signal, killpg};
        let _ = killpg(nix::unistd::Pid::from_raw(pid), Signal::SIGKILL);
    }
    #[cfg(not(unix))]
    let _ = group;
}

/// The idle processes of one external program (a method or a detector): a worker takes one (or
/// starts one where none is idle) for each request and gives it back after an answer; a process
/// that faulted is dropped instead, which kills its group.
#[derive(Default)]
pub(super) struct Pool {
    idle: Mutex<Vec<Process>>,
}

impl Pool {
    /// An idle process, or a new one from `start`.
    pub(super) fn take<E>(&self, start: impl FnOnce() -> Result<Process, E>) -> Result<Process, E> {
        let idle = self
            .idle
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .pop();
        idle.map_or_else(start, Ok)
    }

    /// Gives `process` back for the next request.
    pub(super) fn give(&self, process: Process) {
        self.idle
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .push(process);
    }
}

/// A running process of an external method.
pub(super) struct Process {
    child: Child,
    /// Its process group (its own id).
    group: u32,
    /// Requests to the writer thread (`None` once closed).
    requests: Option<Sender<Vec<u8>>>,
    /// The writer thread's outcome of each request.
    written: Receiver<std::io::Result<()>>,
    /// Lines of its stdout.
    lines: Receiver<std::io::Result<String>>,
    /// The trial of the last request it answered.
    last_trial: Option<usize>,
}

impl Drop for Process {
    fn drop(&mut self) {
        self.requests = None;
        kill_group(self.group);
        self.child.kill().ok();
        LIVE_GROUPS
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .remove(&self.group);
        self.child.wait().ok();
    }
}

impl Process {
    /// Starts `program` with `args` in `dir`, in a new process group, its stderr appended to
    /// `log` (or discarded).
    pub(super) fn start(
        program: &Path,
        args: &[String],
        dir: &Path,
        log: Option<Arc<Mutex<Log>>>,
    ) -> std::io::Result<Self> {
        let mut command = Command::new(program);
        command
            .args(args)
            .current_dir(dir)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(if log.is_some() {
                Stdio::piped()
            } else {
                Stdio::null()
            });
        #[cfg(unix)]
        std::os::unix::process::CommandExt::process_group(&mut command, 0);
        let mut child = command.spawn()?;
        let group = child.id();
        LIVE_GROUPS
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .insert(group);
        let (Some(mut stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
            kill_group(group);
            return Err(std::io::Error::other("no pipes to the process"));
        };
        let (send_line, lines) = channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                if send_line.send(line).is_err() {
                    break;
                }
            }
        });
        let (requests, to_write) = channel::<Vec<u8>>();
        let (send_written, written) = channel();
        std::thread::spawn(move || {
            for request in to_write {
                let outcome = stdin.write_all(&request).and_then(|()| stdin.flush());
                let failed = outcome.is_err();
                if send_written.send(outcome).is_err() || failed {
                    break;
                }
            }
        });
        if let (Some(mut stderr), Some(log)) = (child.stderr.take(), log) {
            std::thread::spawn(move || {
                let mut buf = [0u8; 8192];
                while let Ok(n) = stderr.read(&mut buf) {
                    if n == 0 {
                        break;
                    }
                    log.lock()
                        .unwrap_or_else(PoisonError::into_inner)
                        .append(&buf[..n]);
                }
            });
        }
        Ok(Self {
            child,
            group,
            requests: Some(requests),
            written,
            lines,
            last_trial: None,
        })
    }

    /// Writes `request` (one line) for trial `trial` and reads one line back, both within
    /// `timeout`. `Err` is a fault; the caller then drops the process, which kills its group.
    pub(super) fn exchange(
        &mut self,
        request: &[u8],
        trial: usize,
        timeout: Duration,
    ) -> Result<String, String> {
        let deadline = Instant::now() + timeout;
        let seconds = timeout.as_secs_f64();
        self.check_quiet()?;
        self.requests
            .as_ref()
            .and_then(|r| r.send(request.to_vec()).ok())
            .ok_or_else(|| self.exited("before its request was written"))?;
        match wait(&mut self.child, &self.written, deadline) {
            Waited::Got(Ok(())) => {}
            Waited::Got(Err(e)) => {
                return Err(format!(
                    "the process does not read its requests ({e}): {}",
                    self.exited("before reading its request")
                ));
            }
            Waited::TimedOut => {
                return Err(format!(
                    "the request could not be written within {seconds} s (timeout_s): the \
                     process does not read its stdin; the process was killed"
                ));
            }
            Waited::Exited(status) | Waited::Closed(status) => {
                return Err(exit_message(status, "before reading its request"));
            }
        }
        match wait(&mut self.child, &self.lines, deadline) {
            Waited::Got(Ok(line)) => {
                self.last_trial = Some(trial);
                Ok(line)
            }
            Waited::Got(Err(e)) => Err(format!("cannot read the response: {e}")),
            Waited::TimedOut => Err(format!(
                "no response within {seconds} s (timeout_s); the process was killed"
            )),
            Waited::Closed(status) => Err(exit_message(status, "without a response")),
            Waited::Exited(status) => Err(format!(
                "{}; a process it started still held its output open and was killed with its \
                 group",
                exit_message(status, "without a response")
            )),
        }
    }

    /// A fault when the process wrote anything since its last answer: a line with no request
    /// outstanding is never taken as the answer to the next one.
    fn check_quiet(&mut self) -> Result<(), String> {
        match self.lines.try_recv() {
            Err(TryRecvError::Empty) => Ok(()),
            Ok(Ok(line)) => Err(format!(
                "protocol fault: the process wrote a line while no request was outstanding \
                 ({}): {}; stdout must carry one answer per request and nothing else; the \
                 process was restarted",
                self.last_trial
                    .map_or("before its first request".into(), |t| format!(
                        "after its answer to trial {t}"
                    )),
                shown(&line)
            )),
            Ok(Err(e)) => Err(format!("cannot read the process's output: {e}")),
            Err(TryRecvError::Disconnected) => Err(self.exited("between requests")),
        }
    }

    /// Why the process cannot take a request: it exited (with its status where known).
    fn exited(&mut self, when: &str) -> String {
        let status = self.child.try_wait().ok().flatten();
        exit_message(status, when)
    }
}

/// Waits for a message on `channel` until `deadline`, checking every [`POLL`] that the
/// process `child` still runs.
fn wait<T>(child: &mut Child, channel: &Receiver<T>, deadline: Instant) -> Waited<T> {
    let mut exited_at: Option<(Instant, Option<ExitStatus>)> = None;
    loop {
        let now = Instant::now();
        if now >= deadline {
            return Waited::TimedOut;
        }
        match channel.recv_timeout(POLL.min(deadline - now)) {
            Ok(message) => return Waited::Got(message),
            Err(RecvTimeoutError::Disconnected) => {
                return Waited::Closed(child.wait().ok());
            }
            Err(RecvTimeoutError::Timeout) => {}
        }
        match exited_at {
            Some((at, status)) if at.elapsed() >= EXIT_GRACE => {
                return Waited::Exited(status);
            }
            Some(_) => {}
            None => {
                if let Ok(Some(status)) = child.try_wait() {
                    exited_at = Some((Instant::now(), Some(status)));
                }
            }
        }
    }
}

/// What a wait on a pipe's channel came to.
enum Waited<T> {
    /// The message.
    Got(T),
    /// The deadline passed.
    TimedOut,
    /// The pipe's thread ended (the pipe closed), and the process's status.
    Closed(Option<ExitStatus>),
    /// The process exited while the pipe stayed open (a child of it holds the pipe).
    Exited(Option<ExitStatus>),
}

/// "the process exited {when} ({status})".
fn exit_message(status: Option<ExitStatus>, when: &str) -> String {
    let status = status.map_or("status unknown".into(), |s| s.to_string());
    format!("the process exited {when} ({status})")
}
