//! A sweep folder's manifest (`sweep.json`): the definition that made its cells, so that a
//! resume or a merge refuses cells of another definition.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::Axis;

/// What a sweep's output folder records (`sweep.json`) about the definition that made its
/// cells, so that a resume or a merge refuses cells of another definition and a merge knows
/// which cells make the sweep complete.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Version of this layout: 1.
    pub schema_version: u32,
    /// The sweep's name.
    pub sweep: String,
    /// The handeye version that ran it.
    pub program_version: String,
    /// SHA-256 of the resolved definition: every cell's scenario (base scenario, axis values,
    /// trials), the cells selected and the program version.
    pub definition_sha256: String,
    /// SHA-256 of the base scenario file.
    pub base_scenario_sha256: String,
    /// The axes as resolved.
    pub axes: Vec<Axis>,
    /// Trials per cell set by the sweep file (`None`: the scenario's).
    pub trials: Option<usize>,
    /// The cells of the whole sweep (every shard), in grid order.
    pub cells: Vec<usize>,
    /// The shard this folder holds: `[index, count]`.
    pub shard: [usize; 2],
}

/// The layout version of [`Manifest`].
pub(super) const MANIFEST_VERSION: u32 = 1;

impl Manifest {
    /// What differs between the definition of `self` and of `other`, in words (empty when the
    /// definitions are the same).
    pub fn differences(&self, other: &Manifest) -> Vec<String> {
        let mut out = Vec::new();
        if self.sweep != other.sweep {
            out.push(format!("the sweep name ({} / {})", self.sweep, other.sweep));
        }
        if self.program_version != other.program_version {
            out.push(format!(
                "the handeye version ({} / {})",
                self.program_version, other.program_version
            ));
        }
        if self.base_scenario_sha256 != other.base_scenario_sha256 {
            out.push("the base scenario file".into());
        }
        for (a, b) in self.axes.iter().zip(&other.axes) {
            if a != b {
                let show = |x: &Axis| {
                    let values: Vec<String> = x.values.iter().map(ToString::to_string).collect();
                    format!("{} = [{}]", x.key, values.join(", "))
                };
                out.push(format!("the axis {} / {}", show(a), show(b)));
            }
        }
        if self.axes.len() != other.axes.len() {
            out.push(format!(
                "the number of axes ({} / {})",
                self.axes.len(),
                other.axes.len()
            ));
        }
        if self.trials != other.trials {
            let show = |t: Option<usize>| t.map_or("the scenario's".into(), |n| n.to_string());
            out.push(format!(
                "the trials ({} / {})",
                show(self.trials),
                show(other.trials)
            ));
        }
        if self.cells != other.cells {
            out.push("the cells selected".into());
        }
        if out.is_empty() && self.definition_sha256 != other.definition_sha256 {
            out.push("the resolved definition".into());
        }
        out
    }

    /// Reads `dir/sweep.json`; `Ok(None)` where there is none.
    pub fn read(dir: &Path) -> Result<Option<Self>, std::io::Error> {
        let path = dir.join("sweep.json");
        match std::fs::read_to_string(&path) {
            Ok(text) => serde_json::from_str(&text).map(Some).map_err(|e| {
                std::io::Error::other(format!("{}: not a sweep manifest: {e}", path.display()))
            }),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(e),
        }
    }
}

/// SHA-256 of `bytes` as lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    format!("{:x}", sha2::Sha256::digest(bytes))
}
