//! rosbag2's sqlite3 storage: a `topics` table and a `messages` table of (topic, bag time,
//! CDR bytes), read in bag-time order; written with the schema rosbag2 Jazzy writes
//! (schema version 4, the metadata in the file as well).

use std::path::Path;

use rusqlite::{Connection, OpenFlags, params};

use super::{BagError, RawMessage};

fn storage_error(file: &Path) -> impl Fn(rusqlite::Error) -> BagError + '_ {
    move |e| BagError::Storage {
        file: file.to_owned(),
        reason: e.to_string(),
    }
}

/// The messages of `topics` in the sqlite3 file `file`, in bag-time order.
pub(crate) fn read(file: &Path, topics: &[&str]) -> Result<Vec<RawMessage>, BagError> {
    let fail = storage_error(file);
    let db = Connection::open_with_flags(file, OpenFlags::SQLITE_OPEN_READ_ONLY).map_err(&fail)?;
    let mut query = db
        .prepare(
            "SELECT topics.name, topics.type, messages.timestamp, messages.data \
             FROM messages JOIN topics ON messages.topic_id = topics.id \
             ORDER BY messages.timestamp, messages.id",
        )
        .map_err(&fail)?;
    let rows = query
        .query_map([], |row| {
            Ok(RawMessage {
                topic: row.get(0)?,
                kind: row.get(1)?,
                time_ns: row.get(2)?,
                data: row.get(3)?,
            })
        })
        .map_err(&fail)?;
    let mut out = Vec::new();
    for row in rows {
        let message = row.map_err(&fail)?;
        if topics.contains(&message.topic.as_str()) {
            out.push(message);
        }
    }
    Ok(out)
}

/// Writes `messages` (each topic's type given) as the sqlite3 file `file`, with `metadata`
/// (the bag's `metadata.yaml`) in its `metadata` table.
pub(crate) fn write(
    file: &Path,
    topics: &[(&str, &str)],
    messages: &[RawMessage],
    metadata: &str,
) -> Result<(), BagError> {
    let fail = storage_error(file);
    let mut db = Connection::open(file).map_err(&fail)?;
    let tx = db.transaction().map_err(&fail)?;
    tx.execute_batch(
        "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
         CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL,
           metadata TEXT NOT NULL);
         CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
           serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL,
           type_description_hash TEXT NOT NULL);
         CREATE TABLE message_definitions(id INTEGER PRIMARY KEY, topic_type TEXT NOT NULL,
           encoding TEXT NOT NULL, encoded_message_definition TEXT NOT NULL,
           type_description_hash TEXT NOT NULL);
         CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
           timestamp INTEGER NOT NULL, data BLOB NOT NULL);
         CREATE INDEX timestamp_idx ON messages (timestamp ASC);
         INSERT INTO schema(schema_version, ros_distro) VALUES (4, 'handeye');",
    )
    .map_err(&fail)?;
    let mut kinds: Vec<&str> = topics.iter().map(|t| t.1).collect();
    kinds.dedup();
    for kind in kinds {
        let (definition, hash) = super::definition(kind);
        tx.execute(
            "INSERT INTO message_definitions (topic_type, encoding, encoded_message_definition, \
             type_description_hash) VALUES (?1, 'ros2msg', ?2, ?3)",
            params![kind, definition, hash],
        )
        .map_err(&fail)?;
    }
    for (id, (name, kind)) in topics.iter().enumerate() {
        tx.execute(
            "INSERT INTO topics VALUES (?1, ?2, ?3, 'cdr', '[]', ?4)",
            params![id as i64 + 1, name, kind, super::definition(kind).1],
        )
        .map_err(&fail)?;
    }
    {
        let mut insert = tx
            .prepare("INSERT INTO messages (topic_id, timestamp, data) VALUES (?1, ?2, ?3)")
            .map_err(&fail)?;
        for m in messages {
            let id = topics.iter().position(|t| t.0 == m.topic).unwrap_or(0) as i64 + 1;
            insert
                .execute(params![id, m.time_ns, m.data])
                .map_err(&fail)?;
        }
    }
    tx.execute(
        "INSERT INTO metadata(metadata_version, metadata) VALUES (9, ?1)",
        params![metadata],
    )
    .map_err(&fail)?;
    tx.commit().map_err(&fail)
}
