//! What the process sets up before any command runs and undoes after: a private runtime folder
//! for Mesa where none is valid, and the end of every external method's processes on Ctrl-C,
//! SIGTERM, SIGHUP or a panic.

use std::path::{Path, PathBuf};

/// External methods run in process groups of their own, so the terminal's Ctrl-C reaches
/// only handeye: on Ctrl-C (or SIGTERM, SIGHUP) this kills every group and leaves with exit
/// code 130; a panic kills them too, so the trials still running fail at once instead of
/// waiting for their time-outs.
pub fn end_external_methods_with_the_run() {
    use handeye_scenarios::external::end_all_processes;
    let handler = ctrlc::set_handler(|| {
        end_all_processes();
        eprintln!("\ninterrupted: every external method's processes were killed");
        std::process::exit(130);
    });
    if let Err(e) = handler {
        eprintln!("warning: no Ctrl-C handler ({e}); an interrupted run may leave processes");
    }
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        default_hook(info);
        end_all_processes();
    }));
}

/// Mesa's Vulkan drivers print `error: XDG_RUNTIME_DIR is invalid or not set` whenever the
/// variable is missing (a container, a CI job, `sudo`), though offscreen rendering needs no
/// window system. Where it is unset or not a folder, this points it at a private folder made
/// for this process (removed at exit), which it returns.
#[allow(unsafe_code)]
pub fn private_runtime_dir() -> Option<PathBuf> {
    let valid = std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| Path::new(&d).is_dir());
    if valid {
        return None;
    }
    let dir = std::env::temp_dir().join(format!("handeye-runtime-{}", std::process::id()));
    let mut builder = std::fs::DirBuilder::new();
    #[cfg(unix)]
    std::os::unix::fs::DirBuilderExt::mode(&mut builder, 0o700);
    builder.recursive(true).create(&dir).ok()?;
    // SAFETY: called first thing in `main`, before any other thread exists, so nothing reads
    // the environment concurrently.
    unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
    Some(dir)
}
