//! Characters ticking at a fixed step, independent of the display rate.
//!
//! [`Sim`] owns its characters (SMG, BPMG and motion matching; one, two or three are shown), advances them in fixed
//! steps of [`STEP_S`] from an accumulator fed by real time × playback speed, keeps a short
//! history so that `,` can step back, and records each character's root trail. What drives a
//! character is a [`Player`]: a graph character ([`runtime`] wraps `bpmg_core::runtime::Character`)
//! or a motion-matching one ([`matching`]); [`drivers`] makes them.

pub mod drivers;
pub mod matching;
pub mod runtime;

use std::collections::VecDeque;
use std::sync::Arc;

use bpmg_core::retarget::{RetargetConfig, RetargetMap, Retargeter};
use bpmg_core::runtime::{Gaits, Steer, SteerScript};
use glam::{Vec2, Vec3};

use crate::steer::SteerCommand;

/// The fixed simulation step (60 Hz, the frame rate graphs are built at).
pub const STEP_S: f32 = 1.0 / 60.0;
/// Steps kept for stepping backwards (10 s).
const HISTORY: usize = 600;
/// Longest catch-up after a stall: more real time than this is dropped, so a slow frame does
/// not make the next one slower still.
const MAX_STEPS_PER_ADVANCE: u32 = 20;
/// Trail: one point every this many steps, at most this many points (45 s: a figure eight of
/// 4 m loops at a walk).
const TRAIL_EVERY: u64 = 3;
const TRAIL_LEN: usize = 900;

/// Which motion graph method drives a character.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// Standard motion graph: the whole body is one part.
    Smg,
    /// Body part motion graphs.
    Bpmg,
    /// Motion matching (no graph; the baseline game engines ship).
    Mm,
}

impl Method {
    /// Short label for the UI.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Method::Smg => "SMG",
            Method::Bpmg => "BPMG",
            Method::Mm => "MM",
        }
    }
}

/// What a part is doing now.
#[derive(Clone, Debug, PartialEq)]
pub enum PartActivity {
    /// Playing its clip.
    Playing,
    /// Waiting on its clip for `frames_left` more frames before its transition starts.
    Waiting {
        /// Frames until the transition starts.
        frames_left: u32,
    },
    /// Inside a transition toward the target behaviour.
    Transition {
        /// Frames left until the synchronisation frame.
        frames_left: u32,
        /// Blending source into target (inside a blend window).
        blending: bool,
    },
}

/// One step of a part's planned route, for the timeline, in frames relative to the request.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    /// What the part plays (clip name).
    pub clip: String,
    /// Start frame relative to the request.
    pub start: u32,
    /// End frame relative to the request (exclusive).
    pub end: u32,
    /// Kind of segment.
    pub kind: SegmentKind,
}

/// Kinds of timeline segment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SegmentKind {
    /// Waiting on the current clip before the first transition.
    Wait,
    /// On the transition path (between the first jump and the synchronisation frame).
    Path,
    /// A blend window (source crossfaded into target).
    Blend,
    /// Playing the target clip after synchronisation.
    Target,
}

/// A part's last plan as the timeline draws it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PartTimeline {
    /// Segments in time order.
    pub segments: Vec<Segment>,
    /// Frame (relative to the request) at which all parts are synchronised in the target clip.
    pub sync_frame: Option<u32>,
}

/// What the UI shows for one part.
#[derive(Clone, Debug, PartialEq)]
pub struct PartView {
    /// Part name (`lower_body`, …, or `whole_body` for SMG).
    pub name: String,
    /// Behaviour the part plays now (index into the motion set's behaviours).
    pub behaviour: usize,
    /// Clip name.
    pub clip: String,
    /// Frame position in the clip.
    pub frame: f32,
    /// Frames of the clip.
    pub clip_frames: u32,
    /// Activity.
    pub activity: PartActivity,
    /// The last request's plan for this part; `None` before any request.
    pub timeline: Option<PartTimeline>,
}

/// The answer to one request.
#[derive(Clone, Debug, PartialEq)]
pub struct RequestOutcome {
    /// Behaviour requested.
    pub behaviour: usize,
    /// Frames from the request until the first part starts its transition.
    pub response_frames: Option<u32>,
    /// Frames from the request until the whole body plays the target (paper eq. 1).
    pub transition_frames: Option<u32>,
    /// Why the request was not served (already in it, unreachable, …).
    pub refused: Option<String>,
}

impl RequestOutcome {
    /// A request for `behaviour` not served, and why.
    #[must_use]
    pub fn refused(behaviour: usize, why: impl Into<String>) -> Self {
        Self { behaviour, response_frames: None, transition_frames: None, refused: Some(why.into()) }
    }

    /// A request for `behaviour` served by a plan: its response and transition time in frames.
    #[must_use]
    pub fn planned(behaviour: usize, response_frames: u32, transition_frames: u32) -> Self {
        Self {
            behaviour,
            response_frames: Some(response_frames),
            transition_frames: Some(transition_frames),
            refused: None,
        }
    }
}

/// What drives one character: a graph character (SMG or BPMG) or a motion-matching one. Both
/// keep their pose in a [`bpmg_core::pose::Pose`], so queries borrow it.
#[derive(Clone, Debug)]
pub enum Player {
    /// SMG (one whole-body part) or BPMG (the paper's four parts).
    Graph(runtime::RuntimeDriver),
    /// Motion matching.
    Matching(matching::MatchingDriver),
}

impl Player {
    /// The method.
    #[must_use]
    pub fn method(&self) -> Method {
        match self {
            Self::Graph(d) => d.method(),
            Self::Matching(_) => Method::Mm,
        }
    }

    /// Requests `behaviour` (index into the motion set's behaviours) now.
    pub fn request(&mut self, behaviour: usize) -> RequestOutcome {
        match self {
            Self::Graph(d) => d.request(behaviour),
            Self::Matching(d) => d.request(behaviour),
        }
    }

    /// Requests `behaviour` for the parts named (part names, or `arms`, `upper`) only: a layer.
    /// Motion matching has no parts to layer and refuses.
    pub fn request_parts(&mut self, behaviour: usize, parts: &[String]) -> RequestOutcome {
        match self {
            Self::Graph(d) => d.request_parts(behaviour, parts),
            Self::Matching(_) => RequestOutcome::refused(
                behaviour,
                format!("{} has no body parts to layer", Method::Mm.label()),
            ),
        }
    }

    /// Steers toward `goal` (world ground velocity, file units per second), held until
    /// changed; `None` stops steering.
    pub fn set_steer(&mut self, goal: Option<Steer>) {
        match self {
            Self::Graph(d) => d.set_steer(goal),
            Self::Matching(d) => d.set_steer(goal),
        }
    }

    /// The steering goal, if the character steers.
    #[must_use]
    pub fn steer(&self) -> Option<Steer> {
        match self {
            Self::Graph(d) => d.steer(),
            Self::Matching(d) => d.steer(),
        }
    }

    /// The root's facing on the ground (radians, [`Steer::heading`]'s convention).
    #[must_use]
    pub fn facing(&self) -> f32 {
        match self {
            Self::Graph(d) => d.facing(),
            Self::Matching(d) => d.facing(),
        }
    }

    /// The gaits a steering goal picks from, with their speeds (file units per second).
    #[must_use]
    pub fn gaits(&self) -> &Gaits {
        match self {
            Self::Graph(d) => d.gaits(),
            Self::Matching(d) => d.gaits(),
        }
    }

    /// The root's ground position (world x, z; file units).
    #[must_use]
    pub fn ground(&self) -> Vec2 {
        let t = self.pose().root_transform().translation;
        Vec2::new(t.x, t.z)
    }

    /// Advances by one fixed step.
    pub fn tick(&mut self, dt_s: f32) {
        match self {
            Self::Graph(d) => d.tick(dt_s),
            Self::Matching(d) => d.tick(dt_s),
        }
    }

    /// The pose after the last tick (its model transforms are in world space, file units).
    #[must_use]
    pub fn pose(&self) -> &bpmg_core::pose::Pose {
        match self {
            Self::Graph(d) => d.pose(),
            Self::Matching(d) => d.pose(),
        }
    }

    /// The behaviour the whole body plays (or is heading for).
    #[must_use]
    pub fn behaviour(&self) -> usize {
        match self {
            Self::Graph(d) => d.behaviour(),
            Self::Matching(d) => d.behaviour(),
        }
    }

    /// Per-part state for the panels.
    #[must_use]
    pub fn parts(&self) -> Vec<PartView> {
        match self {
            Self::Graph(d) => d.parts(),
            Self::Matching(d) => d.parts(),
        }
    }

    /// Switches how later jumps are blended (a blend under way ends at once). Motion matching
    /// always inertializes its jumps: nothing to switch.
    pub fn set_blend(&mut self, blend: bpmg_core::runtime::BlendMode) {
        if let Self::Graph(d) = self {
            d.set_blend(blend);
        }
    }

    /// Switches foot locking on or off (locks let go, or engage at the next touch-down).
    pub fn set_foot_lock(&mut self, on: bool) {
        match self {
            Self::Graph(d) => d.set_foot_lock(on),
            Self::Matching(d) => d.set_foot_lock(on),
        }
    }
}

/// One character in the scene.
#[derive(Clone, Debug)]
pub struct Actor {
    /// What drives it.
    pub player: Player,
    /// Root positions (file units), oldest first.
    pub trail: VecDeque<Vec3>,
    /// The last request's outcome.
    pub last_outcome: Option<RequestOutcome>,
    /// A steering script or path it plays (`--steer`, `--path`), if any.
    pub script: Option<SteerScript>,
    /// Its pose on the user's character (`--character`), retargeted after every step; part of
    /// the actor so that stepping back and resetting restore the feet's history with the pose.
    pub retarget: Option<Retargeter>,
}

/// The simulation: fixed-step characters plus playback control.
#[derive(Debug)]
pub struct Sim {
    actors: Vec<Actor>,
    initial: Vec<Actor>,
    history: VecDeque<(u64, Vec<Actor>)>,
    accumulator_s: f32,
    step: u64,
    root_joint: usize,
}

impl Sim {
    /// A simulation of `drivers` (one per character), all starting now.
    #[must_use]
    pub fn new(players: Vec<Player>, root_joint: usize) -> Self {
        let actors: Vec<Actor> = players
            .into_iter()
            .map(|player| Actor {
                player,
                trail: VecDeque::new(),
                last_outcome: None,
                script: None,
                retarget: None,
            })
            .collect();
        let mut sim = Self {
            initial: actors.clone(),
            actors,
            history: VecDeque::new(),
            accumulator_s: 0.0,
            step: 0,
            root_joint,
        };
        sim.record_trail();
        sim
    }

    /// The characters.
    #[must_use]
    pub fn actors(&self) -> &[Actor] {
        &self.actors
    }

    /// Steps taken since the start (or the last reset).
    #[must_use]
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Simulated time in seconds.
    #[must_use]
    pub fn time_s(&self) -> f64 {
        self.step as f64 * f64::from(STEP_S)
    }

    /// Feeds `real_dt_s × speed` seconds into the accumulator and returns how many whole steps
    /// it now holds (and removes them); the caller takes them with [`step_forward`], so that it
    /// can fire scheduled requests between steps.
    ///
    /// [`step_forward`]: Self::step_forward
    pub fn steps_due(&mut self, real_dt_s: f32, speed: f32) -> u32 {
        let dt = real_dt_s * speed;
        if !(dt.is_finite() && dt > 0.0) {
            return 0;
        }
        self.accumulator_s += dt;
        let mut steps = 0;
        while self.accumulator_s >= STEP_S && steps < MAX_STEPS_PER_ADVANCE {
            self.accumulator_s -= STEP_S;
            steps += 1;
        }
        if steps == MAX_STEPS_PER_ADVANCE {
            self.accumulator_s = self.accumulator_s.min(STEP_S);
        }
        steps
    }

    /// Advances exactly one step.
    pub fn step_forward(&mut self) {
        self.history.push_back((self.step, self.actors.clone()));
        if self.history.len() > HISTORY {
            self.history.pop_front();
        }
        let t = self.time_s() as f32;
        for actor in &mut self.actors {
            if let Some(script) = &mut actor.script
                && let Some(goal) = script.goal(t, actor.player.ground(), actor.player.facing())
            {
                actor.player.set_steer(Some(goal));
            }
            actor.player.tick(STEP_S);
            if let Some(r) = &mut actor.retarget {
                r.apply(actor.player.pose().model_transforms(), STEP_S);
            }
        }
        self.step += 1;
        if self.step.is_multiple_of(TRAIL_EVERY) {
            self.record_trail();
        }
    }

    /// Goes back one step if the history holds it. Returns whether it did.
    pub fn step_back(&mut self) -> bool {
        match self.history.pop_back() {
            Some((step, actors)) => {
                self.step = step;
                self.actors = actors;
                self.accumulator_s = 0.0;
                for actor in &mut self.actors {
                    actor.trail.pop_back();
                }
                true
            }
            None => false,
        }
    }

    /// Sends the same request to every character at the same instant.
    pub fn request(&mut self, behaviour: usize) {
        for actor in &mut self.actors {
            actor.last_outcome = Some(actor.player.request(behaviour));
        }
    }

    /// Sends the same request for the parts named (a layer) to every character at once.
    pub fn request_parts(&mut self, behaviour: usize, parts: &[String]) {
        for actor in &mut self.actors {
            actor.last_outcome = Some(actor.player.request_parts(behaviour, parts));
        }
    }

    /// Gives every character the goal of `command` (each its own, for a goal relative to its
    /// facing).
    pub fn steer(&mut self, command: SteerCommand) {
        for actor in &mut self.actors {
            let goal = command.goal(actor.player.facing());
            actor.player.set_steer(Some(goal));
        }
    }

    /// Makes every character play `script` from the start (its own copy, laid down where it
    /// stands; kept through a reset).
    pub fn set_script(&mut self, script: &SteerScript) {
        for actor in self.actors.iter_mut().chain(self.initial.iter_mut()) {
            actor.script = Some(script.clone());
        }
    }

    /// Retargets every character onto `map`'s target from now on (and after a reset), each
    /// with a retargeter of its own, posed at once; `None` stops retargeting.
    pub fn set_retarget(&mut self, map: Option<&Arc<RetargetMap>>) {
        for actor in self.actors.iter_mut().chain(self.initial.iter_mut()) {
            actor.retarget = map.map(|m| {
                let mut r = Retargeter::new(Arc::clone(m), RetargetConfig::default());
                r.apply(actor.player.pose().model_transforms(), 0.0);
                r
            });
        }
        // Earlier states have no retargeted pose to go back to.
        self.history.clear();
    }

    /// The character whose gaits stand for all (they play the same data): the BPMG one, else
    /// the first.
    #[must_use]
    pub fn reference(&self) -> Option<&Actor> {
        self.actors.iter().find(|a| a.player.method() == Method::Bpmg).or_else(|| self.actors.first())
    }

    /// The gaits' speeds (file units per second), slowest first, of the
    /// [`reference`](Self::reference) character.
    #[must_use]
    pub fn gait_speeds(&self) -> Vec<f32> {
        self.reference().map(|a| a.player.gaits().all().iter().map(|g| g.1).collect()).unwrap_or_default()
    }

    /// Switches every character (and the state a reset returns to) to `blend`.
    pub fn set_blend(&mut self, blend: bpmg_core::runtime::BlendMode) {
        for actor in self.actors.iter_mut().chain(self.initial.iter_mut()) {
            actor.player.set_blend(blend);
        }
    }

    /// Switches foot locking on or off for every character, now and after a reset.
    pub fn set_foot_lock(&mut self, on: bool) {
        for actor in self.actors.iter_mut().chain(self.initial.iter_mut()) {
            actor.player.set_foot_lock(on);
        }
    }

    /// Back to the state at construction.
    pub fn reset(&mut self) {
        self.actors = self.initial.clone();
        self.history.clear();
        self.accumulator_s = 0.0;
        self.step = 0;
    }

    fn record_trail(&mut self) {
        let root = self.root_joint;
        for actor in &mut self.actors {
            let Some(m) = actor.player.pose().model_transforms().get(root) else { continue };
            let p = Vec3::from(m.translation);
            actor.trail.push_back(p);
            if actor.trail.len() > TRAIL_LEN {
                actor.trail.pop_front();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sim() -> Sim {
        let data =
            crate::data::Data { dir: "(demo)".into(), set: crate::demo::motion_set(), warnings: Vec::new() };
        let d = drivers::Drivers::build(Arc::new(data), 0.1, &|_, _| {}).unwrap();
        Sim::new(d.make_all(), 0)
    }

    #[test]
    fn steps_do_not_depend_on_display_rate() {
        // One simulated second at 30, 60, 144 and 240 Hz display rates: the same 60 steps and
        // the same pose.
        let mut poses = Vec::new();
        for hz in [30.0f32, 60.0, 144.0, 240.0] {
            let mut s = sim();
            let frames = hz as usize;
            let mut taken = 0;
            for _ in 0..frames {
                for _ in 0..s.steps_due(1.0 / hz, 1.0) {
                    s.step_forward();
                    taken += 1;
                }
            }
            assert!((59..=60).contains(&taken), "{hz} Hz took {taken} steps");
            while s.step_count() < 60 {
                s.step_forward();
            }
            poses.push(Vec3::from(s.actors()[0].player.pose().model_transforms()[0].translation));
        }
        for p in &poses {
            assert!((*p - poses[0]).length() < 1e-4, "{poses:?}");
        }
    }

    #[test]
    fn step_back_restores_and_reset_rewinds() {
        let mut s = sim();
        for _ in 0..10 {
            s.step_forward();
        }
        let at10 = Vec3::from(s.actors()[1].player.pose().model_transforms()[3].translation);
        s.step_forward();
        assert!(s.step_back());
        assert_eq!(s.step_count(), 10);
        let again = Vec3::from(s.actors()[1].player.pose().model_transforms()[3].translation);
        assert!((at10 - again).length() < 1e-6);
        s.request(1);
        assert!(s.actors().iter().all(|a| a.last_outcome.is_some()));
        s.reset();
        assert_eq!(s.step_count(), 0);
        assert!(s.actors().iter().all(|a| a.last_outcome.is_none()));
        // A stalled display does not make the simulation run away.
        assert!(s.steps_due(10.0, 1.0) <= MAX_STEPS_PER_ADVANCE);
    }

    #[test]
    fn foot_locking_switches_for_every_character_and_stays_switched_after_a_reset() {
        let run = |s: &mut Sim| {
            for _ in 0..90 {
                s.step_forward();
            }
            s.actors().iter().map(|a| a.player.pose().model_transforms().to_vec()).collect::<Vec<_>>()
        };
        let (mut on, mut off) = (sim(), sim());
        off.set_foot_lock(false);
        let (locked, free) = (run(&mut on), run(&mut off));
        assert_eq!(locked.len(), free.len());
        for (k, (a, b)) in locked.iter().zip(&free).enumerate() {
            assert_ne!(a, b, "character {k}: its feet locked either way");
        }
        off.reset();
        assert_eq!(run(&mut off), free, "a reset keeps foot locking off");
    }
}
