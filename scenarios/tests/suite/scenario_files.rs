//! The shipped scenario files and what loading one checks: the paper's scenario, the demo, located
//! errors, studies and their cells, methods added from Rust.

use std::path::PathBuf;

use handeye_scenarios::metric::Metric;
use handeye_scenarios::runner::Experiment;
use handeye_scenarios::scenario::{Observer, Scenario};

use crate::{assert_thresholds_hold, median, path, run};

checks!(
    "scenario_files":
    paper_scenario_reproduces_table_1_and_the_masking,
    demo_scenario_is_valid,
    errors_are_located,
    studies_load_and_cells_select_a_subset,
    library_methods_run_in_experiments_and_sweeps,
);

/// The paper scenario: Table 1's layout (5 groups of 88 points), positioning near the published
/// 0.53 mm for the corrected method, and the literal method's masking: as good as the others at
/// the calibration orientation, tens of millimetres off at varied ones, flagged rank deficient.
fn paper_scenario_reproduces_table_1_and_the_masking() {
    let result = run("paper/xie-peng-2018.toml", None, None);
    assert_thresholds_hold(&result);
    let literal = result
        .summaries
        .iter()
        .find(|s| s.method == "xie-peng")
        .unwrap();
    assert_eq!(literal.rank_deficient_trials, result.trials);
    let (fixed, varied) = (
        median(&result, "xie-peng", Metric::Positioning),
        median(&result, "xie-peng", Metric::PositioningVaried),
    );
    let tsai = median(&result, "tsai-lenz", Metric::Positioning);
    println!(
        "xie-peng positioning: {fixed:.3} mm at the calibration orientation, {varied:.2} mm varied; tsai-lenz {tsai:.3} mm"
    );
    assert!(
        fixed < 2.0 * tsai && varied > 20.0,
        "{fixed} {varied} {tsai}"
    );
    let table = result
        .table1
        .iter()
        .find(|t| t.method == "xie-peng-ls")
        .unwrap();
    assert_eq!(table.calibration_orientation.len(), 5);
    assert!(table.calibration_orientation.iter().all(|g| g.points == 88));
    let all = table.calibration_orientation_all.as_ref().unwrap();
    println!(
        "xie-peng-ls, trial 0: mean {:.3} mm, std {:.3} mm over {} points",
        all.mean_mm, all.std_mm, all.points
    );
    assert!(
        (all.mean_mm - 0.53).abs() < 0.15 && (all.std_mm - 0.19).abs() < 0.1,
        "{all:?}"
    );
}

/// The demo scenario builds (its rendered run is the README's main command; CI runs it).
fn demo_scenario_is_valid() {
    let scenario = Scenario::load(&path("demo.toml")).unwrap();
    let experiment = Experiment::new(scenario, None, None).unwrap();
    assert_eq!(experiment.observer(), Observer::Rendered);
}

/// Errors name the file, line, column and key.
fn errors_are_located() {
    let err = Scenario::parse(
        "name = \"x\"\n\n[rig]\nfocal_px = -3\n",
        &path("inline.toml"),
    )
    .unwrap_err();
    assert_eq!(
        (err.line, err.column, err.key.as_str()),
        (4, 12, "rig.focal_px"),
        "{err}"
    );
    assert!(err.to_string().starts_with(&format!(
        "{}:4:12: rig.focal_px:",
        path("inline.toml").display()
    )));
    // A chessboard whose counts are both even looks the same after a half turn.
    let err = Scenario::parse(
        "name = \"x\"\n\n[board]\nkind = \"chessboard\"\ncols = 8\nrows = 6\n",
        &path("inline.toml"),
    )
    .unwrap_err();
    assert_eq!((err.line, err.key.as_str()), (6, "board.rows"), "{err}");
    assert!(err.to_string().contains("half turn"), "{err}");
    // A ChArUco board: a marker as large as its square, a dictionary with too few codes, a
    // name OpenCV does not have; each named at its key and line.
    let charuco = |keys: &str| {
        Scenario::parse(
            &format!("name = \"x\"\n\n[board]\nkind = \"charuco\"\n{keys}"),
            &path("inline.toml"),
        )
    };
    let err = charuco("square_mm = 30.0\nmarker_mm = 30.0\n").unwrap_err();
    assert_eq!(
        (err.line, err.key.as_str()),
        (6, "board.marker_mm"),
        "{err}"
    );
    let err =
        charuco("squares_x = 12\nsquares_y = 10\ndictionary = \"DICT_4X4_50\"\n").unwrap_err();
    assert_eq!(
        (err.line, err.key.as_str()),
        (7, "board.dictionary"),
        "{err}"
    );
    assert!(err.to_string().contains("at least 60 codes"), "{err}");
    let err = charuco("dictionary = \"DICT_5X5_101\"\n").unwrap_err();
    assert_eq!(err.line, 5, "{err}");
    assert!(err.to_string().contains("DICT_5X5_100"), "{err}");
    let good = charuco("squares_x = 12\nsquares_y = 10\ndictionary = \"DICT_4X4_100\"\n").unwrap();
    assert_eq!(good.file.board.target().point_count(), 11 * 9);
}

/// Every shipped study loads (all its cells build and pass the checks), and `cells` picks a
/// subset of the grid: only those run, and one outside the grid is an error naming the key.
fn studies_load_and_cells_select_a_subset() {
    use handeye_scenarios::sweep::{Sweep, read_journal};
    let studies = path("studies");
    for entry in std::fs::read_dir(&studies).unwrap() {
        let file = entry.unwrap().path();
        let name = file.file_name().unwrap().to_string_lossy().into_owned();
        if !name.starts_with("reference-") {
            let sweep = Sweep::load(&file).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(!sweep.cells.is_empty(), "{name}");
        }
    }
    // The shipped sweep over detectors (its cells' scenarios name the OpenCV client).
    let detectors = Sweep::load(&path("external/detectors.toml")).unwrap();
    let labels: Vec<String> = detectors
        .cells
        .iter()
        .map(|(values, s)| format!("{} {}", s.file.board.target().kind(), values[1]))
        .collect();
    assert_eq!(
        labels,
        [
            "chessboard \"built-in\"",
            "chessboard \"opencv\"",
            "charuco \"built-in\"",
            "charuco \"opencv\""
        ]
    );
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("sweep-subset");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let base = path("studies/reference-analytic.toml")
        .display()
        .to_string();
    let sweep_file = |cells: &str| {
        let file = dir.join(format!("subset-{}.toml", cells.len()));
        let text = format!(
            "name = \"subset\"\nscenario = {base:?}\ntrials = 3\ncells = {cells}\n\n[[axis]]\n\
             key = \"analytic.pixel_sigma_px\"\nvalues = [0.05, 0.1, 0.2, 0.5, 1.0]\n"
        );
        std::fs::write(&file, text).unwrap();
        file
    };
    let sweep = Sweep::load(&sweep_file("[1, 3]")).unwrap();
    let ran = sweep
        .run(&dir.join("out"), (0, 1), &|_, _| {}, &|_, _, _| Ok(()))
        .unwrap();
    assert_eq!(ran, 2);
    let cells: Vec<usize> = read_journal(&dir.join("out/cells.jsonl"), false)
        .unwrap()
        .iter()
        .map(|r| r.cell)
        .collect();
    assert_eq!(cells, [1, 3]);
    let err = Sweep::load(&sweep_file("[0, 7]"))
        .err()
        .expect("cell 7 is outside the grid");
    assert_eq!(err.key, "cells", "{err}");
    assert!(err.to_string().contains("not in the grid"), "{err}");
    // One set-up per sweep: its metrics are named for that set-up's unknowns.
    let file = dir.join("both-set-ups.toml");
    std::fs::write(
        &file,
        format!(
            "name = \"both\"\nscenario = {base:?}\n\n[[axis]]\nkey = \"setup\"\n\
             values = [\"eye-to-hand\", \"eye-in-hand\"]\n"
        ),
    )
    .unwrap();
    let err = Sweep::load(&file).err().expect("two set-ups in one sweep");
    assert!(
        err.key == "axis" && err.message.contains("a sweep runs one set-up"),
        "{err}"
    );
    // An axis of tables sets a whole section per cell: the cells hold each table's board, and
    // a bad key inside one is placed at the axis's line of the sweep file.
    let file = dir.join("boards.toml");
    let boards = |second: &str| {
        format!(
            "name = \"boards\"\nscenario = {base:?}\n\n[[axis]]\nkey = \"board\"\nvalues = [\n  \
             {{ kind = \"dots\" }},\n  {second},\n]\n"
        )
    };
    std::fs::write(
        &file,
        boards("{ kind = \"chessboard\", cols = 9, rows = 6, square_mm = 25.0 }"),
    )
    .unwrap();
    let sweep = Sweep::load(&file).unwrap();
    let kinds: Vec<&str> = sweep
        .cells
        .iter()
        .map(|(_, s)| s.file.board.target().kind())
        .collect();
    assert_eq!(kinds, ["dots", "chessboard"]);
    assert_eq!(sweep.cells[1].1.file.board.square_mm, 25.0);
    std::fs::write(
        &file,
        boards("{ kind = \"chessboard\", cols = 9, rows = 6, correct_perspective = false }"),
    )
    .unwrap();
    let err = Sweep::load(&file)
        .err()
        .expect("no correction to switch off");
    assert_eq!(
        (err.key.as_str(), err.line),
        ("board.correct_perspective", 5),
        "{err}"
    );
    assert!(err.file.ends_with("boards.toml"), "{err}");
    assert!(err.message.contains("only a dot board's"), "{err}");
}

/// A method that answers the truth it is given: what a library method's results look like.
struct Oracle(handeye_solver::HandEyeTransforms);

impl handeye_scenarios::calibrator::Calibrator for Oracle {
    fn calibrate(
        &self,
        _trial: usize,
        _data: handeye_scenarios::calibrator::TrialData<'_>,
        _seed_roles: Option<&handeye_solver::SeedProtocol>,
    ) -> Result<handeye_scenarios::calibrator::Answer, handeye_scenarios::calibrator::MethodError>
    {
        Ok(self.0.into())
    }
}

/// Methods added from Rust run in every trial and every sweep cell with the built-in ones'
/// metrics (the truth scores 0 error); a taken or malformed name is refused.
fn library_methods_run_in_experiments_and_sweeps() {
    use std::sync::Arc;
    let scenario = Scenario::load(&path("ci/analytic-exact-robot.toml")).unwrap();
    let mut experiment = Experiment::new(scenario, None, Some(2)).unwrap();
    let truth = *experiment.truth();
    experiment
        .add_method("oracle", Arc::new(Oracle(truth)))
        .unwrap();
    assert!(
        experiment
            .add_method("oracle", Arc::new(Oracle(truth)))
            .is_err()
    );
    assert!(
        experiment
            .add_method("tsai-lenz", Arc::new(Oracle(truth)))
            .is_err()
    );
    assert!(
        experiment
            .add_method("Bad Name", Arc::new(Oracle(truth)))
            .is_err()
    );
    let result = experiment.run(&|| {});
    let oracle = result
        .summaries
        .iter()
        .find(|s| s.method == "oracle")
        .unwrap();
    assert_eq!(oracle.solved, 2);
    assert!(oracle.metric(Metric::BaseCamRot).unwrap().max < 1e-9);

    let mut sweep =
        handeye_scenarios::sweep::Sweep::load(&path("studies/pixel-noise.toml")).unwrap();
    let before = sweep.manifest((0, 1)).definition_sha256;
    sweep.add_method("oracle", Arc::new(Oracle(truth)));
    assert_ne!(sweep.manifest((0, 1)).definition_sha256, before);
    let dir = std::env::temp_dir().join(format!("handeye-library-sweep-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let cells = std::cell::RefCell::new(Vec::new());
    sweep
        .run(&dir, (0, 5), &|_, _| {}, &|_, _, result| {
            cells
                .borrow_mut()
                .push(result.summaries.iter().any(|s| s.method == "oracle"));
            Ok(())
        })
        .unwrap();
    assert_eq!(*cells.borrow(), vec![true]);
}
