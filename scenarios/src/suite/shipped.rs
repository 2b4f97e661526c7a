//! The suite definitions shipped inside handeye: every file of `scenarios/suite/` as it was when
//! the crate was built (`build.rs`), so that `handeye suite` runs from any folder. A run writes
//! them out ([`write_to`]) and loads them like any suite folder, so a shipped run and a run of
//! the checkout's folder are the same run.

use std::path::{Path, PathBuf};

mod files {
    include!(concat!(env!("OUT_DIR"), "/shipped_suite.rs"));
}

pub use files::FILES;

/// The version `handeye suite` runs unless told another: the newest shipped.
pub const DEFAULT_VERSION: u32 = 3;

/// Writes every shipped version's files under `dir` (`dir/v1/...`, `dir/v2/...`, as in
/// `scenarios/suite/`) and returns the folder of [`DEFAULT_VERSION`].
pub fn write_to(dir: &Path) -> std::io::Result<PathBuf> {
    for (relative, text) in FILES {
        let path = dir.join(relative);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)?;
        }
        std::fs::write(&path, text)?;
    }
    Ok(dir.join(format!("v{DEFAULT_VERSION}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_suite_file_ships_as_it_is_in_the_checkout() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("suite");
        let default = root.join(format!("v{DEFAULT_VERSION}")).join("suite.toml");
        assert!(default.exists(), "{} is missing", default.display());
        for (relative, text) in FILES {
            let on_disk = std::fs::read_to_string(root.join(relative)).expect(relative);
            assert_eq!(&on_disk, text, "{relative} differs from the shipped copy");
        }
        assert!(
            FILES
                .iter()
                .any(|(r, _)| *r == "v1/base/reference-analytic.toml")
        );
    }

    #[test]
    fn the_written_definitions_load_as_a_suite() {
        let dir = std::env::temp_dir().join(format!("handeye-shipped-{}", std::process::id()));
        let version = write_to(&dir).expect("written");
        let suite = super::super::Suite::load(&version).expect("a suite");
        assert_eq!(suite.file.version, DEFAULT_VERSION);
        let on_disk = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("suite")
            .join(format!("v{DEFAULT_VERSION}"));
        assert_eq!(
            suite.sha256,
            super::super::Suite::load(&on_disk).expect("a suite").sha256
        );
        std::fs::remove_dir_all(&dir).expect("removed");
    }
}
