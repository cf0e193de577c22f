//! BVH (Biovision Hierarchy) reading and writing.
//!
//! The reader accepts any channel order and any rotation order per joint (a joint's rotation is
//! the product of its axis rotations in the order the `CHANNELS` line lists them, in degrees),
//! joints with 0 to 6 channels, position channels on any joint, and `End Site`s, which become
//! [`Joint::end_sites`](crate::skeleton::Joint::end_sites) rather than joints.
//!
//! Position channels give a joint's whole local translation on the axes they name (they replace
//! the `OFFSET` there, as Blender reads them). The motion root of the skeleton is the topmost
//! joint whose translation varies over the clip, so a file whose `ROOT` stays still while a
//! child (`Hips`) carries the motion gets that child as its motion root. Every other joint whose
//! translation varies keeps a [`TranslationTrack`](crate::clip::TranslationTrack); a joint whose
//! position channels are constant gets their value as its offset.
//!
//! The writer writes ZYX rotation channels (as the CMU files do), 6 channels on the motion root
//! and on joints with translation tracks, 3 elsewhere, so that reading what it wrote gives the
//! same skeleton and poses.
//!
//! Errors name the file, the 1-based line and column, and a [`BvhErrorKind`]. The reader never
//! panics, never recurses on nesting, and checks every limit of [`crate::limits`] before it
//! allocates for it.
//!
//! ```
//! use std::path::Path;
//! let text = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition \
//!             Zrotation Yrotation Xrotation\n End Site\n {\n  OFFSET 0 10 0\n }\n}\n\
//!             MOTION\nFrames: 2\nFrame Time: 0.0083333\n0 17 0 0 0 0\n0 17 1 0 90 0\n";
//! let (skeleton, clip) = bpmg_core::io::bvh::parse(text.as_bytes(), Path::new("walk.bvh")).unwrap();
//! assert_eq!(skeleton.len(), 1);
//! assert_eq!((clip.frames(), clip.fps(), clip.behaviour.as_str()), (2, 120.0, "walk"));
//! let again = bpmg_core::io::bvh::to_string(&skeleton, &clip);
//! assert!(bpmg_core::io::bvh::parse(again.as_bytes(), Path::new("walk.bvh")).is_ok());
//! ```

mod euler;
mod lex;
mod parse;
mod write;

use std::path::Path;

use crate::clip::Clip;
use crate::error::LoadError;
use crate::skeleton::Skeleton;

pub use write::{to_string, write, write_file};

/// What is wrong in a BVH file. [`LoadError::Bvh`] adds the file, line and column.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BvhErrorKind {
    /// A word or brace that does not belong where it stands.
    #[error("expected {expected}, found `{found}`")]
    UnexpectedToken {
        /// What the grammar allows here.
        expected: &'static str,
        /// What the file holds (cut to 40 characters).
        found: String,
    },
    /// The file ends where the grammar needs more (a truncated file).
    #[error("unexpected end of file, expected {expected}")]
    UnexpectedEof {
        /// What the grammar needs here.
        expected: &'static str,
    },
    /// The bytes are not valid UTF-8.
    #[error("the file is not valid UTF-8 text")]
    NotUtf8,
    /// A word that should be a number is not one.
    #[error("`{text}` is not a number")]
    BadNumber {
        /// The word (cut to 40 characters).
        text: String,
    },
    /// A number is NaN or infinite.
    #[error("`{text}` is not a finite number")]
    NonFinite {
        /// The word.
        text: String,
    },
    /// A number is larger in magnitude than [`crate::limits::MAX_ABS_VALUE`]; treated as corrupt.
    #[error("{value:e} is larger in magnitude than the limit of {limit:e}", limit = crate::limits::MAX_ABS_VALUE)]
    OutOfRange {
        /// The value read (infinite when the digits overflow).
        value: f64,
    },
    /// A joint's `CHANNELS` count is not an integer from 0 to 6.
    #[error("channel count `{text}` is not an integer from 0 to {}", crate::limits::MAX_CHANNELS_PER_JOINT)]
    BadChannelCount {
        /// The word.
        text: String,
    },
    /// A `CHANNELS` line names fewer channels than its count says.
    #[error("CHANNELS declares {declared} channels but names {found}")]
    ChannelCountMismatch {
        /// The count on the line.
        declared: usize,
        /// The channel names that follow it.
        found: usize,
    },
    /// A channel name other than `X/Y/Z` + `position/rotation`.
    #[error("`{name}` is not a channel name (Xposition … Zrotation)")]
    BadChannelName {
        /// The word.
        name: String,
    },
    /// A joint lists the same channel twice.
    #[error("channel `{name}` is listed twice on one joint")]
    DuplicateChannel {
        /// The channel.
        name: String,
    },
    /// A `ROOT` or `JOINT` keyword without a name on its line.
    #[error("joint without a name")]
    MissingName,
    /// Two joints share a name.
    #[error("a second joint is called `{name}`")]
    DuplicateJoint {
        /// The repeated name.
        name: String,
    },
    /// A second `ROOT`: a skeleton here has one top joint.
    #[error("a second ROOT `{name}`; only one hierarchy per file is supported")]
    SecondRoot {
        /// Its name.
        name: String,
    },
    /// Joints nest deeper than [`crate::limits::MAX_DEPTH`].
    #[error("joints nest deeper than the limit of {limit}")]
    TooDeep {
        /// The limit.
        limit: usize,
    },
    /// More joints than [`crate::limits::MAX_JOINTS`].
    #[error("more joints than the limit of {limit}")]
    TooManyJoints {
        /// The limit.
        limit: usize,
    },
    /// The hierarchy declares no channels at all, so the file holds no motion.
    #[error("the hierarchy declares no channels, so there is no motion to read")]
    NoChannels,
    /// `Frames:` is 0; a clip needs a frame.
    #[error("Frames: 0; a clip needs at least one frame")]
    NoFrames,
    /// `Frames:` is above [`crate::limits::MAX_FRAMES`].
    #[error("Frames: {frames} is more than the limit of {limit}")]
    TooManyFrames {
        /// The count declared.
        frames: u64,
        /// The limit.
        limit: usize,
    },
    /// Frames × values per frame is above [`crate::limits::MAX_VALUES`].
    #[error("{values} values ({frames} frames × {per_frame}) is more than the limit of {limit}")]
    TooManyValues {
        /// Frames × values per frame.
        values: u64,
        /// The frame count declared.
        frames: u64,
        /// Values per frame: the file's channels, or the 4 per joint of the rotations stored
        /// if that is more (a file of many joints without channels still costs memory).
        per_frame: usize,
        /// The limit.
        limit: usize,
    },
    /// `Frame Time:` is zero or negative (or so small that the frame rate is infinite).
    #[error("frame time {value} is not a positive number")]
    BadFrameTime {
        /// The value read.
        value: f64,
    },
    /// A motion line holds another number of values than the hierarchy's channels.
    #[error("motion line has {found} values, the hierarchy declares {expected} channels")]
    WrongValueCount {
        /// Channels in the hierarchy.
        expected: usize,
        /// Values on the line.
        found: usize,
    },
    /// The number of motion lines differs from `Frames:`.
    #[error("Frames: says {declared} but the file holds {found} motion lines")]
    FrameCountMismatch {
        /// The count declared.
        declared: usize,
        /// The motion lines found (blank lines do not count).
        found: usize,
    },
}

/// Parses a BVH file already in memory. `path` is used for error messages and for the clip's
/// name and behaviour (the file stem).
pub fn parse(bytes: &[u8], path: &Path) -> Result<(Skeleton, Clip), LoadError> {
    parse::parse(bytes, path)
}

/// Reads and parses a BVH file, refusing files above [`crate::limits::MAX_FILE_BYTES`].
pub fn read_file(path: &Path) -> Result<(Skeleton, Clip), LoadError> {
    let bytes = crate::io::read_bytes(path)?;
    parse(&bytes, path)
}
