//! The runtime character: per-part cursors following plans, crossfades, root motion, pose.

use std::sync::Arc;

use glam::{Quat, Vec3};

use super::Event;
use super::cursor::{Crossfade, PartCursor, Stage};
use super::footlock::{FootLocks, Legs};
use super::inertia::{Inertia, PartClock, Step, carry_joint, carry_translation, exp_rotation};
use super::seam::Seam;
use super::steps::{Body, sample_joints};
use crate::clip::slerp_short;
use crate::graph::{GraphSet, Transition};
use crate::motion::MotionSet;
use crate::pose::sample::{Bracket, PartSample};
use crate::pose::{Ground, NO_PARENT, Pose};
use crate::search::tables::Tables;
use crate::search::{
    Join, PartMask, PartPlan, PlanLayout, PlanRequest, Scratch, SearchConfig, SearchError, TransitionPlan,
};

mod layer;
mod play;
mod posing;
mod steering;

#[cfg(feature = "eval")]
pub(crate) use layer::parts_named;
use layer::{BehaviourRule, Group};

/// How a part's pose continues across a jump to another clip.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
#[non_exhaustive]
pub enum BlendMode {
    /// The paper's blend: the source clip keeps playing after the jump and fades out over the
    /// transition's blend window (a smoothstep slerp). Two clips are sampled while it lasts; a
    /// jump during a fade keeps the older source and the weight reached so far.
    Crossfade,
    /// Inertialization (the default): the part plays the new clip at once, and the difference
    /// between the pose it showed and the new clip's pose — per joint a rotation offset and its
    /// angular velocity, for the motion root also a translation offset and its velocity in the
    /// ground frame — decays with a critically damped spring of half-life
    /// [`CharacterConfig::halflife_s`]. Offsets accumulate, so a jump during a decay continues
    /// from what is shown: position and velocity stay continuous through any sequence of jumps.
    #[default]
    Inertialize,
}

impl BlendMode {
    /// The name used by the CLI and the configuration files (`crossfade`, `inertialize`).
    #[must_use]
    pub fn key(self) -> &'static str {
        match self {
            Self::Crossfade => "crossfade",
            Self::Inertialize => "inertialize",
        }
    }

    /// The mode named `key` (see [`key`](Self::key)).
    #[must_use]
    pub fn from_key(key: &str) -> Option<Self> {
        [Self::Crossfade, Self::Inertialize].into_iter().find(|m| m.key() == key)
    }
}

/// Runtime parameters of a [`Character`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CharacterConfig {
    /// The search parameters used for requests and loops.
    pub search: SearchConfig,
    /// When the body is this many frames (or fewer) from the end of a part's run, the character
    /// plans a transition into its own behaviour (a loop). Default 30 (0.5 s at 60 fps).
    pub loop_margin_frames: u32,
    /// The time window of loop plans (transitions into the behaviour the character is in), when
    /// it differs from the search's: `Some(0)` makes the parts of a loop leave and arrive
    /// together, as a whole-body loop does, falling back to the search's window where no such
    /// loop exists. Default `Some(0)`: on the CMU clips it makes the motion clearly smoother for
    /// a few frames more transition time, and idle looping becomes as smooth as SMG's
    /// (measurements: docs/tuning.md, section "Loop time window"). `None` plans loops with the
    /// search's window.
    pub loop_time_window: Option<u32>,
    /// How jumps are blended (default [`BlendMode::Inertialize`]).
    pub blend: BlendMode,
    /// Half-life of the inertialization spring in seconds (default 0.1). The spring's damping is
    /// `4 ln 2 / halflife` (Holden's convention); a resting offset is under 1 % of its size after
    /// seven half-lives. Values at or below a millisecond are taken as one millisecond.
    pub halflife_s: f32,
    /// Frames of time over which a part's playback rate changes (at a path's start and end and
    /// when staying parts reach the synchronisation frame), so joint velocities do not step;
    /// the ramp's shape costs no time, so plans keep their timing (default 8; 0: at once, the
    /// paper's model). See `PartCursor::instant_rate`.
    pub rate_ramp_frames: f32,
    /// Whether planted feet stay where they were planted (default true): contacts are detected
    /// from the clips when the character is made ([`crate::contact`]), and while the part that
    /// holds a foot plays a planted frame, two-bone IK keeps its ankle at the place it touched
    /// down; the lock releases over a few frames when the foot lifts. A skeleton without
    /// recognisable legs runs without locking (with one warning). A character made with it can
    /// switch it off and on while it plays ([`Character::set_foot_lock`]).
    pub foot_lock: bool,
    /// How much faster or slower than its rate a part may play to catch up with the root's
    /// part, when both play the same clip outside a plan (default 0.05: 5 %; 0: off). Plans
    /// start parts from whole frames and rate ramps end a fraction of a frame off, so without it
    /// parts drift out of step over many transitions, and a trunk a frame and a half ahead of
    /// the hips shows every hips rotation the source corrects in the same frame as a jolt of the
    /// upper body (pops), and loops must be planned on demand instead of taken from the table.
    /// The lag closes by a fifth per frame, up to this limit, so the speed changes smoothly.
    /// On the CMU clips the motion pops without it and not with it, and its acceleration is
    /// lower (measurements: docs/tuning.md, section "Phase lock").
    pub phase_lock: f32,
    /// Whether each part's top joint takes its rotation relative to the ground from its own
    /// clip, keeping only the heading of the parts above it (default true; see
    /// the runtime's `seam` module for what it changes), rather than composing its local rotation
    /// under whatever the parts above play. Used with [`BlendMode::Inertialize`]; the paper's
    /// crossfade composes local rotations. On the CMU clips the seams lower both the
    /// acceleration and the jerk of BPMG's motion, to below SMG's acceleration (measurements:
    /// docs/tuning.md, section "Ground seams").
    pub ground_seams: bool,
    /// Whether a seam where a layered part meets a part of another layer (the arms of a wave
    /// over a walking trunk) stays ground-relative (with [`ground_seams`](Self::ground_seams);
    /// default true), rather than composing its local rotation under the chest, so that the
    /// arms ride the trunk's sway. On the bandai-layers clips (a wave layered over a walk) the
    /// ground-relative seam is a little smoother and shows no pops, where the local one pops
    /// at the forearm when the returning arms merge with the walk and the seam changes space
    /// while an inertialization offset still decays (measurements: docs/tuning.md, section
    /// "Layer ground seams").
    pub layer_ground_seams: bool,
}

impl CharacterConfig {
    /// Frames a jump's blend visibly lasts at `fps`, for timelines: with
    /// [`BlendMode::Crossfade`] the transition's window (`blend_frames`); with
    /// [`BlendMode::Inertialize`] the time a resting offset takes to fall to 5 % of its size
    /// (about 3.4 half-lives), whatever the window.
    #[must_use]
    pub fn visible_blend_frames(&self, blend_frames: u16, fps: f32) -> f32 {
        match self.blend {
            BlendMode::Crossfade => f32::from(blend_frames),
            BlendMode::Inertialize => super::inertia::settle_time(self.halflife_s, 0.05) * fps,
        }
    }
}

impl Default for CharacterConfig {
    fn default() -> Self {
        Self {
            search: SearchConfig::default(),
            loop_margin_frames: 30,
            loop_time_window: Some(0),
            blend: BlendMode::default(),
            halflife_s: 0.1,
            rate_ramp_frames: 8.0,
            foot_lock: true,
            phase_lock: 0.05,
            ground_seams: true,
            layer_ground_seams: true,
        }
    }
}

/// A character that cannot be made from the given data.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CharacterError {
    /// The graphs were not built from this motion set.
    #[error("the graph set does not belong to the motion set: {what}")]
    Mismatch {
        /// What differs.
        what: String,
    },
    /// The start behaviour does not exist.
    #[error("unknown behaviour `{name}`; known behaviours: {}", known.join(", "))]
    UnknownBehaviour {
        /// The name given.
        name: String,
        /// The behaviours of the graph set.
        known: Vec<String>,
    },
    /// No frame of the behaviour lies in every part's graph.
    #[error("no frame of behaviour `{behaviour}` lies in every part's graph")]
    NoStart {
        /// The behaviour.
        behaviour: String,
    },
    /// The search parameters of the configuration are invalid.
    #[error("invalid character configuration: {0}")]
    BadConfig(#[source] SearchError),
    /// The motion set's spec of a behaviour names parts the character does not have.
    #[error("behaviour `{behaviour}` in the manifest's [behaviours]: {what}; parts: {}, or the aliases `arms` and `upper`", known.join(", "))]
    BadSpec {
        /// The behaviour.
        behaviour: String,
        /// What is wrong.
        what: String,
        /// The character's part names.
        known: Vec<String>,
    },
    /// The steering configuration is out of range ([`Character::set_steer_config`]).
    #[error("invalid steering configuration: {reason}")]
    BadSteer {
        /// What is wrong.
        reason: String,
    },
    /// [`Character::warp`] to a frame that is not in every part's graph.
    #[error("frame {frame} of clip {clip} is not in every part's graph")]
    NotInGraph {
        /// The clip index.
        clip: usize,
        /// The frame.
        frame: u32,
    },
}

/// A request the character could not serve; it keeps playing what it played.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RequestError {
    /// No behaviour has this name.
    #[error("unknown behaviour `{name}`; known behaviours: {}", known.join(", "))]
    UnknownBehaviour {
        /// The name given.
        name: String,
        /// The behaviours of the graph set.
        known: Vec<String>,
    },
    /// The parts named are not parts of the character (or none).
    #[error("{what}; parts: {}, or the aliases `arms` and `upper`", known.join(", "))]
    BadParts {
        /// What is wrong.
        what: String,
        /// The character's part names.
        known: Vec<String>,
    },
    /// The behaviour may not drive the parts requested (the manifest's `[behaviours]` says
    /// which it may).
    #[error("`{behaviour}` cannot drive {}: it can drive only {}", requested.join(", "), allowed.join(", "))]
    PartsNotAllowed {
        /// The behaviour.
        behaviour: String,
        /// The parts requested.
        requested: Vec<String>,
        /// The parts it may drive.
        allowed: Vec<String>,
    },
    /// The search found no plan.
    #[error("cannot transition to `{behaviour}` from here: {source}")]
    Unreachable {
        /// The behaviour.
        behaviour: String,
        /// Why.
        #[source]
        source: SearchError,
    },
}

/// What a successful request scheduled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlanSummary {
    /// Target behaviour index.
    pub behaviour: usize,
    /// Frames until the whole body plays the target clip (`T`).
    pub time: u32,
    /// Frames until the first part starts (the response).
    pub response: u32,
    /// The target clip.
    pub target_clip: usize,
    /// The synchronisation frame in the target clip.
    pub sync_frame: u32,
    /// The parts the request moves (every part for a whole-body request).
    pub parts: PartMask,
}

/// Tables shared by every clone of a character.
#[derive(Clone, Debug)]
struct Shared {
    /// The search tables of the graph set, for the character's dwell.
    tables: Arc<Tables>,
    /// Per part, per node: the last frame of the successor run the node lies on.
    run_end: Vec<Vec<u32>>,
    /// Per node (whole-body state): the loop plan into the node's own behaviour, for nodes
    /// within the loop margin of a run end.
    loops: Vec<Option<TransitionPlan>>,
    root_part: usize,
    /// Per part: its joints, in skeleton order.
    part_joints: Vec<Vec<u32>>,
    /// Per joint: its parent, or `NO_PARENT` (placed by the character's ground transform).
    parents: Vec<u32>,
    /// The joints whose parent lies in another part, in skeleton order.
    seams: Vec<Seam>,
    /// Per joint: its index in `seams`, or `NO_PARENT`.
    seam_of: Vec<u32>,
    /// The legs and the clips' foot contacts, when foot locking is on and the skeleton has legs.
    feet: Option<Legs>,
    /// Per seam: the part of the joint it hangs from.
    seam_above: Vec<u32>,
    /// Per behaviour: the parts it may drive and whether it plays once (the motion set's specs).
    rules: Vec<BehaviourRule>,
    /// Steering's tables (headings, coming turns, gaits), made on first use.
    steering: std::sync::OnceLock<Arc<super::steer::SteerTables>>,
}

impl Shared {
    /// The tables of a character on `graphs` and `motion`: run ends, part joints, the loop plans
    /// (planned with `scratch`) and, when foot locking is on, the legs and their contacts.
    fn new(graphs: &GraphSet, motion: &MotionSet, config: &CharacterConfig, scratch: &mut Scratch) -> Self {
        let skeleton = motion.skeleton();
        let seg = graphs.segmentation();
        let mut part_joints = vec![Vec::new(); seg.len()];
        for j in 0..skeleton.len() {
            part_joints[seg.part_of(j)].push(j as u32);
        }
        let parents = crate::pose::parent_table(skeleton);
        let seams = super::seam::seams(skeleton, seg);
        let mut shared = Self {
            tables: Tables::new(graphs, config.search.dwell()),
            run_end: graphs.parts().iter().map(crate::search::run_ends).collect(),
            loops: Vec::new(),
            root_part: seg.part_of(skeleton.root()),
            part_joints,
            parents,
            seam_of: {
                let mut of = vec![NO_PARENT; skeleton.len()];
                for (i, s) in seams.iter().enumerate() {
                    of[s.joint as usize] = i as u32;
                }
                of
            },
            seam_above: seams
                .iter()
                .map(|s| skeleton.parent(s.joint as usize).map_or(s.part, |a| seg.part_of(a) as u32))
                .collect(),
            seams,
            feet: config.foot_lock.then(|| Legs::find(motion, seg)).flatten(),
            rules: Vec::new(),
            steering: std::sync::OnceLock::new(),
        };
        shared.loops = shared.loop_plans(graphs, config, scratch);
        shared
    }

    /// Frames until the first part reaches the end of its run, for a whole-body state
    /// `(clip, frame)` in every part's graph (`None` outside one).
    fn remaining(&self, graphs: &GraphSet, clip: usize, frame: u32) -> Option<u32> {
        if !graphs.parts().iter().all(|g| g.contains(clip, frame)) {
            return None;
        }
        let node = graphs.part(0).node(clip, frame);
        self.run_end.iter().map(|r| r[node] - frame).min()
    }

    /// The loop plans, computed once for every whole-body state within the loop margin of a
    /// run end: per node, the plan into the node's own behaviour, if one exists.
    fn loop_plans(
        &self,
        graphs: &GraphSet,
        config: &CharacterConfig,
        scratch: &mut Scratch,
    ) -> Vec<Option<TransitionPlan>> {
        let g0 = graphs.part(0);
        let mut loops = vec![None; g0.node_count()];
        for (c, info) in graphs.clips().iter().enumerate() {
            for f in 0..info.frames {
                // Inclusive: the body triggers a loop once a part's fractional frame is within the
                // margin, which its whole frame may not yet be.
                if self.remaining(graphs, c, f).is_some_and(|r| r <= config.loop_margin_frames) {
                    let cursors = vec![(c, f); graphs.parts().len()];
                    let mut plan = TransitionPlan::default();
                    let request = PlanRequest::whole_body(&cursors, info.behaviour_index as usize);
                    if loop_searches(config).any(|s| {
                        scratch
                            .plan_found(&self.tables, graphs, &request, &s, &mut plan, PlanLayout::EveryPart)
                            .is_some()
                    }) {
                        loops[g0.node(c, f)] = Some(plan);
                    }
                }
            }
        }
        loops
    }

    /// Where a character starting in `behaviour` begins: the whole-body state of its clips
    /// furthest from a run end.
    fn start_frame(&self, graphs: &GraphSet, behaviour: usize) -> Option<(usize, u32)> {
        graphs
            .clips()
            .iter()
            .enumerate()
            .filter(|(_, i)| i.behaviour_index as usize == behaviour)
            .flat_map(|(c, i)| (0..i.frames).filter_map(move |f| Some((c, f, self.remaining(graphs, c, f)?))))
            .max_by_key(|&(_, _, r)| r)
            .map(|(c, f, _)| (c, f))
    }
}

/// Largest lag (frames) [`Character::phase_lock`] corrects.
const MAX_PHASE_LAG: f32 = 8.0;

/// How fast [`Character::phase_lock`] closes a lag: this fraction of it per frame (a time
/// constant of 5 frames), up to [`CharacterConfig::phase_lock`]. The lowest gain tried that
/// leaves no pops on the CMU clips; a higher one gained little smoothness for a longer
/// response (measurements: docs/tuning.md, section "Phase-lock gain").
const PHASE_LOCK_GAIN: f32 = 0.2;

/// A lag (frames) below which [`Character::phase_lock`] puts the part on the root's part's
/// frame at once.
const PHASE_SNAP: f32 = 1e-3;

/// A character's own search scratch. A clone starts without one (it holds nothing between
/// searches, and a crowd of clones lends its own), so cloning a character costs only its state.
#[derive(Debug, Default)]
struct OwnScratch(Option<Box<Scratch>>);

impl Clone for OwnScratch {
    fn clone(&self) -> Self {
        Self(None)
    }
}

/// Whether the character follows a plan, and which.
#[derive(Clone, Copy, Debug, PartialEq)]
enum PlanState {
    /// Playing its behaviour's runs; a loop is planned as the body nears a run's end.
    Free,
    /// Playing its behaviour, but no loop leaves from where the parts are; it stays so until a
    /// part takes an emergency transition or a request starts a plan.
    LoopBlocked,
    /// Following the character's plan buffer, `elapsed` frames of time after it started.
    Following {
        /// Requested, or a loop into the behaviour the character is in.
        kind: PlanKind,
        /// Frames of time since the plan started.
        elapsed: f32,
    },
}

/// Why a plan was made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PlanKind {
    /// A behaviour request: its parts' starts and arrival are reported as events.
    Request,
    /// A loop, silent.
    Loop,
}

/// The longest tick: a larger `dt` is taken as this many seconds, with a warning (at 60 fps it
/// is 36,000 frames, 2,400 sub-steps of half the default loop margin).
pub const MAX_TICK_S: f32 = 600.0;

/// Stage boundaries one part may cross in one sub-step before the rest of the step is dropped
/// with a warning. A sub-step is at most half the loop margin long and a path a few
/// transitions, so valid data crosses far fewer; only a graph whose runs are empty (every
/// emergency transition landing at a run's end) could reach it.
const MAX_BOUNDARIES: u32 = 256;

/// A character driven by a graph set. Caller-owned; `Send + Sync`; cloning shares the graphs,
/// the motion, the search tables and the precomputed loop plans, and copies only the
/// character's own state (a few KiB): a clone has no search scratch until its first plan makes
/// one, or is lent one ([`swap_scratch`](Self::swap_scratch), [`Crowd`](super::Crowd)).
#[derive(Clone, Debug)]
pub struct Character {
    graphs: Arc<GraphSet>,
    motion: Arc<MotionSet>,
    shared: Arc<Shared>,
    config: CharacterConfig,
    /// The character's own search scratch, for requests and loops made without a lent one
    /// ([`swap_scratch`](Self::swap_scratch) lends another or drops it; the next plan without
    /// one makes one).
    scratch: OwnScratch,
    /// The groups of parts that play one behaviour and follow one plan each: `groups[..live]`
    /// (one for a character without layers), then spares, so that a request always has a
    /// free group to plan into and groups never allocate after warm-up (see `layer`).
    groups: Vec<Group>,
    live: usize,
    /// Per part: its group (an index into `groups[..live]`).
    group_of: Vec<u8>,
    /// Per part: the behaviour it plays (the previous one until its request arrives).
    part_behaviour: Vec<u16>,
    /// Seams composed from local rotations while layered (bit `i`: `shared.seams[i]`; see
    /// [`CharacterConfig::layer_ground_seams`]).
    local_seams: u64,
    cursors: Vec<PartCursor>,
    ground: Ground,
    fps: f32,
    pose: Pose,
    events: Vec<Event>,
    search_cursors: Vec<(usize, u32)>,
    /// Per part: where its cursor samples this tick (scratch of `pose`).
    samples: Vec<PartSample>,
    /// The offsets of inertialized blending (unused with [`BlendMode::Crossfade`]).
    inertia: Inertia,
    /// Per leg: where its foot is locked.
    locks: FootLocks,
    /// The steering goal and its state, when steering ([`Character::set_steer`]).
    steer: Option<Box<super::steer::Steering>>,
    steer_config: super::SteerConfig,
}

const _: () = {
    const fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<Character>();
};

/// Checks that `graphs` were built from `motion` (clip names and frames, frame rate, skeleton).
/// The graph set's own shape (one graph per part, over its clips) holds by construction.
pub(crate) fn check_match(graphs: &GraphSet, motion: &MotionSet) -> Result<(), CharacterError> {
    let bad = |what: String| Err(CharacterError::Mismatch { what });
    if graphs.skeleton_hash() != motion.skeleton().structure_hash() {
        return bad("the skeleton differs (structure hash)".into());
    }
    if graphs.clips().len() != motion.clips().len() {
        return bad(format!(
            "{} clips in the graphs, {} in the motion set",
            graphs.clips().len(),
            motion.clips().len()
        ));
    }
    for (info, clip) in graphs.clips().iter().zip(motion.clips()) {
        if info.name != clip.name || info.frames as usize != clip.frames() {
            return bad(format!(
                "clip `{}` ({} frames) in the graphs, `{}` ({} frames) in the motion set",
                info.name,
                info.frames,
                clip.name,
                clip.frames()
            ));
        }
        if (clip.fps() - graphs.config().fps).abs() > 1e-3 * graphs.config().fps {
            return bad(format!(
                "clip `{}` is at {} fps, the graphs at {}",
                clip.name,
                clip.fps(),
                graphs.config().fps
            ));
        }
    }
    let seg = &graphs.segmentation();
    let joints: usize = seg.parts().iter().map(|p| p.joints.len()).sum();
    let n = motion.skeleton().len();
    if seg.is_empty() || joints != n || seg.parts().iter().flat_map(|p| &p.joints).any(|&j| j >= n) {
        return bad("the segmentation does not cover the skeleton".into());
    }
    Ok(())
}

/// Why [`Character::plan_from_cursors`] made no plan.
#[derive(Debug)]
enum PlanFail {
    /// The request's inputs are wrong.
    Inputs(SearchError),
    /// No plan reaches the behaviour.
    Unreachable,
}

impl PlanFail {
    /// The search's error for it.
    fn into_error(self, graphs: &GraphSet, target: usize, config: &SearchConfig) -> SearchError {
        match self {
            PlanFail::Inputs(e) => e,
            PlanFail::Unreachable => crate::search::unreachable(graphs, target, config),
        }
    }
}

/// What a group plans for: its parts (with `stand_in`, those planned beside them from the
/// root's frame instead of their own), perhaps joining the others' step, into `target` with
/// `config`.
#[derive(Clone, Copy, Debug)]
struct GroupAsk {
    parts: PartMask,
    stand_in: PartMask,
    join: Option<Join>,
    target: usize,
    config: SearchConfig,
    /// Land on the steering goal's landing set.
    landing: bool,
}

impl Character {
    /// A character playing `start_behaviour`, at the frame of its first clip that is in every
    /// part's graph and furthest from a run end. `motion` must be the set the graphs were built
    /// from, at the graphs' frame rate.
    pub fn new(
        graphs: Arc<GraphSet>,
        motion: Arc<MotionSet>,
        config: CharacterConfig,
        start_behaviour: &str,
    ) -> Result<Self, CharacterError> {
        check_match(&graphs, &motion)?;
        config.search.validate().map_err(CharacterError::BadConfig)?;
        let behaviour =
            graphs.behaviour_index(start_behaviour).ok_or_else(|| CharacterError::UnknownBehaviour {
                name: start_behaviour.to_owned(),
                known: graphs.behaviours().to_vec(),
            })?;
        let mut scratch = Box::<Scratch>::default();
        let mut shared = Shared::new(&graphs, &motion, &config, &mut scratch);
        shared.rules = layer::rules(&graphs, &motion)?;
        let (start_clip, start_frame) = shared
            .start_frame(&graphs, behaviour)
            .ok_or_else(|| CharacterError::NoStart { behaviour: start_behaviour.to_owned() })?;
        let (n, parts, fps) = (motion.skeleton().len(), graphs.parts().len(), graphs.config().fps);
        let legs = shared.feet.as_ref().map_or(0, Legs::len);
        let shared = Arc::new(shared);
        let pose = Pose::rest(motion.skeleton());
        let mut ch = Self {
            graphs,
            motion,
            shared,
            config,
            scratch: OwnScratch(Some(scratch)),
            // One group per part and a spare; room for long paths, so following plans does not
            // allocate after warm-up.
            groups: (0..=parts)
                .map(|k| Group {
                    parts: if k == 0 { PartMask::all(parts) } else { PartMask::EMPTY },
                    behaviour,
                    plan: TransitionPlan {
                        parts: (0..parts)
                            .map(|_| PartPlan { path: Vec::with_capacity(PATH_ROOM), ..PartPlan::default() })
                            .collect(),
                        ..TransitionPlan::default()
                    },
                    state: PlanState::Free,
                })
                .collect(),
            live: 1,
            group_of: vec![0; parts],
            part_behaviour: vec![behaviour as u16; parts],
            local_seams: 0,
            cursors: vec![PartCursor::new(start_clip as u32, start_frame as f32); parts],
            ground: Ground::IDENTITY,
            fps,
            // Rest offsets; `update_pose` rewrites only the motion root's translation.
            pose,
            events: Vec::with_capacity(16),
            search_cursors: Vec::with_capacity(parts),
            samples: vec![PartSample::default(); parts],
            inertia: Inertia::new(n, parts, config.halflife_s),
            locks: FootLocks::new(legs),
            steer: None,
            steer_config: super::SteerConfig::default(),
        };
        ch.update_pose();
        Ok(ch)
    }

    /// Moves every part to frame `frame` of clip `clip` (ending any plan), e.g. to spread a
    /// crowd over the clips.
    pub fn warp(&mut self, clip: usize, frame: u32) -> Result<(), CharacterError> {
        if !self.graphs.parts().iter().all(|g| g.contains(clip, frame)) {
            return Err(CharacterError::NotInGraph { clip, frame });
        }
        self.reset_groups(self.graphs.clips()[clip].behaviour_index as usize);
        for c in &mut self.cursors {
            *c = PartCursor::new(clip as u32, frame as f32);
        }
        self.inertia.clear();
        self.locks.clear();
        self.update_pose();
        Ok(())
    }

    /// Plans a transition to `behaviour` from the parts' current cursors (replanning if a
    /// transition is under way). On an error nothing changes.
    /// While steering, a request wins over the goal's gait until the next goal.
    pub fn request(&mut self, behaviour: &str) -> Result<PlanSummary, RequestError> {
        let r = self.request_inner(behaviour, PartMask::all(self.cursors.len()))?;
        self.steer_pause_gait();
        Ok(r)
    }

    /// Plans `ask` into group `g`'s plan buffer (one entry per part, those outside `ask.parts`
    /// left as they were), with the character's search scratch (made if it has none). On an
    /// error the buffer is as it was. Finding no plan makes no error value (loops and steering
    /// try often, and a tick must not allocate): [`PlanFail::Unreachable`].
    fn plan_from_cursors(&mut self, g: usize, ask: GroupAsk) -> Result<(), PlanFail> {
        let GroupAsk { parts, stand_in, join, target, config, landing } = ask;
        let root = self.cursors[self.shared.root_part].node();
        self.search_cursors.clear();
        self.search_cursors.extend(
            self.cursors.iter().enumerate().map(|(p, c)| if stand_in.contains(p) { root } else { c.node() }),
        );
        let landing = if landing { self.steer.as_deref().map(|s| &s.landing) } else { None };
        let request = PlanRequest { cursors: &self.search_cursors, parts, join, target, landing };
        crate::search::check_part_inputs(&self.graphs, &request, &config).map_err(PlanFail::Inputs)?;
        let scratch = self.scratch.0.get_or_insert_default();
        let plan = &mut self.groups[g].plan;
        normalise_path_room(plan);
        let tables = &self.shared.tables;
        match scratch.plan_found(tables, &self.graphs, &request, &config, plan, PlanLayout::EveryPart) {
            Some(_) => Ok(()),
            None => Err(PlanFail::Unreachable),
        }
    }

    /// Puts the cursors of group `g`'s parts on their parts of its plan.
    fn start_plan(&mut self, g: usize, kind: PlanKind) {
        let group = &mut self.groups[g];
        group.state = PlanState::Following { kind, elapsed: 0.0 };
        let ramp = self.config.rate_ramp_frames;
        for p in group.parts.iter() {
            let (c, pp) = (&mut self.cursors[p], &group.plan.parts[p]);
            if pp.stays {
                c.stage = Stage::Staying;
                c.set_rate(pp.rate(), ramp);
            } else {
                c.stage = Stage::Waiting;
                c.set_rate(1.0, ramp);
            }
        }
    }

    /// Advances the character by `dt_s` seconds and returns this tick's events. Any `dt_s ≥ 0`
    /// works (large steps are sub-stepped); a negative or non-finite `dt_s` is treated as 0, and
    /// one above [`MAX_TICK_S`] as that, with a warning. Does not allocate after the first
    /// ticks.
    pub fn tick(&mut self, dt_s: f32) -> &[Event] {
        self.tick_inner(dt_s)
    }

    /// Asks the CPU to bring this character's state into cache (its cursors, locks, blend
    /// offsets, pose buffers and the plan it follows): a hint for ticking many characters one
    /// after another, issued for the next character while this one ticks ([`Crowd`](super::Crowd)
    /// does so, a few characters ahead). It reads the character's own fields only and changes
    /// nothing.
    #[inline]
    pub fn prefetch(&self) {
        self.prefetch_buffers();
        self.prefetch_plans();
        self.prefetch_paths();
        self.prefetch_frames();
    }

    /// The first stage of [`prefetch`](Self::prefetch): the buffers the character's fields point
    /// to (reads the character itself, not the buffers).
    #[inline]
    pub(crate) fn prefetch_buffers(&self) {
        use super::prefetch::slice;
        slice(&self.cursors);
        slice(&self.samples);
        self.locks.prefetch();
        slice(&self.groups[..self.live]);
        slice(&self.group_of);
        slice(&self.part_behaviour);
        slice(&self.pose.local_rotations);
        slice(&self.pose.local_translations);
        slice(&self.pose.model);
        self.inertia.prefetch();
    }

    /// The plans the character follows (one per group following one).
    fn followed_plans(&self) -> impl Iterator<Item = &TransitionPlan> {
        self.groups[..self.live]
            .iter()
            .filter(|g| matches!(g.state, PlanState::Following { .. }))
            .map(|g| &g.plan)
    }

    /// The second stage of [`prefetch`](Self::prefetch): the part entries of the plans the
    /// character follows (reads its groups, which [`prefetch_buffers`](Self::prefetch_buffers)
    /// asked for).
    #[inline]
    pub(crate) fn prefetch_plans(&self) {
        for plan in self.followed_plans() {
            super::prefetch::slice(&plan.parts);
        }
    }

    /// The third stage of [`prefetch`](Self::prefetch): the paths of the plans the character
    /// follows (reads the plans' part entries, which [`prefetch_plans`](Self::prefetch_plans)
    /// asked for).
    #[inline]
    pub(crate) fn prefetch_paths(&self) {
        for pp in self.followed_plans().flat_map(|plan| &plan.parts) {
            super::prefetch::slice(&pp.path);
        }
    }

    /// With the third stage of [`prefetch`](Self::prefetch): the clip frames each part samples
    /// next (reads the cursors, which [`prefetch_buffers`](Self::prefetch_buffers) asked for).
    #[inline]
    pub(crate) fn prefetch_frames(&self) {
        let clips = self.motion.clips();
        let mut last = (u32::MAX, usize::MAX);
        for c in &self.cursors {
            let f = c.frame.max(0.0) as usize;
            if (c.clip, f) == last {
                continue;
            }
            last = (c.clip, f);
            if let Some(clip) = clips.get(c.clip as usize) {
                for frame in [f, f + 1] {
                    if frame < clip.frames() {
                        super::prefetch::slice(clip.rotations(frame));
                    }
                }
            }
        }
    }

    /// Exchanges the character's search scratch with `slot`. A character makes its own scratch
    /// (about 250 bytes per node of its largest part graph) at its first search; characters
    /// that share one — a [`Crowd`](super::Crowd)'s, one per thread — are lent it before a tick
    /// or a request and give it back after, by calling this twice. `swap_scratch(&mut None)`
    /// drops the character's own (a search afterwards makes a new one).
    pub fn swap_scratch(&mut self, slot: &mut Option<Box<Scratch>>) {
        std::mem::swap(&mut self.scratch.0, slot);
    }

    /// Runs `f` (a tick, a request) with the scratch in `slot` lent to the character, and puts
    /// it back in `slot` after: [`swap_scratch`](Self::swap_scratch) before and after, so
    /// that the lending cannot be left half done. An empty slot lends nothing; the character
    /// then searches with a scratch it makes, which ends up in `slot`.
    pub fn with_scratch<R>(&mut self, slot: &mut Option<Box<Scratch>>, f: impl FnOnce(&mut Self) -> R) -> R {
        self.swap_scratch(slot);
        let r = f(self);
        self.swap_scratch(slot);
        r
    }

    fn tick_inner(&mut self, dt_s: f32) -> &[Event] {
        self.events.clear();
        let dt = if !(dt_s.is_finite() && dt_s >= 0.0) {
            tracing::warn!(dt_s, "Character::tick: dt must be a finite number ≥ 0; treated as 0");
            0.0
        } else if dt_s > MAX_TICK_S {
            tracing::warn!(dt_s, "Character::tick: dt above {MAX_TICK_S} s; treated as {MAX_TICK_S} s");
            MAX_TICK_S
        } else {
            dt_s
        };
        self.locks.advance(dt * self.fps);
        if self.steer.is_some() {
            self.steer_plan_step(dt);
        }
        let mut frames = f64::from(dt) * f64::from(self.fps);
        // Sub-steps of at most half the loop margin, so loops are planned in time at any dt.
        let max_step = (f64::from(self.config.loop_margin_frames) * 0.5).max(1.0);
        loop {
            for g in 0..self.live {
                self.maybe_loop(g);
                self.check_arrival(g);
            }
            if self.live > 1 {
                self.merge_groups();
            }
            if frames <= 0.0 {
                break;
            }
            let step = frames.min(max_step);
            for p in 0..self.cursors.len() {
                self.advance_part(p, step as f32);
            }
            self.phase_lock(step as f32);
            for group in &mut self.groups[..self.live] {
                if let PlanState::Following { elapsed, .. } = &mut group.state {
                    *elapsed += step as f32;
                }
            }
            frames -= step;
        }
        if self.steer.is_some() {
            self.steer_correct(dt);
        }
        self.update_pose();
        &self.events
    }

    /// Whether part top joints take ground-relative rotations ([`CharacterConfig::ground_seams`]).
    #[inline]
    fn seams_on(&self) -> bool {
        self.config.ground_seams && self.config.blend == BlendMode::Inertialize
    }

    /// Pulls every part that plays its group's leader's clip outside a plan toward that
    /// part's frame over `frames` frames of time ([`CharacterConfig::phase_lock`]). The leader
    /// is the root's part in its group, the first part in a layer; parts of other groups
    /// (layers) are never pulled: they play their own behaviour, or are not meant to be in step.
    fn phase_lock(&mut self, frames: f32) {
        for g in 0..self.live {
            let parts = self.groups[g].parts;
            let root_part = self.shared.root_part;
            let leader = if parts.contains(root_part) { root_part } else { parts.iter().next().unwrap_or(0) };
            self.phase_lock_group(parts, leader, frames);
        }
    }

    /// [`phase_lock`](Self::phase_lock) for the parts of `parts`, toward part `leader`.
    fn phase_lock_group(&mut self, parts: PartMask, root_part: usize, frames: f32) {
        let limit = self.config.phase_lock;
        let root = self.cursors[root_part];
        let free = |c: &PartCursor| matches!(c.stage, Stage::Idle | Stage::InTarget) && c.fade.is_none();
        if !(limit > 0.0 && free(&root)) {
            return;
        }
        for p in parts.iter() {
            let c = &self.cursors[p];
            if p == root_part || c.clip != root.clip || !free(c) {
                continue;
            }
            let lag = root.frame - c.frame;
            // A part a cycle away is not out of step but elsewhere; leave it to the plans.
            if lag == 0.0 || lag.abs() > MAX_PHASE_LAG {
                continue;
            }
            if lag.abs() <= PHASE_SNAP {
                // In step to a thousandth of a frame: the same frame exactly, so the part samples
                // what the root's part does.
                self.cursors[p].frame = root.frame;
                continue;
            }
            let step = ((PHASE_LOCK_GAIN * lag).clamp(-limit, limit) * frames).clamp(-lag.abs(), lag.abs());
            self.move_by(p, step);
        }
    }

    /// Starts a loop plan for group `g` when its parts near the end of a run and it follows no
    /// plan; a layer in a one-shot behaviour plans its way back to the base behaviour instead.
    fn maybe_loop(&mut self, g: usize) {
        let group = &self.groups[g];
        if group.state != PlanState::Free {
            return;
        }
        let parts = group.parts;
        let g0 = &self.graphs.parts()[0];
        let remaining = parts
            .iter()
            .map(|p| {
                let (c, r) = (&self.cursors[p], &self.shared.run_end[p]);
                let (clip, f) = c.node();
                if f < g0.clip_frames(clip) { r[g0.node(clip, f)] as f32 - c.frame } else { 0.0 }
            })
            .fold(f32::INFINITY, f32::min);
        if remaining >= self.config.loop_margin_frames as f32 {
            return;
        }
        // Past the common case (far from a run's end): a crowd's characters tick on several
        // threads, and an `Arc` clone per tick would bounce its count between their caches.
        let graphs = Arc::clone(&self.graphs);
        let g0 = &graphs.parts()[0];
        if self.shared.rules[self.groups[g].behaviour].one_shot
            && !parts.contains(self.shared.root_part)
            && self.plan_return(g)
        {
            return;
        }
        // A layer in the lower body's behaviour but out of its step loops into its step.
        if self.plan_join_loop(g) {
            return;
        }
        // Steering, the root's group loops into frames that keep to the goal's heading.
        if self.steer.is_some() && self.steer_loop(g) {
            return;
        }
        // The root's group loops as the whole body would (its parts' share of the whole-body
        // loop), so a layer changes nothing of the lower body's motion; a layer plans its own.
        let base = parts.contains(self.shared.root_part);
        let (clip, f) = self.cursors[self.shared.root_part].node();
        let shared = Arc::clone(&self.shared);
        let table =
            (base && f < g0.clip_frames(clip)).then(|| shared.loops[g0.node(clip, f)].as_ref()).flatten();
        if let Some(plan) = table
            && parts.iter().all(|p| {
                let (cc, cf) = self.cursors[p].node();
                let pp = &plan.parts[p];
                cc == pp.start_clip as usize && cf <= pp.origin_frame
            })
        {
            let own = &mut self.groups[g].plan;
            normalise_path_room(own);
            own.clone_from(plan);
            self.start_plan(g, PlanKind::Loop);
            return;
        }
        // Parts out of step (after an emergency jump), or a layer: plan on demand. The root's
        // group first plans as the whole body would, the other parts standing in at the
        // root's frame.
        let (config, behaviour) = (self.config, self.groups[g].behaviour);
        let all = PartMask::all(self.cursors.len());
        let stand_in = if base { all.without(parts) } else { PartMask::EMPTY };
        let mut tries = loop_searches(&config)
            .map(|c| (stand_in, c))
            .filter(|(s, _)| !s.is_empty())
            .chain(loop_searches(&config).map(|c| (PartMask::EMPTY, c)));
        if tries.any(|(s, c)| self.plan_loop(g, parts, s, behaviour, c)) {
            self.start_plan(g, PlanKind::Loop);
        } else {
            self.groups[g].state = PlanState::LoopBlocked;
        }
    }

    /// Plans a loop of group `g` (its `parts`) into `behaviour`, with the parts of
    /// `stand_in` planned beside them from the root's frame (their share is not followed).
    fn plan_loop(
        &mut self,
        g: usize,
        parts: PartMask,
        stand_in: PartMask,
        behaviour: usize,
        config: SearchConfig,
    ) -> bool {
        let planned = parts.with(stand_in);
        self.plan_from_cursors(
            g,
            GroupAsk { parts: planned, stand_in, join: None, target: behaviour, config, landing: false },
        )
        .is_ok()
    }

    /// Ends group `g`'s plan when every part of it plays the target clip at the sync frame
    /// (or the plan is long overdue): the parts are then in the target behaviour.
    fn check_arrival(&mut self, g: usize) {
        let group = &mut self.groups[g];
        let PlanState::Following { kind, elapsed } = group.state else {
            return;
        };
        let (c, s) = (group.plan.target_clip, group.plan.sync_frame as f32);
        let arrived = group.parts.iter().all(|p| {
            let k = &self.cursors[p];
            k.stage == Stage::InTarget && k.clip == c && k.frame >= s - 1e-3
        });
        // A plan that overran its time by far (float drift, a part forced off its path) ends
        // anyway, so the character never gets stuck in a plan.
        let overdue = elapsed > group.plan.time as f32 + 2.0 * self.config.search.horizon as f32;
        if arrived || overdue {
            group.state = PlanState::Free;
            let behaviour = group.plan.target_behaviour as usize;
            group.behaviour = behaviour;
            let ramp = self.config.rate_ramp_frames;
            for p in group.parts.iter() {
                let k = &mut self.cursors[p];
                k.stage = Stage::Idle;
                k.set_rate(1.0, ramp);
                self.part_behaviour[p] = behaviour as u16;
            }
            if kind == PlanKind::Request {
                let parts = group.parts;
                self.events.push(if parts == PartMask::all(self.cursors.len()) {
                    Event::Arrived { behaviour: behaviour as u16 }
                } else {
                    Event::PartsArrived { behaviour: behaviour as u16, parts }
                });
            }
        }
    }

    /// The pose after the last tick: local rotations and translations, and every joint's
    /// world transform (root motion included).
    #[must_use]
    pub fn pose(&self) -> &Pose {
        &self.pose
    }

    /// The events of the last tick.
    #[must_use]
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// One cursor per part.
    #[must_use]
    pub fn cursors(&self) -> &[PartCursor] {
        &self.cursors
    }

    /// The plan being followed, if a requested whole-body transition is under way (loops and
    /// layers are not shown: see [`part_plan`](Self::part_plan)).
    #[must_use]
    pub fn plan(&self) -> Option<&TransitionPlan> {
        let root = self.shared.root_part;
        let group = &self.groups[self.group_of[root] as usize];
        (self.announces(root) && group.parts == PartMask::all(self.cursors.len())).then_some(&group.plan)
    }

    /// The behaviour the character is in: the lower body's (the part that moves the root),
    /// the previous one until its transition arrives. Each part's is
    /// [`part_behaviour`](Self::part_behaviour).
    #[must_use]
    pub fn behaviour(&self) -> &str {
        &self.graphs.behaviours()[self.behaviour_index()]
    }

    /// Index of [`behaviour`](Self::behaviour).
    #[must_use]
    pub fn behaviour_index(&self) -> usize {
        usize::from(self.part_behaviour[self.shared.root_part])
    }

    /// The graphs.
    #[must_use]
    pub fn graphs(&self) -> &Arc<GraphSet> {
        &self.graphs
    }

    /// The motion set.
    #[must_use]
    pub fn motion(&self) -> &Arc<MotionSet> {
        &self.motion
    }

    /// The part holding the motion root (whose cursor drives root motion).
    #[must_use]
    pub fn root_part(&self) -> usize {
        self.shared.root_part
    }

    /// The character's configuration.
    #[must_use]
    pub fn config(&self) -> &CharacterConfig {
        &self.config
    }

    /// Switches how later jumps are blended. A crossfade or inertialization under way ends
    /// at once (the pose may step once), so the two modes never mix.
    pub fn set_blend(&mut self, blend: BlendMode) {
        if blend == self.config.blend {
            return;
        }
        self.config.blend = blend;
        for c in &mut self.cursors {
            c.fade = None;
        }
        self.inertia.clear();
        self.update_pose();
    }

    /// Switches foot locking on or off while the character plays: a level of detail for crowds,
    /// whose distant characters can leave out the two-bone IK, its largest cost per tick.
    /// Switched off, every engaged lock lets go as at lift-off (over 20 frames), and from then
    /// on the legs play as animated, at the cost of a character made without foot locking (and
    /// with its pose). Switched on, each foot locks at its next planted frame, engaging over a
    /// few frames as at any touch-down, so neither switch makes a leg step.
    ///
    /// Returns whether the character can lock its feet: it was made with
    /// [`CharacterConfig::foot_lock`] on a skeleton with recognisable legs (the contacts are
    /// found when the character is made). Without them the call changes nothing.
    pub fn set_foot_lock(&mut self, on: bool) -> bool {
        self.locks.switch(self.shared.feet.as_ref(), on, &mut self.config.foot_lock)
    }

    /// Whether part `part` is still blending out of a jump (a crossfade playing, or an
    /// inertialization offset decaying). `false` for a part index out of range.
    #[must_use]
    pub fn part_blending(&self, part: usize) -> bool {
        self.cursors.get(part).is_some_and(|c| c.fade.is_some())
            || self.inertia.clocks.get(part).is_some_and(|c| c.active)
    }
}

/// The searches a loop plan tries, in order: with the loop's own time window, when one is set,
/// then with the search's (no part may stay: a loop leaves its run).
fn loop_searches(config: &CharacterConfig) -> impl Iterator<Item = SearchConfig> {
    let base = SearchConfig { allow_stay: false, ..config.search };
    config.loop_time_window.map(|w| SearchConfig { time_window: w, ..base }).into_iter().chain([base])
}

/// Transitions every part's path has room for. Paths are a few transitions long; a longer one
/// grows its buffer for as long as it is followed, and the next plan gives the excess back.
const PATH_ROOM: usize = 32;

/// Gives each of the plan's paths room for [`PATH_ROOM`] transitions exactly (or its length, if
/// longer), keeping its contents — a failed request must leave the plan under way as it was. A
/// character's memory then does not depend on the plans it has followed (nor on whether it is a
/// clone, whose paths `Vec::clone` leaves without spare room).
fn normalise_path_room(plan: &mut TransitionPlan) {
    for pp in &mut plan.parts {
        if pp.path.capacity() > PATH_ROOM {
            pp.path.shrink_to(PATH_ROOM);
        } else {
            pp.path.reserve_exact(PATH_ROOM - pp.path.len());
        }
    }
}

#[cfg(test)]
mod tests;
