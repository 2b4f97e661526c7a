//! Numeric scenario keys described once: name, unit, range and meaning ([`KeyDoc`]). The
//! same description checks a file's value ([`check_keys`], a [`KeyProblem`] naming the key and
//! what was expected) and writes the key table of `scenarios/README.md` ([`key_table`]; a test
//! holds the committed tables current).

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
    /// Kilograms.
    Kg,
    /// Seconds.
    Seconds,
    /// A count (no unit in messages).
    Count,
}

impl Unit {
    /// In a check's message.
    fn in_message(self) -> &'static str {
        match self {
            Unit::Px => " px",
            Unit::Mm => " mm",
            Unit::Deg => " degrees",
            Unit::None => " (unitless)",
            Unit::Fraction | Unit::Factor | Unit::Count => "",
            Unit::Dn => " DN",
            Unit::Electrons => " electrons",
            Unit::Kg => " kg",
            Unit::Seconds => " s",
        }
    }

    /// In a key table.
    fn in_table(self) -> &'static str {
        match self {
            Unit::Px => "px",
            Unit::Mm => "mm",
            Unit::Deg => "deg",
            Unit::None | Unit::Fraction | Unit::Factor | Unit::Count => "-",
            Unit::Dn => "DN",
            Unit::Electrons => "e-",
            Unit::Kg => "kg",
            Unit::Seconds => "s",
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

    /// The key with `low` itself refused: `(low, high]`.
    pub const fn open_low(self) -> Self {
        Self {
            low_open: true,
            ..self
        }
    }

    /// The key with `high` itself refused: `[low, high)`.
    pub const fn open_high(self) -> Self {
        Self {
            high_open: true,
            ..self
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

/// A bound as people read it: `1e9` rather than `1000000000` (from a million), `inf` for
/// no bound.
fn number(x: f64) -> String {
    if x.is_infinite() {
        if x > 0.0 { "inf".into() } else { "-inf".into() }
    } else if x.abs() >= 1e6 && x.fract() == 0.0 {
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
