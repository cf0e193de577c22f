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

pub use crate::error::BvhErrorKind;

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
