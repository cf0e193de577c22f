//! The runtime: a [`Character`] that plays the graphs, plans transitions on request and blends
//! them, and a [`Crowd`] that ticks many characters in parallel.
//!
//! A character holds one cursor per part (clip, continuous frame, playback rate, place in the
//! current plan). [`Character::tick`] advances every cursor by `dt`, samples each part's clip
//! with interpolation between frames, blends every jump — by default with inertialization (the
//! new clip plays at once; the pose and velocity it jumped from decay into it with a critically
//! damped spring, see [`BlendMode::Inertialize`]), or with the paper's crossfade over the
//! [`Transition::blend_frames`] frames after the jump ([`BlendMode::Crossfade`]: slerp with a
//! smoothstep weight, from the continuing source clip into the target) — writes each joint's
//! rotation from its part's cursor, integrates root motion from the part that holds the motion
//! root (re-aligning heading and ground position at each of its jumps), and runs forward
//! kinematics. Inside a behaviour it loops by planning a transition into the
//! same behaviour before a clip's run ends. `tick` never fails and does not allocate after the
//! first ticks.
//!
//! [`Transition::blend_frames`]: crate::graph::Transition::blend_frames

pub(crate) mod blend;
mod character;
mod crowd;
mod cursor;
mod footlock;
pub(crate) mod ik;
mod inertia;
mod matching;
mod prefetch;
mod script;
pub(crate) mod seam;
pub mod steer;
mod steer_script;
mod steps;

#[cfg(feature = "eval")]
pub(crate) use character::parts_named;
pub use character::{
    BlendMode, Character, CharacterConfig, CharacterError, MAX_TICK_S, PlanSummary, RequestError,
};
pub use crowd::Crowd;
pub use cursor::{PartCursor, Stage};
pub use matching::{MatchSummary, MatchingCharacter, MatchingCharacterError, MatchingConfig};
pub use script::{ScriptEntry, ScriptError, parse_script};
pub use steer::{
    Gaits, HeadingTracks, PathFollower, Steer, SteerConfig, SteerEntry, SteerPath, SteerSpeed, SteerStats,
    parse_steer_script,
};
pub use steer_script::SteerScript;

/// Something that happened during one [`Character::tick`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Event {
    /// Part `part` took the first transition of its planned path.
    PartStarted {
        /// Part index.
        part: u16,
    },
    /// Part `part` entered the target clip (the end of its path).
    PartFinished {
        /// Part index.
        part: u16,
    },
    /// Every part plays the target clip at the synchronisation frame: the whole body is in
    /// `behaviour`.
    Arrived {
        /// Behaviour index.
        behaviour: u16,
    },
    /// The parts of a request for some parts ([`Character::request_parts`], or a one-shot
    /// layer's return) play the target clip at the synchronisation frame: they are in
    /// `behaviour`, the other parts in theirs.
    PartsArrived {
        /// Behaviour index.
        behaviour: u16,
        /// The parts that arrived.
        parts: crate::search::PartMask,
    },
}
