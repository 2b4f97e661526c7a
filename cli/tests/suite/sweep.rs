//! `handeye sweep` and `handeye report`: resume, shards, definitions.

use std::process::Command;
use std::process::Output;

use crate::{assert_exit, handeye, repo, scratch, small_sweep};

/// A sweep killed (SIGKILL) after its first finished cell and finished with `--resume` writes
/// the same `cells.csv` as an uninterrupted run; two shards merged with `report` equal it too.
#[test]
fn sweeps_resume_after_kill_and_shards_merge_to_the_same_cells() {
    let sweep = repo("scenarios/studies/pixel-noise.toml");
    let sweep = sweep.to_str().unwrap();
    let whole = scratch("sweep-whole");
    let r = handeye(&["sweep", sweep, "--out", whole.to_str().unwrap()]);
    assert_exit(&r, 0);
    let expected = std::fs::read(whole.join("pixel-noise/cells.csv")).unwrap();
    assert!(expected.len() > 1000);
    // The report and the plot in both formats come with it.
    let report = std::fs::read_to_string(whole.join("pixel-noise/report.md")).unwrap();
    assert!(
        report.contains("| ml-refine |") && report.contains("Cramer-Rao"),
        "{report}"
    );
    // The pixel-noise figure names the methods whose curves coincide and draws intervals.
    let svg = std::fs::read_to_string(whole.join("pixel-noise/errors.svg")).unwrap();
    assert!(
        svg.contains("coinciding (within the line):")
            && svg.contains("park-martin = horaud-dornaika")
            && svg.contains("bars: their 95 % intervals"),
        "{svg}"
    );
    let png = std::fs::read(whole.join("pixel-noise/errors.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG") && png.len() > 10_000);

    let killed = scratch("sweep-killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_handeye"))
        .args(["sweep", sweep, "--out", killed.to_str().unwrap()])
        .spawn()
        .unwrap();
    let journal = killed.join("pixel-noise/cells.jsonl");
    while std::fs::read_to_string(&journal).map_or(true, |t| t.lines().count() < 1) {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().ok();
    child.wait().unwrap();
    // A torn line, as a kill in the middle of a write would leave.
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(&journal)
        .unwrap();
    std::io::Write::write_all(&mut f, b"{\"cell\": 4, \"val").unwrap();
    drop(f);
    let again = handeye(&["sweep", sweep, "--out", killed.to_str().unwrap()]);
    assert_eq!(
        again.status.code(),
        Some(2),
        "a second run without --resume must refuse"
    );
    let r = handeye(&[
        "sweep",
        sweep,
        "--out",
        killed.to_str().unwrap(),
        "--resume",
    ]);
    assert_exit(&r, 0);
    assert!(std::fs::read(killed.join("pixel-noise/cells.csv")).unwrap() == expected);

    let shards = scratch("sweep-shards");
    for shard in ["0/2", "1/2"] {
        let r = handeye(&[
            "sweep",
            sweep,
            "--out",
            shards.to_str().unwrap(),
            "--shard",
            shard,
        ]);
        assert_exit(&r, 0);
    }
    let merged = scratch("sweep-merged");
    let r = handeye(&[
        "report",
        shards.join("pixel-noise/shard-0-of-2").to_str().unwrap(),
        shards.join("pixel-noise/shard-1-of-2").to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_exit(&r, 0);
    assert!(std::fs::read(merged.join("cells.csv")).unwrap() == expected);
}

/// A journal written in another layout (here: schema version 0) is refused on resume with exit
/// 2 naming the file, the line and the versions, and the journal is left as it was.
#[test]
fn a_journal_of_another_version_is_refused_and_kept() {
    let sweep = small_sweep("old-journal");
    let out = scratch("old-journal-out");
    let args = |resume: bool| {
        let mut a = vec![
            "sweep".to_string(),
            sweep.to_str().unwrap().to_string(),
            "--out".into(),
            out.to_str().unwrap().to_string(),
        ];
        if resume {
            a.push("--resume".into());
        }
        a
    };
    let run = |resume: bool| {
        let a = args(resume);
        handeye(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    assert_eq!(run(false).status.code(), Some(0));
    let journal = out.join("old-journal/cells.jsonl");
    let text = std::fs::read_to_string(&journal).unwrap();
    let old = text.replacen("\"schema_version\":1", "\"schema_version\":0", 1);
    std::fs::write(&journal, &old).unwrap();
    let r = run(true);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("cells.jsonl:1") && stderr.contains("schema version 0"),
        "{stderr}"
    );
    assert_eq!(std::fs::read_to_string(&journal).unwrap(), old);
}

/// `handeye sweep FILE --out OUT --shard SHARD` with the scheduler's variables `env` set.
fn sweep_shard(file: &str, out: &str, shard: &str, env: &[(&str, &str)]) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_handeye"));
    command.args(["sweep", file, "--out", out, "--shard", shard]);
    for name in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "JOB_COMPLETION_INDEX",
    ] {
        command.env_remove(name);
    }
    command.envs(env.iter().copied()).output().unwrap()
}

/// A resume refuses a changed definition and names what changed; `report` refuses different
/// sweeps, and incomplete shard sets (listing the missing cells) unless `--partial`, which the
/// report then says; `--shard auto` under a Slurm job array's variables and `--shard auto/2`
/// under a Kubernetes Indexed Job's give shards, run as separate processes, whose merge equals
/// the single-machine sweep.
#[test]
fn sweep_definitions_are_checked_on_resume_and_merge_and_shards_follow_the_scheduler() {
    let sweep = small_sweep("guarded");
    let file = sweep.to_str().unwrap();
    let text = std::fs::read_to_string(&sweep).unwrap();
    let whole = scratch("guarded-whole");
    let whole = whole.to_str().unwrap();
    let r = handeye(&["sweep", file, "--out", whole]);
    assert_exit(&r, 0);
    let expected = std::fs::read(format!("{whole}/guarded/cells.csv")).unwrap();
    let variant = |name: &str, from: &str, to: &str| {
        let path = scratch(&format!("{name}.toml"));
        assert!(text.contains(from));
        std::fs::write(&path, text.replace(from, to)).unwrap();
        path.to_str().unwrap().to_string()
    };
    let other_values = variant("guarded-values", "[0.1, 0.2]", "[0.1, 0.3]");
    let other_trials = variant("guarded-trials", "trials = 3", "trials = 4");
    for (changed, needle) in [
        (&other_values, "analytic.pixel_sigma_px"),
        (&other_trials, "trials (3 / 4)"),
    ] {
        let r = handeye(&["sweep", changed, "--out", whole, "--resume"]);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(needle), "{stderr}");
    }

    let slurm_task =
        |i: &'static str| vec![("SLURM_ARRAY_TASK_ID", i), ("SLURM_ARRAY_TASK_COUNT", "2")];
    let k8s_task = |i: &'static str| vec![("JOB_COMPLETION_INDEX", i)];
    let schedulers = [
        ("slurm", "auto", [slurm_task("0"), slurm_task("1")]),
        ("kubernetes", "auto/2", [k8s_task("0"), k8s_task("1")]),
    ];
    for (name, shard, tasks) in schedulers {
        let out = scratch(&format!("guarded-{name}"));
        let out = out.to_str().unwrap();
        for env in tasks {
            let r = sweep_shard(file, out, shard, &env);
            assert_eq!(
                r.status.code(),
                Some(0),
                "{name}: {}",
                String::from_utf8_lossy(&r.stderr)
            );
        }
        let merged = format!("{out}/merged");
        let r = handeye(&[
            "report",
            &format!("{out}/guarded/shard-0-of-2"),
            &format!("{out}/guarded/shard-1-of-2"),
            "--out",
            &merged,
        ]);
        assert_exit(&r, 0);
        assert!(
            std::fs::read(format!("{merged}/cells.csv")).unwrap() == expected,
            "{name}: the merged shards differ from the single-machine sweep"
        );
    }
    let r = sweep_shard(file, "unused", "auto", &[]);
    assert_eq!(r.status.code(), Some(2), "--shard auto outside a job array");

    // A Slurm task resubmitted on its own (`sbatch --array=1`: the count 1) reruns shard 1 of
    // the folder's 2, resuming what it began; an explicit other count is refused, naming both.
    let resubmitted = scratch("guarded-resubmitted");
    let resubmitted = resubmitted.to_str().unwrap();
    let r = sweep_shard(file, resubmitted, "0/2", &[]);
    assert_exit(&r, 0);
    let lone = [
        ("SLURM_ARRAY_TASK_ID", "1"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
        ("SLURM_ARRAY_TASK_COUNT", "1"),
    ];
    let mut resume = Command::new(env!("CARGO_BIN_EXE_handeye"));
    resume.args([
        "sweep",
        file,
        "--out",
        resubmitted,
        "--shard",
        "auto",
        "--resume",
    ]);
    let r = resume.envs(lone).output().unwrap();
    assert_exit(&r, 0);
    let said = String::from_utf8_lossy(&r.stderr);
    assert!(said.contains("running shard 1/2 there"), "{said}");
    assert!(!std::path::Path::new(&format!("{resubmitted}/guarded/shard-0-of-1")).exists());
    let merged = format!("{resubmitted}/merged");
    let r = handeye(&[
        "report",
        &format!("{resubmitted}/guarded/shard-0-of-2"),
        &format!("{resubmitted}/guarded/shard-1-of-2"),
        "--out",
        &merged,
    ]);
    assert_exit(&r, 0);
    assert!(std::fs::read(format!("{merged}/cells.csv")).unwrap() == expected);
    let r = sweep_shard(file, resubmitted, "0/3", &[]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("shard 0/3") && stderr.contains("shard-*-of-2"),
        "{stderr}"
    );

    let slurm = scratch("guarded-slurm");
    let shard0 = format!("{}/guarded/shard-0-of-2", slurm.to_str().unwrap());
    let partial = scratch("guarded-partial");
    let partial = partial.to_str().unwrap();
    let r = handeye(&["report", &shard0, "--out", partial]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("missing: 1"), "{stderr}");
    let r = handeye(&["report", &shard0, "--out", partial, "--partial"]);
    assert_exit(&r, 0);
    let report = std::fs::read_to_string(format!("{partial}/report.md")).unwrap();
    assert!(
        report
            .starts_with("# Sweep `guarded`\n\n**Partial merge: 1 of 2 cells; missing cells 1.**"),
        "{report}"
    );

    let other = scratch("guarded-other");
    let other = other.to_str().unwrap();
    let r = handeye(&["sweep", &other_trials, "--out", other, "--shard", "1/2"]);
    assert_eq!(r.status.code(), Some(0));
    let r = handeye(&[
        "report",
        &shard0,
        &format!("{other}/guarded/shard-1-of-2"),
        "--out",
        partial,
    ]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("different sweeps"), "{stderr}");
}

/// `--figure-width-mm 85` lays the pixel-noise figure out for one column of a paper: its PDF
/// is a PDF 85 mm wide with its fonts embedded, its smallest text at 7 pt or more, and the
/// same bytes in a second sweep; a width out of range is exit 2.
#[test]
fn pixel_noise_figure_prints_in_a_column() {
    let sweep = repo("scenarios/studies/pixel-noise.toml");
    let sweep = sweep.to_str().unwrap();
    let mut pdfs = Vec::new();
    for name in ["figure-column-a", "figure-column-b"] {
        let out = scratch(name);
        let r = handeye(&[
            "sweep",
            sweep,
            "--out",
            out.to_str().unwrap(),
            "--figure-width-mm",
            "85",
        ]);
        assert_exit(&r, 0);
        let svg = std::fs::read_to_string(out.join("pixel-noise/errors.svg")).unwrap();
        let pt = handeye_reports::pdf::smallest_text_pt(&svg, 85.0).unwrap();
        assert!(pt >= 7.0, "smallest text {pt} pt");
        assert!(svg.contains("coinciding") && svg.contains("95 % intervals"));
        pdfs.push(std::fs::read(out.join("pixel-noise/errors.pdf")).unwrap());
    }
    let pdf = &pdfs[0];
    assert!(pdf == &pdfs[1], "the PDF differs between two sweeps");
    assert!(pdf.starts_with(b"%PDF-") && pdf.trim_ascii_end().ends_with(b"%%EOF"));
    let text = String::from_utf8_lossy(pdf);
    assert!(
        text.contains("/FontFile2") || text.contains("/FontFile3"),
        "no embedded font"
    );
    let width_pt: f64 = text
        .split("/MediaBox [0 0 ")
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|w| w.parse().ok())
        .unwrap();
    assert!(
        (width_pt - 85.0 / 25.4 * 72.0).abs() < 0.01,
        "{width_pt} pt"
    );
    let bad = handeye(&["sweep", sweep, "--figure-width-mm", "5"]);
    assert_exit(&bad, 2);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("40 to 500"));
}

/// A sweep records each cell's coverage of the stated covariances and the quality figures'
/// rank correlations (`cells.jsonl`, `cells.csv`, `report.md`, `coverage.{svg,png}`): ml-refine's
/// own covariance is honest with an exact rig and turns optimistic under a rig baseline error
/// of 0.75 mm, and the report says so.
#[test]
fn a_sweep_shows_where_the_stated_uncertainty_turns_optimistic() {
    let dir = scratch("coverage-sweep");
    std::fs::create_dir_all(&dir).unwrap();
    let base = dir.join("reference-coverage.toml");
    std::fs::write(
        &base,
        "name = \"reference-coverage\"\nseed = 7\ntrials = 200\nobserver = \"analytic\"\n\
         methods = [\"ml-refine\"]\n\n[analytic]\npixel_sigma_px = 0.1\n",
    )
    .unwrap();
    let sweep = dir.join("coverage.toml");
    std::fs::write(
        &sweep,
        "name = \"coverage\"\nscenario = \"reference-coverage.toml\"\n\n[[axis]]\n\
         key = \"rig_error.baseline_mm\"\nvalues = [0.0, 0.75]\n",
    )
    .unwrap();
    let out = dir.join("out");
    assert_exit(
        &handeye(&[
            "sweep",
            sweep.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]),
        0,
    );
    let journal = std::fs::read_to_string(out.join("coverage/cells.jsonl")).unwrap();
    let cells: Vec<serde_json::Value> = journal
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let block = |cell: usize| {
        cells[cell]["methods"][0]["uncertainty"]["blocks"]["base_cam_trans_mm"].clone()
    };
    let (exact, off) = (block(0), block(1));
    let covered = exact["coverage_95"].as_f64().unwrap();
    assert!((0.9..=0.99).contains(&covered), "{exact}");
    assert_eq!(exact["honesty"], "honest", "{exact}");
    assert!(off["coverage_95"].as_f64().unwrap() < 0.5, "{off}");
    assert_eq!(off["honesty"], "optimistic", "{off}");
    assert_eq!(
        cells[0]["methods"][0]["uncertainty"]["covariance"],
        "stated"
    );
    let figures: Vec<&str> = cells[0]["methods"][0]["quality"]
        .as_array()
        .unwrap()
        .iter()
        .map(|q| q["figure"].as_str().unwrap())
        .collect();
    assert!(figures.contains(&"consistency_mm"), "{figures:?}");
    let csv = std::fs::read_to_string(out.join("coverage/cells.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.contains("base_cam_trans_mm_coverage_95")
            && header.contains("consistency_mm_rho_base_cam_trans_mm"),
        "{header}"
    );
    let report = std::fs::read_to_string(out.join("coverage/report.md")).unwrap();
    assert!(
        report.contains("### Stated uncertainty: 95 % coverage")
            && report.contains("optimistic")
            && report.contains("![")
            && report.contains("coverage.png"),
        "{report}"
    );
    assert!(out.join("coverage/coverage.png").exists());
    let svg = std::fs::read_to_string(out.join("coverage/coverage.svg")).unwrap();
    assert!(svg.contains("95 % coverage"), "no axis label");
}
