//! The versioned binary graph file (`.bpmg`).
//!
//! Layout, little-endian:
//!
//! | bytes | content |
//! | --- | --- |
//! | 8 | magic `BPMG\0GRF` |
//! | 4 | format version ([`FORMAT_VERSION`]) |
//! | 8 | [`crate::Skeleton::structure_hash`] of the skeleton the graphs were built for |
//! | 8 | payload length `n` |
//! | n | the [`GraphSet`] as postcard |
//! | 8 | FNV-1a of the payload |
//!
//! The header is read before the payload, so a file of another version or for another skeleton
//! is rejected with a clear error without decoding anything.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::GraphSet;
use crate::limits::MAX_FILE_BYTES;
use crate::skeleton::{Fnv, Skeleton};

/// The first eight bytes of a graph file.
pub const MAGIC: [u8; 8] = *b"BPMG\0GRF";
/// The format version written; files of any other version are refused. Bump it whenever a
/// serialised type changes.
pub const FORMAT_VERSION: u32 = 1;
/// Bytes before the payload.
pub const HEADER_LEN: usize = 8 + 4 + 8 + 8;

/// Why a graph file could not be written or read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GraphFileError {
    /// The file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// A writer failed.
    #[error("writing the graph file: {0}")]
    Write(#[source] std::io::Error),
    /// The file does not start with [`MAGIC`].
    #[error("not a bpmg graph file (wrong magic bytes)")]
    BadMagic,
    /// The file has another format version.
    #[error("graph file format version {found}; this build reads version {expected} (rebuild the graphs)")]
    Version {
        /// The file's version.
        found: u32,
        /// [`FORMAT_VERSION`].
        expected: u32,
    },
    /// The file ends early.
    #[error("graph file is truncated: {needed} bytes needed, {found} present")]
    Truncated {
        /// Bytes the header promises.
        needed: u64,
        /// Bytes present.
        found: u64,
    },
    /// Bytes follow the checksum.
    #[error("graph file has {0} unexpected bytes after the checksum")]
    TrailingBytes(u64),
    /// The payload's checksum does not match: the file is corrupted.
    #[error("graph file is corrupted (checksum {found:#018x}, expected {expected:#018x})")]
    Checksum {
        /// Checksum of the bytes read.
        found: u64,
        /// Checksum stored in the file.
        expected: u64,
    },
    /// The payload does not decode (or does not match its header).
    #[error("graph file payload does not decode: {0}")]
    Decode(String),
    /// The file is larger than [`MAX_FILE_BYTES`].
    #[error("graph file is {size} bytes, more than the limit of {limit} bytes")]
    TooLarge {
        /// Its size.
        size: u64,
        /// The limit.
        limit: u64,
    },
    /// The graphs were built for another skeleton.
    #[error("graph file was built for skeleton {file:#018x}, this skeleton is {expected:#018x}")]
    SkeletonMismatch {
        /// Hash in the file.
        file: u64,
        /// Hash of the skeleton given.
        expected: u64,
    },
}

/// Where [`GraphSet::save`] sends the payload: counts it, and with a writer also hashes it and
/// passes it on in blocks. `Extend` cannot fail, so the first write error is kept for
/// [`finish`](Sink::finish).
struct Sink<'w, W: Write> {
    writer: Option<&'w mut W>,
    buffer: Vec<u8>,
    len: u64,
    hash: Fnv,
    error: Option<std::io::Error>,
}

/// Bytes [`Sink`] gathers before each write.
const SINK_BLOCK: usize = 1 << 16;

impl Sink<'static, std::io::Sink> {
    fn counting() -> Self {
        Self { writer: None, buffer: Vec::new(), len: 0, hash: Fnv::new(), error: None }
    }
}

impl<'w, W: Write> Sink<'w, W> {
    fn writing(writer: &'w mut W) -> Self {
        Self {
            writer: Some(writer),
            buffer: Vec::with_capacity(SINK_BLOCK),
            len: 0,
            hash: Fnv::new(),
            error: None,
        }
    }

    fn flush_block(&mut self) {
        if let Some(w) = self.writer.as_mut()
            && self.error.is_none()
        {
            self.hash.write(&self.buffer);
            if let Err(e) = w.write_all(&self.buffer) {
                self.error = Some(e);
            }
        }
        self.buffer.clear();
    }

    fn finish(mut self) -> Result<Self, GraphFileError> {
        self.flush_block();
        match self.error.take() {
            Some(e) => Err(GraphFileError::Write(e)),
            None => Ok(self),
        }
    }
}

impl<W: Write> Extend<u8> for Sink<'_, W> {
    fn extend<I: IntoIterator<Item = u8>>(&mut self, bytes: I) {
        for b in bytes {
            self.len += 1;
            if self.writer.is_some() {
                self.buffer.push(b);
                if self.buffer.len() == SINK_BLOCK {
                    self.flush_block();
                }
            }
        }
    }
}

fn checksum(bytes: &[u8]) -> u64 {
    let mut h = Fnv::new();
    h.write(bytes);
    h.finish()
}

/// The header fields of a graph file, read without decoding the payload.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GraphFileHeader {
    /// Format version.
    pub version: u32,
    /// Skeleton structure hash.
    pub skeleton_hash: u64,
    /// Payload bytes.
    pub payload_len: u64,
}

impl GraphFileHeader {
    /// Reads and checks the header: magic, version, and that the file is long enough.
    pub fn read(bytes: &[u8]) -> Result<Self, GraphFileError> {
        let short =
            |needed: usize| GraphFileError::Truncated { needed: needed as u64, found: bytes.len() as u64 };
        if bytes.len() < MAGIC.len() {
            // A short prefix of the magic is a truncated file; anything else is not ours.
            return Err(if MAGIC.starts_with(bytes) { short(HEADER_LEN) } else { GraphFileError::BadMagic });
        }
        if bytes[..8] != MAGIC {
            return Err(GraphFileError::BadMagic);
        }
        let Some(head) = bytes.get(..HEADER_LEN) else {
            return Err(short(HEADER_LEN));
        };
        let u32_at = |o: usize| u32::from_le_bytes([head[o], head[o + 1], head[o + 2], head[o + 3]]);
        let u64_at = |o: usize| {
            let mut b = [0u8; 8];
            b.copy_from_slice(&head[o..o + 8]);
            u64::from_le_bytes(b)
        };
        let version = u32_at(8);
        if version != FORMAT_VERSION {
            return Err(GraphFileError::Version { found: version, expected: FORMAT_VERSION });
        }
        Ok(Self { version, skeleton_hash: u64_at(12), payload_len: u64_at(20) })
    }
}

impl GraphSet {
    /// Writes the graph set in the format above. The payload is streamed (serialised once to
    /// measure it, then again into `w`), so saving needs no copy of the file in memory.
    pub fn save(&self, w: &mut impl Write) -> Result<(), GraphFileError> {
        let encode = |e: postcard::Error| GraphFileError::Decode(e.to_string());
        let measured = postcard::to_extend(self, Sink::counting()).map_err(encode)?;
        let mut head = Vec::with_capacity(HEADER_LEN);
        head.extend_from_slice(&MAGIC);
        head.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        head.extend_from_slice(&self.skeleton_hash.to_le_bytes());
        head.extend_from_slice(&measured.len.to_le_bytes());
        w.write_all(&head).map_err(GraphFileError::Write)?;
        let written = postcard::to_extend(self, Sink::writing(&mut *w)).map_err(encode)?.finish()?;
        let (len, sum) = (written.len, written.hash.finish());
        if len != measured.len {
            // Serialising the same value twice gives the same bytes; this guards the header.
            return Err(GraphFileError::Write(std::io::Error::other(
                "the payload changed while it was written",
            )));
        }
        w.write_all(&sum.to_le_bytes()).map_err(GraphFileError::Write)
    }

    /// Writes the graph set to `path` (created or replaced).
    pub fn save_file(&self, path: &Path) -> Result<(), GraphFileError> {
        let io = |source| GraphFileError::Io { path: path.to_owned(), source };
        let mut file = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
        self.save(&mut file)?;
        file.flush().map_err(io)
    }

    /// Reads a graph set from the bytes of a file. Wrong magic, another version, a truncated or
    /// corrupted file are errors naming the problem.
    pub fn load(bytes: &[u8]) -> Result<Self, GraphFileError> {
        if bytes.len() as u64 > MAX_FILE_BYTES {
            return Err(GraphFileError::TooLarge { size: bytes.len() as u64, limit: MAX_FILE_BYTES });
        }
        let header = GraphFileHeader::read(bytes)?;
        let needed = (HEADER_LEN as u64).saturating_add(header.payload_len).saturating_add(8);
        let found = bytes.len() as u64;
        if found < needed {
            return Err(GraphFileError::Truncated { needed, found });
        }
        if found > needed {
            return Err(GraphFileError::TrailingBytes(found - needed));
        }
        // `needed` fits in memory: it is at most the length of `bytes`.
        let end = HEADER_LEN + header.payload_len as usize;
        let payload = &bytes[HEADER_LEN..end];
        let mut stored = [0u8; 8];
        stored.copy_from_slice(&bytes[end..end + 8]);
        let expected = u64::from_le_bytes(stored);
        let found_sum = checksum(payload);
        if found_sum != expected {
            return Err(GraphFileError::Checksum { found: found_sum, expected });
        }
        let set: GraphSet =
            postcard::from_bytes(payload).map_err(|e| GraphFileError::Decode(e.to_string()))?;
        if set.skeleton_hash != header.skeleton_hash {
            return Err(GraphFileError::Decode(
                "the header's skeleton hash differs from the payload's".into(),
            ));
        }
        // A crafted file with a valid checksum must not make the accessors panic.
        set.check_shape().map_err(GraphFileError::Decode)?;
        Ok(set)
    }

    /// Reads a graph set from `path`.
    pub fn load_file(path: &Path) -> Result<Self, GraphFileError> {
        let io = |source| GraphFileError::Io { path: path.to_owned(), source };
        let size = std::fs::metadata(path).map_err(io)?.len();
        if size > MAX_FILE_BYTES {
            return Err(GraphFileError::TooLarge { size, limit: MAX_FILE_BYTES });
        }
        Self::load(&std::fs::read(path).map_err(io)?)
    }

    /// [`load`](Self::load), then checks that the graphs were built for `skeleton`.
    pub fn load_for(bytes: &[u8], skeleton: &Skeleton) -> Result<Self, GraphFileError> {
        let set = Self::load(bytes)?;
        set.check_skeleton(skeleton)?;
        Ok(set)
    }

    /// Whether the graphs were built for `skeleton` (by structure hash).
    pub fn check_skeleton(&self, skeleton: &Skeleton) -> Result<(), GraphFileError> {
        let expected = skeleton.structure_hash();
        if self.skeleton_hash == expected {
            Ok(())
        } else {
            Err(GraphFileError::SkeletonMismatch { file: self.skeleton_hash, expected })
        }
    }
}
