//! A procedural locomotion generator: the project's own default data set.
//!
//! [`generate_locomotion`] makes the paper's four behaviours — `walk`, `run`, `long_step_walk`,
//! `slow_walk` — on a CMU-like 31-joint skeleton ([`cmu_like_skeleton`]: CMU's joint names,
//! order and hierarchy, subject 16's bone lengths), so that the paper segmentation and
//! everything built for the CMU clips apply unchanged.
//!
//! The motion comes from a parametric gait model ([`GaitParams`]), not from noise: a timeline
//! of steps (cadence, step length), footholds planned along +Z, each foot planted through stance
//! while it rolls over the heel and then the toes, and arcing through the swing; the legs are
//! solved by analytic two-bone IK onto those feet, so that a stance foot does not slide and
//! touches the ground; the hips bob (vaulting in walks, flight in the run), turn and drop with
//! the stride; the trunk leans and counter-rotates; the arms swing against the legs. Cycles
//! differ slightly, drawn from the seed by a built-in SplitMix64, so a seed always gives the
//! same data on every platform.
//!
//! With [`GenerateConfig::turns`] each gait also turns: veers of ±40° and right-angle turns of
//! ±90° ([`turns`], [`generate_turn`]), the same plan bent along a curve — planted feet stay on
//! the curve, inner steps shorten, the body leans into the turn by its centripetal acceleration
//! and the head looks ahead — so the steering runtime finds captured turns in the default data.
//!
//! ```
//! use bpmg_core::generate::{GenerateConfig, generate_locomotion};
//! let set = generate_locomotion(&GenerateConfig { cycles: 2, ..GenerateConfig::default() })?;
//! assert_eq!(set.behaviours(), ["walk", "run", "long_step_walk", "slow_walk"]);
//! assert_eq!(set.skeleton().len(), 31);
//! # Ok::<(), bpmg_core::generate::GenerateError>(())
//! ```

mod bend;
mod gait;
mod pose;
pub(crate) mod rng;
mod skel;

use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

pub use bend::Turn;
pub use gait::GaitParams;
pub use skel::cmu_like_skeleton;

use crate::clip::Clip;
use crate::error::ClipError;
use crate::motion::MotionSet;
use gait::{FootPlanner, Timeline};
use rng::SplitMix64;

/// Metres per skeleton unit: CMU's ASF unit, 1/0.45 inch.
pub const METRES_PER_UNIT: f32 = 0.056_444;

/// The behaviours [`generate_locomotion`] makes, in display order.
pub const BEHAVIOURS: [&str; 4] = ["walk", "run", "long_step_walk", "slow_walk"];

/// Most gait cycles per clip: beyond this a clip would exceed [`crate::limits::MAX_FRAMES`]
/// at ordinary frame rates anyway.
pub const MAX_CYCLES: usize = 10_000;

/// What to generate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GenerateConfig {
    /// Seed of the cycle-to-cycle variation; the same seed gives the same data.
    pub seed: u64,
    /// Gait cycles (two steps each) per clip, 1 to [`MAX_CYCLES`].
    pub cycles: usize,
    /// Frame rate of the clips, positive (the paper works at 60).
    pub fps: f32,
    /// Whether each behaviour also gets the turning clips of [`turns`] (each [`TURN_CYCLES`]
    /// cycles long, named `{behaviour}_{turn}`), so the data can be steered through captured
    /// turns. Off by default: the paper's evaluation uses the straight clips.
    #[serde(default)]
    pub turns: bool,
}

impl Default for GenerateConfig {
    fn default() -> Self {
        Self { seed: 1, cycles: 6, fps: 60.0, turns: false }
    }
}

/// Gait cycles of each turning clip: a straight lead-in, the turn, a straight lead-out.
pub const TURN_CYCLES: usize = 4;

/// The turning clips [`GenerateConfig::turns`] adds per behaviour, by name suffix: veers of
/// ±40° over 1.2 s and right-angle turns of ±90° over 1.8 s, left then right.
#[must_use]
pub fn turns() -> [(&'static str, Turn); 4] {
    [
        ("veer_left", Turn::veer(true)),
        ("veer_right", Turn::veer(false)),
        ("turn_left", Turn::right_angle(true)),
        ("turn_right", Turn::right_angle(false)),
    ]
}

/// A configuration the generator cannot honour.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum GenerateError {
    /// `cycles` is 0 or above [`MAX_CYCLES`].
    #[error("cycles must be between 1 and {MAX_CYCLES}, got {cycles}")]
    BadCycles {
        /// The value given.
        cycles: usize,
    },
    /// `fps` is not a positive finite number.
    #[error("frame rate {fps} is not a positive finite number")]
    BadFps {
        /// The value given.
        fps: f32,
    },
    /// The clip would have more frames than [`crate::limits::MAX_FRAMES`].
    #[error("behaviour `{behaviour}` would have {frames} frames, more than the limit of {limit}")]
    TooLong {
        /// The behaviour.
        behaviour: String,
        /// Frames it would have.
        frames: f64,
        /// The limit.
        limit: usize,
    },
    /// [`generate_database`] was asked for more than [`MAX_DATABASE_FRAMES`] frames.
    #[error("a database of {frames} frames is more than the limit of {limit}")]
    DatabaseTooLarge {
        /// Frames asked for.
        frames: usize,
        /// The limit.
        limit: usize,
    },
    /// Gait parameters outside what the model can produce.
    #[error("behaviour `{behaviour}`: {reason}")]
    BadParams {
        /// The behaviour.
        behaviour: String,
        /// What is wrong.
        reason: String,
    },
    /// The generated clip was rejected (a bug: it would contain NaN).
    #[error(transparent)]
    Clip(#[from] ClipError),
}

/// The gait parameters of one of [`BEHAVIOURS`].
#[must_use]
pub fn behaviour_params(behaviour: &str) -> Option<GaitParams> {
    match behaviour {
        "walk" => Some(GaitParams::walk()),
        "run" => Some(GaitParams::run()),
        "long_step_walk" => Some(GaitParams::long_step_walk()),
        "slow_walk" => Some(GaitParams::slow_walk()),
        _ => None,
    }
}

/// The four behaviours of the paper as one motion set on [`cmu_like_skeleton`], each clip
/// `config.cycles` gait cycles long, named and labelled after its behaviour.
///
/// # Errors
/// [`GenerateError`] for a zero or huge cycle count or a bad frame rate.
pub fn generate_locomotion(config: &GenerateConfig) -> Result<MotionSet, GenerateError> {
    let skeleton = cmu_like_skeleton();
    let mut clips = Vec::with_capacity(BEHAVIOURS.len());
    for behaviour in BEHAVIOURS {
        let params = behaviour_params(behaviour).unwrap_or_else(GaitParams::walk);
        clips.push(generate_gait(behaviour, &params, config)?);
    }
    if config.turns {
        for behaviour in BEHAVIOURS {
            let params = behaviour_params(behaviour).unwrap_or_else(GaitParams::walk);
            for (suffix, turn) in turns() {
                let name = format!("{behaviour}_{suffix}");
                clips.push(generate_turn(&name, behaviour, &params, turn, config)?);
            }
        }
    }
    let mut set = MotionSet::new(skeleton, clips)?;
    set.set_behaviour_order(&BEHAVIOURS.map(String::from));
    set.set_metres_per_unit(Some(METRES_PER_UNIT));
    Ok(set)
}

/// Most frames [`generate_database`] makes: 10 million (46 hours at 60 fps, about 8 GB of
/// rotations).
pub const MAX_DATABASE_FRAMES: usize = 10_000_000;

/// A large locomotion database of at least `frames` frames (and at most one copy more), for
/// scale work: copies `k = 0, 1, …` of [`generate_locomotion`]'s clips (with
/// [`GenerateConfig::turns`], the turning clips too), copy `k` drawn from seed `config.seed + k`
/// and at its own speed — every gait's speed scaled by a factor in `[0.85, 1.15]` (a golden-ratio
/// sequence over the copies), its cadence by the factor's square root, so that its stride
/// grows with it — and named `{clip}_{k}` (clip `{clip}` of copy 0 is named as
/// [`generate_locomotion`] names it). Every clip keeps its gait's behaviour.
///
/// # Errors
/// [`GenerateError`] for a bad config, or [`GenerateError::DatabaseTooLarge`] for more than
/// [`MAX_DATABASE_FRAMES`] frames.
pub fn generate_database(config: &GenerateConfig, frames: usize) -> Result<MotionSet, GenerateError> {
    if frames > MAX_DATABASE_FRAMES {
        return Err(GenerateError::DatabaseTooLarge { frames, limit: MAX_DATABASE_FRAMES });
    }
    let mut clips = Vec::new();
    let mut total = 0usize;
    for k in 0usize.. {
        if total >= frames && k > 0 {
            break;
        }
        let factor = if k == 0 { 1.0 } else { 0.85 + 0.3 * (k as f32 * 0.618_034).fract() };
        let copy = GenerateConfig { seed: config.seed.wrapping_add(k as u64), ..config.clone() };
        let suffix = if k == 0 { String::new() } else { format!("_{k}") };
        for behaviour in BEHAVIOURS {
            let mut params = behaviour_params(behaviour).unwrap_or_else(GaitParams::walk);
            params.speed_mps *= factor;
            params.cadence_spm *= factor.sqrt();
            let mut copy_clips = vec![generate_gait(behaviour, &params, &copy)?];
            if config.turns {
                for (turn_name, turn) in turns() {
                    let name = format!("{behaviour}_{turn_name}");
                    copy_clips.push(generate_turn(&name, behaviour, &params, turn, &copy)?);
                }
            }
            for mut clip in copy_clips {
                clip.name.push_str(&suffix);
                total += clip.frames();
                clips.push(clip);
            }
        }
    }
    let mut set = MotionSet::new(cmu_like_skeleton(), clips)?;
    set.set_behaviour_order(&BEHAVIOURS.map(String::from));
    set.set_metres_per_unit(Some(METRES_PER_UNIT));
    Ok(set)
}

/// One clip of gait `params` on [`cmu_like_skeleton`], named and labelled `behaviour`. The
/// variation depends on `config.seed` and on `behaviour`, not on what else is generated.
///
/// # Errors
/// [`GenerateError`] for a bad config or parameters.
pub fn generate_gait(
    behaviour: &str,
    params: &GaitParams,
    config: &GenerateConfig,
) -> Result<Clip, GenerateError> {
    let timeline = timeline_for(behaviour, params, config.cycles, config)?;
    render(behaviour, behaviour, params, &timeline, None, config)
}

/// One turning clip of gait `params`, named `name` and labelled `behaviour`, [`TURN_CYCLES`]
/// cycles long: the gait's plan bent along a path whose heading eases through `turn` in the
/// middle of the clip. Planted feet stay where they were put on the curve, the inner steps are
/// shorter, the body leans into the turn (by its centripetal acceleration at the gait's speed)
/// and the head looks ahead along the path. The variation depends on `config.seed` and `name`.
///
/// # Errors
/// [`GenerateError`] for a bad config, parameters or turn.
pub fn generate_turn(
    name: &str,
    behaviour: &str,
    params: &GaitParams,
    turn: Turn,
    config: &GenerateConfig,
) -> Result<Clip, GenerateError> {
    turn.check().map_err(|reason| GenerateError::BadParams { behaviour: behaviour.to_owned(), reason })?;
    let timeline = timeline_for(name, params, TURN_CYCLES, config)?;
    let mid = timeline.root_z(timeline.sigma(0.5 * timeline.duration_s));
    let len = params.speed_units() * turn.duration_s;
    let bend = bend::Bend::new(mid - 0.5 * len, len, turn.degrees.to_radians());
    render(name, behaviour, params, &timeline, Some(&bend), config)
}

/// The frames of a clip from its timeline, straight or bent.
fn render(
    name: &str,
    behaviour: &str,
    params: &GaitParams,
    timeline: &Timeline,
    bend: Option<&bend::Bend>,
    config: &GenerateConfig,
) -> Result<Clip, GenerateError> {
    let planner = FootPlanner { params, timeline, hip_z: skel::hip_offset().z, bend };
    let timeline = &timeline;
    let frames = frame_count(timeline, config);
    // Frames are planned with half a second of margin on both sides, so that the hips can dip
    // ahead of a reach just outside the clip.
    let margin = (0.5 * config.fps).ceil() as usize;
    let plans: Vec<pose::FramePlan> = (0..frames + 2 * margin)
        .map(|i| {
            let t = (i as f32 - margin as f32) / config.fps;
            pose::plan(params, timeline, &planner, timeline.sigma(t))
        })
        .collect();
    let heights = pose::hip_heights(params, &plans, config.fps);
    let mut roots = Vec::with_capacity(frames);
    let mut rotations = Vec::with_capacity(frames * skel::JOINTS);
    let mut frame = [Quat::IDENTITY; skel::JOINTS];
    for (plan, &y) in plans.iter().zip(&heights).skip(margin).take(frames) {
        let root: Vec3 = pose::solve(params, timeline, plan, y, &mut frame);
        roots.push(root);
        rotations.extend_from_slice(&frame);
    }
    Ok(Clip::new(name, behaviour, config.fps, skel::JOINTS, roots, rotations, Vec::new())?)
}

/// Number of frames of a clip with this timeline.
fn frame_count(timeline: &Timeline, config: &GenerateConfig) -> usize {
    ((timeline.duration_s * config.fps).round() as usize).max(2)
}

/// The checked step timeline of one clip, drawn from the seed and the behaviour name.
fn timeline_for(
    behaviour: &str,
    params: &GaitParams,
    cycles: usize,
    config: &GenerateConfig,
) -> Result<Timeline, GenerateError> {
    if config.cycles == 0 || config.cycles > MAX_CYCLES {
        return Err(GenerateError::BadCycles { cycles: config.cycles });
    }
    if !(config.fps.is_finite() && config.fps > 0.0) {
        return Err(GenerateError::BadFps { fps: config.fps });
    }
    params.check().map_err(|reason| GenerateError::BadParams { behaviour: behaviour.to_owned(), reason })?;
    let expected = 2.0 * cycles as f64 * f64::from(params.step_s()) * f64::from(config.fps) * 1.2;
    if expected > crate::limits::MAX_FRAMES as f64 {
        return Err(GenerateError::TooLong {
            behaviour: behaviour.to_owned(),
            frames: expected,
            limit: crate::limits::MAX_FRAMES,
        });
    }
    let mut rng = SplitMix64::new(config.seed ^ name_hash(behaviour));
    // Decorrelate nearby seeds before use.
    rng = SplitMix64::new(rng.next_u64());
    Ok(Timeline::new(params, cycles, &mut rng))
}

/// The generator's own contact plan for the clip [`generate_gait`] makes with the same
/// arguments: per frame, whether the left and the right foot are in stance (planted: rolling
/// over the heel, flat, or pivoting on the toes), for checking contact detection.
#[cfg(test)]
pub(crate) fn stance_phases(
    behaviour: &str,
    params: &GaitParams,
    config: &GenerateConfig,
) -> Result<Vec<[bool; 2]>, GenerateError> {
    let timeline = timeline_for(behaviour, params, config.cycles, config)?;
    let planner = FootPlanner { params, timeline: &timeline, hip_z: skel::hip_offset().z, bend: None };
    Ok((0..frame_count(&timeline, config))
        .map(|i| {
            let sigma = timeline.sigma(i as f32 / config.fps);
            [gait::Foot::Left, gait::Foot::Right].map(|f| planner.pose(f, sigma).1.is_none())
        })
        .collect())
}

/// FNV-1a of a behaviour name, so that each behaviour has its own random stream.
fn name_hash(name: &str) -> u64 {
    let mut h = crate::skeleton::Fnv::new();
    h.write(name.as_bytes());
    h.finish()
}
