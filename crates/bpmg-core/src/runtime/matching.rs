//! The motion-matching player: a [`MatchingCharacter`] plays one clip at a time and, every
//! [`MatchingConfig::search_interval_s`] and at once on a request, searches the feature
//! [`Database`] for the frame nearest to its current pose and desired trajectory, restricted to
//! the requested behaviour; it jumps there when that frame is not the one playing (nor within
//! [`MatchingConfig::ignore_surrounding_frames`] of it). Jumps are blended by the same
//! inertialization as the graph characters' (the spring of [`super::inertia`], whole body),
//! root motion is carried by the same ground alignment, and planted feet are locked by the same
//! foot locks. It has the [`super::Character`] API's shape: [`request`](MatchingCharacter::request),
//! [`tick`](MatchingCharacter::tick) with [`Event`]s, the same [`Pose`] ([`pose`](MatchingCharacter::pose)),
//! and allocates nothing per tick.
//!
//! # The desired trajectory
//!
//! As a game drives it from a stick: the character keeps its current facing and wants to move
//! at the requested behaviour's median ground speed ([`Database::median_speed`]), reached by a
//! critically damped spring on the speed (half-life [`MatchingConfig::velocity_halflife_s`],
//! Holden's simulation spring). The query's trajectory samples are where that spring carries
//! the body along the data's forward direction ([`Database::forward`]) 20, 40 and 60 frames
//! ahead, facing as it faces now.

use std::sync::Arc;

use glam::{Quat, Vec3};

use super::Event;
use super::cursor::PartCursor;
use super::footlock::{FootLocks, Legs};
use super::inertia::{Inertia, PartClock, Step, carry_joint, carry_translation, damping};
use super::steps::{Body, sample_joints};
use super::{MAX_TICK_S, RequestError};
use crate::matching::{DIMS, Database, Exclude, Trajectory};
use crate::motion::MotionSet;
use crate::pose::sample::Bracket;
use crate::pose::{Ground, Pose, parent_table};

/// Runtime parameters of a [`MatchingCharacter`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct MatchingConfig {
    /// Seconds between two searches (default 0.1, Holden's; 6 frames at 60 fps). A request
    /// searches at once whatever the interval. Positive.
    pub search_interval_s: f32,
    /// A search does not jump to the frame playing nor to frames of its clip closer than this
    /// (default 20, Holden's `ignore_surrounding`): such a jump would change nothing.
    pub ignore_surrounding_frames: u32,
    /// Half-life of the desired-speed spring, seconds (default 0.27, Holden's
    /// `simulation_velocity_halflife`). Positive.
    pub velocity_halflife_s: f32,
    /// Half-life of the inertialization spring, seconds (default 0.1, as the graph
    /// characters'). Positive.
    pub halflife_s: f32,
    /// Whether planted feet stay where they were planted (default true), as in
    /// [`super::CharacterConfig::foot_lock`].
    pub foot_lock: bool,
}

impl Default for MatchingConfig {
    fn default() -> Self {
        Self {
            search_interval_s: 0.1,
            ignore_surrounding_frames: 20,
            velocity_halflife_s: 0.27,
            halflife_s: 0.1,
            foot_lock: true,
        }
    }
}

/// A matching character that cannot be made or moved as asked.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MatchingCharacterError {
    /// The database was not built from this motion set.
    #[error("the feature database does not belong to the motion set: {what}")]
    Mismatch {
        /// What differs.
        what: String,
    },
    /// No behaviour has this name.
    #[error("unknown behaviour `{name}`; known behaviours: {}", known.join(", "))]
    UnknownBehaviour {
        /// The name given.
        name: String,
        /// The behaviours of the database.
        known: Vec<String>,
    },
    /// A parameter is out of range.
    #[error("invalid motion-matching configuration: {what}")]
    BadConfig {
        /// What is wrong.
        what: String,
    },
    /// [`MatchingCharacter::warp`] to a frame that does not exist.
    #[error("clip {clip} has no frame {frame}")]
    NoFrame {
        /// The clip index.
        clip: usize,
        /// The frame.
        frame: u32,
    },
}

/// What a request found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MatchSummary {
    /// Target behaviour index.
    pub behaviour: usize,
    /// Whether the request's search jumped (into a frame of the target behaviour).
    pub jumped: bool,
    /// The clip playing after the search.
    pub clip: usize,
    /// The frame playing after the search.
    pub frame: u32,
}

/// Tables shared by every clone.
#[derive(Debug)]
struct Shared {
    parents: Vec<u32>,
    feet: Option<Legs>,
    /// Steering's tables (headings, coming turns, gaits), made on first use.
    steering: std::sync::OnceLock<Arc<super::steer::SteerTables>>,
}

/// The request being answered.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Pending {
    /// Frames of time since the request.
    elapsed: f32,
    /// Frames from the request to the first jump into the target behaviour.
    response: Option<f32>,
}

/// The blend of the jump that brought the body into the requested behaviour: its offsets and
/// their velocities at the jump. The spring is linear, so its own decay can be followed in
/// closed form whatever later jumps add.
#[derive(Clone, Debug, PartialEq)]
struct ArrivalBlend {
    x0: Vec<Vec3>,
    v0: Vec<Vec3>,
    /// Σ |x0|.
    size: f32,
}

/// A character driven by motion matching. Caller-owned; `Send + Sync`; cloning shares the
/// database and the motion and copies the character's state.
#[derive(Clone, Debug)]
pub struct MatchingCharacter {
    db: Arc<Database>,
    motion: Arc<MotionSet>,
    shared: Arc<Shared>,
    config: MatchingConfig,
    fps: f32,
    /// The clip and continuous frame playing (`cursor[0]`, the one cursor foot locking reads).
    cursor: [PartCursor; 1],
    ground: Ground,
    /// The requested behaviour: searches are restricted to its frames.
    behaviour: usize,
    /// Desired ground speed (file units/s) and its rate of change: the spring's state.
    speed: f32,
    speed_rate: f32,
    /// Seconds until the next search.
    timer_s: f32,
    pending: Option<Pending>,
    /// An arrival to report in the next tick's events (a request's search jumped between ticks).
    unreported: bool,
    /// Σ |rotation offset| over the joints at the last jump (the blend's initial offset).
    jump_offset: f32,
    jumps: u64,
    arrival: ArrivalBlend,
    query: [f32; DIMS],
    inertia: Inertia,
    locks: FootLocks,
    pose: Pose,
    events: Vec<Event>,
    /// The steering goal and its state, when steering ([`MatchingCharacter::set_steer`]).
    steer: Option<Box<super::steer::Steering>>,
    steer_config: super::SteerConfig,
}

const _: () = {
    const fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<MatchingCharacter>();
};

fn check_config(config: &MatchingConfig) -> Result<(), MatchingCharacterError> {
    let positive = |x: f32| x.is_finite() && x > 0.0;
    let bad = |what: &str| Err(MatchingCharacterError::BadConfig { what: what.to_owned() });
    if !positive(config.search_interval_s) {
        return bad("search_interval_s must be a positive number of seconds");
    }
    if !positive(config.velocity_halflife_s) {
        return bad("velocity_halflife_s must be a positive number of seconds");
    }
    if !positive(config.halflife_s) {
        return bad("halflife_s must be a positive number of seconds");
    }
    Ok(())
}

/// Checks that `db` was built from `motion` (clips, frames, behaviours, frame rate).
fn check_match(db: &Database, motion: &MotionSet) -> Result<(), MatchingCharacterError> {
    let bad = |what: String| Err(MatchingCharacterError::Mismatch { what });
    if db.clip_count() != motion.clips().len() {
        return bad(format!(
            "{} clips in the database, {} in the motion set",
            db.clip_count(),
            motion.clips().len()
        ));
    }
    for (c, clip) in motion.clips().iter().enumerate() {
        if db.clip_frames(c) as usize != clip.frames() {
            return bad(format!(
                "clip `{}` has {} frames in the motion set, {} in the database",
                clip.name,
                clip.frames(),
                db.clip_frames(c)
            ));
        }
        if (clip.fps() - db.fps()).abs() > 1e-3 * db.fps() {
            return bad(format!(
                "clip `{}` is at {} fps, the database at {}",
                clip.name,
                clip.fps(),
                db.fps()
            ));
        }
    }
    if db.behaviours() != motion.behaviours() {
        return bad("the behaviours differ".into());
    }
    if db.foot_joints().iter().any(|&j| j >= motion.skeleton().len()) {
        return bad("the skeleton differs".into());
    }
    Ok(())
}

impl MatchingCharacter {
    /// A character playing `start_behaviour` from the first frame of its longest clip.
    /// `motion` must be the set `db` was built from.
    ///
    /// # Errors
    /// [`MatchingCharacterError`] for a database of other data, an unknown behaviour or a bad
    /// configuration.
    pub fn new(
        db: Arc<Database>,
        motion: Arc<MotionSet>,
        config: MatchingConfig,
        start_behaviour: &str,
    ) -> Result<Self, MatchingCharacterError> {
        check_match(&db, &motion)?;
        check_config(&config)?;
        let behaviour =
            db.behaviour_index(start_behaviour).ok_or_else(|| MatchingCharacterError::UnknownBehaviour {
                name: start_behaviour.to_owned(),
                known: db.behaviours().to_vec(),
            })?;
        let skeleton = motion.skeleton();
        let parents = parent_table(skeleton);
        let whole = crate::parts::Segmentation::whole_body(skeleton);
        let feet = config.foot_lock.then(|| Legs::find(&motion, &whole)).flatten();
        let legs = feet.as_ref().map_or(0, Legs::len);
        let start = (0..db.clip_count())
            .filter(|&c| db.clip_behaviour(c) == behaviour)
            .max_by_key(|&c| (db.clip_candidates(c), std::cmp::Reverse(c)))
            .unwrap_or(0);
        let n = skeleton.len();
        let mut ch = Self {
            fps: db.fps(),
            cursor: [PartCursor::new(start as u32, 0.0)],
            ground: Ground::IDENTITY,
            behaviour,
            speed: db.speed(start, 0),
            speed_rate: 0.0,
            timer_s: config.search_interval_s,
            pending: None,
            unreported: false,
            jump_offset: 0.0,
            jumps: 0,
            arrival: ArrivalBlend { x0: vec![Vec3::ZERO; n], v0: vec![Vec3::ZERO; n], size: 0.0 },
            query: [0.0; DIMS],
            inertia: Inertia::new(n, 1, config.halflife_s),
            locks: FootLocks::new(legs),
            pose: Pose::rest(skeleton),
            events: Vec::with_capacity(8),
            shared: Arc::new(Shared { parents, feet, steering: std::sync::OnceLock::new() }),
            steer: None,
            steer_config: super::SteerConfig::default(),
            db,
            motion,
            config,
        };
        ch.update_pose();
        Ok(ch)
    }

    /// Moves the character to frame `frame` of clip `clip` (its behaviour becomes the clip's;
    /// any request and blend ends; the desired speed becomes the clip's there), e.g. to spread a
    /// crowd or to evaluate a request from a given frame. The world placement is kept.
    ///
    /// # Errors
    /// [`MatchingCharacterError::NoFrame`] when the clip or frame does not exist.
    pub fn warp(&mut self, clip: usize, frame: u32) -> Result<(), MatchingCharacterError> {
        if frame >= self.db.clip_frames(clip) {
            return Err(MatchingCharacterError::NoFrame { clip, frame });
        }
        self.cursor[0] = PartCursor::new(clip as u32, frame as f32);
        self.behaviour = self.db.clip_behaviour(clip);
        self.speed = self.db.speed(clip, frame);
        self.speed_rate = 0.0;
        self.timer_s = self.config.search_interval_s;
        self.pending = None;
        self.unreported = false;
        self.jump_offset = 0.0;
        self.inertia.clear();
        self.locks.clear();
        self.update_pose();
        Ok(())
    }

    /// Asks for behaviour `behaviour`: from now on searches are restricted to its frames and the
    /// desired speed moves to its median; a search runs at once (and jumps into the behaviour
    /// unless the frame playing is already its best). On an error nothing changes.
    ///
    /// # Errors
    /// [`RequestError::UnknownBehaviour`] for a name the database does not have.
    ///
    /// While steering, a request wins over the goal's gait until the next goal.
    pub fn request(&mut self, behaviour: &str) -> Result<MatchSummary, RequestError> {
        let target = self.db.behaviour_index(behaviour).ok_or_else(|| RequestError::UnknownBehaviour {
            name: behaviour.to_owned(),
            known: self.db.behaviours().to_vec(),
        })?;
        if let Some(s) = self.steer.as_deref_mut() {
            s.gait_paused = true;
        }
        Ok(self.request_index(target))
    }

    /// [`request`](Self::request) of behaviour `target` (an index of the database's).
    fn request_index(&mut self, target: usize) -> MatchSummary {
        self.behaviour = target;
        self.pending = Some(Pending { elapsed: 0.0, response: None });
        self.arrival.size = 0.0;
        let jumped = self.search();
        if jumped {
            self.update_pose();
        } else if self.playing_behaviour() == target
            && let Some(p) = &mut self.pending
        {
            // Already playing the behaviour, at its best frame: nothing to wait for.
            p.response = Some(0.0);
        }
        let c = self.cursor[0];
        MatchSummary { behaviour: target, jumped, clip: c.clip as usize, frame: c.frame as u32 }
    }

    /// Advances the character by `dt_s` seconds and returns this tick's events: when a jump
    /// lands in the requested behaviour for the first time since the request,
    /// [`Event::PartStarted`] and [`Event::PartFinished`] of part 0 (the whole body) and
    /// [`Event::Arrived`]. Any `dt_s ≥ 0` works; a negative or non-finite one is taken as 0, one
    /// above [`MAX_TICK_S`] as that, with a warning. Never allocates.
    pub fn tick(&mut self, dt_s: f32) -> &[Event] {
        self.events.clear();
        let dt = if !(dt_s.is_finite() && dt_s >= 0.0) {
            tracing::warn!(dt_s, "MatchingCharacter::tick: dt must be a finite number ≥ 0; treated as 0");
            0.0
        } else if dt_s > MAX_TICK_S {
            tracing::warn!(
                dt_s,
                "MatchingCharacter::tick: dt above {MAX_TICK_S} s; treated as {MAX_TICK_S} s"
            );
            MAX_TICK_S
        } else {
            dt_s
        };
        if self.unreported {
            self.announce();
        }
        if self.steer.is_some() {
            self.steer_gait(dt);
        }
        self.locks.advance(dt * self.fps);
        let mut left = dt * self.fps;
        loop {
            let end = self.db.clip_candidates(self.cursor[0].clip as usize) as f32;
            if self.timer_s <= 1e-6 || self.cursor[0].frame >= end - 1e-4 {
                self.search();
            }
            if left <= 1e-6 {
                break;
            }
            let c = self.cursor[0];
            let end = self.db.clip_candidates(c.clip as usize) as f32;
            let until_search = (self.timer_s * self.fps).max(1e-4);
            let step = if c.frame < end - 1e-4 {
                left.min(until_search).min(end - c.frame)
            } else {
                // At the end of the candidates and no jump found (every candidate excluded):
                // hold the frame until the next search.
                let step = left.min(until_search);
                self.pass(step, false);
                left -= step;
                continue;
            };
            self.pass(step, true);
            left -= step;
        }
        if self.unreported {
            self.announce();
        }
        if self.steer.is_some() {
            self.steer_correct(dt);
        }
        self.update_pose();
        &self.events
    }

    /// Lets `frames` frames of time pass, moving the cursor when `moving`.
    fn pass(&mut self, frames: f32, moving: bool) {
        let dt = frames / self.fps;
        if moving {
            let c = &mut self.cursor[0];
            let last = (self.db.clip_frames(c.clip as usize).max(1) - 1) as f32;
            c.frame = (c.frame + frames).min(last);
        }
        self.inertia.advance(0, dt);
        self.timer_s -= dt;
        if let Some(p) = &mut self.pending {
            p.elapsed += frames;
        }
        // The desired-speed spring (exact step).
        let goal = self.goal_speed();
        let y = damping(self.config.velocity_halflife_s);
        let j0 = self.speed - goal;
        let j1 = self.speed_rate + j0 * y;
        let e = (-y * dt).exp();
        self.speed = goal + e * (j0 + j1 * dt);
        self.speed_rate = e * (self.speed_rate - j1 * y * dt);
    }

    fn announce(&mut self) {
        self.unreported = false;
        self.events.push(Event::PartStarted { part: 0 });
        self.events.push(Event::PartFinished { part: 0 });
        self.events.push(Event::Arrived { behaviour: self.behaviour as u16 });
    }

    /// The desired trajectory now, in the ground frame of the frame playing.
    #[must_use]
    pub fn desired_trajectory(&self) -> Trajectory {
        if let Some(t) = self.steered_trajectory() {
            return t;
        }
        let goal = self.db.median_speed(self.behaviour);
        let y = damping(self.config.velocity_halflife_s);
        let j0 = self.speed - goal;
        let j1 = self.speed_rate + j0 * y;
        let fwd = self.db.forward();
        let mut t = Trajectory::default();
        for (k, &h) in self.db.config().trajectory_frames.iter().enumerate() {
            let s = h as f32 / self.fps;
            let e = (-y * s).exp();
            let dist = goal * s + j0 * (1.0 - e) / y + j1 * (1.0 - e * (1.0 + y * s)) / (y * y);
            t.positions[k] = [fwd[0] * dist, fwd[1] * dist];
            t.directions[k] = [0.0, 1.0];
        }
        t
    }

    /// Searches from where the character is and jumps if the search says so; the next search is
    /// an interval away. Returns whether it jumped.
    fn search(&mut self) -> bool {
        self.timer_s = self.config.search_interval_s;
        let c = self.cursor[0];
        let (clip, frame) = (c.clip as usize, c.frame as u32);
        let trajectory = self.desired_trajectory();
        let mut query = self.query;
        self.db.query_into(clip, frame, &trajectory, &mut query);
        self.query = query;
        let here = self.db.clip_behaviour(clip) == self.behaviour && frame < self.db.clip_candidates(clip);
        let stay = if here { self.db.cost(&self.query, clip, frame) } else { f32::INFINITY };
        let exclude = Exclude { clip, frame, radius: self.config.ignore_surrounding_frames };
        let mut found = self.db.search(&self.query, self.behaviour, Some(exclude), stay);
        if found.is_none() && !here {
            // Every candidate of the behaviour is near the frame playing, which is no candidate.
            found = self.db.search(&self.query, self.behaviour, None, f32::INFINITY);
        }
        match found {
            Some(m) if !(m.clip == clip && m.frame as f32 == c.frame) => {
                self.jump(m.clip, m.frame);
                true
            }
            _ => false,
        }
    }

    /// Jumps to frame `frame` of `clip`, folding what was shown into the inertialization
    /// offsets and re-aligning the ground (as the graph characters' jumps do).
    fn jump(&mut self, clip: usize, frame: u32) {
        // Borrowed, not cloned (see `Character::inertialize_jump`).
        let motion = &*self.motion;
        let clips = motion.clips();
        let root = motion.skeleton().root();
        let c = self.cursor[0];
        let (src, dst) = (&clips[c.clip as usize], &clips[clip]);
        let old_ground = self.ground;
        let from = Ground::of_clip(src, root, c.frame);
        let to = Ground::of_clip(dst, root, frame as f32);
        self.ground = self.ground.then(&from).then(&to.inverse());
        let dt = 1.0 / self.fps;
        let (s1, s0) = (c.frame, (c.frame - 1.0).max(0.0));
        let has_sv = s1 > s0;
        let d0 = frame as usize;
        let d1 = (d0 + 1).min(dst.frames() - 1);
        let (fs0, fs1) = (Bracket::of(src, s0).frames(src), Bracket::of(src, s1).frames(src));
        let turn = Quat::from_rotation_y(old_ground.yaw - self.ground.yaw);
        let (src_dt, dst_dt) = (has_sv.then_some(dt * (s1 - s0)), (d1 > d0).then_some(dt));
        let mut size = 0.0f32;
        for j in 0..self.pose.len() {
            let (x, v) = self.inertia.rotation(0, j);
            let from = Step { from: fs0.rotation(j), to: fs1.rotation(j), dt_s: src_dt };
            let into = Step { from: dst.rotations(d0)[j], to: dst.rotations(d1)[j], dt_s: dst_dt };
            let (x0, v0) = carry_joint(x, v, from, into, (j == root).then_some(turn));
            self.inertia.rot_x0[j] = x0;
            self.inertia.rot_v0[j] = v0;
            size += x0.length();
        }
        let (x, v) = self.inertia.translation(0);
        let from =
            Step { from: src.sample_root_translation(s0), to: src.sample_root_translation(s1), dt_s: src_dt };
        let into = Step { from: dst.root_translation(d0), to: dst.root_translation(d1), dt_s: dst_dt };
        (self.inertia.pos_x0, self.inertia.pos_v0) =
            carry_translation(x, v, from, into, old_ground, self.ground);
        self.inertia.clocks[0] = PartClock { elapsed_s: 0.0, active: true };
        self.jump_offset = size;
        self.jumps += 1;
        self.cursor[0] = PartCursor::new(clip as u32, frame as f32);
        if let Some(p) = &mut self.pending
            && p.response.is_none()
            && self.db.clip_behaviour(clip) == self.behaviour
        {
            p.response = Some(p.elapsed);
            self.unreported = true;
            self.arrival.x0.copy_from_slice(&self.inertia.rot_x0);
            self.arrival.v0.copy_from_slice(&self.inertia.rot_v0);
            self.arrival.size = size;
        }
    }

    /// Samples the clip playing, adds the offsets, runs forward kinematics and the foot locks.
    fn update_pose(&mut self) {
        let motion = &*self.motion;
        let c = self.cursor[0];
        let clip = &motion.clips()[c.clip as usize];
        let root = motion.skeleton().root();
        let frames = Bracket::of(clip, c.frame).frames(clip);
        let offset =
            self.inertia.part_decay(0).map(|d| (d, &self.inertia.rot_x0[..], &self.inertia.rot_v0[..]));
        sample_joints(&frames, 0..self.pose.len(), offset, &mut self.pose.local_rotations);
        self.pose.local_translations[root] =
            clip.sample_root_translation(c.frame) + self.inertia.translation(0).0;
        let shared = &*self.shared;
        let body = Body {
            skeleton: motion.skeleton(),
            parents: &shared.parents,
            legs: shared.feet.as_ref(),
            foot_lock: self.config.foot_lock,
            ground: self.ground,
        };
        body.pose(&mut self.locks, &self.cursor, &mut self.pose);
    }

    /// How much of the last jump's blend is left: the summed size of the joints' rotation
    /// offsets now over their size at the jump (1 just after a jump, falling to 0; 0 when no
    /// blend runs).
    #[must_use]
    pub fn blend_remaining(&self) -> f32 {
        let Some(d) = self.inertia.part_decay(0) else { return 0.0 };
        if self.jump_offset <= 0.0 {
            return 0.0;
        }
        let now: f32 = (0..self.pose.len())
            .map(|j| d.offset(self.inertia.rot_x0[j], self.inertia.rot_v0[j]).length())
            .sum();
        now / self.jump_offset
    }

    /// How much is left of the blend of the jump that brought the body into the requested
    /// behaviour (the request's transition): its summed rotation offsets now, decaying on their
    /// own whatever later jumps add, over their size at that jump. `None` before that jump;
    /// 0 when the jump needed no blend (or the request found the body already there).
    #[must_use]
    pub fn transition_blend_remaining(&self) -> Option<f32> {
        let p = self.pending?;
        let since = (p.elapsed - p.response?) / self.fps;
        if self.arrival.size <= 0.0 {
            return Some(0.0);
        }
        let d = super::inertia::Decay::at(self.inertia.y, since.max(0.0));
        let now: f32 =
            self.arrival.x0.iter().zip(&self.arrival.v0).map(|(&x, &v)| d.offset(x, v).length()).sum();
        Some(now / self.arrival.size)
    }

    /// Frames from the last request to its first jump into the requested behaviour (`None`
    /// before that jump, or without a request since the last warp).
    #[must_use]
    pub fn response(&self) -> Option<f32> {
        self.pending.and_then(|p| p.response)
    }

    /// Frames of time since the last request (`None` without one).
    #[must_use]
    pub fn since_request(&self) -> Option<f32> {
        self.pending.map(|p| p.elapsed)
    }

    /// Jumps taken since the character was made.
    #[must_use]
    pub fn jumps(&self) -> u64 {
        self.jumps
    }

    /// The clip playing.
    #[must_use]
    pub fn clip(&self) -> usize {
        self.cursor[0].clip as usize
    }

    /// The continuous frame playing.
    #[must_use]
    pub fn frame(&self) -> f32 {
        self.cursor[0].frame
    }

    /// The requested behaviour (searches are restricted to it).
    #[must_use]
    pub fn behaviour(&self) -> &str {
        &self.db.behaviours()[self.behaviour]
    }

    /// Index of [`behaviour`](Self::behaviour).
    #[must_use]
    pub fn behaviour_index(&self) -> usize {
        self.behaviour
    }

    /// The behaviour of the clip playing.
    #[must_use]
    pub fn playing_behaviour(&self) -> usize {
        self.db.clip_behaviour(self.clip())
    }

    /// The pose after the last tick (the same [`Pose`] a [`super::Character`] shows).
    #[must_use]
    pub fn pose(&self) -> &Pose {
        &self.pose
    }

    /// The events of the last tick.
    #[must_use]
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// The feature database.
    #[must_use]
    pub fn database(&self) -> &Arc<Database> {
        &self.db
    }

    /// The motion set.
    #[must_use]
    pub fn motion(&self) -> &Arc<MotionSet> {
        &self.motion
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &MatchingConfig {
        &self.config
    }

    /// Switches foot locking on or off while the character plays, as
    /// [`Character::set_foot_lock`](super::Character::set_foot_lock) does: locks let go over a
    /// few frames, or engage at the next planted frame. Returns whether the character can lock
    /// its feet (made with [`MatchingConfig::foot_lock`] on a skeleton with legs); without them
    /// it changes nothing.
    pub fn set_foot_lock(&mut self, on: bool) -> bool {
        self.locks.switch(self.shared.feet.as_ref(), on, &mut self.config.foot_lock)
    }

    /// Whether a jump's blend is still decaying.
    #[must_use]
    pub fn blending(&self) -> bool {
        self.inertia.part_decay(0).is_some()
    }
}

mod steering;
#[cfg(test)]
mod tests;
