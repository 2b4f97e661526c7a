//! The error sources of a scenario, one module each, owning the section's keys (a serde
//! struct), their documentation ([`KeyDoc`], rendered into `scenarios/README.md` and held
//! current by a test), their checks, and the per-trial draws (each from a stream of its own).
//! Adding a source is adding a module here. So far [`rig_error`], [`outliers`] and
//! [`image_noise`] have moved in; the others still live in `scenario`, `runner` and `handeye_sim::noise` (issue 27).

pub mod image_noise;
pub mod outliers;
pub mod rig_error;

/// The unit of a key, as messages and tables write it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// Pixels.
    Px,
    /// Millimetres.
    Mm,
    /// Degrees.
    Deg,
    /// No unit ("(unitless)" in messages).
    None,
    /// A fraction (no unit in messages).
    Fraction,
    /// A dimensionless factor (no unit in messages).
    Factor,
    /// Digital numbers of the output depth.
    Dn,
    /// Electrons.
    Electrons,
}

impl Unit {
    /// In a check's message.
    fn in_message(self) -> &'static str {
        match self {
            Unit::Px => " px",
            Unit::Mm => " mm",
            Unit::Deg => " degrees",
            Unit::None => " (unitless)",
            Unit::Fraction | Unit::Factor => "",
            Unit::Dn => " DN",
            Unit::Electrons => " electrons",
        }
    }

    /// In a key table.
    fn in_table(self) -> &'static str {
        match self {
            Unit::Px => "px",
            Unit::Mm => "mm",
            Unit::Deg => "deg",
            Unit::None | Unit::Fraction | Unit::Factor => "-",
            Unit::Dn => "DN",
            Unit::Electrons => "e-",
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
    /// What it is, for messages (`an error`, `a per-trial sigma`, `a fraction`).
    pub what: &'static str,
    /// The smallest value a file may give (or the bound above which it must lie, when
    /// `low_open`).
    pub low: f64,
    /// Whether `low` itself is refused.
    pub low_open: bool,
    /// The largest value a file may give (or the bound below which it must lie, when
    /// `high_open`).
    pub high: f64,
    /// Whether `high` itself is refused.
    pub high_open: bool,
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
    /// A key whose value may be anything from `low` to `high`, both included.
    pub const fn closed(
        name: &'static str,
        unit: Unit,
        what: &'static str,
        (low, high): (f64, f64),
        meaning: &'static str,
        value: fn(&S) -> f64,
    ) -> Self {
        Self {
            name,
            unit,
            what,
            low,
            low_open: false,
            high,
            high_open: false,
            meaning,
            value,
        }
    }

    /// Checks the key's value in `section` against its range.
    pub fn check(&self, section: &S) -> Result<(), KeyProblem> {
        let value = (self.value)(section);
        let above = if self.low_open {
            value > self.low
        } else {
            value >= self.low
        };
        let below = if self.high_open {
            value < self.high
        } else {
            value <= self.high
        };
        if above && below {
            return Ok(());
        }
        Err(KeyProblem {
            key: self.name,
            message: format!(
                "expected {} {}{}, got {value}",
                self.what,
                self.range(),
                self.unit.in_message()
            ),
        })
    }

    /// The range in words: `from 0 to 20`, or in interval notation where a bound is open
    /// (`in (0, 10]`).
    pub fn range(&self) -> String {
        if self.low_open || self.high_open {
            format!(
                "in {}{}, {}{}",
                if self.low_open { '(' } else { '[' },
                number(self.low),
                number(self.high),
                if self.high_open { ')' } else { ']' }
            )
        } else {
            format!("from {} to {}", number(self.low), number(self.high))
        }
    }
}

/// A bound as people read it: `1e9` rather than `1000000000`.
fn number(x: f64) -> String {
    if x.abs() >= 1e5 && x.fract() == 0.0 {
        format!("{x:e}")
    } else {
        x.to_string()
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
        let range = k.range();
        let range = range
            .strip_prefix("from ")
            .or_else(|| range.strip_prefix("in "))
            .unwrap_or(&range);
        table.push_str(&format!(
            "| `{}` | {} | {range} | {} | {} |\n",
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
        let tables = [
            ("rig_error", key_table(rig_error::KEYS)),
            (
                "image_noise",
                key_table(image_noise::KEYS) + image_noise::BIT_DEPTH_ROW,
            ),
            (
                "outliers",
                key_table(outliers::KEYS) + outliers::PIXEL_T_DOF_ROW,
            ),
        ];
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
