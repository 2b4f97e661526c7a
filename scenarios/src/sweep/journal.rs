//! A sweep's journal, `cells.jsonl`: one finished cell per line, read back on a resume or a
//! merge, a torn last line repaired.

use std::path::Path;

use super::record::{CELL_SCHEMA_VERSION, CellRecord};

/// One journal line as a cell record of this version, or why it is not one.
fn parse_cell(line: &str) -> Result<CellRecord, String> {
    let value: serde_json::Value =
        serde_json::from_str(line).map_err(|e| format!("not a cell record: {e}"))?;
    match value.get("schema_version").map(serde_json::Value::as_u64) {
        None => Err(format!(
            "a cell record of an older handeye (no schema_version); this handeye writes \
             version {CELL_SCHEMA_VERSION}"
        )),
        Some(Some(v)) if v != u64::from(CELL_SCHEMA_VERSION) => Err(format!(
            "a cell record of schema version {v}; this handeye writes version \
             {CELL_SCHEMA_VERSION}"
        )),
        _ => serde_json::from_value(value).map_err(|e| format!("not a cell record: {e}")),
    }
}

/// The finished cells of a journal, by cell index; with `repair`, a torn last line (one
/// without its newline: a run killed mid-write) is cut off the file. A whole line that is not a
/// cell record of this version is an error naming the file and the line, and nothing is cut.
pub fn read_journal(path: &Path, repair: bool) -> Result<Vec<CellRecord>, std::io::Error> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Ok(Vec::new());
    };
    let mut records = Vec::new();
    let mut good_bytes = 0;
    for (number, line) in text.split_inclusive('\n').enumerate() {
        if !line.ends_with('\n') {
            break;
        }
        let record = parse_cell(line.trim_end()).map_err(|why| {
            std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "{}:{}: {why}; sweep into a new folder",
                    path.display(),
                    number + 1
                ),
            )
        })?;
        good_bytes += line.len();
        records.push(record);
    }
    if repair && good_bytes < text.len() {
        let f = std::fs::OpenOptions::new().write(true).open(path)?;
        f.set_len(good_bytes as u64)?;
    }
    records.sort_by_key(|r| r.cell);
    records.dedup_by_key(|r| r.cell);
    Ok(records)
}
