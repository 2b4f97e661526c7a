//! Hostile external methods (`cli/tests/external/clients.py`): clients that never read, keep
//! the pipes open in a child, write an extra line, answer for another trial, or answer an error
//! on every other trial. No run hangs (each ends within `trials x timeout_s + 10 s`), no trial is
//! scored on another trial's answer (every solved trial equals `park-martin`'s in the same
//! trial), no process is left (by process group and by name), and the reasons reach the
//! console, trials.csv and JUnit.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use crate::{assert_exit, assert_gone, handeye, repo, scratch};

/// The scenario `name` with `park-martin` and the client `kind` of clients.py as the external
/// method `kind` (the analytic reference set-up), plus `extra` TOML. The client's command line
/// ends in `name`, so a test finds its own processes by name.
fn twin_scenario(name: &str, kind: &str, trials: usize, timeout_s: f64, extra: &str) -> PathBuf {
    let clients = repo("cli/tests/external/clients.py");
    let text = format!(
        "name = \"{name}\"\nseed = 7\ntrials = {trials}\nobserver = \"analytic\"\n\
         methods = [\"park-martin\", \"{kind}\"]\n{extra}\n\n[[external]]\nname = \"{kind}\"\n\
         command = [\"python3\", {:?}, \"{kind}\", \"{name}\"]\ntimeout_s = {timeout_s}\n",
        clients.to_str().unwrap()
    );
    let path = scratch(&format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// One row of trials.csv: trial, status, message, the eight metrics, the warning.
struct Row {
    trial: usize,
    ok: bool,
    message: String,
    metrics: Vec<f64>,
    warning: String,
}

/// trials.csv's rows of `method`, in trial order.
fn rows(csv: &str, method: &str) -> Vec<Row> {
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (message, warning) = (column("message"), column("warning"));
    csv.lines()
        .skip(1)
        .map(split_csv)
        .filter(|cells| cells[1] == method)
        .map(|cells| Row {
            trial: cells[0].parse().unwrap(),
            ok: cells[2] == "ok",
            message: cells[message].clone(),
            metrics: cells[6..14].iter().filter_map(|v| v.parse().ok()).collect(),
            warning: cells[warning].clone(),
        })
        .collect()
}

/// The cells of a CSV line whose text cells are double-quoted without inner quotes.
fn split_csv(line: &str) -> Vec<String> {
    let mut cells = vec![String::new()];
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => cells.push(String::new()),
            c => cells.last_mut().unwrap().push(c),
        }
    }
    cells
}

/// The process groups the clients of `log` ran in (each writes `pgid N started`).
fn groups(log: &Path) -> Vec<String> {
    std::fs::read_to_string(log)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| l.strip_prefix("pgid "))
        .filter_map(|l| l.split_whitespace().next())
        .map(str::to_string)
        .collect()
}

/// Fails when a process of one of the groups `group_ids`, or one whose command line holds
/// `name`, outlives the run.
fn assert_nothing_left(group_ids: &[String], name: &str) {
    let own = format!("{}", std::process::id());
    for group in group_ids {
        assert_ne!(group, &own, "a client ran in the test's own process group");
        assert_gone(&["-g", group]);
    }
    assert_gone(&["-f", name]);
}

/// Runs the scenario of `kind` on 2 threads into its own folder, within the time bound.
fn run_hostile(
    kind: &str,
    trials: usize,
    timeout_s: f64,
    extra: &str,
    args: &[&str],
) -> (Output, PathBuf) {
    let scenario = twin_scenario(&format!("hostile-{kind}"), kind, trials, timeout_s, extra);
    let out = scratch(&format!("hostile-{kind}-out"));
    let started = Instant::now();
    let mut all = vec![
        "run",
        scenario.to_str().unwrap(),
        "--threads",
        "2",
        "--out",
        out.to_str().unwrap(),
    ];
    all.extend_from_slice(args);
    let r = handeye(&all);
    let bound = Duration::from_secs_f64(trials as f64 * timeout_s + 10.0);
    assert!(
        started.elapsed() < bound,
        "{kind}: {:?} (bound {bound:?})",
        started.elapsed()
    );
    let dir = out.join(format!("hostile-{kind}"));
    let group_ids = groups(&dir.join(format!("external/{kind}.log")));
    assert!(!group_ids.is_empty(), "{kind}: no client started");
    assert_nothing_left(&group_ids, &format!("clients.py {kind} hostile-{kind}"));
    (r, dir)
}

/// Every solved trial of `kind` equals park-martin's in the same trial (to trials.csv's
/// precision); returns the failed rows.
fn solved_rows_match_the_twin(dir: &Path, kind: &str) -> Vec<Row> {
    let csv = std::fs::read_to_string(dir.join("trials.csv")).unwrap();
    let (twin, theirs) = (rows(&csv, "park-martin"), rows(&csv, kind));
    assert_eq!(twin.len(), theirs.len(), "{csv}");
    let mut failed = Vec::new();
    for (ours, row) in twin.iter().zip(theirs) {
        assert_eq!(ours.trial, row.trial);
        if !row.ok {
            failed.push(row);
            continue;
        }
        assert_eq!(ours.metrics.len(), 8);
        for (x, y) in ours.metrics.iter().zip(&row.metrics) {
            assert!(
                (x - y).abs() < 1e-6,
                "{kind} trial {}: {:?} against park-martin's {:?}",
                row.trial,
                row.metrics,
                ours.metrics
            );
        }
    }
    failed
}

#[test]
fn a_client_that_never_reads_times_out_on_the_write() {
    let (r, dir) = run_hostile("never-reads", 4, 2.0, "", &[]);
    // Without a threshold the run passes, and says that the method failed every trial.
    assert_exit(&r, 0);
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(
        stdout.contains("warning: never-reads failed every trial (4 of 4): "),
        "{stdout}"
    );
    let failed = solved_rows_match_the_twin(&dir, "never-reads");
    assert_eq!(failed.len(), 4);
    for row in failed {
        assert!(
            row.message.contains("could not be written within 2 s"),
            "{}",
            row.message
        );
    }
}

#[test]
fn a_child_holding_the_pipes_neither_hangs_the_run_nor_outlives_it() {
    let (r, dir) = run_hostile("child-holds-pipes", 4, 5.0, "", &[]);
    assert_exit(&r, 0);
    assert!(solved_rows_match_the_twin(&dir, "child-holds-pipes").is_empty());
    // The client exits on odd trials while its child keeps stdout open.
    let (r, dir) = run_hostile("exits-child-holds-pipes", 6, 5.0, "", &[]);
    assert_exit(&r, 0);
    let failed = solved_rows_match_the_twin(&dir, "exits-child-holds-pipes");
    assert_eq!(
        failed.iter().map(|f| f.trial).collect::<Vec<_>>(),
        [1, 3, 5]
    );
    for row in failed {
        assert!(
            row.message.contains("exited without a response")
                && row.message.contains("held its output open"),
            "{}",
            row.message
        );
    }
}

#[test]
fn extra_lines_and_answers_for_another_trial_are_protocol_faults() {
    let (r, dir) = run_hostile("extra-line", 8, 5.0, "", &[]);
    assert_exit(&r, 0);
    let failed = solved_rows_match_the_twin(&dir, "extra-line");
    assert!(!failed.is_empty(), "no extra line was noticed");
    for row in failed {
        // A line already there when the next request is sent, or one that arrives after it.
        assert!(
            row.message.contains("no request was outstanding")
                || row.message.contains("no 4x4")
                || row
                    .message
                    .contains("protocol fault: the response is for trial"),
            "{}",
            row.message
        );
    }
    let junit = scratch("hostile-wrong-trial.xml");
    let (r, dir) = run_hostile(
        "wrong-trial",
        4,
        5.0,
        "\n[thresholds.wrong-trial]\nbase_cam_rot_deg = { median = 1.0 }\n",
        &["--junit", junit.to_str().unwrap()],
    );
    assert_exit(&r, 1);
    let failed = solved_rows_match_the_twin(&dir, "wrong-trial");
    assert_eq!(failed.len(), 4);
    let reason = "protocol fault: the response is for trial";
    assert!(failed.iter().all(|f| f.message.contains(reason)));
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(
        stdout.contains(&format!(
            "warning: wrong-trial failed every trial (4 of 4): {reason}"
        )),
        "{stdout}"
    );
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(
        xml.contains("4 of 4 trials failed, the first: protocol fault"),
        "{xml}"
    );
    assert!(
        xml.contains("warning: wrong-trial failed every trial (4 of 4): protocol fault"),
        "{xml}"
    );
}

#[test]
fn an_error_answer_keeps_the_process() {
    let (r, dir) = run_hostile("alternate-error", 8, 5.0, "", &[]);
    assert_exit(&r, 0);
    let failed = solved_rows_match_the_twin(&dir, "alternate-error");
    assert_eq!(
        failed.iter().map(|f| f.trial).collect::<Vec<_>>(),
        [0, 2, 4, 6]
    );
    assert!(
        failed
            .iter()
            .all(|f| f.message.contains("the method failed: trial")),
        "{}",
        failed[0].message
    );
    let starts = groups(&dir.join("external/alternate-error.log")).len();
    assert!(
        (1..=2).contains(&starts),
        "{starts} starts on 2 worker threads"
    );
}

/// An answer with `cam_from_base` in place of `base_from_cam` is scored and warned of on the
/// console, in trials.csv and the report; a correct client gets no warning in 100 trials of
/// the reference set-up nor in 100 of a noisy one.
#[test]
fn an_inverted_answer_is_warned_of_and_a_correct_one_is_not() {
    let (r, dir) = run_hostile("inverted", 4, 5.0, "", &[]);
    assert_exit(&r, 0);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(
        stderr.contains("warning: inverted: the answer looks wrong in 4 of 4 trials: base_from_cam looks inverted"),
        "{stderr}"
    );
    let csv = std::fs::read_to_string(dir.join("trials.csv")).unwrap();
    let inverted = rows(&csv, "inverted");
    assert!(
        inverted
            .iter()
            .all(|r| r.ok && r.warning.contains("cam_from_base"))
    );
    assert!(
        rows(&csv, "park-martin")
            .iter()
            .all(|r| r.warning.is_empty())
    );
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("looks inverted"), "{report}");

    let noisy = "\n[analytic]\npixel_sigma_px = 1.0\n\n[robot]\nencoder_sigma_deg = 0.02\n";
    for extra in ["", noisy] {
        let (r, dir) = run_hostile("correct", 100, 5.0, extra, &[]);
        assert_exit(&r, 0);
        let summary: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
        let correct = &summary["methods"][1];
        assert_eq!(correct["method"], "correct");
        assert_eq!(correct["solved"], 100, "{correct}");
        assert_eq!(correct["warned"], 0, "{correct}");
        assert!(!String::from_utf8_lossy(&r.stderr).contains("warning"));
    }
}

/// `cd scenarios/external && handeye run minimal.toml`: the bare file name is the current
/// folder's file, and its relative command resolves from there.
#[test]
fn a_scenario_named_by_a_bare_file_name_starts_its_external_methods() {
    let out = scratch("bare-name-out");
    let r = Command::new(env!("CARGO_BIN_EXE_handeye"))
        .current_dir(repo("scenarios/external"))
        .args(["run", "minimal.toml", "--trials", "2", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_exit(&r, 0);
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(
        stdout
            .lines()
            .any(|l| l.starts_with("minimal") && l.contains("2/2")),
        "{stdout}"
    );
}

/// A run that cannot start (exit 2) still writes its JUnit file, with the error.
#[test]
fn an_exit_2_run_writes_the_error_as_junit() {
    let scenario = scratch("junit-missing.toml");
    std::fs::write(
        &scenario,
        "name = \"junit-missing\"\ntrials = 2\nobserver = \"analytic\"\nmethods = [\"nowhere\"]\n\n\
         [[external]]\nname = \"nowhere\"\ncommand = [\"no-such-program-y\"]\n",
    )
    .unwrap();
    let junit = scratch("junit-missing.xml");
    let out = scratch("junit-missing-out");
    let r = handeye(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
    ]);
    assert_exit(&r, 2);
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(
        xml.contains("<error") && xml.contains("cannot start") && xml.contains("no-such-program-y"),
        "{xml}"
    );
}

/// A child process killed when dropped, so a failing test leaves no run behind.
struct Ended(std::process::Child);

impl Drop for Ended {
    fn drop(&mut self) {
        self.0.kill().ok();
        self.0.wait().ok();
    }
}

/// Ctrl-C (SIGINT to handeye, whose clients no longer share its process group) kills every
/// client's group and exits 130.
#[test]
fn ctrl_c_ends_the_run_and_every_client() {
    let scenario = twin_scenario("ctrl-c", "never-reads", 4, 600.0, "");
    let out = scratch("hostile-ctrl-c-out");
    let run = Command::new(env!("CARGO_BIN_EXE_handeye"))
        .args(["run", scenario.to_str().unwrap(), "--threads", "2", "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut run = Ended(run);
    let log = out.join("ctrl-c/external/never-reads.log");
    let started = Instant::now();
    // Both workers' clients are waiting on their requests.
    while groups(&log).len() < 2 {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "no client started"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let interrupted = Command::new("kill")
        .args(["-INT", &run.0.id().to_string()])
        .status()
        .unwrap();
    assert!(interrupted.success());
    let status = run.0.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    assert_nothing_left(&groups(&log), "clients.py never-reads ctrl-c");
}
