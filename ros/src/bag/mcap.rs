//! rosbag2's MCAP storage (profile `ros2`): channels named by topic with the message type as
//! their schema, messages as CDR, in chunks compressed with zstd or lz4 or not at all. Read in
//! bag-time order; written in zstd chunks as `ros2 bag record` writes them.

use std::collections::BTreeMap;
use std::path::Path;

use super::{BagError, RawMessage};

/// The messages of `topics` in the MCAP file `file`, in bag-time (log time) order.
pub(crate) fn read(file: &Path, topics: &[&str]) -> Result<Vec<RawMessage>, BagError> {
    let fail = |reason: String| BagError::Storage {
        file: file.to_owned(),
        reason,
    };
    let bytes = std::fs::read(file).map_err(|e| fail(e.to_string()))?;
    let stream = mcap::MessageStream::new(&bytes).map_err(|e| fail(e.to_string()))?;
    let mut out = Vec::new();
    for (index, message) in stream.enumerate() {
        let message = message.map_err(|e| {
            fail(format!(
                "{e}, after {index} messages of its {} bytes (is the file cut short?)",
                bytes.len()
            ))
        })?;
        if !topics.contains(&message.channel.topic.as_str()) {
            continue;
        }
        let kind = message
            .channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default();
        out.push(RawMessage {
            topic: message.channel.topic.clone(),
            kind,
            time_ns: i64::try_from(message.log_time).map_err(|_| {
                fail(format!(
                    "message {index} has log time {} ns, past 2262",
                    message.log_time
                ))
            })?,
            data: message.data.into_owned(),
        });
    }
    // A file's chunks need not be in time order; rosbag2 replays in time order.
    out.sort_by_key(|m| m.time_ns);
    Ok(out)
}

/// Writes `messages` (each topic's type given) as the MCAP file `file`.
pub(crate) fn write(
    file: &Path,
    topics: &[(&str, &str)],
    messages: &[RawMessage],
) -> Result<(), BagError> {
    let fail = |e: mcap::McapError| BagError::Storage {
        file: file.to_owned(),
        reason: e.to_string(),
    };
    let out = std::fs::File::create(file).map_err(|e| fail(e.into()))?;
    let mut writer = mcap::WriteOptions::new()
        .profile("ros2")
        .library("handeye")
        .compression(Some(mcap::Compression::Zstd))
        .create(std::io::BufWriter::new(out))
        .map_err(fail)?;
    let mut channels = Vec::new();
    for (topic, kind) in topics {
        let (definition, _) = super::definition(kind);
        let schema = writer
            .add_schema(kind, "ros2msg", definition.as_bytes())
            .map_err(fail)?;
        let metadata = BTreeMap::from([("offered_qos_profiles".to_owned(), String::new())]);
        channels.push(
            writer
                .add_channel(schema, topic, "cdr", &metadata)
                .map_err(fail)?,
        );
    }
    for (sequence, m) in messages.iter().enumerate() {
        let channel = topics
            .iter()
            .position(|t| t.0 == m.topic)
            .map_or(channels[0], |k| channels[k]);
        let time = u64::try_from(m.time_ns).unwrap_or(0);
        writer
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: channel,
                    sequence: u32::try_from(sequence).unwrap_or(u32::MAX),
                    log_time: time,
                    publish_time: time,
                },
                &m.data,
            )
            .map_err(fail)?;
    }
    writer.finish().map_err(fail)?;
    Ok(())
}
