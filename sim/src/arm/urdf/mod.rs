//! Arms described by URDF: the file's links and joints ([`parse`]), and the serial chain from
//! a base link to a tip link with its kinematics ([`chain`]). `xacro` is not expanded; the
//! error names the command that does.

pub mod chain;
pub mod parse;

pub use chain::{ChainIkOptions, ChainJoint, UrdfChain};
pub use parse::{JointKind, UrdfJoint, UrdfRobot};

use std::path::{Path, PathBuf};

/// Why a URDF could not be read or its chain made: the file, the line (0: the file as a
/// whole) and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{}: {reason}", file.display(), if *line > 0 { format!(":{line}") } else { String::new() })]
pub struct UrdfError {
    /// The URDF file.
    pub file: PathBuf,
    /// The line, 1-based; 0 where the error is not on one line.
    pub line: u32,
    /// What is wrong.
    pub reason: String,
}

impl UrdfError {
    pub(crate) fn at(file: &Path, line: u32, reason: String) -> Self {
        Self {
            file: file.to_owned(),
            line,
            reason,
        }
    }
}
