//! Sharded builds: [`GraphBuilder::scan_shard`](super::GraphBuilder::scan_shard) scans one
//! deterministic share of the window-distance grid (the rows of a range of first clips, in
//! every feature set) into a [`PartialScan`], and
//! [`GraphBuilder::merge_shards`](super::GraphBuilder::merge_shards) joins the scans of all
//! shards into the graphs a single build makes, byte for byte.
//!
//! A share holds, per feature set, the transitions its rows give each source clip. Every
//! (source clip, target clip) group of transitions comes from one row (the lower clip's), so a
//! share holds whole groups, and the whole-body set (which no forced transitions join) is
//! compacted in the share as the build compacts it. The part sets stay raw: the whole-body
//! transitions forced into them are known only once every share of the whole body is in, and
//! they change what compaction keeps. The merge compacts every clip's transitions of all shares
//! with the forced ones, as the build does when a clip's rows are done.
//!
//! The partial file (`.bpmgpart`), little-endian: magic `BPMG\0PRT`, format version (4 bytes),
//! then blocks — the head (fingerprint, shard, number of feature sets), then one per feature
//! set — each as its length (8 bytes), postcard, and FNV-1a of those bytes (8). A shard writes
//! each set's block as soon as it is scanned.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::compact::{Dropped, Edge};
use super::file::Sink;
use crate::skeleton::Fnv;

/// The first eight bytes of a partial file.
pub const PARTIAL_MAGIC: [u8; 8] = *b"BPMG\0PRT";
/// The partial-file format version written and read.
pub const PARTIAL_VERSION: u32 = 1;
/// Largest partial file read: a share of a dense database's raw part transitions is large
/// (about 140 MB for a quarter of 100,000 generated frames), and a merge holds all shares.
pub const MAX_PARTIAL_BYTES: u64 = 32 * 1024 * 1024 * 1024;

/// Shard `index` of `count` (`index < count`), written `K/N` with `K` from 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which share, from 0.
    pub index: usize,
    /// How many shares the grid is split into (≥ 1).
    pub count: usize,
}

impl Shard {
    /// A shard; `None` unless `index < count`.
    #[must_use]
    pub fn new(index: usize, count: usize) -> Option<Self> {
        (index < count).then_some(Self { index, count })
    }

    /// The share of `0..rows.len()` (first clips) with tile counts `rows` this shard scans: the
    /// clips whose first tile falls in the shard's `1/count` of all tiles, so the shares have
    /// about equal work and together cover every clip once.
    #[must_use]
    pub fn share(&self, rows: &[usize]) -> std::ops::Range<usize> {
        let total: usize = rows.iter().sum();
        // In u128: `before × count` must not overflow for any count a command line can give.
        let owner = |before: usize| {
            ((before as u128 * self.count as u128).checked_div(total as u128).unwrap_or(0) as usize)
                .min(self.count - 1)
        };
        let mut before = 0;
        let (mut start, mut end) = (None, 0);
        for (a, &t) in rows.iter().enumerate() {
            if owner(before) == self.index {
                start.get_or_insert(a);
                end = a + 1;
            }
            before += t;
        }
        start.map_or(0..0, |s| s..end)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = String;

    /// `K/N` with `0 ≤ K < N`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || format!("shard `{s}` is not K/N with 0 ≤ K < N (e.g. 0/4)");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n) = (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        Shard::new(k, n).ok_or_else(bad)
    }
}

/// One feature set's share: what its rows gave each source clip.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct SharePart {
    /// The feature set (a part's name, or the whole body's).
    pub(crate) part: String,
    /// Transitions found (two per candidate).
    pub(crate) own_found: usize,
    /// What the share's compaction dropped.
    pub(crate) dropped: Dropped,
    /// Per source clip, its transitions from this share's rows.
    pub(crate) edges: Vec<Vec<Edge>>,
}

/// One shard's scan of the grid ([`GraphBuilder::scan_shard`](super::GraphBuilder::scan_shard)),
/// to be saved, moved to the machine that merges, and loaded there.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PartialScan {
    /// Of the data, the build parameters and the method: shards of another build do not merge.
    pub(crate) fingerprint: u64,
    pub(crate) shard: Shard,
    pub(crate) parts: Vec<SharePart>,
}

impl PartialScan {
    /// Which shard this is.
    #[must_use]
    pub fn shard(&self) -> Shard {
        self.shard
    }

    /// The share of feature set `part`.
    pub(crate) fn part(&self, part: &str) -> Option<&SharePart> {
        self.parts.iter().find(|p| p.part == part)
    }

    /// Transitions held (over every feature set).
    #[must_use]
    pub fn transitions(&self) -> usize {
        self.parts.iter().flat_map(|p| &p.edges).map(Vec::len).sum()
    }

    /// Writes the partial file format.
    pub fn save(&self, w: &mut impl Write) -> Result<(), PartialFileError> {
        write_head(w, self.fingerprint, self.shard, self.parts.len())?;
        for p in &self.parts {
            write_block(w, p)?;
        }
        Ok(())
    }

    /// Writes the partial file `path` (created or replaced).
    pub fn save_file(&self, path: &Path) -> Result<(), PartialFileError> {
        let io = |source| PartialFileError::Io { path: path.to_owned(), source };
        let mut file = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
        self.save(&mut file)?;
        file.flush().map_err(io)
    }

    /// Reads a partial file's bytes: wrong magic, another version, a truncated or corrupted
    /// file and a payload that does not hold together are errors.
    pub fn load(bytes: &[u8]) -> Result<Self, PartialFileError> {
        if bytes.len() < 12 || bytes[..8] != PARTIAL_MAGIC {
            return Err(PartialFileError::BadMagic);
        }
        let version = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
        if version != PARTIAL_VERSION {
            return Err(PartialFileError::Version { found: version, expected: PARTIAL_VERSION });
        }
        let mut at = 12;
        let head: Head = read_block(bytes, &mut at)?;
        if head.shard.index >= head.shard.count {
            return Err(PartialFileError::Decode(format!(
                "shard {} of {}",
                head.shard.index, head.shard.count
            )));
        }
        // Each block is at least its 16 bytes of length and checksum, which bounds the count
        // a crafted head can make the reader reserve.
        let mut parts = Vec::with_capacity(head.sets.min((bytes.len() - at) / 16));
        for _ in 0..head.sets {
            parts.push(read_block(bytes, &mut at)?);
        }
        if at != bytes.len() {
            return Err(PartialFileError::Length { needed: at as u64, found: bytes.len() as u64 });
        }
        Ok(Self { fingerprint: head.fingerprint, shard: head.shard, parts })
    }

    /// Reads the partial file `path`.
    pub fn load_file(path: &Path) -> Result<Self, PartialFileError> {
        let io = |source| PartialFileError::Io { path: path.to_owned(), source };
        let size = std::fs::metadata(path).map_err(io)?.len();
        if size > MAX_PARTIAL_BYTES {
            return Err(PartialFileError::TooLarge { size, limit: MAX_PARTIAL_BYTES });
        }
        Self::load(&std::fs::read(path).map_err(io)?)
    }
}

/// The first block of a partial file.
#[derive(Serialize, Deserialize)]
struct Head {
    fingerprint: u64,
    shard: Shard,
    /// Blocks (feature sets) that follow.
    sets: usize,
}

/// Writes the magic, the version and the head block.
pub(crate) fn write_head(
    w: &mut dyn Write,
    fingerprint: u64,
    shard: Shard,
    sets: usize,
) -> Result<(), PartialFileError> {
    w.write_all(&PARTIAL_MAGIC).map_err(PartialFileError::Write)?;
    w.write_all(&PARTIAL_VERSION.to_le_bytes()).map_err(PartialFileError::Write)?;
    write_block(w, &Head { fingerprint, shard, sets })
}

/// Writes one block: its length, the value as postcard, FNV-1a of those bytes. Streamed
/// (serialised once to measure it, then again into `w`): no copy of the block in memory.
pub(crate) fn write_block<T: Serialize>(mut w: &mut dyn Write, value: &T) -> Result<(), PartialFileError> {
    let encode = |e: postcard::Error| PartialFileError::Decode(e.to_string());
    let write = |e: super::GraphFileError| match e {
        super::GraphFileError::Write(e) => PartialFileError::Write(e),
        other => PartialFileError::Decode(other.to_string()),
    };
    let measured = postcard::to_extend(value, Sink::counting()).map_err(encode)?;
    w.write_all(&measured.len.to_le_bytes()).map_err(PartialFileError::Write)?;
    let written =
        postcard::to_extend(value, Sink::writing(&mut w)).map_err(encode)?.finish().map_err(write)?;
    let (len, sum) = (written.len, written.hash.finish());
    if len != measured.len {
        return Err(PartialFileError::Write(std::io::Error::other("the scan changed while it was written")));
    }
    w.write_all(&sum.to_le_bytes()).map_err(PartialFileError::Write)
}

/// Reads the block at `*at` and moves past it.
fn read_block<T: serde::de::DeserializeOwned>(bytes: &[u8], at: &mut usize) -> Result<T, PartialFileError> {
    let word = |o: usize| {
        bytes.get(o..o + 8).map(|b| u64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]))
    };
    let truncated = |needed: u64| PartialFileError::Length { needed, found: bytes.len() as u64 };
    let len = word(*at).ok_or_else(|| truncated(*at as u64 + 8))?;
    let start = *at + 8;
    let end = (start as u64).saturating_add(len);
    if end.saturating_add(8) > bytes.len() as u64 {
        return Err(truncated(end.saturating_add(8)));
    }
    let end = end as usize;
    let payload = &bytes[start..end];
    let mut h = Fnv::new();
    h.write(payload);
    if Some(h.finish()) != word(end) {
        return Err(PartialFileError::Checksum);
    }
    *at = end + 8;
    postcard::from_bytes(payload).map_err(|e| PartialFileError::Decode(e.to_string()))
}

/// Why a partial file could not be written or read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PartialFileError {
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
    #[error("writing the partial file: {0}")]
    Write(#[source] std::io::Error),
    /// The file does not start with [`PARTIAL_MAGIC`].
    #[error("not a bpmg partial scan (wrong magic bytes; `bpmg build --shard K/N` writes one)")]
    BadMagic,
    /// Another format version.
    #[error(
        "partial scan format version {found}; this build reads version {expected} (scan the shard again)"
    )]
    Version {
        /// The file's version.
        found: u32,
        /// [`PARTIAL_VERSION`].
        expected: u32,
    },
    /// The file is shorter or longer than its header says.
    #[error("partial scan has {found} bytes, its header says {needed} (truncated or appended to)")]
    Length {
        /// Bytes the header promises.
        needed: u64,
        /// Bytes present.
        found: u64,
    },
    /// The checksum does not match.
    #[error("partial scan is corrupted (checksum mismatch)")]
    Checksum,
    /// The payload does not decode.
    #[error("partial scan payload does not decode: {0}")]
    Decode(String),
    /// The file is larger than [`MAX_PARTIAL_BYTES`].
    #[error("partial scan is {size} bytes, more than the limit of {limit} bytes")]
    TooLarge {
        /// Its size.
        size: u64,
        /// The limit.
        limit: u64,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_cover_every_clip_once_in_order() {
        let rows = [5, 0, 3, 9, 1, 1, 0, 7, 2, 2];
        for count in 1..=12 {
            let mut next = 0;
            for index in 0..count {
                let share = Shard::new(index, count).unwrap().share(&rows);
                if !share.is_empty() {
                    assert_eq!(share.start, next, "{index}/{count}");
                    next = share.end;
                }
            }
            assert_eq!(next, rows.len(), "{count} shards cover every clip");
        }
        assert_eq!(Shard::new(0, 1).unwrap().share(&rows), 0..rows.len());
        assert_eq!(Shard::new(0, 3).unwrap().share(&[]), 0..0);
        // A huge count: no overflow; shard 0 takes the first clip, the last shard nothing.
        assert_eq!(Shard::new(0, usize::MAX).unwrap().share(&rows), 0..1);
        assert_eq!(Shard::new(usize::MAX - 1, usize::MAX).unwrap().share(&rows), 0..0);
    }

    #[test]
    fn shard_parses_and_rejects() {
        assert_eq!("2/4".parse::<Shard>(), Ok(Shard { index: 2, count: 4 }));
        for bad in ["4/4", "1", "a/2", "1/0", "-1/2", ""] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        assert_eq!(Shard::new(1, 3).unwrap().to_string(), "1/3");
    }

    #[test]
    fn partial_files_round_trip_and_refuse_damage() {
        let scan = PartialScan {
            fingerprint: 7,
            shard: Shard { index: 1, count: 2 },
            parts: vec![SharePart {
                part: "trunk".into(),
                own_found: 2,
                dropped: Dropped { per_target: 1, per_node: 0 },
                edges: vec![vec![Edge { from: 1, to: 9, distance: 0.25 }], Vec::new()],
            }],
        };
        let mut bytes = Vec::new();
        scan.save(&mut bytes).unwrap();
        assert_eq!(PartialScan::load(&bytes).unwrap(), scan);
        assert!(matches!(PartialScan::load(&bytes[..bytes.len() - 1]), Err(PartialFileError::Length { .. })));
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(matches!(PartialScan::load(&longer), Err(PartialFileError::Length { .. })));
        assert!(matches!(PartialScan::load(b"BPMG\0GRF"), Err(PartialFileError::BadMagic)));
        let mut flipped = bytes.clone();
        let n = flipped.len() - 9;
        flipped[n] ^= 1;
        assert!(matches!(PartialScan::load(&flipped), Err(PartialFileError::Checksum)));
        let mut version = bytes;
        version[8] = 9;
        assert!(matches!(PartialScan::load(&version), Err(PartialFileError::Version { found: 9, .. })));
    }
}
