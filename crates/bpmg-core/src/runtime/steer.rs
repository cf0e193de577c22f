//! Steering: a goal velocity on the ground ([`Steer`]), the gait it picks ([`Gaits`], nearest
//! measured ground speed with hysteresis), the heading of every clip frame and the turn the
//! clip is about to make ([`HeadingTracks`]), and the bounded yaw correction that turns what
//! the data does not ([`correction`]).
//!
//! Headings are yaw angles about +Y in radians, measured from +Z toward +X: positive turns
//! left, counter-clockwise seen from above. A clip's heading at a frame is the facing of its
//! motion root smoothed over a stride (the root's own facing swings with every step), turned by
//! the data's forward direction (the way the clips travel in the root's ground frame), so that
//! it is the direction the body travels in.

use std::sync::Arc;

use glam::{Quat, Vec2, Vec3};

use crate::motion::MotionSet;
use crate::pose::{Ground, smoothed};
use crate::search::LandingSet;

/// A steering goal: the ground velocity the player asks for, in world space (x, z), file units
/// per second. Held until changed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Steer {
    /// The desired velocity on the ground: its direction is where to go, its length how fast.
    pub velocity: Vec2,
}

impl Steer {
    /// Going toward world heading `yaw` (radians from +Z toward +X, positive to the left) at
    /// `speed` file units per second.
    #[must_use]
    pub fn heading(yaw: f32, speed: f32) -> Self {
        Self { velocity: Vec2::new(yaw.sin(), yaw.cos()) * speed.max(0.0) }
    }

    /// The speed asked for, file units per second.
    #[must_use]
    pub fn speed(&self) -> f32 {
        self.velocity.length()
    }

    /// The heading asked for (radians), `None` for a goal too slow to have one.
    #[must_use]
    pub fn yaw(&self) -> Option<f32> {
        (self.velocity.length_squared() > 1e-12).then(|| self.velocity.x.atan2(self.velocity.y))
    }

    /// Whether both components are finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.velocity.is_finite()
    }
}

/// How a character steers.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct SteerConfig {
    /// How far ahead the clips' coming turn is read, seconds (default 1).
    pub lookahead_s: f32,
    /// A coming heading error (the goal against where the clip will face after the lookahead)
    /// above which the character looks for a transition into frames that turn the right way,
    /// radians (default 25°).
    pub replan_error: f32,
    /// Seconds between two such searches while the error stays (default 0.25).
    pub replan_interval_s: f32,
    /// The fastest the yaw correction turns the body, radians per second (default 60°/s). The
    /// correction removes the coming error over [`correction_time_s`](Self::correction_time_s),
    /// never faster than this.
    pub max_correction: f32,
    /// The time constant of the correction, seconds (default 0.6): each tick removes `dt / this`
    /// of the coming error beyond the dead band (about a stride, so the turn is spread over it).
    pub correction_time_s: f32,
    /// Coming errors below this are left alone, and larger ones corrected by what exceeds it,
    /// radians (default 3°): a clip's facing, smoothed over a stride, still sways by a degree
    /// or two, and a correction chasing the sway would warp straight motion.
    pub deadband: f32,
    /// Gait hysteresis, a fraction of the speed gap between two gaits (default 0.2): the goal
    /// speed must pass the midpoint between the current gait's speed and the next one's by this
    /// share of their gap before the character changes gait.
    pub hysteresis: f32,
}

impl Default for SteerConfig {
    fn default() -> Self {
        Self {
            lookahead_s: 1.0,
            replan_error: 25f32.to_radians(),
            replan_interval_s: 0.25,
            max_correction: 60f32.to_radians(),
            correction_time_s: 0.6,
            deadband: 3f32.to_radians(),
            hysteresis: 0.2,
        }
    }
}

impl SteerConfig {
    /// Checks every field's range.
    ///
    /// # Errors
    /// A message naming the first field out of range.
    pub fn validate(&self) -> Result<(), String> {
        let positive = |v: f32| v.is_finite() && v > 0.0;
        if !positive(self.lookahead_s) {
            return Err(format!("steer lookahead_s must be positive, got {}", self.lookahead_s));
        }
        if !(self.replan_error.is_finite() && self.replan_error >= 0.0) {
            return Err(format!("steer replan_error must be ≥ 0, got {}", self.replan_error));
        }
        if !positive(self.replan_interval_s) {
            return Err(format!("steer replan_interval_s must be positive, got {}", self.replan_interval_s));
        }
        if !positive(self.correction_time_s) {
            return Err(format!("steer correction_time_s must be positive, got {}", self.correction_time_s));
        }
        if !(self.max_correction.is_finite() && self.max_correction >= 0.0) {
            return Err(format!("steer max_correction must be ≥ 0, got {}", self.max_correction));
        }
        if !(self.deadband.is_finite() && self.deadband >= 0.0) {
            return Err(format!("steer deadband must be ≥ 0, got {}", self.deadband));
        }
        if !(self.hysteresis.is_finite() && (0.0..1.0).contains(&self.hysteresis)) {
            return Err(format!("steer hysteresis must be in [0, 1), got {}", self.hysteresis));
        }
        Ok(())
    }
}

/// An angle wrapped into (−π, π].
#[inline]
#[must_use]
pub fn wrap(a: f32) -> f32 {
    let t = std::f32::consts::TAU;
    let r = a.rem_euclid(t);
    if r > std::f32::consts::PI { r - t } else { r }
}

/// The gaits a steering goal picks from: the behaviours that loop (not one-shots), each with
/// its ground speed (the median over its clips' frames, file units per second), slowest first.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Gaits {
    /// `(behaviour index, speed)`, by speed.
    gaits: Vec<(usize, f32)>,
}

impl Gaits {
    /// The gaits of `motion`: every behaviour that is not a one-shot, with its median ground
    /// speed, or the speed its manifest entry gives ([`crate::motion::BehaviourSpec::speed`]).
    #[must_use]
    pub fn measure(motion: &MotionSet) -> Self {
        let root = motion.skeleton().root();
        let mut speeds: Vec<Vec<f32>> = vec![Vec::new(); motion.behaviours().len()];
        for clip in motion.clips() {
            let Some(b) = motion.behaviour_index(&clip.behaviour) else { continue };
            let raw: Vec<Ground> =
                (0..clip.frames()).map(|f| Ground::of_clip(clip, root, f as f32)).collect();
            let half = (0.25 * clip.fps()).round() as usize;
            let g = smoothed(&raw, half);
            for f in 1..g.len() {
                speeds[b].push((g[f].offset - g[f - 1].offset).length() * clip.fps());
            }
        }
        let mut gaits: Vec<(usize, f32)> = motion
            .behaviours()
            .iter()
            .enumerate()
            .filter(|(_, name)| !motion.behaviour_spec(name).is_some_and(|s| s.one_shot))
            .filter_map(|(b, name)| {
                let given =
                    motion.behaviour_spec(name).and_then(|s| s.speed).filter(|v| v.is_finite() && *v > 0.0);
                Some((b, given.or_else(|| crate::stats::percentile(&mut speeds[b], 0.5))?))
            })
            .collect();
        gaits.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        Self { gaits }
    }

    /// Gaits from `(behaviour, speed)` pairs (speeds in file units per second), for data whose
    /// speeds are known otherwise. Pairs with a speed that is not finite are left out.
    #[must_use]
    pub fn from_speeds(pairs: impl IntoIterator<Item = (usize, f32)>) -> Self {
        let mut gaits: Vec<(usize, f32)> = pairs.into_iter().filter(|p| p.1.is_finite()).collect();
        gaits.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        Self { gaits }
    }

    /// `(behaviour index, speed)` of every gait, slowest first.
    #[must_use]
    pub fn all(&self) -> &[(usize, f32)] {
        &self.gaits
    }

    /// The speed of gait `behaviour`, `None` when it is not a gait.
    #[must_use]
    pub fn speed_of(&self, behaviour: usize) -> Option<f32> {
        self.gaits.iter().find(|g| g.0 == behaviour).map(|g| g.1)
    }

    /// The gait for `speed` when the character is in gait `current` (any behaviour; one that
    /// is not a gait changes at once): the nearest by speed, except that the character keeps
    /// `current` until `speed` passes the midpoint to a neighbour by `hysteresis` of their gap.
    /// `None` without gaits.
    #[must_use]
    pub fn choose(&self, current: usize, speed: f32, hysteresis: f32) -> Option<usize> {
        let nearest = self.gaits.iter().min_by(|a, b| (a.1 - speed).abs().total_cmp(&(b.1 - speed).abs()))?;
        let Some(k) = self.gaits.iter().position(|g| g.0 == current) else {
            return Some(nearest.0);
        };
        // Walk toward the goal speed one gait at a time while each step's midpoint (moved by
        // the hysteresis margin) is passed.
        let mut at = k;
        loop {
            let next = if speed > self.gaits[at].1 { at + 1 } else { at.wrapping_sub(1) };
            let Some(&(_, s)) = self.gaits.get(next) else { break };
            let from = self.gaits[at].1;
            let gap = (s - from).abs();
            let mid = 0.5 * (s + from);
            let passed = if s > from {
                speed > mid + 0.5 * hysteresis * gap
            } else {
                speed < mid - 0.5 * hysteresis * gap
            };
            if !passed {
                break;
            }
            at = next;
        }
        Some(self.gaits[at].0)
    }
}

/// Per node of a graph set's layout (clip, frame): the heading of the clip there (radians, in
/// the clip's own space) and the heading change over the coming lookahead (clamped at the
/// clip's end, where the clip stops turning).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HeadingTracks {
    /// Per clip, its first node.
    starts: Vec<usize>,
    heading: Vec<f32>,
    coming: Vec<f32>,
}

impl HeadingTracks {
    /// The tracks of every clip of `motion`, the coming turn over `lookahead_s` seconds.
    #[must_use]
    pub fn measure(motion: &MotionSet, lookahead_s: f32) -> Self {
        let root = motion.skeleton().root();
        let forward = forward_yaw(motion);
        let mut starts = Vec::with_capacity(motion.clips().len());
        let (mut heading, mut coming) = (Vec::new(), Vec::new());
        for clip in motion.clips() {
            starts.push(heading.len());
            let raw: Vec<Ground> =
                (0..clip.frames()).map(|f| Ground::of_clip(clip, root, f as f32)).collect();
            // Smoothed over half a second each side: a stride or more at any gait.
            let half = (0.5 * clip.fps()).round() as usize;
            let g = smoothed(&raw, half);
            // Unwrapped, so differences are turns however far the clip turns.
            let mut h = Vec::with_capacity(g.len());
            for (f, x) in g.iter().enumerate() {
                let yaw = x.yaw + forward;
                h.push(if f == 0 { yaw } else { h[f - 1] + wrap(yaw - h[f - 1]) });
            }
            let ahead = (lookahead_s * clip.fps()).round().max(1.0) as usize;
            let last = h.len().saturating_sub(1);
            for f in 0..h.len() {
                coming.push(h[(f + ahead).min(last)] - h[f]);
            }
            heading.extend(h.iter().map(|&y| wrap(y)));
        }
        Self { starts, heading, coming }
    }

    /// The node of `(clip, frame)`, clamped into the clip.
    #[inline]
    fn node(&self, clip: usize, frame: f32) -> Option<usize> {
        let start = *self.starts.get(clip)?;
        let end = self.starts.get(clip + 1).copied().unwrap_or(self.heading.len());
        (end > start).then(|| start + (frame.max(0.0) as usize).min(end - start - 1))
    }

    /// The clip's heading at `frame` (radians, clip space); 0 out of range.
    #[must_use]
    pub fn heading(&self, clip: usize, frame: f32) -> f32 {
        self.node(clip, frame).map_or(0.0, |n| self.heading[n])
    }

    /// The clip's heading change over the lookahead from `frame` (radians, positive left); 0
    /// out of range.
    #[must_use]
    pub fn coming(&self, clip: usize, frame: f32) -> f32 {
        self.node(clip, frame).map_or(0.0, |n| self.coming[n])
    }

    /// The coming turn of every node, in the graph layout's order.
    #[must_use]
    pub fn coming_per_node(&self) -> &[f32] {
        &self.coming
    }
}

/// The data's forward direction as a yaw in the motion root's ground frame: the mean direction
/// the clips travel in, seen from their smoothed facing (0 when the root faces +Z as it walks).
fn forward_yaw(motion: &MotionSet) -> f32 {
    let root = motion.skeleton().root();
    let (mut x, mut z) = (0.0f64, 0.0f64);
    for clip in motion.clips() {
        let raw: Vec<Ground> = (0..clip.frames()).map(|f| Ground::of_clip(clip, root, f as f32)).collect();
        let g = smoothed(&raw, (0.5 * clip.fps()).round() as usize);
        let step = (0.25 * clip.fps()).round().max(1.0) as usize;
        for f in 0..g.len().saturating_sub(step) {
            let d = g[f + step].offset - g[f].offset;
            let local = glam::Quat::from_rotation_y(-g[f].yaw) * d;
            let len = local.length();
            if len > 1e-6 {
                x += f64::from(local.x / len);
                z += f64::from(local.z / len);
            }
        }
    }
    if x.abs() + z.abs() > 1e-9 { x.atan2(z) as f32 } else { 0.0 }
}

/// The yaw correction of one step of `dt_s` seconds: the coming error `error` (radians) beyond
/// the dead band, removed over the correction's time constant, never faster than its rate.
#[inline]
#[must_use]
pub fn correction(error: f32, dt_s: f32, config: &SteerConfig) -> f32 {
    let step = config.max_correction * dt_s;
    let beyond = error.signum() * (error.abs() - config.deadband).max(0.0);
    (beyond * (dt_s / config.correction_time_s).min(1.0)).clamp(-step, step)
}

/// The tables steering reads: the clips' headings and coming turns, and the gaits. Made once
/// per motion set and lookahead, shared by clones.
#[derive(Debug)]
pub(crate) struct SteerTables {
    pub(crate) tracks: HeadingTracks,
    pub(crate) gaits: Gaits,
    /// The lookahead the coming turns were measured over, seconds.
    pub(crate) lookahead_s: f32,
}

impl SteerTables {
    pub(crate) fn measure(motion: &MotionSet, lookahead_s: f32) -> Self {
        Self {
            tracks: HeadingTracks::measure(motion, lookahead_s),
            gaits: Gaits::measure(motion),
            lookahead_s,
        }
    }

    /// `shared` (made on first use) when it was measured over `lookahead_s`, else new tables.
    pub(crate) fn for_lookahead(
        shared: &std::sync::OnceLock<Arc<SteerTables>>,
        motion: &MotionSet,
        lookahead_s: f32,
    ) -> Arc<SteerTables> {
        let t = shared.get_or_init(|| Arc::new(Self::measure(motion, lookahead_s)));
        if (t.lookahead_s - lookahead_s).abs() <= 1e-6 {
            Arc::clone(t)
        } else {
            Arc::new(Self::measure(motion, lookahead_s))
        }
    }
}

/// What a steered character keeps (both players).
#[derive(Clone, Debug)]
pub(crate) struct Steering {
    pub(crate) goal: Steer,
    /// The goal's heading, held from the last goal that had one (a goal of speed 0 keeps it).
    pub(crate) yaw: Option<f32>,
    /// A behaviour request wins over the goal's gait until the next goal.
    pub(crate) gait_paused: bool,
    /// Seconds until the next gait or heading decision.
    pub(crate) timer_s: f32,
    /// Where a heading search may land (graph characters).
    pub(crate) landing: LandingSet,
    /// The tables for the configured lookahead.
    pub(crate) tables: Arc<SteerTables>,
    /// Radians turned by the correction, and by the body, both absolute, since the goal was set.
    warp: f64,
    turned: f64,
    last_facing: f32,
}

impl Steering {
    pub(crate) fn new(goal: Steer, tables: Arc<SteerTables>, facing: f32, landing: LandingSet) -> Self {
        Self {
            goal,
            yaw: goal.yaw(),
            gait_paused: false,
            timer_s: 0.0,
            landing,
            tables,
            warp: 0.0,
            turned: 0.0,
            last_facing: facing,
        }
    }

    /// A new goal: its heading (or the last one for a goal too slow to have one); the gait
    /// choice resumes, and the next tick decides at once.
    pub(crate) fn set_goal(&mut self, goal: Steer) {
        self.goal = goal;
        self.yaw = goal.yaw().or(self.yaw);
        self.gait_paused = false;
        self.timer_s = 0.0;
    }

    /// Counts a tick's correction `delta` and the facing `now` it left.
    pub(crate) fn record(&mut self, delta: f32, now: f32) {
        self.warp += f64::from(delta.abs());
        self.turned += f64::from(wrap(now - self.last_facing).abs());
        self.last_facing = now;
    }

    pub(crate) fn stats(&self) -> SteerStats {
        SteerStats { correction: self.warp, turned: self.turned }
    }

    /// The correction of a tick of `dt` toward the goal for a body facing `facing` whose clip
    /// turns `coming` over the lookahead.
    pub(crate) fn correction(&self, facing: f32, coming: f32, dt: f32, config: &SteerConfig) -> f32 {
        self.yaw.map_or(0.0, |yaw| correction(wrap(yaw - facing - coming), dt, config))
    }
}

/// What steering did since the goal was first set (`steer_stats` of either player).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SteerStats {
    /// Radians the yaw correction turned the body (absolute sum).
    pub correction: f64,
    /// Radians the body's facing turned (absolute sum), the correction's share included.
    pub turned: f64,
}

impl SteerStats {
    /// The share of the turning the correction did (0 when the body did not turn).
    #[must_use]
    pub fn warp_share(&self) -> f64 {
        if self.turned > 1e-9 { (self.correction / self.turned).min(1.0) } else { 0.0 }
    }
}

/// `ground` turned by `delta` radians about the vertical through `pivot` (a world point).
#[must_use]
pub(crate) fn turn_ground(ground: Ground, pivot: Vec3, delta: f32) -> Ground {
    let pivot = Vec3::new(pivot.x, 0.0, pivot.z);
    Ground { yaw: ground.yaw + delta, offset: Quat::from_rotation_y(delta) * (ground.offset - pivot) + pivot }
}

/// A path on the ground to follow: a polyline of world points (x, z), open or closed.
/// [`PathFollower`] turns it into a [`Steer`] goal each tick.
#[derive(Clone, Debug, PartialEq)]
pub struct SteerPath {
    points: Vec<Vec2>,
    closed: bool,
    /// Arc length at each point (and, closed, at the return to the first).
    arc: Vec<f32>,
}

impl SteerPath {
    /// A path through `points` (at least two, finite, not all the same), back to the first
    /// when `closed`.
    ///
    /// # Errors
    /// A message saying what is wrong with the points.
    pub fn new(points: Vec<Vec2>, closed: bool) -> Result<Self, String> {
        if points.len() < 2 {
            return Err(format!("a path needs at least two points, got {}", points.len()));
        }
        if let Some(k) = points.iter().position(|p| !p.is_finite()) {
            return Err(format!("path point {k} is not finite: {:?}", points[k]));
        }
        let n = points.len() + usize::from(closed);
        let mut arc = Vec::with_capacity(n);
        arc.push(0.0);
        for k in 1..n {
            let d = points[k % points.len()].distance(points[k - 1]);
            arc.push(arc[k - 1] + d);
        }
        if arc[n - 1] <= 1e-6 {
            return Err("a path's points must not all be the same".to_owned());
        }
        Ok(Self { points, closed, arc })
    }

    /// A circle of `radius` about `center`, counter-clockwise seen from above: it starts at
    /// `center + (0, radius)` heading +X and turns left; `segments` (3 or more) chords.
    ///
    /// # Errors
    /// A radius that is not positive, or fewer than three segments.
    pub fn circle(center: Vec2, radius: f32, segments: usize) -> Result<Self, String> {
        if !(radius.is_finite() && radius > 0.0) || segments < 3 {
            return Err(format!(
                "a circle needs a positive radius and 3 or more segments, got {radius} and {segments}"
            ));
        }
        let points = (0..segments)
            .map(|k| {
                let a = std::f32::consts::TAU * k as f32 / segments as f32;
                center + radius * Vec2::new(a.sin(), a.cos())
            })
            .collect();
        Self::new(points, true)
    }

    /// A figure eight of two loops of `radius` touching at `center`, where the path heads +Z:
    /// first the loop to the left (counter-clockwise seen from above, about `center + (radius,
    /// 0)`), then the one to the right; `segments` chords per loop.
    ///
    /// # Errors
    /// As [`circle`](Self::circle).
    pub fn figure_eight(center: Vec2, radius: f32, segments: usize) -> Result<Self, String> {
        if !(radius.is_finite() && radius > 0.0) || segments < 3 {
            return Err(format!(
                "a figure eight needs a positive radius and 3 or more segments, got {radius} and {segments}"
            ));
        }
        let mut points = Vec::with_capacity(2 * segments);
        for side in [1.0f32, -1.0] {
            for k in 0..segments {
                let a = std::f32::consts::TAU * k as f32 / segments as f32;
                points.push(center + radius * Vec2::new(side * (1.0 - a.cos()), a.sin()));
            }
        }
        Self::new(points, true)
    }

    /// The same path moved so that it starts at `position` heading `yaw` (radians, world): a
    /// path made about the origin, placed where a character stands.
    #[must_use]
    pub fn placed(&self, position: Vec2, yaw: f32) -> Self {
        let (p0, p1) = (self.points[0], self.points[1]);
        let d = p1 - p0;
        let delta = yaw - d.x.atan2(d.y);
        let (sin, cos) = delta.sin_cos();
        let points = self
            .points
            .iter()
            .map(|&q| {
                let r = q - p0;
                position + Vec2::new(r.x * cos + r.y * sin, -r.x * sin + r.y * cos)
            })
            .collect();
        Self { points, closed: self.closed, arc: self.arc.clone() }
    }

    /// Its length, file units.
    #[must_use]
    pub fn length(&self) -> f32 {
        self.arc[self.arc.len() - 1]
    }

    /// Its points (world x, z), in order.
    #[must_use]
    pub fn points(&self) -> &[Vec2] {
        &self.points
    }

    /// Whether it closes on itself.
    #[must_use]
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// Segments: `(from, to, arc at from)`.
    fn segment(&self, k: usize) -> (Vec2, Vec2, f32) {
        let n = self.points.len();
        (self.points[k % n], self.points[(k + 1) % n], self.arc[k])
    }

    fn segments(&self) -> usize {
        self.arc.len() - 1
    }

    /// The point at arc length `s` (wrapped on a closed path, clamped on an open one).
    #[must_use]
    pub fn point_at(&self, s: f32) -> Vec2 {
        let len = self.length();
        let s = if self.closed { s.rem_euclid(len) } else { s.clamp(0.0, len) };
        let k = self.arc.partition_point(|&a| a <= s).saturating_sub(1).min(self.segments() - 1);
        let (a, b, at) = self.segment(k);
        let seg = self.arc[k + 1] - at;
        if seg <= 1e-9 { a } else { a.lerp(b, (s - at) / seg) }
    }

    /// The arc length of the point of the path nearest to `p` among the arcs `window` (a range
    /// of arc lengths; wrapped on a closed path), and its distance.
    #[must_use]
    pub fn nearest_within(&self, p: Vec2, window: (f32, f32)) -> (f32, f32) {
        let len = self.length();
        let mut best = (window.0, f32::INFINITY);
        for k in 0..self.segments() {
            let (a, b, at) = self.segment(k);
            let ab = b - a;
            let t = if ab.length_squared() > 1e-12 {
                ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let s = at + t * ab.length();
            // The candidate's arc, moved by whole laps into the window on a closed path.
            let s = if self.closed { s + len * ((window.0 - s) / len).ceil() } else { s };
            if s < window.0 - 1e-4 || s > window.1 + 1e-4 {
                continue;
            }
            let d = p.distance(a + t * ab);
            if d < best.1 {
                best = (s, d);
            }
        }
        best
    }
}

/// Follows a [`SteerPath`]: keeps its progress along the path (so a figure eight's crossing is
/// passed straight, not cut), and steers toward the point `lookahead` ahead of it.
#[derive(Clone, Debug, PartialEq)]
pub struct PathFollower {
    path: SteerPath,
    /// Arc length of the progress (unwrapped: it grows past the length on a closed path).
    progress: f32,
    /// File units ahead of the progress the goal points at.
    pub lookahead: f32,
    /// The goal's speed, file units per second.
    pub speed: f32,
    started: bool,
}

impl PathFollower {
    /// Follows `path` at `speed`, aiming `lookahead` ahead.
    #[must_use]
    pub fn new(path: SteerPath, lookahead: f32, speed: f32) -> Self {
        Self { path, progress: 0.0, lookahead: lookahead.max(1e-3), speed, started: false }
    }

    /// The path.
    #[must_use]
    pub fn path(&self) -> &SteerPath {
        &self.path
    }

    /// Progress along the path, file units (past the length after a lap of a closed path).
    #[must_use]
    pub fn progress(&self) -> f32 {
        self.progress
    }

    /// The goal for a body at `position` (world x, z): moves the progress to the nearest point
    /// of the path a little behind to two look-aheads ahead of it (the whole path at the first
    /// call), and points at the look-ahead point. Also returns the distance to the path.
    pub fn goal(&mut self, position: Vec2) -> (Steer, f32) {
        let window = if self.started {
            (self.progress - 0.5 * self.lookahead, self.progress + 2.0 * self.lookahead)
        } else {
            (0.0, self.path.length())
        };
        let first = !self.started;
        self.started = true;
        let (s, distance) = self.path.nearest_within(position, window);
        if distance.is_finite() {
            self.progress = if first { s } else { self.progress.max(s) };
        }
        let target = self.path.point_at(self.progress + self.lookahead);
        let d = target - position;
        let steer = if d.length_squared() > 1e-12 {
            Steer { velocity: d.normalize() * self.speed }
        } else {
            Steer::default()
        };
        (steer, distance)
    }
}

/// One entry of a steering script ([`parse_steer_script`]).
#[derive(Clone, Debug, PartialEq)]
pub enum SteerEntry {
    /// From `at_s` on, head `degrees` from the facing at the start (positive left).
    Heading {
        /// Seconds.
        at_s: f32,
        /// Degrees.
        degrees: f32,
    },
    /// From `at_s` on, go at this speed.
    Speed {
        /// Seconds.
        at_s: f32,
        /// The speed.
        speed: SteerSpeed,
    },
}

impl SteerEntry {
    /// When it takes effect, seconds.
    #[must_use]
    pub fn at_s(&self) -> f32 {
        match self {
            SteerEntry::Heading { at_s, .. } | SteerEntry::Speed { at_s, .. } => *at_s,
        }
    }
}

/// A speed in a steering script: a number (metres per second, as the scripts and
/// `bpmg synth --steer` give it; [`crate::runtime::SteerScript`] turns it into file units) or a
/// gait's name (its measured speed).
#[derive(Clone, Debug, PartialEq)]
pub enum SteerSpeed {
    /// Metres per second.
    Value(f32),
    /// A behaviour's name: its measured ground speed.
    Gait(String),
}

/// Parses a steering script: comma-separated `DEGREES@SECONDS` (a heading from the facing at the
/// start, positive left) and `speed=VALUE@SECONDS` (metres per second, or a gait's name),
/// times not decreasing, e.g. `0@0,90@2,speed=jog@4,-90@6`.
///
/// # Errors
/// A message naming the entry (from 0) and what is wrong with it.
pub fn parse_steer_script(text: &str) -> Result<Vec<SteerEntry>, String> {
    let mut out: Vec<SteerEntry> = Vec::new();
    for (k, raw) in text.split(',').enumerate() {
        let entry = raw.trim();
        let bad = |what: &str| format!("entry {k} (`{entry}`): {what}");
        let (what, at) = entry
            .rsplit_once('@')
            .ok_or_else(|| bad("expected `DEGREES@SECONDS` or `speed=VALUE@SECONDS`"))?;
        let at_s: f32 = at.trim().parse().map_err(|_| bad("the time after `@` is not a number"))?;
        if !(at_s.is_finite() && at_s >= 0.0) {
            return Err(bad("the time must be a number of seconds ≥ 0"));
        }
        if out.last().is_some_and(|e| e.at_s() > at_s) {
            return Err(bad("times must not decrease"));
        }
        let what = what.trim();
        let e = if let Some(v) = what.strip_prefix("speed=") {
            let v = v.trim();
            let speed = match v.parse::<f32>() {
                Ok(x) if x.is_finite() && x >= 0.0 => SteerSpeed::Value(x),
                Ok(_) => return Err(bad("a speed must be a number ≥ 0 or a gait's name")),
                Err(_) if !v.is_empty() => SteerSpeed::Gait(v.to_owned()),
                Err(_) => return Err(bad("`speed=` needs a value")),
            };
            SteerEntry::Speed { at_s, speed }
        } else {
            let degrees: f32 = what.parse().map_err(|_| bad("the heading is not a number of degrees"))?;
            if !degrees.is_finite() {
                return Err(bad("the heading must be finite"));
            }
            SteerEntry::Heading { at_s, degrees }
        };
        out.push(e);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_folds_angles_into_a_half_turn() {
        use std::f32::consts::PI;
        for (a, w) in [
            (0.0, 0.0),
            (PI, PI),
            (-PI, PI),
            (1.5 * PI, -0.5 * PI),
            (-1.5 * PI, 0.5 * PI),
            (7.0, 7.0 - 2.0 * PI),
        ] {
            assert!((wrap(a) - w).abs() < 1e-5, "wrap({a}) = {}, want {w}", wrap(a));
        }
    }

    #[test]
    fn a_heading_goal_points_where_it_says() {
        let s = Steer::heading(90f32.to_radians(), 2.0);
        assert!((s.velocity - Vec2::new(2.0, 0.0)).length() < 1e-5, "{s:?}");
        assert!((s.yaw().unwrap() - 90f32.to_radians()).abs() < 1e-5);
        assert!((s.speed() - 2.0).abs() < 1e-5);
        assert_eq!(Steer::heading(1.0, 0.0).yaw(), None);
    }

    #[test]
    fn gait_choice_has_hysteresis() {
        // Gaits 7 (walk, 1.0), 3 (jog, 2.0), 5 (run, 4.0).
        let g = Gaits::from_speeds([(3, 2.0), (7, 1.0), (5, 4.0)]);
        assert_eq!(g.all().iter().map(|x| x.0).collect::<Vec<_>>(), [7, 3, 5]);
        // From something that is not a gait: the nearest.
        assert_eq!(g.choose(99, 1.4, 0.2), Some(7));
        assert_eq!(g.choose(99, 1.6, 0.2), Some(3));
        // Walking: the midpoint to jog is 1.5, plus 0.1 of margin.
        assert_eq!(g.choose(7, 1.55, 0.2), Some(7));
        assert_eq!(g.choose(7, 1.65, 0.2), Some(3));
        // Jogging: back to walk only below 1.4.
        assert_eq!(g.choose(3, 1.45, 0.2), Some(3));
        assert_eq!(g.choose(3, 1.35, 0.2), Some(7));
        // A speed far past a neighbour walks on to the gait beyond.
        assert_eq!(g.choose(7, 5.0, 0.2), Some(5));
        assert_eq!(g.choose(5, 0.0, 0.2), Some(7));
        // Oscillating about a midpoint does not flip gaits.
        let mut at = 7;
        for k in 0..100 {
            let speed = 1.5 + 0.04 * if k % 2 == 0 { 1.0 } else { -1.0 };
            at = g.choose(at, speed, 0.2).unwrap();
            assert_eq!(at, 7, "flipped at step {k}");
        }
        assert_eq!(Gaits::default().choose(0, 1.0, 0.2), None);
    }

    #[test]
    fn the_correction_never_exceeds_its_rate() {
        let c = SteerConfig::default();
        for error in [-3.0f32, -1.0, -0.1, 0.0, 0.05, 0.5, 3.0] {
            for dt in [1.0 / 240.0, 1.0 / 60.0, 0.1, 2.0] {
                let d = correction(error, dt, &c);
                assert!(d.abs() <= c.max_correction * dt + 1e-6, "{error} {dt}: {d}");
                assert!(d.abs() <= error.abs() + 1e-6, "{error} {dt}: overshoots with {d}");
                assert!(d * error >= 0.0, "{error} {dt}: turns the wrong way");
            }
        }
        assert_eq!(correction(0.0, 1.0 / 60.0, &c), 0.0);
    }

    #[test]
    fn config_ranges_are_checked() {
        assert!(SteerConfig::default().validate().is_ok());
        assert!(SteerConfig { lookahead_s: 0.0, ..SteerConfig::default() }.validate().is_err());
        assert!(SteerConfig { hysteresis: 1.0, ..SteerConfig::default() }.validate().is_err());
        assert!(SteerConfig { max_correction: f32::NAN, ..SteerConfig::default() }.validate().is_err());
    }

    #[test]
    fn a_circle_path_is_followed_counter_clockwise() {
        let path = SteerPath::circle(Vec2::ZERO, 4.0, 64).unwrap();
        assert!(path.is_closed());
        assert!((path.length() - std::f32::consts::TAU * 4.0).abs() < 0.05, "{}", path.length());
        // Starts at (0, 4) heading +X, turning left (toward −Z).
        assert!(path.point_at(0.0).distance(Vec2::new(0.0, 4.0)) < 1e-4);
        let ahead = path.point_at(1.0);
        assert!(ahead.x > 0.5 && ahead.y < 4.0, "{ahead:?}");
        // A point a quarter turn on is at (4, 0).
        assert!(path.point_at(path.length() / 4.0).distance(Vec2::new(4.0, 0.0)) < 0.05);
        let mut f = PathFollower::new(path, 1.0, 2.0);
        // On the path at its start: the goal points along it, at the speed asked.
        let (goal, distance) = f.goal(Vec2::new(0.0, 4.0));
        assert!(distance < 1e-3);
        assert!((goal.speed() - 2.0).abs() < 1e-4);
        let yaw = goal.yaw().unwrap();
        // Heading +X (90°) and a little left of it, since the look-ahead point has turned.
        assert!(wrap(yaw - std::f32::consts::FRAC_PI_2) > 0.0, "heading {:.1}°", yaw.to_degrees());
        assert!(wrap(yaw - std::f32::consts::FRAC_PI_2) < 0.3, "heading {:.1}°", yaw.to_degrees());
        // A metre outside the circle: the distance says so, and the goal turns in toward it.
        let (goal, distance) = f.goal(Vec2::new(0.3, 5.0));
        assert!((distance - 1.0).abs() < 0.1, "{distance}");
        assert!(goal.velocity.y < 0.0, "points back in toward the circle: {goal:?}");
    }

    #[test]
    fn a_figure_eight_is_passed_straight_at_its_crossing() {
        let path = SteerPath::figure_eight(Vec2::ZERO, 4.0, 64).unwrap();
        let mut f = PathFollower::new(path.clone(), 1.0, 1.0);
        // Walk the path itself: progress grows steadily through the crossing.
        let mut last = 0.0;
        for k in 0..400 {
            let s = k as f32 * path.length() / 300.0;
            let (_, d) = f.goal(path.point_at(s));
            assert!(d < 0.05, "step {k}: {d} off the path");
            assert!(f.progress() + 1e-3 >= last, "progress went back at step {k}");
            assert!((f.progress() - s).abs() < 0.6, "step {k}: progress {} at arc {s}", f.progress());
            last = f.progress();
        }
        assert!(f.progress() > path.length(), "a closed path is followed past a lap");
    }

    #[test]
    fn a_placed_path_starts_where_the_body_stands_and_heads_its_way() {
        let path = SteerPath::circle(Vec2::ZERO, 4.0, 64).unwrap();
        let placed = path.placed(Vec2::new(10.0, -3.0), 0.0);
        assert!(placed.point_at(0.0).distance(Vec2::new(10.0, -3.0)) < 1e-4);
        let d = placed.point_at(0.01) - placed.point_at(0.0);
        assert!(d.x.atan2(d.y).abs() < 0.05, "heads +Z: {d:?}");
        assert!((placed.length() - path.length()).abs() < 1e-3);
        // Still a left turn: a quarter on, the body is at +X of where it started.
        assert!(placed.point_at(placed.length() / 4.0).x > 13.0);
    }

    #[test]
    fn bad_paths_are_errors() {
        assert!(SteerPath::new(vec![Vec2::ZERO], false).is_err());
        assert!(SteerPath::new(vec![Vec2::ZERO, Vec2::ZERO], false).is_err());
        assert!(SteerPath::new(vec![Vec2::ZERO, Vec2::new(f32::NAN, 0.0)], false).is_err());
        assert!(SteerPath::circle(Vec2::ZERO, 0.0, 8).is_err());
        assert!(SteerPath::figure_eight(Vec2::ZERO, 1.0, 2).is_err());
        let open = SteerPath::new(vec![Vec2::ZERO, Vec2::new(0.0, 10.0)], false).unwrap();
        assert_eq!(open.point_at(20.0), Vec2::new(0.0, 10.0), "an open path clamps");
    }

    #[test]
    fn steering_scripts_parse_and_bad_ones_name_the_entry() {
        let s = parse_steer_script("0@0, 90@2,speed=3.5@4,-90@6,speed=jog@6").unwrap();
        assert_eq!(s.len(), 5);
        assert_eq!(s[1], SteerEntry::Heading { at_s: 2.0, degrees: 90.0 });
        assert_eq!(s[2], SteerEntry::Speed { at_s: 4.0, speed: SteerSpeed::Value(3.5) });
        assert_eq!(s[4], SteerEntry::Speed { at_s: 6.0, speed: SteerSpeed::Gait("jog".into()) });
        for (text, entry, what) in [
            ("90", 0, "expected"),
            ("90@x", 0, "time"),
            ("0@0,90@-1", 1, "≥ 0"),
            ("0@2,90@1", 1, "decrease"),
            ("0@0,left@1", 1, "heading"),
            ("speed=@1", 0, "needs a value"),
            ("speed=-2@1", 0, "≥ 0"),
        ] {
            let e = parse_steer_script(text).unwrap_err();
            assert!(e.starts_with(&format!("entry {entry} ")) && e.contains(what), "{text}: {e}");
        }
    }
}
