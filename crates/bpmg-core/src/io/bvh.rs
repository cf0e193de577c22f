//! BVH (Biovision Hierarchy) reading and writing. (Being written.)
use std::path::Path;

use crate::clip::Clip;
use crate::error::LoadError;
use crate::skeleton::Skeleton;

/// What is wrong in a BVH file.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BvhErrorKind {
    /// Placeholder while the reader is written.
    #[error("unsupported")]
    Unsupported,
}

/// Reads a BVH file.
pub fn read_file(path: &Path) -> Result<(Skeleton, Clip), LoadError> {
    Err(LoadError::Bvh { path: path.to_owned(), line: 1, column: 1, kind: BvhErrorKind::Unsupported })
}
