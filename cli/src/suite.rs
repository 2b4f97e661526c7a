//! `handeye suite`: the standard suite's tracks in one tier, each an ordinary sweep into
//! OUT/tracks/<track>/, scored into OUT/leaderboard.{md,json} and the efficiency heat map; and
//! `--verify`, which reruns what a leaderboard names and compares every figure.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use handeye_reports::FigureWidth;
use handeye_reports::leaderboard::{efficiency_heat_map_svg, leaderboard_markdown};
use handeye_scenarios::suite::score::{
    JoinedFile, LEADERBOARD_SCHEMA_VERSION, Leaderboard, TrackDefinition, TrackRun, differences,
    ranking, track_scores,
};
use handeye_scenarios::suite::{JoiningFile, Suite, Tier};
use handeye_scenarios::sweep::read_journal;

use crate::console::outln;
use crate::output::{write_file, write_plot};
use crate::sweep::run_sweep;

/// What a suite run is asked for.
pub struct SuiteRun<'a> {
    /// The suite version's folder.
    pub suite: &'a Path,
    /// The tier.
    pub tier: Tier,
    /// Scenario files whose external methods join.
    pub files: &'a [PathBuf],
    /// The methods to run; empty: all.
    pub methods: &'a [String],
    /// The output folder.
    pub out: &'a Path,
    /// Figure width.
    pub width: Option<FigureWidth>,
    /// Run only this shard of every track and write no leaderboard.
    pub shard: Option<crate::sweep::ShardRequest>,
    /// Asked after each cell of every track (`crate::sweep::Stop`).
    pub stop: crate::sweep::Stop<'a>,
    /// Methods added from a library, in every track whose set-up and camera count they
    /// calibrate (beside `methods`, which filters the built-in and joining ones).
    pub library: &'a crate::sweep::LibraryMethods,
}

/// The suite definitions shipped inside handeye, written to a temporary folder for one run
/// (every version, so that `--verify` finds an older one beside the default) and removed when
/// dropped.
pub struct ShippedSuite {
    root: PathBuf,
    default: PathBuf,
}

impl ShippedSuite {
    /// Writes them; [`ShippedSuite::dir`] is the default version's folder.
    pub fn write() -> Result<Self> {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos());
        let root =
            std::env::temp_dir().join(format!("handeye-suite-{}-{nanos}", std::process::id()));
        let default = handeye_scenarios::suite::shipped::write_to(&root).with_context(|| {
            format!(
                "cannot write the shipped suite definitions to {}",
                root.display()
            )
        })?;
        Ok(Self { root, default })
    }

    /// The default version's folder.
    pub fn dir(&self) -> &Path {
        &self.default
    }
}

impl Drop for ShippedSuite {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.root);
    }
}

/// The shard folders (`shard-I-of-N`) of a track's folder, sorted.
fn shard_dirs(dir: &Path) -> Vec<PathBuf> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.is_dir()
                && p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("shard-"))
        })
        .collect();
    found.sort();
    found
}

/// Runs every track of the tier into `run.out`, writes the leaderboard and prints the ranking.
/// With `run.shard`, runs that shard of every track into `tracks/<track>/shard-I-of-N/` and
/// writes no leaderboard; a later run without a shard into a folder whose tracks hold shard
/// folders merges them (each checked against the track's definition) and scores the merge.
pub fn suite(run: &SuiteRun) -> Result<()> {
    let started = Instant::now();
    let suite = Suite::load(run.suite)?;
    let joining: Vec<JoiningFile> = run
        .files
        .iter()
        .map(|f| JoiningFile::load(f))
        .collect::<Result<_, _>>()?;
    let mut tracks = suite.tracks(run.tier, &joining, run.methods)?;
    for track in &mut tracks {
        let Some((_, base)) = track.sweep.cells.first() else {
            continue;
        };
        let (setup, cameras) = (base.file.setup, base.file.rig.cameras());
        let joining: Vec<_> = run
            .library
            .iter()
            .filter(|(_, m)| m.setups().contains(&setup) && m.cameras().contains(&cameras))
            .cloned()
            .collect();
        for (name, method) in joining {
            track.sweep.add_method(&name, method);
        }
    }
    let track_dir = |name: &str| run.out.join("tracks").join(name);
    let track_dirs: Vec<PathBuf> = tracks.iter().map(|t| track_dir(&t.spec.name)).collect();
    let shard = run.shard.map(|s| s.resolve(&track_dirs)).transpose()?;
    let merging = run.shard.is_none()
        && tracks
            .iter()
            .any(|t| !shard_dirs(&track_dir(&t.spec.name)).is_empty());
    let started_here = run.shard.is_none() && !merging && run.out.join("tracks").exists();
    if run.out.join("leaderboard.json").exists() || started_here {
        bail!(
            "{} already holds a suite run: choose another --out (a suite run starts afresh, so \
             that every figure of its leaderboard comes from one definition)",
            run.out.display()
        );
    }
    let mut scores = Vec::new();
    for (k, track) in tracks.iter().enumerate() {
        outln!(
            "track {} of {}: {} ({} cells)",
            k + 1,
            tracks.len(),
            track.spec.name,
            track.sweep.selected_cells().len()
        );
        let dir = track_dir(&track.spec.name);
        let solve_ms: RefCell<BTreeMap<String, Vec<f64>>> = RefCell::default();
        let manifest = track.sweep.manifest((0, 1));
        let records = if let Some((i, n)) = shard {
            let folder = dir.join(format!("shard-{i}-of-{n}"));
            run_sweep(&track.sweep, &folder, shard, false, run.width, &|_| {
                (run.stop)()
            })
            .with_context(|| format!("track {}", track.spec.name))?;
            continue;
        } else if merging {
            merged_shards(
                &dir,
                &track.spec.name,
                &manifest.definition_sha256,
                run.width,
            )?
        } else {
            run_sweep(&track.sweep, &dir, None, false, run.width, &|result| {
                let mut times = solve_ms.borrow_mut();
                for (summary, sample) in result.summaries.iter().zip(&result.samples) {
                    times
                        .entry(summary.method.clone())
                        .or_default()
                        .push(sample.median_solve_ms);
                }
                (run.stop)()
            })
            .with_context(|| format!("track {}", track.spec.name))?;
            read_journal(&dir.join("cells.jsonl"), false)?
        };
        scores.push(track_scores(&TrackRun {
            name: &track.spec.name,
            measures: &track.spec.measures,
            shows: track.spec.shows,
            definition: TrackDefinition {
                sweep_sha256: track.sweep_sha256.clone(),
                base_scenario_sha256: manifest.base_scenario_sha256,
                definition_sha256: manifest.definition_sha256,
            },
            records: &records,
            solve_ms: &solve_ms.borrow(),
            not_joined: &track.not_joined,
        }));
    }
    if let Some((i, n)) = shard {
        outln!(
            "suite v{} {} tier, shard {i}/{n}: {} tracks in {:.0} s. When every shard has run \
             into {}, `handeye suite --tier {}` with the same files and --method into it merges \
             them into the leaderboard",
            suite.file.version,
            run.tier.name(),
            tracks.len(),
            started.elapsed().as_secs_f64(),
            run.out.display(),
            run.tier.name()
        );
        return Ok(());
    }
    let board = Leaderboard {
        schema_version: LEADERBOARD_SCHEMA_VERSION,
        suite_version: suite.file.version,
        tier: run.tier,
        handeye_version: env!("CARGO_PKG_VERSION").into(),
        suite_sha256: suite.sha256.clone(),
        methods_filter: run.methods.to_vec(),
        joined: joining
            .iter()
            .map(|j| JoinedFile {
                path: j.path.display().to_string(),
                sha256: j.sha256.clone(),
            })
            .collect(),
        ranking: ranking(&scores),
        tracks: scores,
    };
    let heat_map = efficiency_heat_map_svg(&board, run.width)?;
    if let Some(svg) = &heat_map {
        write_plot(run.out, "efficiency", svg, run.width)?;
    }
    write_file(
        &run.out.join("leaderboard.json"),
        serde_json::to_string_pretty(&board)? + "\n",
    )?;
    write_file(
        &run.out.join("leaderboard.md"),
        leaderboard_markdown(&board, heat_map.as_ref().map(|_| "efficiency.png")),
    )?;
    print_ranking(&board);
    outln!(
        "suite v{} {} tier: {} tracks in {:.0} s; wrote {}",
        board.suite_version,
        run.tier.name(),
        board.tracks.len(),
        started.elapsed().as_secs_f64(),
        run.out.join("leaderboard.md").display()
    );
    Ok(())
}

/// Merges the shard folders of the track `name` in `dir` into `dir`'s sweep outputs, refusing
/// shards of another definition than `definition_sha256` (or a missing cell); returns the
/// merged cells.
fn merged_shards(
    dir: &Path,
    name: &str,
    definition_sha256: &str,
    width: Option<FigureWidth>,
) -> Result<Vec<handeye_scenarios::sweep::CellRecord>> {
    let shards = shard_dirs(dir);
    if shards.is_empty() {
        bail!(
            "track {name}: {} holds no shard folders while other tracks' do: run every shard \
             of the suite into the folder first",
            dir.display()
        );
    }
    for shard in &shards {
        let manifest = handeye_scenarios::sweep::Manifest::read(shard)?
            .with_context(|| format!("{}: no sweep.json", shard.display()))?;
        if manifest.definition_sha256 != definition_sha256 {
            bail!(
                "{} holds cells of another definition of track {name} (another tier, methods, \
                 joining files or handeye version)",
                shard.display()
            );
        }
    }
    // A shard that drew none of the track's cells has no journal.
    let shards: Vec<PathBuf> = shards
        .into_iter()
        .filter(|s| s.join("cells.jsonl").exists())
        .collect();
    if shards.is_empty() {
        bail!(
            "track {name}: no shard in {} has run a cell yet",
            dir.display()
        );
    }
    crate::sweep::report(&shards, dir, false, width).with_context(|| format!("track {name}"))?;
    let mut records = Vec::new();
    for shard in &shards {
        records.extend(read_journal(&shard.join("cells.jsonl"), false)?);
    }
    records.sort_by_key(|r| r.cell);
    records.dedup_by_key(|r| r.cell);
    Ok(records)
}

/// The ranking on the console.
fn print_ranking(board: &Leaderboard) {
    outln!(
        "\n{:>4}  {:<22} {:>8} {:>7} {:>8}",
        "rank",
        "method",
        "score",
        "tracks",
        "failed"
    );
    for r in &board.ranking {
        outln!(
            "{:>4}  {:<22} {:>8.3} {:>7} {:>7.1}%",
            r.rank,
            r.method,
            r.score,
            r.tracks,
            100.0 * r.failure_rate
        );
    }
    outln!();
    for track in &board.tracks {
        let trials: usize = track.cells.iter().map(|c| c.trials).sum();
        for m in &track.methods {
            let failed = m.failed_trials();
            if failed == 0 {
                continue;
            }
            let every = if failed == trials { "warning: " } else { "" };
            outln!(
                "{every}{} failed {failed} of {trials} trials in {}: {}",
                m.method,
                track.name,
                m.first_failure.as_deref().unwrap_or("no reason recorded")
            );
        }
    }
}

/// Reruns what the leaderboard at `path` names into `out` and compares every figure (timings
/// and the handeye version aside): exit 0 when all are reproduced, 1 naming those that are not.
pub fn verify(path: &Path, suite_dir: &Path, out: &Path) -> Result<ExitCode> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?;
    let version = value
        .get("schema_version")
        .and_then(serde_json::Value::as_u64);
    if version != Some(u64::from(LEADERBOARD_SCHEMA_VERSION)) {
        bail!(
            "{}: not a leaderboard of schema version {LEADERBOARD_SCHEMA_VERSION} (its \
             schema_version: {})",
            path.display(),
            version.map_or("none".into(), |v| v.to_string())
        );
    }
    let board: Leaderboard = serde_json::from_value(value.clone())
        .with_context(|| format!("{}: not a leaderboard", path.display()))?;
    let mut notes = Vec::new();
    let mut suite = Suite::load(suite_dir)?;
    // A leaderboard of another version is verified against that version's folder beside this
    // one (`scenarios/suite/v1` for a version 1 leaderboard), where it is there.
    let sibling = suite_dir.with_file_name(format!("v{}", board.suite_version));
    let other = (suite.file.version != board.suite_version)
        .then(|| Suite::load(&sibling).ok())
        .flatten()
        .filter(|other| other.file.version == board.suite_version);
    let suite_dir: &Path = match other {
        Some(other) => {
            notes.push(format!(
                "the leaderboard is of suite version {}: verified against {}",
                board.suite_version,
                sibling.display()
            ));
            suite = other;
            &sibling
        }
        None => suite_dir,
    };
    if suite.file.version != board.suite_version {
        bail!(
            "{} is of suite version {}, {} holds version {}: give --suite-dir the folder of \
             version {}",
            path.display(),
            board.suite_version,
            suite_dir.display(),
            suite.file.version,
            board.suite_version
        );
    }
    if suite.sha256 != board.suite_sha256 {
        notes.push(format!(
            "{}/suite.toml differs from the one that made the leaderboard",
            suite_dir.display()
        ));
    }
    if board.handeye_version != env!("CARGO_PKG_VERSION") {
        notes.push(format!(
            "the leaderboard was made by handeye {}, this is {}",
            board.handeye_version,
            env!("CARGO_PKG_VERSION")
        ));
    }
    let files: Vec<PathBuf> = board
        .joined
        .iter()
        .map(|j| PathBuf::from(&j.path))
        .collect();
    suite_run_of(&board, suite_dir, &files, out)?;
    let written = out.join("leaderboard.json");
    let rerun: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(&written)
            .with_context(|| format!("cannot read {}", written.display()))?,
    )?;
    let found = differences(&value, &rerun);
    for note in &notes {
        outln!("note: {note}");
    }
    if found.is_empty() {
        outln!(
            "verified: every figure of {} ({} tracks, {} methods) reproduced",
            path.display(),
            board.tracks.len(),
            board.ranking.len()
        );
        return Ok(ExitCode::SUCCESS);
    }
    outln!(
        "NOT verified: {} figure{} of {} not reproduced:",
        found.len(),
        if found.len() == 1 { "" } else { "s" },
        path.display()
    );
    for line in found.iter().take(20) {
        outln!("  {line}");
    }
    if found.len() > 20 {
        outln!("  ... and {} more", found.len() - 20);
    }
    Ok(ExitCode::from(1))
}

/// Runs the suite as `board` records it was run (tier, methods, joining files) into `out`.
fn suite_run_of(
    board: &Leaderboard,
    suite_dir: &Path,
    files: &[PathBuf],
    out: &Path,
) -> Result<()> {
    for (file, joined) in files.iter().zip(&board.joined) {
        let now = handeye_scenarios::sweep::sha256_hex(
            &std::fs::read(file).with_context(|| format!("cannot read {}", file.display()))?,
        );
        if now != joined.sha256 {
            outln!(
                "note: {} differs from the file that made the leaderboard",
                file.display()
            );
        }
    }
    suite(&SuiteRun {
        suite: suite_dir,
        tier: board.tier,
        files,
        methods: &board.methods_filter,
        out,
        width: None,
        shard: None,
        library: &[],
        stop: &|| Ok(()),
    })
}
