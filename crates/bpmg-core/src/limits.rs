//! Resource limits on everything the crate reads. Input beyond these is rejected with an error
//! that names the limit, so that a hostile or broken file cannot exhaust memory or time.

/// Largest motion or graph file read, in bytes (512 MiB).
pub const MAX_FILE_BYTES: u64 = 512 * 1024 * 1024;
/// Most joints in one skeleton.
pub const MAX_JOINTS: usize = 1024;
/// Deepest joint nesting in a hierarchy (also bounds BVH brace nesting).
pub const MAX_DEPTH: usize = 256;
/// Most channels on one BVH joint (BVH defines at most 6).
pub const MAX_CHANNELS_PER_JOINT: usize = 6;
/// Most frames in one clip.
pub const MAX_FRAMES: usize = 2_000_000;
/// Most values (frames × channels) in one clip, bounding its memory (about 1 GiB of f32).
pub const MAX_VALUES: usize = 256 * 1024 * 1024;
/// Largest absolute coordinate or angle accepted in a file; larger values are treated as
/// corrupt data rather than motion.
pub const MAX_ABS_VALUE: f64 = 1.0e7;
/// A glTF animation is sampled at 60 fps; it may yield at most this many frames per key of its
/// densest channel (10 s of samples per key) ...
pub const MAX_GLTF_FRAMES_PER_KEY: usize = 600;
/// ... or this many frames (one minute at 60 fps), whichever is more. A few keys spread over
/// hours would otherwise make a tiny file expand into gigabytes of samples.
pub const MIN_GLTF_FRAME_BUDGET: usize = 3600;
/// An FBX take is sampled at the file's frame rate; it may yield at most this many frames per
/// key on the skeleton's curves, or [`MIN_GLTF_FRAME_BUDGET`] frames, whichever is more (the
/// glTF rule: a take of a few keys over hours is refused, not sampled into gigabytes).
pub const MAX_FBX_FRAMES_PER_KEY: usize = MAX_GLTF_FRAMES_PER_KEY;
