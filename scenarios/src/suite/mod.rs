//! The standard suite: a pinned set of tracks, each a sweep file of one error source, and tiers
//! that set each track's trials and cells; the methods of users' scenario files join every track
//! whose set-up and camera count they calibrate. [`score`] turns the tracks' cells into the
//! leaderboard.
//!
//! A suite version is a folder (`scenarios/suite/v2/`): `suite.toml` names the tracks and their
//! tiers, and the tracks' sweep files and base scenarios, beside it or, where a later version
//! keeps an earlier one's unchanged, in that version's folder (`../v1/`). A new track, or any
//! change to a track or its tiers, is a new version. Every version ships inside handeye
//! ([`shipped`]).

pub mod score;
pub mod shipped;

use std::path::{Path, PathBuf};

use handeye_solver::SetUp;
use serde::{Deserialize, Serialize};

use crate::scenario::{ExternalSection, Scenario, ScenarioError};
use crate::sweep::{Sweep, sha256_hex, sweep_error};

/// A tier of the suite: how many trials and cells each track runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Tier {
    /// A minute on a 2-core machine: one or two cells a track, few trials (CI runs it).
    Smoke,
    /// A quarter of an hour on a 2-core machine: the tracks' levels at enough trials for the
    /// efficiencies to within about 10 %.
    Standard,
    /// Every cell at many trials: meant for a cluster (`docs/cluster.md`).
    Full,
}

impl Tier {
    /// Every tier, smallest first.
    pub const ALL: [Tier; 3] = [Tier::Smoke, Tier::Standard, Tier::Full];

    /// Its name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Tier::Smoke => "smoke",
            Tier::Standard => "standard",
            Tier::Full => "full",
        }
    }
}

/// What a track shows for a method besides its errors: its statistical efficiency against the
/// bound (the track's noise is what the methods are told), or its bias (the track has a model
/// error the methods are not told of, so no efficiency is meaningful).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Shows {
    /// `(bound RMS / method RMS)^2` per block.
    Efficiency,
    /// The RMS error the bound does not explain, `sqrt(max(RMS^2 - bound^2, 0))` per block.
    Bias,
}

/// One tier of a track: trials per cell and the cells run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TierCells {
    /// Trials per cell.
    pub trials: usize,
    /// The cells run (indices in the sweep's grid order); absent: every cell.
    pub cells: Option<Vec<usize>>,
}

/// One `[[track]]` of `suite.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackSpec {
    /// The track's name (its output folder and its column in the leaderboard).
    pub name: String,
    /// Its sweep file, relative to `suite.toml`.
    pub sweep: PathBuf,
    /// What it measures, in a sentence (the leaderboard and `docs/suite.md` print it).
    pub measures: String,
    /// Efficiency or bias.
    pub shows: Shows,
    /// The smoke tier.
    pub smoke: TierCells,
    /// The standard tier.
    pub standard: TierCells,
    /// The full tier.
    pub full: TierCells,
}

impl TrackSpec {
    /// Its cells and trials in `tier`.
    pub fn tier(&self, tier: Tier) -> &TierCells {
        match tier {
            Tier::Smoke => &self.smoke,
            Tier::Standard => &self.standard,
            Tier::Full => &self.full,
        }
    }
}

/// `suite.toml` as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteFile {
    /// The suite's version (the folder's `vN`).
    pub version: u32,
    /// The tracks, in the leaderboard's order.
    #[serde(rename = "track")]
    pub tracks: Vec<TrackSpec>,
}

/// A loaded suite version.
#[derive(Debug, Clone)]
pub struct Suite {
    /// `suite.toml`.
    pub file: SuiteFile,
    /// Its folder.
    pub dir: PathBuf,
    /// SHA-256 of `suite.toml`, hex.
    pub sha256: String,
}

/// A user's scenario file whose `[[external]]` methods join the suite's tracks.
#[derive(Debug, Clone)]
pub struct JoiningFile {
    /// The file as given.
    pub path: PathBuf,
    /// SHA-256 of its text, hex.
    pub sha256: String,
    /// Its external methods, each `dir` made absolute (their commands run where the file says,
    /// whatever track they join).
    pub externals: Vec<ExternalSection>,
}

/// A track ready to run in one tier: its definition and its sweep with the tier, the method
/// selection and the joining methods applied.
pub struct Track {
    /// Its entry in `suite.toml`.
    pub spec: TrackSpec,
    /// The sweep to run.
    pub sweep: Sweep,
    /// SHA-256 of the track's sweep file, hex.
    pub sweep_sha256: String,
    /// External methods of the joining files that do not join this track, each with why.
    pub not_joined: Vec<(String, String)>,
}

impl Suite {
    /// Reads `dir/suite.toml` and checks its tracks' names and tiers (the sweeps themselves are
    /// read by [`Suite::tracks`]).
    pub fn load(dir: &Path) -> Result<Self, ScenarioError> {
        let path = dir.join("suite.toml");
        let text = std::fs::read_to_string(&path).map_err(|e| {
            sweep_error(
                &path,
                "-",
                format!(
                    "cannot read the suite definition: {e} (give --suite-dir the folder of a \
                     suite version, or leave it out for the version shipped with handeye)"
                ),
            )
        })?;
        let file: SuiteFile = toml::from_str(&text).map_err(|e| {
            let offset = e.span().map_or(0, |s| s.start);
            ScenarioError {
                line: text[..offset.min(text.len())].matches('\n').count() + 1,
                ..sweep_error(&path, "-", e.message().trim().to_string())
            }
        })?;
        for (k, track) in file.tracks.iter().enumerate() {
            if !crate::scenario::is_method_name(&track.name) {
                return Err(sweep_error(
                    &path,
                    &format!("track[{k}].name"),
                    "a track name is 1-64 lowercase letters, digits or '-'".into(),
                ));
            }
            if file.tracks[..k].iter().any(|t| t.name == track.name) {
                return Err(sweep_error(
                    &path,
                    &format!("track[{k}].name"),
                    format!("two tracks are named {}", track.name),
                ));
            }
            for tier in Tier::ALL {
                if track.tier(tier).trials == 0 {
                    return Err(sweep_error(
                        &path,
                        &format!("track[{k}].{}.trials", tier.name()),
                        "a tier runs at least one trial a cell".into(),
                    ));
                }
            }
        }
        Ok(Self {
            file,
            dir: dir.to_path_buf(),
            sha256: sha256_hex(text.as_bytes()),
        })
    }

    /// The tracks of `tier`, each with the joining files' external methods that calibrate its
    /// set-up and camera count added to its methods, and with `only` (when not empty) limiting
    /// every track's methods to those named. A track left with no method is dropped; a name of
    /// `only` that no track runs is an error.
    pub fn tracks(
        &self,
        tier: Tier,
        joining: &[JoiningFile],
        only: &[String],
    ) -> Result<Vec<Track>, ScenarioError> {
        let externals: Vec<&ExternalSection> = joining.iter().flat_map(|j| &j.externals).collect();
        let mut tracks = Vec::new();
        let mut named = vec![false; only.len()];
        for spec in &self.file.tracks {
            let path = self.dir.join(&spec.sweep);
            let text = std::fs::read(&path).map_err(|e| {
                sweep_error(&path, "-", format!("cannot read the track's sweep: {e}"))
            })?;
            let cells = spec.tier(tier).clone();
            let not_joined = std::cell::RefCell::new(Vec::new());
            let runs = std::cell::RefCell::new(Vec::new());
            let sweep = Sweep::load_edited(&path, &|file, base| {
                file.name = spec.name.clone();
                file.trials = Some(cells.trials);
                file.cells = cells.cells.clone();
                let (setup, cameras) = setup_and_cameras(base)?;
                let mut methods = methods_of(base)?;
                let mut joined = Vec::new();
                for e in &externals {
                    if let Some(why) = cannot_join(e, setup, cameras) {
                        not_joined.borrow_mut().push((e.name.clone(), why));
                        continue;
                    }
                    methods.push(e.name.clone());
                    joined.push(toml::Value::try_from(e).map_err(|e| e.to_string())?);
                }
                if !only.is_empty() {
                    methods.retain(|m| only.contains(m));
                }
                runs.borrow_mut().clone_from(&methods);
                base.insert(
                    "methods".into(),
                    toml::Value::Array(methods.into_iter().map(toml::Value::String).collect()),
                );
                base.insert("external".into(), toml::Value::Array(joined));
                Ok(())
            })?;
            let runs = runs.into_inner();
            if runs.is_empty() {
                continue;
            }
            for (k, name) in only.iter().enumerate() {
                named[k] |= runs.contains(name);
            }
            tracks.push(Track {
                spec: spec.clone(),
                sweep,
                sweep_sha256: sha256_hex(&text),
                not_joined: not_joined.into_inner(),
            });
        }
        if let Some(k) = named.iter().position(|n| !n) {
            return Err(sweep_error(
                &self.dir.join("suite.toml"),
                "--method",
                format!(
                    "no track of this tier runs a method named {} (`handeye methods` lists \
                     them; an external method joins with its scenario file)",
                    only[k]
                ),
            ));
        }
        Ok(tracks)
    }
}

/// The set-up and camera count of a base scenario's table.
fn setup_and_cameras(base: &toml::Table) -> Result<(SetUp, u32), String> {
    let setup = match base.get("setup").and_then(toml::Value::as_str) {
        None | Some("eye-to-hand") => SetUp::EyeToHand,
        Some("eye-in-hand") => SetUp::EyeInHand,
        Some(other) => return Err(format!("the base scenario's setup {other:?} is unknown")),
    };
    let cameras = base
        .get("rig")
        .and_then(|r| r.get("cameras"))
        .and_then(toml::Value::as_integer)
        .unwrap_or(2);
    Ok((setup, u32::try_from(cameras).unwrap_or(0)))
}

/// The `methods` of a base scenario's table (a track names its methods).
fn methods_of(base: &toml::Table) -> Result<Vec<String>, String> {
    base.get("methods")
        .and_then(toml::Value::as_array)
        .ok_or("a track's base scenario names its methods")?
        .iter()
        .map(|m| {
            m.as_str()
                .map(String::from)
                .ok_or_else(|| "a method is a name".to_string())
        })
        .collect()
}

/// Why `external` cannot run in a track of `setup` with `cameras` cameras, or `None` when it can.
fn cannot_join(external: &ExternalSection, setup: SetUp, cameras: u32) -> Option<String> {
    if !external.setups.contains(&setup) {
        return Some(format!("it does not calibrate {setup} (its `setups`)"));
    }
    if !external.cameras.contains(&cameras) {
        return Some(format!(
            "it does not calibrate from {cameras} camera{} (its `cameras`)",
            if cameras == 1 { "" } else { "s" }
        ));
    }
    None
}

impl JoiningFile {
    /// Reads a scenario file (checked as a scenario) for its external methods.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let scenario = Scenario::load(path)?;
        let text = std::fs::read(path)
            .map_err(|e| sweep_error(path, "-", format!("cannot read the file: {e}")))?;
        if scenario.file.external.is_empty() {
            return Err(sweep_error(
                path,
                "external",
                "the file has no [[external]] method to join the suite with".into(),
            ));
        }
        let folder = path.parent().unwrap_or(Path::new("."));
        let folder = std::path::absolute(if folder.as_os_str().is_empty() {
            Path::new(".")
        } else {
            folder
        })
        .map_err(|e| sweep_error(path, "-", format!("cannot resolve its folder: {e}")))?;
        let externals = scenario
            .file
            .external
            .iter()
            .map(|e| ExternalSection {
                dir: Some(e.dir.as_ref().map_or(folder.clone(), |d| folder.join(d))),
                ..e.clone()
            })
            .collect();
        Ok(Self {
            path: path.to_path_buf(),
            sha256: sha256_hex(&text),
            externals,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped suite versions load: every track of every tier builds its cells, the tiers'
    /// cells are in their grids and the smoke tier is a subset of the standard one; version 2
    /// keeps version 1's tracks and changes one track's tiers; version 3 keeps version 2's
    /// tracks and tiers and adds the targets track, each cell a board of its own kind.
    #[test]
    fn every_track_of_every_tier_of_the_shipped_suite_loads() {
        let load = |version: u32| {
            let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("suite/v{version}"));
            let suite = Suite::load(&dir).unwrap_or_else(|e| panic!("v{version}: {e}"));
            assert_eq!(suite.file.version, version);
            suite
        };
        let (v1, suite) = (load(1), load(2));
        let names = |s: &Suite| {
            s.file
                .tracks
                .iter()
                .map(|t| t.name.clone())
                .collect::<Vec<_>>()
        };
        assert_eq!(names(&v1), names(&suite));
        let changed: Vec<&str> = v1
            .file
            .tracks
            .iter()
            .zip(&suite.file.tracks)
            .filter(|(a, b)| a.standard != b.standard || a.smoke != b.smoke)
            .map(|(a, _)| a.name.as_str())
            .collect();
        assert_eq!(changed, ["image-noise"]);
        let v3 = load(3);
        let v3_names = names(&v3);
        let kept: Vec<&String> = v3_names.iter().filter(|n| *n != "targets").collect();
        assert_eq!(kept, names(&suite).iter().collect::<Vec<_>>());
        for (old, new) in suite
            .file
            .tracks
            .iter()
            .zip(v3.file.tracks.iter().filter(|t| t.name != "targets"))
        {
            assert_eq!(
                (&old.smoke, &old.standard),
                (&new.smoke, &new.standard),
                "{}",
                old.name
            );
        }
        let targets = v3.tracks(Tier::Standard, &[], &[]).unwrap();
        let targets = targets
            .iter()
            .find(|t| t.spec.name == "targets")
            .expect("the targets track");
        let kinds: Vec<&str> = targets
            .sweep
            .cells
            .iter()
            .map(|(_, s)| s.file.board.target().kind())
            .collect();
        assert_eq!(kinds, ["dots", "chessboard", "charuco"]);
        for s in [&v1, &suite, &v3] {
            for tier in Tier::ALL {
                let tracks = s
                    .tracks(tier, &[], &[])
                    .unwrap_or_else(|e| panic!("{}: {e}", tier.name()));
                assert_eq!(tracks.len(), s.file.tracks.len(), "{}", tier.name());
            }
            for track in &s.file.tracks {
                let (smoke, standard) = (&track.smoke.cells, &track.standard.cells);
                if let (Some(smoke), Some(standard)) = (smoke, standard) {
                    assert!(smoke.iter().all(|c| standard.contains(c)), "{}", track.name);
                }
            }
        }
        let only = ["ml-refine".to_string()];
        let tracks = suite.tracks(Tier::Smoke, &[], &only).unwrap();
        assert!(
            tracks
                .iter()
                .all(|t| t.sweep.cells[0].1.file.methods == only)
        );
        let bad = ["no-such-method".to_string()];
        assert!(suite.tracks(Tier::Smoke, &[], &bad).is_err());
    }
}
