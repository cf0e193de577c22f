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
//!
//! Version 2 stores each [`PartGraph`] compactly (version 1 stored every transition whole,
//! 20–30 bytes each). In payload order:
//!
//! | field | content |
//! | --- | --- |
//! | `part` | the part's name |
//! | `clip_frames` | frames per clip (the node layout) |
//! | `component` | one bit per node, least significant first: in the component |
//! | `blend_frames` | the blend length of every transition of the graph |
//! | `distance_step` | f32: a distance is its 16-bit value times this step |
//! | `row_lengths` | transitions per source node (compressed sparse rows: a transition's source is its row) |
//! | `targets` | per transition, its target node: the first of a row as the zigzag difference from the source node, the others as the difference from the previous target (rows are sorted by target) |
//! | `distances` | per transition, two bytes: the distance in steps, little-endian |
//! | `whole_body` | one bit per transition: taken from the whole-body graph |
//! | `stats` | [`PartStats`] |
//!
//! Integers are postcard varints, so a target costs 1–3 bytes and a row length one. Loading
//! decodes the payload once, checks every field against the others (lengths, nodes in range)
//! and expands the rows into [`super::Transition`]s.

use std::cell::Cell;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::de::Error as _;
use serde::ser::{SerializeSeq, SerializeStruct};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::{CandidateSource, GraphSet, PartGraph, PartStats, Transition};
use crate::limits::MAX_FILE_BYTES;
use crate::skeleton::{Fnv, Skeleton};

/// The first eight bytes of a graph file.
pub const MAGIC: [u8; 8] = *b"BPMG\0GRF";
/// The format version written; files of any other version are refused. Bump it whenever a
/// serialised type changes. Version 2: compacted graphs in compressed sparse rows with 16-bit
/// distances (version 1 stored every transition whole). Version 3: the parts each behaviour
/// plays in, and the coverage floor in the build configuration.
pub const FORMAT_VERSION: u32 = 3;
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
pub(crate) struct Sink<'w, W: Write> {
    writer: Option<&'w mut W>,
    buffer: Vec<u8>,
    pub(crate) len: u64,
    pub(crate) hash: Fnv,
    error: Option<std::io::Error>,
}

/// Bytes [`Sink`] gathers before each write.
const SINK_BLOCK: usize = 1 << 16;

impl Sink<'static, std::io::Sink> {
    pub(crate) fn counting() -> Self {
        Self { writer: None, buffer: Vec::new(), len: 0, hash: Fnv::new(), error: None }
    }
}

impl<'w, W: Write> Sink<'w, W> {
    pub(crate) fn writing(writer: &'w mut W) -> Self {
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

    pub(crate) fn finish(mut self) -> Result<Self, GraphFileError> {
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

/// A sequence serialised from an iterator of a known length, once (a [`PartGraph`] builds
/// these afresh for every serialisation, so saving needs no copy of its rows).
struct SeqOnce<I>(Cell<Option<I>>, usize);

impl<I> SeqOnce<I> {
    fn new(len: usize, items: I) -> Self {
        Self(Cell::new(Some(items)), len)
    }
}

impl<T: Serialize, I: Iterator<Item = T>> Serialize for SeqOnce<I> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.1))?;
        let mut written = 0usize;
        for x in self.0.take().into_iter().flatten() {
            seq.serialize_element(&x)?;
            written += 1;
        }
        if written != self.1 {
            return Err(serde::ser::Error::custom("a sequence changed length while it was written"));
        }
        seq.end()
    }
}

/// Booleans packed eight to a byte, least significant first.
fn bits<'a>(flags: impl ExactSizeIterator<Item = bool> + 'a) -> SeqOnce<impl Iterator<Item = u8> + 'a> {
    let len = flags.len().div_ceil(8);
    let mut flags = flags.peekable();
    let bytes = std::iter::from_fn(move || {
        flags.peek()?;
        Some((0..8).fold(0u8, |byte, k| byte | (u8::from(flags.next().unwrap_or(false)) << k)))
    });
    SeqOnce::new(len, bytes)
}

#[inline]
fn zigzag(v: i64) -> u32 {
    ((v << 1) ^ (v >> 63)) as u32
}

#[inline]
fn unzigzag(v: u32) -> i64 {
    i64::from(v >> 1) ^ -i64::from(v & 1)
}

impl Serialize for PartGraph {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let nodes = self.in_component.len();
        let edges = self.transitions.len();
        let node = |c: u32, f: u32| i64::from(self.clip_offsets[c as usize]) + i64::from(f);
        let targets = (0..nodes).flat_map(move |n| {
            let row = &self.transitions[self.out_start[n] as usize..self.out_start[n + 1] as usize];
            let mut previous = None;
            row.iter().map(move |t| {
                let to = node(t.to_clip, t.to_frame);
                let v = match previous {
                    None => zigzag(to - n as i64),
                    Some(p) => (to - p) as u32,
                };
                previous = Some(to);
                v
            })
        });
        let step = self.distance_step;
        let distances =
            self.transitions.iter().flat_map(move |t| super::quantise(t.distance, step).to_le_bytes());
        let mut st = s.serialize_struct("PartGraph", 10)?;
        st.serialize_field("part", &self.part)?;
        st.serialize_field(
            "clip_frames",
            &SeqOnce::new(self.clip_offsets.len() - 1, self.clip_offsets.windows(2).map(|w| w[1] - w[0])),
        )?;
        st.serialize_field("component", &bits(self.in_component.iter().copied()))?;
        st.serialize_field("blend_frames", &self.blend_frames)?;
        st.serialize_field("distance_step", &self.distance_step)?;
        st.serialize_field(
            "row_lengths",
            &SeqOnce::new(nodes, self.out_start.windows(2).map(|w| w[1] - w[0])),
        )?;
        st.serialize_field("targets", &SeqOnce::new(edges, targets))?;
        st.serialize_field("distances", &SeqOnce::new(2 * edges, distances))?;
        st.serialize_field(
            "whole_body",
            &bits(self.transitions.iter().map(|t| t.source == CandidateSource::WholeBody)),
        )?;
        st.serialize_field("stats", &self.stats)?;
        st.end()
    }
}

/// A [`PartGraph`] as the file holds it (see the module docs), decoded before it is checked
/// and expanded.
#[derive(Deserialize)]
struct StoredGraph {
    part: String,
    clip_frames: Vec<u32>,
    component: Vec<u8>,
    blend_frames: u16,
    distance_step: f32,
    row_lengths: Vec<u32>,
    targets: Vec<u32>,
    distances: Vec<u8>,
    whole_body: Vec<u8>,
    stats: PartStats,
}

impl StoredGraph {
    /// Checks every field against the others and expands the rows. Nothing is allocated
    /// beyond what the decoded fields already bound (one entry per node or transition).
    fn expand(self) -> Result<PartGraph, String> {
        let clip_offsets = self.check_sizes()?;
        let nodes = self.row_lengths.len();
        let mut clip_of = Vec::with_capacity(nodes);
        for (c, &f) in self.clip_frames.iter().enumerate() {
            clip_of.extend(std::iter::repeat_n(c as u32, f as usize));
        }
        let mut transitions = Vec::with_capacity(self.targets.len());
        let mut out_start = Vec::with_capacity(nodes + 1);
        out_start.push(0u32);
        for (n, &len) in self.row_lengths.iter().enumerate() {
            let first = transitions.len();
            self.expand_row(n, first..first + len as usize, &clip_of, &clip_offsets, &mut transitions)?;
            out_start.push(transitions.len() as u32);
        }
        let in_component = (0..nodes).map(|n| bit(&self.component, n)).collect();
        Ok(PartGraph {
            part: self.part,
            clip_offsets,
            in_component,
            transitions,
            out_start,
            blend_frames: self.blend_frames,
            distance_step: self.distance_step,
            stats: self.stats,
        })
    }

    /// Checks that the fields' lengths fit together (one row per frame, as many targets as the
    /// rows hold, bit sets and distances to match) and the distance step; returns the clip
    /// offsets.
    fn check_sizes(&self) -> Result<Vec<u32>, String> {
        let mut clip_offsets = Vec::with_capacity(self.clip_frames.len() + 1);
        clip_offsets.push(0u32);
        for &f in &self.clip_frames {
            let last = clip_offsets[clip_offsets.len() - 1];
            clip_offsets.push(last.checked_add(f).ok_or("the clips have more than 2^32 frames")?);
        }
        let nodes = self.row_lengths.len();
        if clip_offsets[clip_offsets.len() - 1] as usize != nodes {
            return Err(format!("{nodes} rows for {} frames", clip_offsets[clip_offsets.len() - 1]));
        }
        let edges = self.targets.len();
        let listed: u64 = self.row_lengths.iter().map(|&n| u64::from(n)).sum();
        if listed != edges as u64 || u32::try_from(edges).is_err() {
            return Err(format!("the rows hold {listed} transitions, the targets {edges}"));
        }
        if self.component.len() != nodes.div_ceil(8)
            || self.distances.len() != 2 * edges
            || self.whole_body.len() != edges.div_ceil(8)
        {
            return Err("component, distance or whole-body fields do not match the rows".into());
        }
        if !(self.distance_step.is_finite() && self.distance_step > 0.0) {
            return Err(format!("distance step {} is not a positive number", self.distance_step));
        }
        Ok(clip_offsets)
    }

    /// Appends the transitions `edges` (indices into the stored fields) of node `n`'s row: the
    /// first target is stored as a zigzag offset from `n`, each further one as the step from
    /// the previous target.
    fn expand_row(
        &self,
        n: usize,
        edges: std::ops::Range<usize>,
        clip_of: &[u32],
        clip_offsets: &[u32],
        out: &mut Vec<Transition>,
    ) -> Result<(), String> {
        let nodes = self.row_lengths.len();
        let from_clip = clip_of[n];
        let from_frame = n as u32 - clip_offsets[from_clip as usize];
        let mut previous: Option<i64> = None;
        for k in edges {
            let v = self.targets[k];
            let to = match previous {
                None => n as i64 + unzigzag(v),
                Some(p) => p + i64::from(v),
            };
            if !(0..nodes as i64).contains(&to) {
                return Err(format!(
                    "a transition of node {n} leads to node {to}, outside the {nodes} nodes"
                ));
            }
            previous = Some(to);
            let to_clip = clip_of[to as usize];
            let q = u16::from_le_bytes([self.distances[2 * k], self.distances[2 * k + 1]]);
            out.push(Transition {
                from_clip,
                from_frame,
                to_clip,
                to_frame: to as u32 - clip_offsets[to_clip as usize],
                distance: f32::from(q) * self.distance_step,
                blend_frames: self.blend_frames,
                source: if bit(&self.whole_body, k) {
                    CandidateSource::WholeBody
                } else {
                    CandidateSource::Part
                },
            });
        }
        Ok(())
    }
}

/// Bit `k` of a little-endian bit set.
#[inline]
fn bit(bytes: &[u8], k: usize) -> bool {
    bytes[k / 8] >> (k % 8) & 1 == 1
}

impl<'de> Deserialize<'de> for PartGraph {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        StoredGraph::deserialize(d)?.expand().map_err(D::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::fixtures::graph_set;

    /// A two-part graph set with transitions of both sources and distances from 0 to 1.3.
    fn sample() -> GraphSet {
        let edges = vec![
            vec![(0, 3, 1, 5), (0, 3, 1, 9), (0, 3, 0, 17), (1, 2, 0, 0), (1, 19, 0, 4)],
            vec![(0, 0, 1, 1), (1, 1, 0, 0)],
        ];
        let mut set = graph_set(&[(0, 20), (1, 24)], 2, &edges, &[vec![(0, 19)], vec![]], |a, i, b, j| {
            (a + 2 * i + 3 * b + j) as f32 * 0.04
        });
        // Mark some transitions as whole-body ones (rebuilt through `new`, as a build does).
        let g = &set.parts()[0];
        let mut t = g.transitions().to_vec();
        t[1].source = CandidateSource::WholeBody;
        t[3].source = CandidateSource::WholeBody;
        set.parts[0] =
            PartGraph::new(g.part.clone(), &[20, 24], g.in_component().to_vec(), t, g.stats.clone());
        set
    }

    #[test]
    fn the_parts_a_behaviour_plays_in_and_the_coverage_floor_round_trip() {
        let mut set = sample();
        set.plays_in[1] = crate::parts::PartMask::one(1);
        set.config.coverage_floor = 0.25;
        let mut bytes = Vec::new();
        set.save(&mut bytes).expect("save");
        let back = GraphSet::load(&bytes).expect("load");
        assert_eq!(back.plays_in(1), crate::parts::PartMask::one(1));
        assert_eq!(back.config().coverage_floor, 0.25);
        assert_eq!(back, set);
        // A stored part set that names no part, or a part the set lacks, is refused.
        for bad in [crate::parts::PartMask::EMPTY, crate::parts::PartMask::one(2)] {
            set.plays_in[1] = bad;
            let mut bytes = Vec::new();
            set.save(&mut bytes).expect("save");
            let e = GraphSet::load(&bytes).expect_err("a bad part set").to_string();
            assert!(e.contains("plays in"), "{e}");
        }
    }

    #[test]
    fn compact_graphs_round_trip_exactly() {
        let set = sample();
        assert!(set.parts()[0].transitions().iter().any(|t| t.source == CandidateSource::WholeBody));
        let mut bytes = Vec::new();
        set.save(&mut bytes).expect("save");
        let back = GraphSet::load(&bytes).expect("load");
        assert_eq!(back, set);
        // Distances are multiples of a power-of-two step below 2^16 steps, and the step is the
        // finest that fits the largest.
        for g in set.parts() {
            let step = g.distance_step();
            assert_eq!(step.log2().fract(), 0.0, "{step}");
            let largest = g.transitions().iter().map(|t| t.distance).fold(0.0, f32::max);
            assert!(largest <= 65535.0 * step && largest > 65535.0 * step / 2.0, "{largest} with {step}");
            for t in g.transitions() {
                assert_eq!((t.distance / step).fract(), 0.0);
            }
        }
    }

    #[test]
    fn quantisation_rounds_and_cleans() {
        let t = |to_frame: u32, distance: f32| Transition {
            from_clip: 0,
            from_frame: 0,
            to_clip: 0,
            to_frame,
            distance,
            blend_frames: 4,
            source: CandidateSource::Part,
        };
        let g = PartGraph::new(
            "p".into(),
            &[10],
            vec![true; 10],
            vec![t(8, 0.3), t(5, -1.0), t(6, f32::NAN), t(7, 0.123_456_7)],
            PartStats::default(),
        );
        let step = g.distance_step();
        // 0.3 needs 2^-17 · 65535 ≥ 0.3 > 2^-18 · 65535: the step is 2^-17.
        assert_eq!(step, 2.0f32.powi(-17));
        let d: Vec<f32> = g.transitions().iter().map(|t| t.distance).collect();
        assert_eq!(d[..2], [0.0, 0.0]);
        assert!((d[2] - 0.123_456_7).abs() <= step / 2.0 && (d[3] - 0.3).abs() <= step / 2.0, "{d:?}");
        // Quantising again changes nothing.
        let again =
            PartGraph::new("p".into(), &[10], vec![true; 10], g.transitions().to_vec(), PartStats::default());
        assert_eq!(again, g);
    }

    /// Decoded fields that contradict each other are errors, never panics.
    #[test]
    fn broken_stored_graphs_are_errors() {
        let set = sample();
        let g = &set.parts()[0];
        let bytes = postcard::to_allocvec(g).expect("encode");
        let stored = || postcard::from_bytes::<StoredGraph>(&bytes).expect("decode");
        assert_eq!(stored().expand().expect("valid"), *g);
        let check = |mutate: &dyn Fn(&mut StoredGraph), needle: &str| {
            let mut s = stored();
            mutate(&mut s);
            let e = s.expand().expect_err(needle);
            assert!(e.contains(needle), "`{e}` does not mention `{needle}`");
        };
        check(&|s| s.targets[0] = u32::MAX - 1, "outside the 44 nodes");
        check(&|s| s.targets[1] = 10_000, "outside the 44 nodes");
        check(&|s| s.row_lengths[0] += 1, "the rows hold");
        check(&|s| s.row_lengths.push(0), "45 rows for 44 frames");
        check(&|s| s.clip_frames = vec![u32::MAX, 2], "more than 2^32 frames");
        check(&|s| s.distances.pop().map_or((), drop), "do not match the rows");
        check(&|s| s.component.push(0), "do not match the rows");
        check(&|s| s.whole_body.clear(), "do not match the rows");
        check(&|s| s.distance_step = f32::NAN, "distance step");
        check(&|s| s.distance_step = 0.0, "distance step");
        // A part graph without clips in a set with clips (the version-2 form of the fuzz find
        // `empty_clip_offsets.bpmg`): the shape check refuses it.
        let mut empty = set.clone();
        empty.parts[1] = PartGraph::new("p1".into(), &[], Vec::new(), Vec::new(), PartStats::default());
        let mut file = Vec::new();
        empty.save(&mut file).expect("save");
        let e = GraphSet::load(&file).expect_err("no clips").to_string();
        assert!(e.contains("clip offsets do not match the clips"), "{e}");
    }
}
