//! A bag's `metadata.yaml` (`rosbag2_bagfile_information`): the storage kind, the storage
//! files and the topics, read from versions 4 to 9 and written as version 9.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{BagError, Storage};

/// The topics and files a bag says it has.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Metadata {
    /// The storage plugin.
    pub storage: Storage,
    /// The storage files, relative to the bag's folder.
    pub files: Vec<String>,
}

#[derive(Deserialize)]
struct Document {
    rosbag2_bagfile_information: Information,
}

#[derive(Deserialize)]
struct Information {
    version: u32,
    storage_identifier: String,
    relative_file_paths: Vec<String>,
    #[serde(default)]
    compression_format: String,
    #[serde(default)]
    compression_mode: String,
}

/// The metadata of the bag whose `metadata.yaml` is `file`.
pub(crate) fn read(file: &Path) -> Result<Metadata, BagError> {
    let fail = |reason: String| BagError::Metadata {
        file: file.to_owned(),
        reason,
    };
    let text = std::fs::read_to_string(file).map_err(|e| fail(e.to_string()))?;
    let doc: Document = serde_yaml_ng::from_str(&text).map_err(|e| fail(e.to_string()))?;
    let info = doc.rosbag2_bagfile_information;
    if !(1..=9).contains(&info.version) {
        return Err(fail(format!(
            "version {} of rosbag2's metadata; handeye reads versions 1 to 9",
            info.version
        )));
    }
    if !info.compression_mode.is_empty() || !info.compression_format.is_empty() {
        return Err(fail(format!(
            "compression_mode {:?} ({}): handeye reads uncompressed bags (MCAP's own chunk \
             compression included); decompress it first with `ros2 bag convert`",
            info.compression_mode, info.compression_format
        )));
    }
    let storage = match info.storage_identifier.as_str() {
        "sqlite3" => Storage::Sqlite3,
        "mcap" => Storage::Mcap,
        other => {
            return Err(fail(format!(
                "storage_identifier {other:?}: expected sqlite3 or mcap"
            )));
        }
    };
    if info.relative_file_paths.is_empty() {
        return Err(fail("relative_file_paths lists no storage file".into()));
    }
    Ok(Metadata {
        storage,
        files: info.relative_file_paths,
    })
}

/// What a written bag holds, for its `metadata.yaml`.
pub(crate) struct Written<'a> {
    /// The storage plugin.
    pub storage: Storage,
    /// The storage file's name in the bag's folder.
    pub file: &'a str,
    /// The earliest and latest bag time, nanoseconds.
    pub span_ns: (i64, i64),
    /// Each topic's name, type and message count.
    pub topics: Vec<(&'a str, &'a str, usize)>,
}

#[derive(Serialize)]
struct Nanoseconds {
    nanoseconds: i64,
}

#[derive(Serialize)]
struct Since {
    nanoseconds_since_epoch: i64,
}

#[derive(Serialize)]
struct FileInfo<'a> {
    path: &'a str,
    starting_time: Since,
    duration: Nanoseconds,
    message_count: usize,
}

#[derive(Serialize)]
struct TopicMetadata<'a> {
    name: &'a str,
    #[serde(rename = "type")]
    kind: &'a str,
    serialization_format: &'a str,
    offered_qos_profiles: Vec<()>,
    type_description_hash: &'a str,
}

#[derive(Serialize)]
struct TopicCount<'a> {
    topic_metadata: TopicMetadata<'a>,
    message_count: usize,
}

#[derive(Serialize)]
struct WrittenInformation<'a> {
    version: u32,
    storage_identifier: &'a str,
    duration: Nanoseconds,
    starting_time: Since,
    message_count: usize,
    topics_with_message_count: Vec<TopicCount<'a>>,
    compression_format: &'a str,
    compression_mode: &'a str,
    relative_file_paths: Vec<&'a str>,
    files: Vec<FileInfo<'a>>,
    custom_data: Option<()>,
    ros_distro: &'a str,
}

#[derive(Serialize)]
struct WrittenDocument<'a> {
    rosbag2_bagfile_information: WrittenInformation<'a>,
}

/// The type description hash (REP 2011) of `tf2_msgs/msg/TFMessage`, as Jazzy's and rosbags'
/// writers record it.
pub(crate) const TF_MESSAGE_HASH: &str =
    "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087";

/// The `metadata.yaml` of a bag holding `written`, as rosbag2 writes version 9.
pub(crate) fn render(written: &Written) -> String {
    let count: usize = written.topics.iter().map(|t| t.2).sum();
    let (start, end) = written.span_ns;
    let doc = WrittenDocument {
        rosbag2_bagfile_information: WrittenInformation {
            version: 9,
            storage_identifier: written.storage.identifier(),
            duration: Nanoseconds {
                nanoseconds: end - start,
            },
            starting_time: Since {
                nanoseconds_since_epoch: start,
            },
            message_count: count,
            topics_with_message_count: written
                .topics
                .iter()
                .map(|&(name, kind, message_count)| TopicCount {
                    topic_metadata: TopicMetadata {
                        name,
                        kind,
                        serialization_format: "cdr",
                        offered_qos_profiles: Vec::new(),
                        type_description_hash: TF_MESSAGE_HASH,
                    },
                    message_count,
                })
                .collect(),
            compression_format: "",
            compression_mode: "",
            relative_file_paths: vec![written.file],
            files: vec![FileInfo {
                path: written.file,
                starting_time: Since {
                    nanoseconds_since_epoch: start,
                },
                duration: Nanoseconds {
                    nanoseconds: end - start,
                },
                message_count: count,
            }],
            custom_data: None,
            ros_distro: "handeye",
        },
    };
    // Plain structs of strings and integers always serialize.
    serde_yaml_ng::to_string(&doc).unwrap_or_default()
}
