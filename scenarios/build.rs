//! Ships the suite definitions inside the crate: every file under `suite/` becomes an entry of
//! `$OUT_DIR/shipped_suite.rs` (`(path relative to suite/, its text)`), so that `handeye
//! suite` runs from any folder (`handeye_scenarios::suite::shipped`).

use std::path::{Path, PathBuf};

fn files_under(dir: &Path, found: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("a readable folder entry").path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            files_under(&path, found);
        } else {
            found.push(path);
        }
    }
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("suite");
    println!("cargo::rerun-if-changed={}", root.display());
    let mut files = Vec::new();
    files_under(&root, &mut files);
    let mut code =
        String::from("/// Every file of `scenarios/suite/`: its path there and its text.\n");
    code.push_str("pub const FILES: &[(&str, &str)] = &[\n");
    for path in &files {
        // Folders are watched for added files; each file for its edits.
        println!("cargo::rerun-if-changed={}", path.display());
        let relative = path
            .strip_prefix(&root)
            .expect("under suite/")
            .to_str()
            .expect("a UTF-8 path")
            .replace('\\', "/");
        code.push_str(&format!(
            "    ({relative:?}, include_str!({:?})),\n",
            path.display().to_string()
        ));
    }
    code.push_str("];\n");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    std::fs::write(out.join("shipped_suite.rs"), code).expect("OUT_DIR is writable");
}
