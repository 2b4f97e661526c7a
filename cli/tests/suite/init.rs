//! `handeye init`, `handeye completions` and `handeye --version`: what a new user meets first.

use crate::{assert_exit, handeye, scratch};

/// `handeye init DIR ARGS...` (exit 0), then `handeye run DIR/scenario.toml` into scratch
/// folder `out` (exit 0, no threshold failed): the run's stdout.
fn init_and_run(name: &str, args: &[&str], out: &str) -> String {
    let dir = scratch(name);
    let mut init = vec!["init", dir.to_str().unwrap()];
    init.extend_from_slice(args);
    assert_exit(&handeye(&init), 0);
    let r = handeye(&[
        "run",
        dir.join("scenario.toml").to_str().unwrap(),
        "--out",
        scratch(out).to_str().unwrap(),
    ]);
    assert_exit(&r, 0);
    let stdout = String::from_utf8_lossy(&r.stdout).into_owned();
    assert!(!stdout.contains("FAIL"), "{stdout}");
    stdout
}

/// `init` writes a scenario and a Python method that run as they are (the method solves every
/// trial, as park-martin does, and its thresholds hold), and keeps existing files.
#[test]
fn init_writes_a_project_that_runs_as_it_is() {
    let stdout = init_and_run("init-project", &[], "init-out");
    assert!(
        stdout
            .lines()
            .any(|l| l.starts_with("my-method") && l.contains("20/20")),
        "{stdout}"
    );
    let dir = scratch("init-project");
    let again = handeye(&["init", dir.to_str().unwrap()]);
    assert_exit(&again, 2);
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    assert_exit(&handeye(&["init", dir.to_str().unwrap(), "--force"]), 0);
}

/// `init --setup eye-in-hand --cameras 1` writes a scenario of that set-up (the unknown
/// T_ee_cam, the left camera alone) whose method answers it: every trial solved, its
/// thresholds (named for the eye-in-hand unknown) held, its errors park-martin's.
#[test]
fn init_writes_an_eye_in_hand_one_camera_project_that_runs() {
    let stdout = init_and_run(
        "init-eye-in-hand",
        &["--setup", "eye-in-hand", "--cameras", "1"],
        "init-eye-in-hand-out",
    );
    let text = std::fs::read_to_string(scratch("init-eye-in-hand").join("scenario.toml")).unwrap();
    assert!(
        text.contains("setup = \"eye-in-hand\"")
            && text.contains("cameras = 1")
            && text.contains("flange_cam_rot_deg"),
        "{text}"
    );
    assert!(
        stdout.contains("T_ee_cam, eye-in-hand, 1 camera;"),
        "{stdout}"
    );
    let median = |method: &str| -> Vec<String> {
        let line = stdout
            .lines()
            .find(|l| l.starts_with(&format!("{method} ")))
            .unwrap_or_else(|| panic!("{stdout}"));
        assert!(line.contains("20/20"), "{line}");
        line.split_whitespace().skip(2).map(String::from).collect()
    };
    assert_eq!(median("my-method"), median("park-martin"), "{stdout}");
    let r = handeye(&[
        "init",
        scratch("init-three").to_str().unwrap(),
        "--cameras",
        "3",
    ]);
    assert_exit(&r, 2);
}

/// `--version` names the binary; completions come for the usual shells.
#[test]
fn version_and_completions() {
    let r = handeye(&["--version"]);
    assert_exit(&r, 0);
    assert_eq!(
        String::from_utf8_lossy(&r.stdout).trim(),
        format!("handeye {}", env!("CARGO_PKG_VERSION"))
    );
    for (shell, needle) in [
        ("bash", "_handeye()"),
        ("zsh", "#compdef handeye"),
        ("fish", "complete -c handeye"),
    ] {
        let r = handeye(&["completions", shell]);
        assert_exit(&r, 0);
        let script = String::from_utf8_lossy(&r.stdout);
        assert!(script.contains(needle), "{shell}: {script}");
        assert!(script.contains("calibrate"), "{shell}");
    }
}
