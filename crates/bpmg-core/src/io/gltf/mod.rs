//! glTF 2.0 reading and writing.
//!
//! [`read_file`] / [`parse`] load the first skin of a `.gltf` (JSON with `data:` URIs or
//! external `.bin` files) or `.glb` file as a [`Skeleton`] and each of its animations as a
//! [`Clip`] sampled at [`SAMPLE_FPS`]. [`write_glb`] / [`write_glb_file`] write a skeleton and one
//! clip as a binary glTF that Blender and game engines import as an armature with a skinned mesh
//! (one capsule per bone) and one animation.
//!
//! The reader trusts nothing in the file: every index, byte range and value is checked, so a
//! malformed file gives [`LoadError::Gltf`] and never a panic.

mod accessor;
pub(crate) mod character;
mod read;
mod tips;
mod write;

use std::path::Path;

use crate::clip::Clip;
use crate::error::LoadError;
use crate::skeleton::Skeleton;

pub use character::{
    SkinnedCharacter, SkinnedMesh, TargetAnimation, character_glb, parse_character, read_character,
    skinned_glb, write_character_glb,
};
pub use write::{write_glb, write_glb_file};

/// The rate at which the reader samples glTF animations (their keys may lie at any times).
pub const SAMPLE_FPS: f32 = 60.0;

/// Reads a `.gltf` or `.glb` file: the first skin's joints and every animation.
///
/// External buffers of a `.gltf` file are looked up next to it. Files larger than
/// [`crate::limits::MAX_FILE_BYTES`] are refused.
pub fn read_file(path: &Path) -> Result<(Skeleton, Vec<Clip>), LoadError> {
    let bytes = crate::io::read_bytes(path)?;
    let base = path.parent().map(|p| if p.as_os_str().is_empty() { Path::new(".") } else { p });
    parse(&bytes, path, base)
}

/// Parses glTF bytes (JSON or binary `.glb`). `path` names the file in errors and gives clip
/// names their stem; `base_dir` is where external buffer URIs are resolved (`None` refuses
/// them, so only `data:` URIs and the GLB binary chunk can be used).
///
/// The skeleton is the first skin's joints plus any nodes between them and their lowest common
/// ancestor, parents first. Each animation becomes a clip named `stem#name` (`stem#index` when
/// unnamed) whose behaviour is the lowercased animation name (the stem when unnamed), sampled
/// at [`SAMPLE_FPS`] from 0 to its last key. Rotation and translation channels with LINEAR or
/// STEP interpolation are read; CUBICSPLINE is an error; scale and morph weight channels are
/// ignored with a warning.
pub fn parse(bytes: &[u8], path: &Path, base_dir: Option<&Path>) -> Result<(Skeleton, Vec<Clip>), LoadError> {
    read::parse(bytes, path, base_dir)
}

/// A [`LoadError::Gltf`] for `path`.
fn gltf_error(path: &Path, message: impl Into<String>) -> LoadError {
    LoadError::Gltf { path: path.to_owned(), message: message.into() }
}
