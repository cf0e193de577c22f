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
        kind: BvhErrorKind,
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
        kind: AcclaimErrorKind,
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
    /// An FBX file is malformed or holds no skeleton, take or skin the reader can use.
    #[error("{}: {message}", path.display())]
    Fbx {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A file's ground motion could not be taken from its feet as the manifest's
    /// `root_motion = "feet"` asks.
    #[error("{}: root motion from the feet: {message}", path.display())]
    RootMotion {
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
            | Self::Fbx { path, .. }
            | Self::RootMotion { path, .. }
            | Self::Skeleton { path, .. }
            | Self::Clip { path, .. }
            | Self::Manifest { path, .. }
            | Self::NoClips { path }
            | Self::TooLarge { path, .. } => path,
            Self::Topology { other, .. } => other,
        }
    }
}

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

/// What is wrong in an ASF or AMC file. [`LoadError::Acclaim`] adds the file, line and column.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AcclaimErrorKind {
    /// The bytes are not valid UTF-8.
    #[error("the file is not valid UTF-8 text")]
    NotUtf8,
    /// The file ends where more is needed (a truncated file).
    #[error("unexpected end of file, expected {expected}")]
    UnexpectedEof {
        /// What is needed.
        expected: &'static str,
    },
    /// A word that does not belong where it stands.
    #[error("expected {expected}, found `{found}`")]
    UnexpectedToken {
        /// What the format allows here.
        expected: &'static str,
        /// What the file holds (cut to 40 characters).
        found: String,
    },
    /// A word that should be a number is not one.
    #[error("`{text}` is not a number")]
    BadNumber {
        /// The word.
        text: String,
    },
    /// A number is NaN or infinite.
    #[error("`{text}` is not a finite number")]
    NonFinite {
        /// The word.
        text: String,
    },
    /// A number is larger in magnitude than [`crate::limits::MAX_ABS_VALUE`].
    #[error("{value:e} is larger in magnitude than the limit of {limit:e}", limit = crate::limits::MAX_ABS_VALUE)]
    OutOfRange {
        /// The value.
        value: f64,
    },
    /// An axis order other than a permutation of `XYZ`.
    #[error("`{text}` is not an axis order (a permutation of XYZ)")]
    BadAxisOrder {
        /// The word.
        text: String,
    },
    /// A dof or root channel name other than `rx ry rz tx ty tz l`.
    #[error("bone `{bone}`: `{text}` is not a degree of freedom (rx ry rz tx ty tz l)")]
    BadDof {
        /// The bone (`root` for the root's `order`).
        bone: String,
        /// The word.
        text: String,
    },
    /// A dof listed twice on one bone.
    #[error("bone `{bone}`: degree of freedom `{dof}` is listed twice")]
    DuplicateDof {
        /// The bone.
        bone: String,
        /// The dof.
        dof: String,
    },
    /// `angle` is neither `deg` nor `rad`.
    #[error("`{text}` is not an angle unit (deg or rad)")]
    BadAngleUnit {
        /// The word.
        text: String,
    },
    /// `length` is not a positive number.
    #[error("length unit {value} is not a positive number")]
    BadLengthUnit {
        /// The value.
        value: f64,
    },
    /// A bone block without a field the format requires.
    #[error("bone `{bone}` has no `{field}`")]
    MissingField {
        /// The bone (or its id when it has no name).
        bone: String,
        /// The field.
        field: &'static str,
    },
    /// A bone's `limits` do not give one `(min max)` per dof.
    #[error("bone `{bone}`: `limits` gives {found} ranges for {dofs} degrees of freedom")]
    BadLimits {
        /// The bone.
        bone: String,
        /// Ranges read.
        found: usize,
        /// Dofs of the bone.
        dofs: usize,
    },
    /// Two bones share a name (or a bone is called `root`).
    #[error("a second bone is called `{name}`")]
    DuplicateBone {
        /// The name.
        name: String,
    },
    /// A name that is not a bone of the skeleton.
    #[error("`{name}` is not a bone of the skeleton{}", if known.is_empty() { String::new() } else { format!(" ({known})") })]
    UnknownBone {
        /// The name.
        name: String,
        /// Where the bones come from (the ASF file), for AMC errors.
        known: String,
    },
    /// A bone listed as the child of two parents (or of itself).
    #[error("bone `{bone}` is listed as a child of `{first}` and of `{second}`")]
    SecondParent {
        /// The bone.
        bone: String,
        /// Its first parent.
        first: String,
        /// The second.
        second: String,
    },
    /// A bone the hierarchy does not connect to the root (no parent, or a cycle of bones).
    #[error("bone `{bone}` has no parent in the hierarchy (it is not reached from the root)")]
    NoParent {
        /// The bone.
        bone: String,
    },
    /// The file has no `:hierarchy` (or no `:bonedata`) section.
    #[error("the file has no `{section}` section")]
    MissingSection {
        /// The section.
        section: &'static str,
    },
    /// More joints than [`crate::limits::MAX_JOINTS`].
    #[error("more bones than the limit of {limit}")]
    TooManyJoints {
        /// The limit.
        limit: usize,
    },
    /// The hierarchy nests deeper than [`crate::limits::MAX_DEPTH`].
    #[error("bones nest deeper than the limit of {limit}")]
    TooDeep {
        /// The limit.
        limit: usize,
    },
    /// A bone line before the first frame number.
    #[error("a bone line before the first frame number")]
    BeforeFirstFrame,
    /// A frame number that does not follow the previous one.
    #[error("frame number {found} is out of sequence: expected {expected}")]
    FrameOutOfSequence {
        /// The number read.
        found: u64,
        /// The previous number plus one.
        expected: u64,
    },
    /// More frames than [`crate::limits::MAX_FRAMES`].
    #[error("frame {frame} is more than the limit of {limit} frames")]
    TooManyFrames {
        /// The frame number read.
        frame: u64,
        /// The limit.
        limit: usize,
    },
    /// Frames × joints above [`crate::limits::MAX_VALUES`].
    #[error("{values} values ({frames} frames × {joints} joints) is more than the limit of {limit}")]
    TooManyValues {
        /// Frames × 4 per joint.
        values: u64,
        /// Frames so far.
        frames: u64,
        /// Joints of the skeleton.
        joints: usize,
        /// The limit.
        limit: usize,
    },
    /// A bone line with another number of values than the bone's dofs.
    #[error("bone `{bone}` has {expected} degrees of freedom ({dofs}), the line has {found} values")]
    WrongValueCount {
        /// The bone.
        bone: String,
        /// Its dofs.
        expected: usize,
        /// Their names.
        dofs: String,
        /// Values on the line.
        found: usize,
    },
    /// A bone with dofs that has no line in a frame.
    #[error("frame {frame} has no line for bone `{bone}`")]
    MissingBoneLine {
        /// The bone.
        bone: String,
        /// The frame number.
        frame: u64,
    },
    /// A bone with two lines in one frame.
    #[error("frame {frame} has a second line for bone `{bone}`")]
    DuplicateBoneLine {
        /// The bone.
        bone: String,
        /// The frame number.
        frame: u64,
    },
    /// A line for a bone that has no dof.
    #[error("bone `{bone}` has no degrees of freedom, so it has no line in a frame")]
    BoneWithoutDofs {
        /// The bone.
        bone: String,
    },
    /// The motion has no frame.
    #[error("the motion has no frames")]
    NoFrames,
}
