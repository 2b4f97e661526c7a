//! The error sources of a scenario, one module each, owning the section's keys (a serde
//! struct), their documentation ([`KeyDoc`], rendered into `scenarios/README.md` and held
//! current by a test), their checks, and the per-trial draws (each from a stream of its own).
//! Adding a source is adding a module here. So far [`rig_error`] has moved in; the others
//! still live in `scenario`, `runner` and `handeye_sim::noise` (issue 27).

pub mod rig_error;

/// What a numeric key holds, which sets its range.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KeyKind {
    /// An error of either sign, within `max` of zero.
    Error,
    /// A per-trial 1-sigma, from 0 to `max`.
    Sigma,
}

/// The unit of a key, as messages and tables write it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// Pixels.
    Px,
    /// Millimetres.
    Mm,
    /// Degrees.
    Deg,
    /// No unit.
    None,
}

impl Unit {
    /// In a check's message.
    fn in_message(self) -> &'static str {
        match self {
            Unit::Px => "px",
            Unit::Mm => "mm",
            Unit::Deg => "degrees",
            Unit::None => "(unitless)",
        }
    }

    /// In a key table.
    fn in_table(self) -> &'static str {
        match self {
            Unit::Px => "px",
            Unit::Mm => "mm",
            Unit::Deg => "deg",
            Unit::None => "-",
        }
    }
}

/// One numeric key of a section `S`: its name, unit, range and meaning, and how to read it
/// from the section (its default is read from `S::default()`).
pub struct KeyDoc<S> {
    /// The key's name in its section.
    pub name: &'static str,
    /// Its unit.
    pub unit: Unit,
    /// An error or a sigma.
    pub kind: KeyKind,
    /// The largest magnitude a file may give.
    pub max: f64,
    /// What it means, for the key table.
    pub meaning: &'static str,
    /// Its value in a section.
    pub value: fn(&S) -> f64,
}

/// A key whose value is out of its range: the key and the message.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyProblem {
    /// The key's name in its section.
    pub key: &'static str,
    /// What was expected and what the file gave.
    pub message: String,
}

impl<S> KeyDoc<S> {
    /// The smallest and largest value a file may give.
    pub fn range(&self) -> (f64, f64) {
        match self.kind {
            KeyKind::Error => (-self.max, self.max),
            KeyKind::Sigma => (0.0, self.max),
        }
    }

    /// Checks the key's value in `section` against its range.
    pub fn check(&self, section: &S) -> Result<(), KeyProblem> {
        let value = (self.value)(section);
        let (low, high) = self.range();
        if (low..=high).contains(&value) {
            return Ok(());
        }
        let what = match self.kind {
            KeyKind::Error => "an error",
            KeyKind::Sigma => "a per-trial sigma",
        };
        Err(KeyProblem {
            key: self.name,
            message: format!(
                "expected {what} from {low} to {high} {}, got {value}",
                self.unit.in_message()
            ),
        })
    }
}

/// Checks every key of `keys` in `section`; the first out of range is the problem.
pub fn check_keys<S>(keys: &[KeyDoc<S>], section: &S) -> Result<(), KeyProblem> {
    keys.iter().try_for_each(|k| k.check(section))
}

/// The Markdown table of `keys`: key, unit, range, default, meaning.
pub fn key_table<S: Default>(keys: &[KeyDoc<S>]) -> String {
    let defaults = S::default();
    let mut table =
        String::from("| key | unit | range | default | meaning |\n|---|---|---|---|---|\n");
    for k in keys {
        let (low, high) = k.range();
        table.push_str(&format!(
            "| `{}` | {} | {low} to {high} | {} | {} |\n",
            k.name,
            k.unit.in_table(),
            (k.value)(&defaults),
            k.meaning
        ));
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The key tables of `scenarios/README.md` are the ones the key definitions give; with
    /// `HANDEYE_BLESS_KEYS=1` the test writes them instead.
    #[test]
    fn the_readme_key_tables_are_generated_from_the_key_definitions() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md");
        let mut text = std::fs::read_to_string(&path).expect("scenarios/README.md");
        let tables = [("rig_error", key_table(rig_error::KEYS))];
        let mut stale = Vec::new();
        for (section, table) in tables {
            let (open, close) = (format!("<!-- keys: {section} -->\n"), "<!-- /keys -->");
            let start = text.find(&open).expect("the section's key-table marker") + open.len();
            let end = start + text[start..].find(close).expect("the marker's end");
            if text[start..end] != table {
                stale.push(section);
                text.replace_range(start..end, &table);
            }
        }
        if std::env::var_os("HANDEYE_BLESS_KEYS").is_some() {
            std::fs::write(&path, text).expect("README written");
        } else {
            assert!(
                stale.is_empty(),
                "scenarios/README.md's key tables of {stale:?} are stale: run \
                 `HANDEYE_BLESS_KEYS=1 cargo test -p handeye-scenarios --lib key_tables`"
            );
        }
    }
}
