//! OMG CDR as ROS 2 serializes messages: a 4-byte encapsulation header (little-endian CDR
//! `00 01`, or big-endian `00 00`), then each primitive at an offset from the header's end
//! that is a multiple of its size, strings as a `u32` length counting the closing NUL.

/// The encapsulation header of little-endian CDR, which handeye writes.
const HEADER_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Reads CDR primitives from one serialized message.
pub(crate) struct Reader<'a> {
    body: &'a [u8],
    at: usize,
    little_endian: bool,
}

/// Why a message could not be read: what was being read and the byte offset (from the
/// message's start).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct CdrError {
    /// What the reader expected there.
    pub what: String,
    /// Byte offset from the start of the message, header included.
    pub offset: usize,
}

impl<'a> Reader<'a> {
    /// A reader of `message`, its encapsulation header checked.
    pub(crate) fn new(message: &'a [u8]) -> Result<Self, CdrError> {
        let little_endian = match message.get(..2) {
            Some([0x00, 0x01]) => true,
            Some([0x00, 0x00]) => false,
            _ => {
                return Err(CdrError {
                    what: "a CDR encapsulation header (00 01 or 00 00)".into(),
                    offset: 0,
                });
            }
        };
        let body = message.get(4..).ok_or(CdrError {
            what: "a 4-byte CDR header".into(),
            offset: 0,
        })?;
        Ok(Self {
            body,
            at: 0,
            little_endian,
        })
    }

    fn take<const N: usize>(&mut self, what: &str) -> Result<[u8; N], CdrError> {
        self.at = self.at.next_multiple_of(N);
        let bytes = self
            .body
            .get(self.at..self.at + N)
            .and_then(|b| <[u8; N]>::try_from(b).ok())
            .ok_or_else(|| self.error(what))?;
        self.at += N;
        Ok(if self.little_endian {
            bytes
        } else {
            let mut b = bytes;
            b.reverse();
            b
        })
    }

    fn error(&self, what: &str) -> CdrError {
        CdrError {
            what: format!("{what} (the message ends first)"),
            offset: self.at + 4,
        }
    }

    /// A `uint32`.
    pub(crate) fn u32(&mut self, what: &str) -> Result<u32, CdrError> {
        self.take::<4>(what).map(u32::from_le_bytes)
    }

    /// An `int32`.
    pub(crate) fn i32(&mut self, what: &str) -> Result<i32, CdrError> {
        self.take::<4>(what).map(i32::from_le_bytes)
    }

    /// A `float64`.
    pub(crate) fn f64(&mut self, what: &str) -> Result<f64, CdrError> {
        self.take::<8>(what).map(f64::from_le_bytes)
    }

    /// A `string`: its length (the NUL counted), its bytes and the NUL.
    pub(crate) fn string(&mut self, what: &str) -> Result<String, CdrError> {
        let length = self.u32(what)? as usize;
        let start = self.at;
        let bytes = self
            .body
            .get(start..start.saturating_add(length))
            .ok_or_else(|| self.error(what))?;
        let text = match bytes.split_last() {
            Some((0, text)) => text,
            _ => {
                return Err(CdrError {
                    what: format!("{what}: a string closed by a NUL"),
                    offset: start + 4,
                });
            }
        };
        let text = std::str::from_utf8(text).map_err(|_| CdrError {
            what: format!("{what}: UTF-8 text"),
            offset: start + 4,
        })?;
        self.at += length;
        Ok(text.to_owned())
    }
}

/// Writes a little-endian CDR message.
pub(crate) struct Writer {
    bytes: Vec<u8>,
}

impl Writer {
    /// An empty message: its header only.
    pub(crate) fn new() -> Self {
        Self {
            bytes: HEADER_LE.to_vec(),
        }
    }

    fn align(&mut self, size: usize) {
        let body = self.bytes.len() - HEADER_LE.len();
        self.bytes
            .resize(HEADER_LE.len() + body.next_multiple_of(size), 0);
    }

    /// A `uint32`.
    pub(crate) fn u32(&mut self, value: u32) {
        self.align(4);
        self.bytes.extend_from_slice(&value.to_le_bytes());
    }

    /// An `int32`.
    pub(crate) fn i32(&mut self, value: i32) {
        self.align(4);
        self.bytes.extend_from_slice(&value.to_le_bytes());
    }

    /// A `float64`.
    pub(crate) fn f64(&mut self, value: f64) {
        self.align(8);
        self.bytes.extend_from_slice(&value.to_le_bytes());
    }

    /// A `string`.
    pub(crate) fn string(&mut self, text: &str) {
        // A frame name longer than 4 GiB is not a frame name.
        self.u32(u32::try_from(text.len() + 1).unwrap_or(u32::MAX));
        self.bytes.extend_from_slice(text.as_bytes());
        self.bytes.push(0);
    }

    /// The message.
    pub(crate) fn finish(self) -> Vec<u8> {
        self.bytes
    }
}
