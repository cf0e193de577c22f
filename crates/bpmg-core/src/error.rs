//! Error types. Loading and building return these; per-frame code never fails.

use std::path::PathBuf;

use thiserror::Error;

/// A skeleton that violates the invariants of [`crate::Skeleton`].
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SkeletonError {
    /// No joints at all.
    #[error("the skeleton has no joints")]
    Empty,
    /// The motion root index is out of range.
    #[error("motion root {root} is out of range for {joints} joints")]
    BadRoot {
        /// The index given.
        root: usize,
        /// The number of joints.
        joints: usize,
    },
    /// A joint has an empty name.
    #[error("joint {index} has an empty name")]
    EmptyName {
        /// Its index.
        index: usize,
    },
    /// Two joints share a name.
    #[error("two joints are called `{name}`")]
    DuplicateName {
        /// The repeated name.
        name: String,
    },
    /// A parent index is not smaller than its child's, or joint 0 has a parent.
    #[error("joint `{joint}` has a parent that does not come before it")]
    BadParent {
        /// The joint.
        joint: String,
    },
    /// More than one joint has no parent.
    #[error("joint `{joint}` is a second top-level joint; a skeleton has one root")]
    SecondTop {
        /// The joint.
        joint: String,
    },
    /// An offset or end site is NaN or infinite.
    #[error("joint `{joint}` has a non-finite offset")]
    NonFinite {
        /// The joint.
        joint: String,
    },
    /// Every joint sits at the same point in the rest pose, so there is no scale to measure
    /// distances against.
    #[error("the rest pose has zero size (every joint at one point), so it has no rest height")]
    DegenerateRest,
}

/// A clip whose buffers do not fit together.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ClipError {
    /// The frame rate is zero, negative or not finite.
    #[error("clip `{clip}`: frame rate {fps} is not a positive finite number")]
    BadFps {
        /// Clip name.
        clip: String,
        /// The rate given.
        fps: f32,
    },
    /// A clip needs at least one frame.
    #[error("clip `{clip}` has no frames")]
    NoFrames {
        /// Clip name.
        clip: String,
    },
    /// Buffer lengths disagree with frames × joints.
    #[error("clip `{clip}`: {what}")]
    Shape {
        /// Clip name.
        clip: String,
        /// What disagrees.
        what: String,
    },
    /// A value is NaN or infinite, or a rotation has zero length.
    #[error("clip `{clip}`, frame {frame}: {what} is not finite")]
    NonFinite {
        /// Clip name.
        clip: String,
        /// Zero-based frame.
        frame: usize,
        /// Which value.
        what: String,
    },
}

/// Everything that can go wrong while reading motion data from disk.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum LoadError {
    /// The file or folder could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// A BVH file is malformed.
    #[error("{}:{line}:{column}: {kind}", path.display())]
    Bvh {
        /// The file.
        path: PathBuf,
        /// One-based line.
        line: usize,
        /// One-based column.
        column: usize,
        /// What is wrong.
        kind: crate::io::bvh::BvhErrorKind,
    },
    /// An ASF or AMC file is malformed.
    #[error("{}:{line}:{column}: {kind}", path.display())]
    Acclaim {
        /// The file.
        path: PathBuf,
        /// One-based line.
        line: usize,
        /// One-based column.
        column: usize,
        /// What is wrong.
        kind: crate::io::acclaim::AcclaimErrorKind,
    },
    /// An `.amc` file whose skeleton cannot be found: the manifest's `skeleton`, else the only
    /// `.asf` of its folder, else `NN.asf` for `NN_MM.amc`.
    #[error("{}: no skeleton for this motion: {reason}", path.display())]
    NoSkeleton {
        /// The `.amc` file.
        path: PathBuf,
        /// Why, with the candidates.
        reason: String,
    },
    /// A glTF file is malformed or uses something the reader does not support.
    #[error("{}: {message}", path.display())]
    Gltf {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The skeleton described by a file is invalid.
    #[error("{}: {source}", path.display())]
    Skeleton {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        #[source]
        source: SkeletonError,
    },
    /// The clip described by a file is invalid.
    #[error("{}: {source}", path.display())]
    Clip {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        #[source]
        source: ClipError,
    },
    /// Two files of one motion set have different joint hierarchies.
    #[error("{} and {} have different skeletons: {detail}", reference.display(), other.display())]
    Topology {
        /// The file whose skeleton the set uses.
        reference: PathBuf,
        /// The file that does not fit.
        other: PathBuf,
        /// The first difference.
        detail: String,
    },
    /// `behaviours.toml` is malformed or names a missing file.
    #[error("{}:{line}: {message}", path.display())]
    Manifest {
        /// The manifest.
        path: PathBuf,
        /// One-based line (0 when unknown).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A folder holds no BVH, glTF or AMC file.
    #[error("{}: no .bvh, .gltf, .glb or .amc files found", path.display())]
    NoClips {
        /// The folder.
        path: PathBuf,
    },
    /// A file is larger than [`crate::limits::MAX_FILE_BYTES`].
    #[error("{}: file is {size} bytes, more than the limit of {limit} bytes", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its size.
        size: u64,
        /// The limit.
        limit: u64,
    },
}

impl LoadError {
    /// The file the error is about.
    #[must_use]
    pub fn path(&self) -> &std::path::Path {
        match self {
            Self::Io { path, .. }
            | Self::Bvh { path, .. }
            | Self::Acclaim { path, .. }
            | Self::NoSkeleton { path, .. }
            | Self::Gltf { path, .. }
            | Self::Skeleton { path, .. }
            | Self::Clip { path, .. }
            | Self::Manifest { path, .. }
            | Self::NoClips { path }
            | Self::TooLarge { path, .. } => path,
            Self::Topology { other, .. } => other,
        }
    }
}
