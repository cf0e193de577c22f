//! The runtime character: per-part cursors following plans, crossfades, root motion, pose.

use std::sync::Arc;

use glam::{Affine3A, Quat, Vec3};

use super::Event;
use super::blend::Ground;
use super::cursor::{Crossfade, PartCursor, Stage};
use super::footlock::{FootLocks, Legs, MAX_DEFERRED_LEGS};
use super::inertia::{Inertia, PartClock, Step, carry_joint, carry_translation, exp_rotation};
use super::sample::{Bracket, PartSample};
use super::seam::Seam;
use crate::clip::slerp_short;
use crate::graph::{GraphSet, Transition};
use crate::motion::MotionSet;
use crate::search::tables::Tables;
use crate::search::{Join, PartMask, PartPlan, Scratch, SearchConfig, SearchError, TransitionPlan};

mod layer;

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
    /// loop exists. Default `Some(0)`: measured on the CMU clips (60 s of seeded requests, BPMG,
    /// three seeds) it lowers the acceleration p99 from 63 / 63 / 53 to 52 / 52 / 48 rest
    /// heights/s², for 1–3 frames more transition time; idle looping becomes as smooth as
    /// SMG's (54 → 37). `None` plans loops with the search's window.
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
    /// Measured on the CMU clips (60 s of seeded requests, BPMG, seeds 1–3): acc p99 48.8 /
    /// 50.7 / 52.9 rest heights/s² and 10 / 9 / 5 pops without it, 42.7 / 44.3 / 43.5 and no
    /// pops with it.
    pub phase_lock: f32,
    /// Whether each part's top joint takes its rotation relative to the ground from its own
    /// clip, keeping only the heading of the parts above it (default true; see
    /// the runtime's `seam` module for what it changes), rather than composing its local rotation
    /// under whatever the parts above play. Used with [`BlendMode::Inertialize`]; the paper's
    /// crossfade composes local rotations. Measured on the CMU clips (60 s of seeded requests,
    /// BPMG, seeds 1–3): acc p99 42.1 / 43.6 / 42.6 rest heights/s² and jerk p99 3,549 / 3,835 / 3,701 /s³
    /// without, 35.1 / 35.4 / 35.9 and 2,591 / 2,680 / 2,831 with (SMG: 38.9 / 39.0 / 40.5).
    pub ground_seams: bool,
    /// Whether a seam where a layered part meets a part of another layer (the arms of a wave
    /// over a walking trunk) stays ground-relative (with [`ground_seams`](Self::ground_seams);
    /// default true), rather than composing its local rotation under the chest, so that the
    /// arms ride the trunk's sway. Measured on the bandai-layers clips (`walk@0,
    /// wave_both_hands:arms@1.5, walk:arms@5`, 8 s at 60 fps): ground-relative, acc p99 41.5 /
    /// p99.9 96.3 rest heights/s², jerk p99 3,056 /s³, no pops; local, 42.5 / 100.0 / 3,184
    /// and one pop (the forearm, where the returning arms merge with the walk and the seam
    /// changes space while an inertialization offset still decays).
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
        let parents = skeleton.joints().iter().map(|j| j.parent.map_or(NO_PARENT, |p| p as u32)).collect();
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
                    let b = info.behaviour_index as usize;
                    if loop_searches(config)
                        .any(|s| scratch.plan_into(&self.tables, graphs, &cursors, b, &s, &mut plan).is_ok())
                    {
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

pub(crate) const NO_PARENT: u32 = u32::MAX;

/// What posing a sampled skeleton needs besides the pose: the skeleton, its parents, its legs
/// (when feet lock) and where the character stands.
pub(crate) struct Body<'a> {
    pub(crate) skeleton: &'a crate::skeleton::Skeleton,
    pub(crate) parents: &'a [u32],
    pub(crate) legs: Option<&'a Legs>,
    /// Whether feet lock at touch-down (the configuration's `foot_lock`); off, the locks still
    /// let go of the feet they hold.
    pub(crate) foot_lock: bool,
    pub(crate) ground: Ground,
}

impl Body<'_> {
    /// Forward kinematics of the local pose into world-space `model`, and the foot locks
    /// (`cursors` say which frame each leg's part plays). The legs whose locks are engaged are
    /// posed once, by the locks, instead of by forward kinematics and again by the locks.
    pub(crate) fn pose(
        &self,
        locks: &mut FootLocks,
        cursors: &[PartCursor],
        local_rotations: &mut [Quat],
        local_translations: &[Vec3],
        model: &mut [Affine3A],
    ) {
        let world = Affine3A::from_rotation_translation(self.ground.rotation(), self.ground.offset);
        let Some(legs) = self.legs.filter(|_| locks.working(self.foot_lock)) else {
            forward_kinematics_except(self.parents, world, local_rotations, local_translations, model, &[]);
            return;
        };
        let mut spans = [(0, 0); MAX_DEFERRED_LEGS];
        let deferred = locks.deferred(legs, &mut spans);
        let skip = &spans[..deferred.len];
        forward_kinematics_except(self.parents, world, local_rotations, local_translations, model, skip);
        let rotation = self.ground.rotation();
        locks.apply(
            self.skeleton,
            legs,
            rotation,
            cursors,
            deferred.legs,
            self.foot_lock,
            local_rotations,
            local_translations,
            model,
        );
    }
}

/// Model transforms from local rotations and translations: joint `j` hangs from
/// `model[parents[j]]`, or from `world` where its parent is `NO_PARENT`. Parents come before
/// their children (skeleton order). The joint ranges `skip` (ascending, disjoint, each a whole
/// subtree: no joint after a range hangs from a joint in it) are left out: someone else writes
/// their transforms — the foot locks write the legs they turn ([`FootLocks::apply`]).
fn forward_kinematics_except(
    parents: &[u32],
    world: Affine3A,
    rotations: &[Quat],
    translations: &[Vec3],
    model: &mut [Affine3A],
    skip: &[(u32, u32)],
) {
    let n = model.len().min(rotations.len()).min(translations.len()).min(parents.len());
    let mut start = 0;
    for &(a, b) in skip.iter().chain(std::iter::once(&(n as u32, n as u32))) {
        for j in start..(a as usize).min(n) {
            let local = Affine3A::from_rotation_translation(rotations[j], translations[j]);
            let parent = match parents[j] {
                NO_PARENT => world,
                p => model[p as usize],
            };
            model[j] = parent * local;
        }
        start = start.max(b as usize);
    }
}

/// Largest lag (frames) [`Character::phase_lock`] corrects.
const MAX_PHASE_LAG: f32 = 8.0;

/// How fast [`Character::phase_lock`] closes a lag: this fraction of it per frame (a time
/// constant of 5 frames), up to [`CharacterConfig::phase_lock`]. Measured on the CMU clips (60 s
/// of seeded requests, BPMG, seeds 1–3, limit 0.05): 0.1 left 2 / 0 / 0 pops, 0.2 none (acc p99
/// 42.7 / 44.3 / 43.5), 0.3 none (40.1 / 44.2 / 43.6) for a longer response on seed 1.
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
/// one, or is lent one ([`tick_with`](Self::tick_with), [`Crowd`](super::Crowd)).
#[derive(Clone, Debug)]
pub struct Character {
    graphs: Arc<GraphSet>,
    motion: Arc<MotionSet>,
    shared: Arc<Shared>,
    config: CharacterConfig,
    /// The character's own search scratch, for requests and loops made without a lent one
    /// ([`release_scratch`](Self::release_scratch) drops it; the next such plan makes one).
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
    local_rotations: Vec<Quat>,
    local_translations: Vec<Vec3>,
    model: Vec<Affine3A>,
    events: Vec<Event>,
    search_cursors: Vec<(usize, u32)>,
    /// Per part: where its cursor samples this tick (scratch of `pose`).
    samples: Vec<PartSample>,
    /// The offsets of inertialized blending (unused with [`BlendMode::Crossfade`]).
    inertia: Inertia,
    /// Per leg: where its foot is locked.
    locks: FootLocks,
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
        let rest_offsets: Vec<Vec3> = motion.skeleton().joints().iter().map(|j| j.offset).collect();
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
            local_rotations: vec![Quat::IDENTITY; n],
            // Rest offsets; `pose` rewrites only the motion root's.
            local_translations: rest_offsets,
            model: vec![Affine3A::IDENTITY; n],
            events: Vec::with_capacity(16),
            search_cursors: Vec::with_capacity(parts),
            samples: vec![PartSample::default(); parts],
            inertia: Inertia::new(n, parts, config.halflife_s),
            locks: FootLocks::new(legs),
        };
        ch.pose();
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
        self.pose();
        Ok(())
    }

    /// Plans a transition to `behaviour` from the parts' current cursors (replanning if a
    /// transition is under way). On an error nothing changes.
    pub fn request(&mut self, behaviour: &str) -> Result<PlanSummary, RequestError> {
        self.request_inner(behaviour, PartMask::all(self.cursors.len()), None)
    }

    /// [`request`](Self::request), searching with `scratch` (a crowd's, shared by its
    /// characters) instead of the character's own.
    pub fn request_with(
        &mut self,
        behaviour: &str,
        scratch: &mut Scratch,
    ) -> Result<PlanSummary, RequestError> {
        self.request_inner(behaviour, PartMask::all(self.cursors.len()), Some(scratch))
    }

    /// Plans from the cursors of the parts of `parts` into group `g`'s plan buffer (one entry
    /// per part, those outside `parts` left as they were), with the lent scratch or the
    /// character's own (made if it has none); the parts of `stand_in` plan from the root's
    /// node instead of their own; with `join`, landing in step with it. On an error the
    /// buffer is as it was.
    #[allow(clippy::too_many_arguments)]
    fn plan_from_cursors(
        &mut self,
        lent: Option<&mut Scratch>,
        g: usize,
        parts: PartMask,
        stand_in: PartMask,
        join: Option<Join>,
        target: usize,
        config: SearchConfig,
    ) -> Result<(), SearchError> {
        let root = self.cursors[self.shared.root_part].node();
        self.search_cursors.clear();
        self.search_cursors.extend(
            self.cursors.iter().enumerate().map(|(p, c)| if stand_in.contains(p) { root } else { c.node() }),
        );
        crate::search::check_part_inputs(&self.graphs, &self.search_cursors, parts, target, &config)?;
        let mut own: Option<Box<Scratch>> = None;
        let scratch: &mut Scratch = match lent {
            Some(s) => s,
            None => own.insert(self.scratch.0.take().unwrap_or_default()),
        };
        let mut plan = std::mem::take(&mut self.groups[g].plan);
        normalise_path_room(&mut plan);
        let r = scratch.plan_parts_into(
            &self.shared.tables,
            &self.graphs,
            &self.search_cursors,
            parts,
            join,
            target,
            &config,
            &mut plan,
            true,
        );
        self.groups[g].plan = plan;
        if own.is_some() {
            self.scratch.0 = own;
        }
        r.map(|_| ())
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
        self.tick_inner(dt_s, None)
    }

    /// [`tick`](Self::tick), planning any loop it needs with `scratch` (a crowd's) instead of
    /// the character's own.
    pub fn tick_with(&mut self, dt_s: f32, scratch: &mut Scratch) -> &[Event] {
        self.tick_inner(dt_s, Some(scratch))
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
        slice(&self.local_rotations);
        slice(&self.local_translations);
        slice(&self.model);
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

    /// Drops the character's own search scratch (about 250 bytes per node of its largest part
    /// graph), for characters that are ticked and requested with a lent one
    /// ([`tick_with`](Self::tick_with), [`request_with`](Self::request_with), a
    /// [`Crowd`](super::Crowd)). A plan made without a lent scratch afterwards makes a new one.
    pub fn release_scratch(&mut self) {
        self.scratch.0 = None;
    }

    fn tick_inner(&mut self, dt_s: f32, mut lent: Option<&mut Scratch>) -> &[Event] {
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
        let mut frames = f64::from(dt) * f64::from(self.fps);
        // Sub-steps of at most half the loop margin, so loops are planned in time at any dt.
        let max_step = (f64::from(self.config.loop_margin_frames) * 0.5).max(1.0);
        loop {
            for g in 0..self.live {
                self.maybe_loop(g, lent.as_deref_mut());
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
        self.pose();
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
    fn maybe_loop(&mut self, g: usize, mut lent: Option<&mut Scratch>) {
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
            && self.plan_return(g, lent.as_deref_mut())
        {
            return;
        }
        // A layer in the lower body's behaviour but out of its step loops into its step.
        if self.plan_join_loop(g, lent.as_deref_mut()) {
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
        if tries.any(|(s, c)| self.plan_loop(lent.as_deref_mut(), g, parts, s, behaviour, c)) {
            self.start_plan(g, PlanKind::Loop);
        } else {
            self.groups[g].state = PlanState::LoopBlocked;
        }
    }

    /// Plans a loop of group `g` (its `parts`) into `behaviour`, with the parts of
    /// `stand_in` planned beside them from the root's frame (their share is not followed).
    fn plan_loop(
        &mut self,
        lent: Option<&mut Scratch>,
        g: usize,
        parts: PartMask,
        stand_in: PartMask,
        behaviour: usize,
        config: SearchConfig,
    ) -> bool {
        let planned = parts.with(stand_in);
        self.plan_from_cursors(lent, g, planned, stand_in, None, behaviour, config).is_ok()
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

    /// Moves part `p` on by `tau` frames of time, through its plan's boundaries: each step
    /// plays the part's stage until its time runs out or the stage ends.
    fn advance_part(&mut self, p: usize, mut tau: f32) {
        let mut boundaries = 0;
        while tau > 1e-6 {
            if boundaries == MAX_BOUNDARIES {
                tracing::warn!(
                    part = p,
                    "{MAX_BOUNDARIES} stage boundaries in one sub-step; the rest of it is dropped"
                );
                break;
            }
            boundaries += 1;
            match self.cursors[p].stage {
                Stage::Waiting => self.play_wait(p, &mut tau),
                Stage::OnPath { step } => self.play_path(p, step, &mut tau),
                Stage::Staying => self.play_stay(p, &mut tau),
                Stage::Idle | Stage::InTarget => self.play_run(p, &mut tau),
            }
        }
    }

    /// Waiting for the path's origin frame; reaching it starts the path.
    fn play_wait(&mut self, p: usize, tau: &mut f32) {
        let pp = &self.groups[self.group_of[p] as usize].plan.parts[p];
        let need = pp.origin_frame as f32 - self.cursors[p].frame;
        if need > 0.0 {
            self.play(p, tau, need);
            return;
        }
        let rate = pp.rate();
        let c = &mut self.cursors[p];
        c.stage = Stage::OnPath { step: 0 };
        c.set_rate(rate, self.config.rate_ramp_frames);
        if self.announces(p) {
            self.events.push(Event::PartStarted { part: p as u16 });
        }
    }

    /// On the path, before its transition `step`: plays up to the transition's source frame,
    /// then jumps; the last jump ends the path.
    fn play_path(&mut self, p: usize, step: u16, tau: &mut f32) {
        let pp = &self.groups[self.group_of[p] as usize].plan.parts[p];
        let Some(&t) = pp.path.get(step as usize) else {
            self.finish_path(p);
            return;
        };
        let last = step as usize + 1 == pp.path.len();
        if self.play(p, tau, t.from_frame as f32 + 1.0 - self.cursors[p].frame) {
            self.jump(p, &t);
            self.cursors[p].stage = Stage::OnPath { step: step + 1 };
            if last {
                self.finish_path(p);
            }
        }
    }

    /// Staying in the target clip (time-scaled) until the synchronisation frame.
    fn play_stay(&mut self, p: usize, tau: &mut f32) {
        let sync = self.groups[self.group_of[p] as usize].plan.sync_frame;
        if self.play(p, tau, sync as f32 - self.cursors[p].frame) {
            let c = &mut self.cursors[p];
            c.stage = Stage::InTarget;
            c.set_rate(1.0, self.config.rate_ramp_frames);
        }
    }

    /// Playing a run with no plan for this part. Past the run's end there is no successor: the
    /// part takes the best transition from the run's last frame (in an SCC one exists). Loops
    /// normally start long before.
    fn play_run(&mut self, p: usize, tau: &mut f32) {
        let g = self.graphs.part(p);
        let (clip, f) = self.cursors[p].node();
        let end = if f < g.clip_frames(clip) { self.shared.run_end[p][g.node(clip, f)] } else { f };
        if !self.play(p, tau, end as f32 + 1.0 - self.cursors[p].frame) {
            return;
        }
        match self.emergency_transition(p, clip, end) {
            Some(t) => {
                self.jump(p, &t);
                let group = &mut self.groups[self.group_of[p] as usize];
                if group.state == PlanState::LoopBlocked {
                    group.state = PlanState::Free;
                }
            }
            None => {
                tracing::warn!(part = p, clip, frame = end, "no edge leaves this frame; holding it");
                self.cursors[p].frame = end as f32;
                *tau = 0.0;
            }
        }
    }

    /// Plays part `p` for up to `*tau` frames of time or until it has moved `frames` frames
    /// (a stage boundary), whichever comes first, at its (possibly ramping) rate; takes the
    /// time spent off `*tau`. Returns whether the boundary was reached.
    fn play(&mut self, p: usize, tau: &mut f32, frames: f32) -> bool {
        let c = self.cursors[p];
        let frames = frames.max(0.0);
        // Most calls end inside the stage: then the move is one evaluation, and only a boundary
        // crossed while a rate ramps needs the inverse (a bisection).
        let ahead = c.frames_in(*tau);
        let (moved, spent, reached) =
            if ahead < frames { (ahead, *tau, false) } else { (frames, c.time_for(frames).min(*tau), true) };
        self.move_by(p, moved);
        self.cursors[p].advance_ramp(spent);
        self.spend(p, spent);
        *tau -= spent;
        reached
    }

    fn finish_path(&mut self, p: usize) {
        let ramp = self.config.rate_ramp_frames;
        let c = &mut self.cursors[p];
        c.stage = Stage::InTarget;
        c.set_rate(1.0, ramp);
        if self.announces(p) {
            self.events.push(Event::PartFinished { part: p as u16 });
        }
    }

    /// Whether the plan part `p` follows reports its progress as events (a requested one
    /// does, a loop does not).
    fn announces(&self, p: usize) -> bool {
        let group = &self.groups[self.group_of[p] as usize];
        matches!(group.state, PlanState::Following { kind: PlanKind::Request, .. })
    }

    /// The transition from `(clip, frame)` a part takes when it runs out of frames: into its
    /// own behaviour if possible, then the smallest distance.
    fn emergency_transition(&self, p: usize, clip: usize, frame: u32) -> Option<Transition> {
        let b = self.graphs.clips()[clip].behaviour_index;
        let key =
            |t: &&Transition| (self.graphs.clips()[t.to_clip as usize].behaviour_index != b, t.distance);
        self.graphs.parts()[p]
            .transitions_from(clip, frame)
            .iter()
            .min_by(|x, y| key(x).partial_cmp(&key(y)).unwrap_or(std::cmp::Ordering::Equal))
            .copied()
    }

    /// Lets `frames` frames of time pass for part `p`'s inertialization clock.
    #[inline]
    fn spend(&mut self, p: usize, frames: f32) {
        self.inertia.advance(p, frames / self.fps);
    }

    #[inline]
    fn move_by(&mut self, p: usize, frames: f32) {
        let c = &mut self.cursors[p];
        c.frame += frames;
        c.advance_fade(frames);
    }

    /// Jumps part `p` along `t` and starts the crossfade from the continuing source.
    fn jump(&mut self, p: usize, t: &Transition) {
        let clips = self.motion.clips();
        let root = self.motion.skeleton().root();
        let src_frame = t.from_frame as f32 + 1.0;
        let c = self.cursors[p];
        let fade = match c.fade {
            // A jump inside a crossfade keeps the older source and the weight reached so far.
            Some(f) => Crossfade { start_weight: f.weight(), elapsed: 0.0, ..f },
            None => Crossfade {
                src_clip: c.clip,
                src_frame,
                src_ground: self.ground,
                elapsed: 0.0,
                length: 1.0,
                start_weight: 0.0,
            },
        };
        let old_ground = self.ground;
        if p == self.shared.root_part {
            let from = Ground::of_clip(&clips[t.from_clip as usize], root, src_frame);
            let to = Ground::of_clip(&clips[t.to_clip as usize], root, t.to_frame as f32);
            self.ground = self.ground.then(&from).then(&to.inverse());
        }
        let c = &mut self.cursors[p];
        c.clip = t.to_clip;
        c.frame = t.to_frame as f32;
        match self.config.blend {
            BlendMode::Crossfade => {
                c.fade =
                    (t.blend_frames > 0).then_some(Crossfade { length: f32::from(t.blend_frames), ..fade });
            }
            BlendMode::Inertialize => {
                c.fade = None;
                self.inertialize_jump(p, t, old_ground);
            }
        }
    }

    /// Folds the pose part `p` showed just before jumping along `t` into its offsets: per joint,
    /// the rotation it showed (offset included) relative to the new clip's, and the difference
    /// of their angular velocities; for the root part also the root's translation and velocity,
    /// carried from the old ground alignment into the new one. Velocities are one-frame
    /// differences: arriving at the source frame, leaving the target frame.
    fn inertialize_jump(&mut self, p: usize, t: &Transition, old_ground: Ground) {
        // Borrowed, not cloned: an `Arc` clone per jump would bounce its count between the
        // caches of a crowd's threads.
        let (motion, shared) = (&*self.motion, &*self.shared);
        let clips = motion.clips();
        let root = motion.skeleton().root();
        let (src, dst) = (&clips[t.from_clip as usize], &clips[t.to_clip as usize]);
        let (sf, df) = (t.from_frame as usize + 1, t.to_frame as usize);
        let (s0, s1) = (sf.saturating_sub(1), sf.min(src.frames() - 1));
        let (d0, d1) = (df.min(dst.frames() - 1), (df + 1).min(dst.frames() - 1));
        // A time-scaled part moves through its clips at its rate: so do the velocities it shows,
        // before and after the jump (the rate carries through it).
        let dt = 1.0 / (self.fps * self.cursors[p].instant_rate().max(1e-3));
        let is_root_part = p == shared.root_part;
        // The root's rotation is shown under the old heading; express it under the new one.
        let turn = Quat::from_rotation_y(old_ground.yaw - self.ground.yaw);
        let seams = self.seams_on();
        for &j in &shared.part_joints[p] {
            let j = j as usize;
            let (x, v) = self.inertia.rotation(p, j);
            let k = shared.seam_of[j] as usize;
            let seam = shared.seams.get(k).filter(|_| seams && !is_local_seam(self.local_seams, k));
            let ((qs0, qs), (qd, qd1)) = match seam {
                // A seam's offsets live in its ground-relative space (see `seam`).
                Some(seam) => (
                    (seam.at_frame(src, s0), seam.at_frame(src, s1)),
                    (seam.at_frame(dst, d0), seam.at_frame(dst, d1)),
                ),
                None => (
                    (src.rotations(s0)[j], src.rotations(s1)[j]),
                    (dst.rotations(d0)[j], dst.rotations(d1)[j]),
                ),
            };
            let from = Step { from: qs0, to: qs, dt_s: (s1 > s0).then_some(dt) };
            let into = Step { from: qd, to: qd1, dt_s: (d1 > d0).then_some(dt) };
            let root_turn = (is_root_part && j == root).then_some(turn);
            (self.inertia.rot_x0[j], self.inertia.rot_v0[j]) = carry_joint(x, v, from, into, root_turn);
        }
        if is_root_part {
            let (x, v) = self.inertia.translation(p);
            let from = Step {
                from: src.root_translation(s0),
                to: src.root_translation(s1),
                dt_s: (s1 > s0).then_some(dt),
            };
            let into = Step {
                from: dst.root_translation(d0),
                to: dst.root_translation(d1),
                dt_s: (d1 > d0).then_some(dt),
            };
            (self.inertia.pos_x0, self.inertia.pos_v0) =
                carry_translation(x, v, from, into, old_ground, self.ground);
        }
        self.inertia.clocks[p] = PartClock { elapsed_s: 0.0, active: true };
    }

    /// Samples every joint from its part's cursor, crossfades, and runs forward kinematics.
    /// The frame brackets and crossfade weight are found once per part, then each part's own
    /// joints are sampled; the arithmetic per joint is that of `sample_rotation` and
    /// [`slerp_short`], so poses do not depend on how the work is grouped.
    fn pose(&mut self) {
        self.sample_parts();
        if self.seams_on() {
            let clips = self.motion.clips();
            let seams = Seams { local: self.local_seams, samples: &self.samples };
            pose_seams(&self.shared, clips, &seams, &self.inertia, &mut self.local_rotations);
        }
        let root = self.motion.skeleton().root();
        self.local_translations[root] = self.root_translation();
        let body = Body {
            skeleton: self.motion.skeleton(),
            parents: &self.shared.parents,
            legs: self.shared.feet.as_ref(),
            foot_lock: self.config.foot_lock,
            ground: self.ground,
        };
        body.pose(
            &mut self.locks,
            &self.cursors,
            &mut self.local_rotations,
            &self.local_translations,
            &mut self.model,
        );
    }

    /// Every joint's local rotation from its part's cursor (crossfaded or with its offset),
    /// and its sample before offsets in `sampled`.
    fn sample_parts(&mut self) {
        let motion = &*self.motion;
        let clips = motion.clips();
        let root = motion.skeleton().root();
        let shared = &*self.shared;
        for (s, cur) in self.samples.iter_mut().zip(&self.cursors) {
            let clip = &clips[cur.clip as usize];
            *s = PartSample {
                clip: cur.clip,
                frames: Bracket::of(clip, cur.frame),
                fade: cur
                    .fade
                    .as_ref()
                    .map(|f| (f.src_clip, Bracket::of(&clips[f.src_clip as usize], f.src_frame), f.weight())),
            };
        }
        for (p, (s, joints)) in self.samples.iter().zip(&shared.part_joints).enumerate() {
            let frames = s.frames.frames(&clips[s.clip as usize]);
            match (s.fade, self.inertia.part_decay(p)) {
                (None, Some(d)) => {
                    for &j in joints {
                        let j = j as usize;
                        let x = d.offset(self.inertia.rot_x0[j], self.inertia.rot_v0[j]);
                        self.local_rotations[j] = exp_rotation(x) * frames.rotation(j);
                    }
                }
                (None, None) => {
                    for &j in joints {
                        let j = j as usize;
                        self.local_rotations[j] = frames.rotation(j);
                    }
                }
                (Some((src_clip, src, w)), _) => {
                    let src = src.frames(&clips[src_clip as usize]);
                    for &j in joints {
                        let j = j as usize;
                        let q = frames.rotation(j);
                        let mut qs = src.rotation(j);
                        if j == root
                            && let Some(f) = &self.cursors[shared.root_part].fade
                        {
                            qs = Quat::from_rotation_y(f.src_ground.yaw - self.ground.yaw) * qs;
                        }
                        self.local_rotations[j] = slerp_short(qs, q, w);
                    }
                }
            }
        }
    }

    /// The motion root's translation now (clip space of the root's part): sampled, crossfaded
    /// from the continuing source, plus the inertialization offset.
    #[inline]
    fn root_translation(&self) -> Vec3 {
        let clips = self.motion.clips();
        let root_part = self.shared.root_part;
        let cur = &self.cursors[root_part];
        let mut pos = clips[cur.clip as usize].sample_root_translation(cur.frame);
        if let Some(f) = &cur.fade {
            let rel = self.ground.inverse().then(&f.src_ground);
            let src = clips[f.src_clip as usize].sample_root_translation(f.src_frame);
            pos = rel.apply(src).lerp(pos, f.weight());
        }
        pos + self.inertia.translation(root_part).0
    }

    /// Local joint rotations of the current pose (clip space; the world heading is in the
    /// transforms of [`model_transforms`](Self::model_transforms)).
    #[must_use]
    pub fn local_rotations(&self) -> &[Quat] {
        &self.local_rotations
    }

    /// Local joint translations (rest offsets; the motion root's clip-space translation).
    #[must_use]
    pub fn local_translations(&self) -> &[Vec3] {
        &self.local_translations
    }

    /// World transforms of every joint (root motion included), in skeleton order.
    #[must_use]
    pub fn model_transforms(&self) -> &[Affine3A] {
        &self.model
    }

    /// World transform of the motion root joint.
    #[must_use]
    pub fn root_transform(&self) -> Affine3A {
        self.model[self.motion.skeleton().root()]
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
        self.pose();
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

/// What [`pose_seams`] reads of the character besides its tables: which seams a layer composes
/// locally, and each part's sample this tick.
struct Seams<'a> {
    local: u64,
    samples: &'a [PartSample],
}

/// Whether seam `k` composes its local rotation (bit `k` of a layer's mask; seams past 64 never).
#[inline]
fn is_local_seam(mask: u64, k: usize) -> bool {
    k < 64 && mask >> k & 1 == 1
}

/// Gives every seam joint its ground-relative rotation (see [`super::seam`]), after the per-part
/// sampling has written every joint's local rotation. The samples the seams need (the seam's
/// chain in its own clip) are taken again here rather than kept per joint by the sampling: a
/// handful of joints for the seams that are not plain, instead of a buffer per character that a
/// crowd's ticks stream through memory (removing it made the 10,000-character tick 6 % faster).
fn pose_seams(
    shared: &Shared,
    clips: &[crate::clip::Clip],
    seams: &Seams<'_>,
    inertia: &Inertia,
    local_rotations: &mut [Quat],
) {
    let samples = seams.samples;
    // Bit `i`: seam `i` was rewritten (its local rotation is no longer its clip's).
    let mut rewritten = 0u64;
    // The last seam rewritten: its index, its part's sample and its rotations above the seam
    // (sampled, shown).
    let mut last: Option<(u32, PartSample, Quat, Quat)> = None;
    for (i, seam) in shared.seams.iter().enumerate() {
        if is_local_seam(seams.local, i) {
            continue; // a layered part composed under the part above (see `layer`)
        }
        let (p, j) = (seam.part as usize, seam.joint as usize);
        let s = &samples[p];
        // Where the seam's part and the parts above play the same frames without offsets, and
        // no seam above was rewritten, what they show is the seam's own chain: nothing to do.
        // (An offset of the seam's own part lives in its ground-relative space, so it counts.)
        let plain = |q: &u32| samples[*q as usize] == *s && !inertia.part_active(*q as usize);
        if !inertia.part_active(p)
            && seam.chain_parts.iter().all(plain)
            && seam.chain_seams.iter().all(|&k| k < 64 && rewritten >> k & 1 == 0)
        {
            continue;
        }
        let frames = s.frames.frames(&clips[s.clip as usize]);
        let sample_above = || seam.sampled_above(&frames);
        // Earlier seams are already final, so `shown_above` sees what the pose shows. A twin
        // (the other shoulder) reuses both rotations above it: no seam between the two lies on
        // their chain, and where the parts play the same frames the chain samples alike.
        let (above, shown) = match last {
            Some((k, ks, above, shown)) if seam.twin == Some(k) => {
                (if ks == *s { above } else { sample_above() }, shown)
            }
            _ => (sample_above(), seam.shown_above(local_rotations)),
        };
        let mut r = above * frames.rotation(j);
        if let Some(d) = inertia.part_decay(p) {
            r = exp_rotation(d.offset(inertia.rot_x0[j], inertia.rot_v0[j])) * r;
        }
        local_rotations[j] = shown.conjugate() * r;
        last = Some((i as u32, *s, above, shown));
        if i < 64 {
            rewritten |= 1 << i;
        }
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
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use crate::generate::{GenerateConfig, generate_locomotion};
    use crate::graph::GraphBuilder;
    use crate::parts::Segmentation;
    use crate::runtime::footlock::{LOCK_IN_FRAMES, RELEASE_FRAMES};

    fn character(config: CharacterConfig) -> Character {
        let motion = generate_locomotion(&GenerateConfig::default()).unwrap();
        let seg = Segmentation::paper(motion.skeleton()).unwrap();
        let graphs = GraphBuilder::new(&motion, &seg).build().unwrap();
        let walk = graphs.behaviours()[0].clone();
        Character::new(Arc::new(graphs), Arc::new(motion), config, &walk).unwrap()
    }

    /// The largest lag of a part behind (or ahead of) the root's part, frames.
    fn lag(c: &Character) -> f32 {
        let root = c.cursors[c.shared.root_part].frame;
        c.cursors.iter().map(|k| (k.frame - root).abs()).fold(0.0, f32::max)
    }

    #[test]
    fn phase_locking_brings_parts_back_in_step_smoothly() {
        let mut c = character(CharacterConfig::default());
        let root = c.shared.root_part;
        let other = (root + 1) % c.cursors.len();
        c.warp(0, 20).unwrap();
        c.cursors[other].frame -= 1.5;
        let (mut last, limit) = (lag(&c), c.config.phase_lock);
        for _ in 0..60 {
            let before = c.cursors[other].frame;
            let root_before = c.cursors[root].frame;
            c.tick(1.0 / 60.0);
            let free = |k: &PartCursor| matches!(k.stage, Stage::Idle | Stage::InTarget);
            if !c.cursors.iter().all(free) || c.cursors[other].clip != c.cursors[root].clip {
                break;
            }
            // The part never plays more than `phase_lock` faster or slower than the root's.
            let (moved, root_moved) = (c.cursors[other].frame - before, c.cursors[root].frame - root_before);
            assert!((moved - root_moved).abs() <= limit + 1e-4, "{moved} vs {root_moved}");
            let now = lag(&c);
            assert!(now <= last + 1e-4, "the lag grew: {last} → {now}");
            last = now;
        }
        assert!(last < 0.05, "lag after a second: {last}");
        // Off: the lag stays.
        let mut c = character(CharacterConfig { phase_lock: 0.0, ..CharacterConfig::default() });
        c.warp(0, 20).unwrap();
        c.cursors[other].frame -= 1.5;
        c.tick(1.0 / 60.0);
        assert!((lag(&c) - 1.5).abs() < 1e-3, "{}", lag(&c));
    }

    #[test]
    fn the_fast_leg_rigs_pose_as_the_reference_ik_does() {
        let mut fast = character(CharacterConfig::default());
        let mut reference = fast.clone();
        let mut shared = (*reference.shared).clone();
        shared.feet = shared.feet.map(Legs::without_rigs);
        reference.shared = Arc::new(shared);
        let behaviours = fast.graphs.behaviours().to_vec();
        for k in 0..600 {
            if k % 90 == 45 {
                let b = &behaviours[(k / 90) % behaviours.len()];
                assert_eq!(fast.request(b).is_ok(), reference.request(b).is_ok());
            }
            fast.tick(1.0 / 60.0);
            reference.tick(1.0 / 60.0);
            for (a, b) in fast.model_transforms().iter().zip(reference.model_transforms()) {
                let d = (Vec3::from(a.translation) - Vec3::from(b.translation)).length();
                assert!(d < 1e-3, "tick {k}: {d}");
            }
        }
    }

    #[test]
    fn foot_locking_switches_off_and_on_without_a_step() {
        let dt = 1.0 / 60.0;
        let mut locked = character(CharacterConfig::default());
        let mut animated = character(CharacterConfig { foot_lock: false, ..CharacterConfig::default() });
        assert!(!animated.set_foot_lock(true), "a character made without foot locking has no contacts");
        assert!(!animated.config().foot_lock);
        let run = animated.graphs.behaviours()[1].clone();
        let ticks = std::cell::Cell::new(0);
        let both = |a: &mut Character, b: &mut Character| {
            if ticks.get() == 30 {
                assert_eq!(a.request(&run).is_ok(), b.request(&run).is_ok());
            }
            ticks.set(ticks.get() + 1);
            a.tick(dt);
            b.tick(dt);
            assert_eq!(a.cursors, b.cursors, "the locks never move the cursors");
        };
        // The largest change of a lock's IK weight in one frame: what a lock that lets go or
        // engages at its own pace may do (the smoothstep's steepest slope, 1.5).
        let release_step = 1.5 / RELEASE_FRAMES + 1e-5;
        let engage_step = 1.5 / LOCK_IN_FRAMES + 1e-5;
        // Until a lock is fully engaged, holding its leg off the animation.
        while !locked.locks.weights().contains(&1.0)
            || locked.model_transforms() == animated.model_transforms()
        {
            both(&mut locked, &mut animated);
            assert!(ticks.get() < 600, "no lock engaged");
        }
        // Off: every lock lets go at the pace of a lift-off.
        let mut last = locked.locks.weights();
        assert!(locked.set_foot_lock(false));
        assert!(!locked.config().foot_lock);
        assert_eq!(locked.locks.weights(), last, "the switch itself changes no weight");
        for _ in 0..=RELEASE_FRAMES as usize + 1 {
            both(&mut locked, &mut animated);
            let now = locked.locks.weights();
            for (a, b) in now.iter().zip(&last) {
                assert!(a <= b && b - a <= release_step, "a lock's weight went {b} → {a}");
            }
            last = now;
        }
        // Let go: the pose is the animation's, bit for bit, and stays so.
        assert!(!locked.locks.working(locked.config.foot_lock));
        for _ in 0..120 {
            assert_eq!(locked.model_transforms(), animated.model_transforms());
            assert_eq!(locked.local_rotations(), animated.local_rotations());
            both(&mut locked, &mut animated);
        }
        // On again: the feet lock at their next touch-down, engaging at its pace.
        assert!(locked.set_foot_lock(true));
        let mut last = locked.locks.weights();
        assert!(last.iter().all(|&w| w == 0.0));
        for _ in 0..120 {
            both(&mut locked, &mut animated);
            let now = locked.locks.weights();
            for (a, b) in now.iter().zip(&last) {
                assert!((a - b).abs() <= engage_step.max(release_step), "a lock's weight went {b} → {a}");
            }
            last = now;
        }
        assert!(locked.locks.working(locked.config.foot_lock));
        assert_ne!(locked.model_transforms(), animated.model_transforms(), "the locks engage again");
    }

    #[test]
    fn seams_change_nothing_while_every_part_plays_the_same_frame() {
        let mut on = character(CharacterConfig::default());
        let mut off = character(CharacterConfig { ground_seams: false, ..CharacterConfig::default() });
        assert!(!on.shared.seams.is_empty());
        for _ in 0..30 {
            on.tick(1.0 / 60.0);
            off.tick(1.0 / 60.0);
        }
        assert_eq!(on.cursors, off.cursors);
        for (a, b) in on.local_rotations().iter().zip(off.local_rotations()) {
            assert!(a.dot(*b).abs() > 1.0 - 1e-6, "{a} vs {b}");
        }
    }

    #[test]
    fn a_seam_keeps_its_own_clips_rotation_over_another_part() {
        let mut c = character(CharacterConfig::default());
        let clips = c.motion.clips().len();
        assert!(clips >= 2);
        let seam = c.shared.seams[0].clone();
        let (p, j) = (seam.part as usize, seam.joint as usize);
        // The seam's part plays another clip than the parts above it.
        let other = (c.cursors[p].clip as usize + 1) % clips;
        c.cursors[p].clip = other as u32;
        c.cursors[p].frame = 10.0;
        c.pose();
        let motion = Arc::clone(&c.motion);
        let clip = &motion.clips()[other];
        let want = seam.at_frame(clip, 10);
        let shown = seam.shown_above(c.local_rotations()) * c.local_rotations()[j];
        assert!(want.dot(shown).abs() > 1.0 - 1e-5, "{want} vs {shown}");
        // Composed from local rotations instead, the joint keeps the clip's local rotation.
        c.config.ground_seams = false;
        c.pose();
        assert!(c.local_rotations()[j].dot(clip.rotations(10)[j]).abs() > 1.0 - 1e-6);
    }
}
