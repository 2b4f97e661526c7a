//! Reading a scenario file: TOML with every key located (line and column) for later errors,
//! overrides of single keys, and the derived views (methods, unit warnings).

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

use handeye_solver::Method;

use super::check::check;
use super::*;

/// valid TOML and so has no parsed keys.
fn key_on_line(source: &str, offset: usize) -> Option<String> {
    let start = source[..offset.min(source.len())]
        .rfind('\n')
        .map_or(0, |i| i + 1);
    let line = source[start..].lines().next()?;
    let (key, _) = line.split_once('=')?;
    let key = key.trim();
    (!key.is_empty() && !key.starts_with('[')).then(|| key.to_string())
}

/// TOML text as `T`; an error is located at its line, column and key.
fn deserialize<T: serde::de::DeserializeOwned>(
    source: &str,
    path: &Path,
) -> Result<T, ScenarioError> {
    toml::from_str(source).map_err(|e| {
        let offset = e.span().map_or(0, |s| s.start);
        let (line, column) = line_column(source, offset);
        ScenarioError {
            file: path.display().to_string(),
            line,
            column,
            key: spans::key_at(source, offset)
                .or_else(|| key_on_line(source, offset))
                .unwrap_or_else(|| "-".into()),
            message: e.message().trim().to_string(),
        }
    })
}

/// The checks' error maker for the file `path` holding `source`: a message about the value at
/// a dotted key, located at its line and column.
fn failure_in<'a>(
    source: &'a str,
    path: &'a Path,
) -> impl Fn(&[&str], String) -> ScenarioError + 'a {
    move |key: &[&str], message: String| {
        let span: Range<usize> = spans::find(source, key).unwrap_or(0..0);
        let (line, column) = line_column(source, span.start);
        ScenarioError {
            file: path.display().to_string(),
            line,
            column,
            key: key.join("."),
            message,
        }
    }
}

/// The text of the file `path`, or an error naming it.
fn read_source(path: &Path) -> Result<String, ScenarioError> {
    std::fs::read_to_string(path).map_err(|e| ScenarioError {
        file: path.display().to_string(),
        line: 1,
        column: 1,
        key: "-".into(),
        message: format!("cannot read the file: {e}"),
    })
}

/// The `[rig]` table of a TOML file, whatever else the file holds.
#[derive(serde::Deserialize)]
struct RigTable {
    /// The table; absent, every key's default (the seed's rectified pair).
    #[serde(default)]
    rig: RigSection,
}

/// Reads the rig of a rig file: the `[rig]` table of a TOML file (a scenario file, or the
/// `rig.toml` of `handeye render --stations`) with its camera files relative to the file,
/// checked as a scenario's is; every problem names the file, the line and the key.
pub fn read_rig(path: &Path) -> Result<handeye_solver::Rig, ScenarioError> {
    let source = read_source(path)?;
    let table: RigTable = deserialize(&source, path)?;
    super::check_cell::check_rig(&table.rig, folder_of(path), &failure_in(&source, path))
}

/// The `[board]` table of a TOML file, whatever else the file holds.
#[derive(serde::Deserialize)]
struct BoardTable {
    /// The table; absent, every key's default (the seed's dot board).
    #[serde(default)]
    board: super::cell::BoardSection,
}

/// Reads the board of a board file: the `[board]` table of a TOML file (a scenario file, or
/// the `board.toml` of `handeye render --stations`), checked as a scenario's is (the mount's
/// keys are read and left alone); every problem names the file, the line and the key.
pub fn read_board(path: &Path) -> Result<handeye_solver::target::Target, ScenarioError> {
    let source = read_source(path)?;
    let table: BoardTable = deserialize(&source, path)?;
    super::check_cell::check_board(&table.board, &failure_in(&source, path))?;
    Ok(table.board.target())
}

/// The folder a scenario file's relative paths (camera files) start from.
fn folder_of(path: &Path) -> &Path {
    path.parent().unwrap_or(Path::new("."))
}

/// Byte offset to 1-based (line, column).
fn line_column(source: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(source.len());
    let before = &source[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rfind('\n').map_or(offset, |i| offset - i - 1) + 1;
    (line, column)
}

/// The span of the value at `path` (dotted keys from the top) in a TOML document, and the
/// path of the innermost key whose value contains `offset`.
mod spans {
    use std::ops::Range;

    use toml::de::{DeTable, DeValue};

    /// Span of the value at `path`, or of the deepest table on the way that exists. A number
    /// after an array's key picks its element (`external.0.name`).
    pub fn find(source: &str, path: &[&str]) -> Option<Range<usize>> {
        let root = DeTable::parse(source).ok()?;
        let mut table = root.get_ref();
        let mut span = None;
        let mut i = 0;
        while i < path.len() {
            let Some(mut value) = table.get(path[i]) else {
                return span;
            };
            span = Some(value.span());
            while let (DeValue::Array(items), Some(index)) = (
                value.get_ref(),
                path.get(i + 1).and_then(|k| k.parse::<usize>().ok()),
            ) {
                let Some(item) = items.get(index) else {
                    return span;
                };
                value = item;
                span = Some(value.span());
                i += 1;
            }
            match value.get_ref() {
                DeValue::Table(t) if i + 1 < path.len() => table = t,
                _ => return span,
            }
            i += 1;
        }
        span
    }

    /// The dotted key whose key or value holds `offset` (innermost), if any.
    pub fn key_at(source: &str, offset: usize) -> Option<String> {
        let root = DeTable::parse(source).ok()?;
        search(root.get_ref(), offset).map(|path| path.join("."))
    }

    fn search(table: &DeTable<'_>, offset: usize) -> Option<Vec<String>> {
        for (key, value) in table.iter() {
            let here = key.span().contains(&offset) || value.span().contains(&offset);
            let deeper = match value.get_ref() {
                DeValue::Table(t) => search(t, offset),
                _ => None,
            };
            if deeper.is_some() || here {
                let mut path = vec![key.get_ref().to_string()];
                path.extend(deeper.unwrap_or_default());
                return Some(path);
            }
        }
        None
    }
}

impl Scenario {
    /// Reads and checks a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        Self::parse(&read_source(path)?, path)
    }

    /// The built-in reference scenario: every key at its default (the seed's rig and board, the
    /// KR 6 R900, the seed protocol), named `reference`.
    pub fn reference() -> Self {
        Self {
            file: ScenarioFile {
                name: "reference".into(),
                description: String::new(),
                seed: default_seed(),
                trials: default_trials(),
                setup: SetUp::EyeToHand,
                observer: default_observer(),
                methods: Vec::new(),
                robot: RobotSection::default(),
                rig: RigSection::default(),
                rig_error: RigErrorSection::default(),
                board: BoardSection::default(),
                protocol: ProtocolSection::default(),
                image_noise: ImageNoiseSection::default(),
                analytic: AnalyticSection::default(),
                evaluation: EvaluationSection::default(),
                workcell: None,
                outliers: OutliersSection::default(),
                robust: RobustSection::default(),
                thresholds: BTreeMap::new(),
                external: Vec::new(),
                detector: super::BUILT_IN_DETECTOR.into(),
                external_detector: Vec::new(),
            },
            path: PathBuf::from("<built-in reference scenario>"),
            rig: RigSection::default().stereo_rig().into(),
            methods: Method::ALL
                .map(|m| MethodRun::plain(MethodId::BuiltIn(m)))
                .to_vec(),
            source: String::new(),
        }
    }

    /// Parses and checks scenario text; `path` names it in errors.
    pub fn parse(source: &str, path: &Path) -> Result<Self, ScenarioError> {
        let file: ScenarioFile = deserialize(source, path)?;
        let fail = failure_in(source, path);
        let (methods, rig) = check(&file, folder_of(path), &fail)?;
        Ok(Self {
            file,
            path: path.to_path_buf(),
            methods,
            rig,
            source: source.to_string(),
        })
    }

    /// An error about the value at `key` (dotted path from the top), located in the file; a key
    /// the file does not set is said to be at its default.
    pub fn error_at(&self, key: &[&str], message: String) -> ScenarioError {
        locate(&self.source, &self.path.display().to_string(), key, message)
    }

    /// Values that pass the range checks but are implausible in their key's unit (a length in
    /// metres where the key is in millimetres, ...), located like errors, for a command to print
    /// as warnings before it runs.
    pub fn unit_warnings(&self) -> Vec<ScenarioError> {
        let f = &self.file;
        let norm = |v: &[f64; 3]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let checks: [(&[&str], bool, String); 5] = [
            (
                &["rig", "baseline_mm"],
                f.rig.baseline_mm < 10.0,
                format!(
                    "a {} mm baseline is implausibly short for a stereo rig: the key is in \
                     millimetres (150 for 0.15 m)",
                    f.rig.baseline_mm
                ),
            ),
            (
                &["rig", "position_mm"],
                f.setup == SetUp::EyeToHand && norm(&f.rig.position_mm()) < 100.0,
                format!(
                    "the rig is {:.3} mm from the robot base's origin: the key is in millimetres \
                     (1200 for 1.2 m)",
                    norm(&f.rig.position_mm())
                ),
            ),
            (
                &["board", "pitch_mm"],
                f.board.pitch_mm < 1.0,
                format!(
                    "a dot pitch of {} mm is implausibly small: the key is in millimetres",
                    f.board.pitch_mm
                ),
            ),
            (
                &["protocol", "home_in_camera_mm"],
                f.protocol.home_in_camera_mm[2] < 50.0,
                format!(
                    "the board is {} mm in front of the camera at home: the key is in millimetres",
                    f.protocol.home_in_camera_mm[2]
                ),
            ),
            (
                &["protocol", "seed_translation_mm"],
                f.protocol.seed_translation_mm < 1.0,
                format!(
                    "seed translations of {} mm are implausibly short: the key is in millimetres",
                    f.protocol.seed_translation_mm
                ),
            ),
        ];
        checks
            .into_iter()
            .filter(|(_, implausible, _)| *implausible)
            .map(|(key, _, message)| self.error_at(key, message))
            .collect()
    }
}

/// An error about the value at `key` in `source` (the text of `file`); a key the text does not
/// set is placed at the start with a note that its default applies.
pub(crate) fn locate(source: &str, file: &str, key: &[&str], message: String) -> ScenarioError {
    let (line, column, message) = match spans::find(source, key) {
        Some(span) => {
            let (line, column) = line_column(source, span.start);
            (line, column, message)
        }
        None => (
            1,
            1,
            format!("{message} (the key is not in the file: its default applies)"),
        ),
    };
    ScenarioError {
        file: file.into(),
        line,
        column,
        key: key.join("."),
        message,
    }
}

/// Sets the dotted `key` in a TOML table, making the tables on its way.
pub(crate) fn set_key(
    table: &mut toml::Table,
    key: &str,
    value: toml::Value,
) -> Result<(), String> {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().ok_or("an empty key")?;
    let mut t = table;
    for p in parts {
        t = t
            .entry(p)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| format!("`{p}` is not a table"))?;
    }
    t.insert(last.into(), value);
    Ok(())
}

/// A value given on the command line for a scenario key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum KeyValue {
    /// A real number.
    Float(f64),
    /// A whole number.
    Integer(i64),
}

impl From<KeyValue> for toml::Value {
    fn from(v: KeyValue) -> Self {
        match v {
            KeyValue::Float(x) => toml::Value::Float(x),
            KeyValue::Integer(n) => toml::Value::Integer(n),
        }
    }
}

impl Scenario {
    /// The scenario with command-line values in place of its keys (`(option, dotted key,
    /// value)`), checked as the file's keys are: an out-of-range value is an error that names
    /// the option and the key it overrides.
    pub fn with_overrides(
        self,
        overrides: &[(&str, &str, KeyValue)],
    ) -> Result<Self, ScenarioError> {
        let on_command_line = |option: &str, message: String| ScenarioError {
            file: "command line".into(),
            line: 0,
            column: 0,
            key: option.into(),
            message,
        };
        let mut table = toml::Table::try_from(&self.file)
            .map_err(|e| on_command_line("-", format!("cannot apply the options: {e}")))?;
        for (option, key, value) in overrides {
            set_key(&mut table, key, (*value).into()).map_err(|e| on_command_line(option, e))?;
        }
        let file: ScenarioFile = table
            .try_into()
            .map_err(|e: toml::de::Error| on_command_line("-", e.message().to_string()))?;
        let fail = |path: &[&str], message: String| {
            let key = path.join(".");
            match overrides.iter().find(|(_, k, _)| *k == key) {
                Some((option, _, _)) => on_command_line(
                    option,
                    format!("{message} (overriding `{key}` of {})", self.path.display()),
                ),
                None => self.error_at(path, message),
            }
        };
        let (methods, rig) = check(&file, folder_of(&self.path), &fail)?;
        Ok(Self {
            file,
            methods,
            rig,
            ..self
        })
    }
}
