//! glTF 2.0 reading and writing. (Being written.)
use std::path::Path;

use crate::clip::Clip;
use crate::error::LoadError;
use crate::skeleton::Skeleton;

/// Reads a glTF file.
pub fn read_file(path: &Path) -> Result<(Skeleton, Vec<Clip>), LoadError> {
    Err(LoadError::Gltf { path: path.to_owned(), message: "unsupported".into() })
}
