//! rosbag2 recordings of `/tf` and `/tf_static`: a bag's folder (its `metadata.yaml` and
//! storage files) or one storage file, in sqlite3 or MCAP storage, read into the transforms
//! they carry; and transforms written as a bag that `ros2 bag play` and rosbags read.

mod mcap;
mod metadata;
mod sqlite;

use std::path::{Path, PathBuf};

use crate::tf::{self, TF_MESSAGE_DEFINITION, TF_MESSAGE_TYPE, Transform};

/// The topic of the transforms that change.
pub const TF_TOPIC: &str = "/tf";
/// The topic of the transforms that do not (latched).
pub const TF_STATIC_TOPIC: &str = "/tf_static";

/// A rosbag2 storage plugin.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Storage {
    /// `sqlite3`: one `.db3` file (rosbag2's default before Iron).
    Sqlite3,
    /// `mcap`: one `.mcap` file (the default since Iron).
    Mcap,
}

impl Storage {
    /// The name `metadata.yaml` gives it.
    pub fn identifier(self) -> &'static str {
        match self {
            Self::Sqlite3 => "sqlite3",
            Self::Mcap => "mcap",
        }
    }

    fn extension(self) -> &'static str {
        match self {
            Self::Sqlite3 => "db3",
            Self::Mcap => "mcap",
        }
    }
}

impl std::str::FromStr for Storage {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        match text {
            "sqlite3" => Ok(Self::Sqlite3),
            "mcap" => Ok(Self::Mcap),
            _ => Err(format!("{text:?}: expected sqlite3 or mcap")),
        }
    }
}

/// Why a bag could not be read or written: the file and what was wrong in it.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    /// The bag's `metadata.yaml` is missing or not what rosbag2 writes.
    #[error("{}: {reason}", file.display())]
    Metadata {
        /// The metadata file.
        file: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A storage file could not be opened, read or written.
    #[error("{}: {reason}", file.display())]
    Storage {
        /// The storage file.
        file: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A message on a transform topic is not a `TFMessage`.
    #[error(
        "{}: message {index} on {topic} (bag time {time_ns} ns): {what} at byte {offset}",
        file.display()
    )]
    Message {
        /// The storage file.
        file: PathBuf,
        /// The message's place among the file's transform messages, from 0.
        index: usize,
        /// Its topic.
        topic: String,
        /// Its bag time, nanoseconds.
        time_ns: i64,
        /// What was expected.
        what: String,
        /// The byte in the message where it was expected.
        offset: usize,
    },
}

/// One transform of a bag, as recorded.
#[derive(Debug, Clone, PartialEq)]
pub struct Recorded {
    /// The transform as its message carries it.
    pub transform: Transform,
    /// Recorded on `/tf_static`.
    pub is_static: bool,
    /// The bag's receive time of its message, nanoseconds.
    pub bag_time_ns: i64,
}

/// One message as a storage file holds it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RawMessage {
    /// Topic name.
    pub topic: String,
    /// Message type (`tf2_msgs/msg/TFMessage`).
    pub kind: String,
    /// Bag time, nanoseconds.
    pub time_ns: i64,
    /// Serialized CDR.
    pub data: Vec<u8>,
}

/// The message definition and type hash rosbag2 records for a type handeye writes.
fn definition(_kind: &str) -> (&'static str, &'static str) {
    (TF_MESSAGE_DEFINITION, metadata::TF_MESSAGE_HASH)
}

/// Every transform recorded on `/tf` and `/tf_static` in the bag at `path` (its folder, or
/// one `.db3` or `.mcap` file), in bag-time order.
pub fn read_transforms(path: &Path) -> Result<Vec<Recorded>, BagError> {
    let files = storage_files(path)?;
    let topics = [TF_TOPIC, TF_STATIC_TOPIC];
    let mut out = Vec::new();
    for (file, storage) in files {
        let messages = match storage {
            Storage::Sqlite3 => sqlite::read(&file, &topics)?,
            Storage::Mcap => mcap::read(&file, &topics)?,
        };
        for (index, m) in messages.into_iter().enumerate() {
            if m.kind != TF_MESSAGE_TYPE && !m.kind.is_empty() {
                return Err(BagError::Message {
                    file,
                    index,
                    topic: m.topic,
                    time_ns: m.time_ns,
                    what: format!("a {TF_MESSAGE_TYPE}, not a {}", m.kind),
                    offset: 0,
                });
            }
            let transforms = tf::decode(&m.data).map_err(|e| BagError::Message {
                file: file.clone(),
                index,
                topic: m.topic.clone(),
                time_ns: m.time_ns,
                what: e.what,
                offset: e.offset,
            })?;
            let is_static = m.topic == TF_STATIC_TOPIC;
            out.extend(transforms.into_iter().map(|transform| Recorded {
                transform,
                is_static,
                bag_time_ns: m.time_ns,
            }));
        }
    }
    Ok(out)
}

/// The storage files of the bag at `path`, each with its storage.
fn storage_files(path: &Path) -> Result<Vec<(PathBuf, Storage)>, BagError> {
    if path.is_dir() {
        let meta = metadata::read(&path.join("metadata.yaml"))?;
        return Ok(meta
            .files
            .iter()
            .map(|f| (path.join(f), meta.storage))
            .collect());
    }
    let storage = match path.extension().and_then(|e| e.to_str()) {
        Some("db3") => Storage::Sqlite3,
        Some("mcap") => Storage::Mcap,
        _ => {
            return Err(BagError::Storage {
                file: path.to_owned(),
                reason: if path.exists() {
                    "not a bag: expected a bag's folder (with metadata.yaml), a .db3 or an .mcap \
                     file"
                        .into()
                } else {
                    "no such file or folder".into()
                },
            });
        }
    };
    Ok(vec![(path.to_owned(), storage)])
}

/// Writes `transforms` as a new bag in the folder `dir` (which must not exist yet): each on
/// `/tf_static` where it is static, else on `/tf`, one message per transform at its stamp's
/// bag time (a static transform at the earliest stamp), with `metadata.yaml`. The bag appears
/// whole or not at all.
pub fn write_transforms(
    dir: &Path,
    storage: Storage,
    transforms: &[(Transform, bool)],
) -> Result<(), BagError> {
    let fail = |reason: String| BagError::Storage {
        file: dir.to_owned(),
        reason,
    };
    if dir.exists() {
        return Err(fail(
            "already exists; a bag is written into a new folder".into(),
        ));
    }
    let name = dir
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| fail("the bag's folder needs a name".into()))?;
    let file_name = format!("{name}_0.{}", storage.extension());
    let start = transforms
        .iter()
        .map(|(t, _)| t.stamp.nanoseconds())
        .min()
        .unwrap_or(0);
    let mut messages: Vec<RawMessage> = transforms
        .iter()
        .map(|(t, is_static)| RawMessage {
            topic: if *is_static {
                TF_STATIC_TOPIC
            } else {
                TF_TOPIC
            }
            .to_owned(),
            kind: TF_MESSAGE_TYPE.to_owned(),
            time_ns: if *is_static {
                start
            } else {
                t.stamp.nanoseconds()
            },
            data: tf::encode(std::slice::from_ref(t)),
        })
        .collect();
    messages.sort_by_key(|m| m.time_ns);
    let end = messages.last().map_or(start, |m| m.time_ns);
    let topics = [
        (TF_TOPIC, TF_MESSAGE_TYPE),
        (TF_STATIC_TOPIC, TF_MESSAGE_TYPE),
    ];
    let count = |topic: &str| messages.iter().filter(|m| m.topic == topic).count();
    let meta = metadata::render(&metadata::Written {
        storage,
        file: &file_name,
        span_ns: (start, end),
        topics: topics
            .iter()
            .map(|&(name, kind)| (name, kind, count(name)))
            .collect(),
    });
    // Written beside, then renamed: an error leaves no half-written bag.
    let partial = dir.with_file_name(format!(".{name}.partial"));
    let _ = std::fs::remove_dir_all(&partial);
    std::fs::create_dir_all(&partial).map_err(|e| fail(e.to_string()))?;
    let written = (|| {
        let file = partial.join(&file_name);
        match storage {
            Storage::Sqlite3 => sqlite::write(&file, &topics, &messages, &meta)?,
            Storage::Mcap => mcap::write(&file, &topics, &messages)?,
        }
        std::fs::write(partial.join("metadata.yaml"), &meta).map_err(|e| fail(e.to_string()))?;
        std::fs::rename(&partial, dir).map_err(|e| fail(e.to_string()))
    })();
    if written.is_err() {
        let _ = std::fs::remove_dir_all(&partial);
    }
    written
}
