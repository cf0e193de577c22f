//! Steering measured ([`measure_steering`]): a seeded *stick* scenario — a new heading every
//! few seconds (the change uniform in ±180°) and a new speed (uniform over the gaits' range) —
//! played on a steered character at the data's frame rate, and what it shows:
//!
//! - **heading error**: `|goal heading − facing|` at every tick, degrees, its mean and 95th
//!   percentile (the facing as the characters measure it: the motion root's clip facing,
//!   smoothed over a stride, placed by the root motion);
//! - **turn time**: for every change of at least [`SteeringConfig::turn_min_deg`], the seconds
//!   until the facing is within [`SteeringConfig::turn_within_deg`] of the new goal (median and
//!   90th percentile over the turns that got there before the next change, and how many did);
//! - **speed error**: `|ground speed − goal speed| / goal speed`, the ground speed of the
//!   motion root over the last half second, mean over the ticks after the first second of each
//!   goal;
//! - **warp share**: the yaw the correction added over all the yaw the body turned;
//! - the motion-quality figures of [`super::quality`] on the world joint positions.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::quality::{Quality, QualityConfig, SourceQuality, measure_positions};
use crate::generate::rng::SplitMix64;
use crate::motion::MotionSet;
use crate::pose::Pose;
use crate::runtime::steer::wrap;
use crate::runtime::{Character, MatchingCharacter, PathFollower, Steer, SteerPath, SteerStats};
use crate::stats::percentile;

/// The stick scenario.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SteeringConfig {
    /// Seconds played (default 120).
    pub seconds: f32,
    /// Seconds between goal changes: uniform in this range (default 1.5 to 4).
    pub min_interval_s: f32,
    /// See [`min_interval_s`](Self::min_interval_s).
    pub max_interval_s: f32,
    /// Seed of the scenario (default 1).
    pub seed: u64,
    /// A change at least this large counts as a turn (degrees, default 60).
    pub turn_min_deg: f32,
    /// A turn is done when the facing is this close to the goal (degrees, default 20).
    pub turn_within_deg: f32,
}

impl Default for SteeringConfig {
    fn default() -> Self {
        Self {
            seconds: 120.0,
            min_interval_s: 1.5,
            max_interval_s: 4.0,
            seed: 1,
            turn_min_deg: 60.0,
            turn_within_deg: 20.0,
        }
    }
}

/// One goal of a scenario.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StickGoal {
    /// When it is set, seconds.
    pub at_s: f32,
    /// Its heading relative to the facing at the start, degrees (positive left).
    pub heading_deg: f32,
    /// Its speed, file units per second.
    pub speed: f32,
}

impl SteeringConfig {
    /// The scenario's goals for speeds in `speeds` (the gaits' range), the first at 0 s.
    #[must_use]
    pub fn goals(&self, speeds: (f32, f32)) -> Vec<StickGoal> {
        let mut rng = SplitMix64::new(self.seed);
        let (lo, hi) = (self.min_interval_s.max(0.1), self.max_interval_s.max(self.min_interval_s.max(0.1)));
        let (mut at, mut heading) = (0.0f32, 0.0f32);
        let mut goals = Vec::new();
        while at < self.seconds {
            let speed = speeds.0 + (speeds.1 - speeds.0) * rng.unit();
            goals.push(StickGoal { at_s: at, heading_deg: heading, speed });
            heading = wrap((heading + 360.0 * (rng.unit() - 0.5)).to_radians()).to_degrees();
            at += lo + (hi - lo) * rng.unit();
        }
        goals
    }
}

/// What a steered character showed on the scenario.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SteeringRow {
    /// The method's name.
    pub method: String,
    /// Mean heading error, degrees.
    pub heading_error_mean_deg: f32,
    /// 95th percentile of the heading error, degrees.
    pub heading_error_p95_deg: f32,
    /// Turns of the scenario (changes at least `turn_min_deg`).
    pub turns: usize,
    /// Turns done before the next change.
    pub turns_done: usize,
    /// Median turn time of the turns done, seconds (`None`: none done).
    pub turn_time_median_s: Option<f32>,
    /// 90th percentile of the turn time of the turns done, seconds.
    pub turn_time_p90_s: Option<f32>,
    /// Mean relative speed error.
    pub speed_error: f32,
    /// The correction's share of the yaw turned.
    pub warp_share: f64,
    /// Motion quality while steering.
    pub quality: Quality,
    /// Per tick (every tenth): seconds, the goal's heading and the facing, degrees relative to
    /// the start (for plots of desired against actual heading).
    pub trace: Vec<[f32; 3]>,
}

/// A character that steers (both players).
pub trait Steered {
    /// [`Character::set_steer`].
    fn steer_to(&mut self, goal: Option<Steer>);
    /// Advances by `dt_s`.
    fn advance(&mut self, dt_s: f32);
    /// [`Character::facing`].
    fn facing_now(&self) -> f32;
    /// The pose after the last tick.
    fn pose_now(&self) -> &Pose;
    /// [`Character::steer_stats`].
    fn stats(&self) -> Option<SteerStats>;
    /// The gaits' speed range, file units per second.
    fn speed_range(&self) -> Option<(f32, f32)>;
}

macro_rules! steered {
    ($t:ty) => {
        impl Steered for $t {
            fn steer_to(&mut self, goal: Option<Steer>) {
                self.set_steer(goal);
            }
            fn advance(&mut self, dt_s: f32) {
                self.tick(dt_s);
            }
            fn facing_now(&self) -> f32 {
                self.facing()
            }
            fn pose_now(&self) -> &Pose {
                self.pose()
            }
            fn stats(&self) -> Option<SteerStats> {
                self.steer_stats()
            }
            fn speed_range(&self) -> Option<(f32, f32)> {
                let g = self.gaits().all();
                Some((g.first()?.1, g.last()?.1))
            }
        }
    };
}
steered!(Character);
steered!(MatchingCharacter);

/// Plays the scenario of `config` on `character` (ticking at `fps`) and measures it, named
/// `method`. `motion` is the character's motion set (for the sources' quality figures).
#[must_use]
pub fn measure_steering(
    method: &str,
    character: &mut impl Steered,
    motion: &MotionSet,
    fps: f32,
    config: &SteeringConfig,
) -> SteeringRow {
    let quality_config = QualityConfig::default();
    let source = SourceQuality::of(motion, &quality_config);
    let root = motion.skeleton().root();
    let joints = motion.skeleton().len();
    let speeds = character.speed_range().unwrap_or((0.0, 0.0));
    let goals = config.goals(speeds);
    let start = character.facing_now();
    let ticks = (config.seconds * fps).floor() as usize;
    let window = (0.5 * fps).round().max(1.0) as usize;
    let mut positions: Vec<Vec3> = Vec::with_capacity((ticks + 1) * joints);
    let mut roots: Vec<Vec3> = Vec::with_capacity(ticks + 1);
    let push = |pose: &Pose, positions: &mut Vec<Vec3>, roots: &mut Vec<Vec3>| {
        let m = pose.model_transforms();
        positions.extend(m.iter().map(|m| Vec3::from(m.translation)));
        roots.push(Vec3::from(m[root].translation));
    };
    push(character.pose_now(), &mut positions, &mut roots);
    let (mut errors, mut turn_times, mut speed_errors) = (Vec::new(), Vec::new(), Vec::new());
    let mut trace = Vec::new();
    let (mut turns, mut next) = (0, 0);
    // The goal playing: its index, when it was set, and whether it is a turn not yet done.
    let mut current: Option<(usize, usize, bool)> = None;
    let before = character.stats().unwrap_or_default();
    for k in 0..ticks {
        let t = k as f32 / fps;
        while next < goals.len() && goals[next].at_s <= t {
            let g = goals[next];
            let previous = current.map_or(0.0, |(i, ..)| goals[i].heading_deg);
            let turn = next > 0
                && wrap((g.heading_deg - previous).to_radians()).abs().to_degrees() >= config.turn_min_deg;
            turns += usize::from(turn);
            character.steer_to(Some(Steer::heading(start + g.heading_deg.to_radians(), g.speed)));
            current = Some((next, k, turn));
            next += 1;
        }
        character.advance(1.0 / fps);
        push(character.pose_now(), &mut positions, &mut roots);
        let Some((i, since, open)) = current else { continue };
        let g = goals[i];
        let error = wrap(start + g.heading_deg.to_radians() - character.facing_now()).abs().to_degrees();
        errors.push(error);
        if open && error <= config.turn_within_deg {
            turn_times.push((k + 1 - since) as f32 / fps);
            current = Some((i, since, false));
        }
        if k + 1 >= since + fps as usize && roots.len() > window && g.speed > 1e-6 {
            let n = roots.len();
            let d = roots[n - 1] - roots[n - 1 - window];
            let speed = Vec3::new(d.x, 0.0, d.z).length() * fps / window as f32;
            speed_errors.push((speed - g.speed).abs() / g.speed);
        }
        if k % 10 == 0 {
            let facing = wrap(character.facing_now() - start).to_degrees();
            trace.push([t, g.heading_deg, facing]);
        }
    }
    let after = character.stats().unwrap_or_default();
    let stats =
        SteerStats { correction: after.correction - before.correction, turned: after.turned - before.turned };
    let mean = |v: &[f32]| if v.is_empty() { 0.0 } else { v.iter().sum::<f32>() / v.len() as f32 };
    SteeringRow {
        method: method.to_owned(),
        heading_error_mean_deg: mean(&errors),
        heading_error_p95_deg: percentile(&mut errors.clone(), 0.95).unwrap_or(0.0),
        turns,
        turns_done: turn_times.len(),
        turn_time_median_s: percentile(&mut turn_times.clone(), 0.5),
        turn_time_p90_s: percentile(&mut turn_times, 0.9),
        speed_error: mean(&speed_errors),
        warp_share: stats.warp_share(),
        quality: measure_positions(&positions, joints, fps, &source, &quality_config),
        trace,
    }
}

/// How closely a steered character followed a path.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PathRow {
    /// The method's name.
    pub method: String,
    /// The path's name.
    pub path: String,
    /// The goal's speed, file units per second.
    pub speed: f32,
    /// Mean and largest distance of the motion root from the path, in the path's units (the
    /// caller's: metres in `bpmg eval`), after the first two seconds.
    pub mean_distance: f32,
    /// See [`mean_distance`](Self::mean_distance).
    pub max_distance: f32,
    /// The share of the path's length covered.
    pub covered: f32,
}

/// Follows `path` (made about the origin; placed where the character stands, heading its way)
/// at `speed` for one lap's time and a tenth (at most `max_seconds`), looking `lookahead` ahead,
/// and measures the motion root's distance from it; distances are multiplied by `unit` (file
/// units to the caller's).
#[must_use]
#[allow(clippy::too_many_arguments)]
pub fn measure_path(
    method: &str,
    name: &str,
    character: &mut impl Steered,
    path: &SteerPath,
    (speed, lookahead): (f32, f32),
    fps: f32,
    max_seconds: f32,
    unit: f32,
) -> PathRow {
    let root = |c: &dyn Steered| {
        let t = c.pose_now().root_transform().translation;
        glam::Vec2::new(t.x, t.z)
    };
    let placed = path.placed(root(character), character.facing_now());
    let length = placed.length();
    let mut follower = PathFollower::new(placed, lookahead, speed);
    let seconds = (1.1 * length / speed.max(1e-6)).min(max_seconds);
    let ticks = (seconds * fps).floor() as usize;
    let settle = (2.0 * fps) as usize;
    let mut distances = Vec::with_capacity(ticks);
    for k in 0..ticks {
        let (goal, distance) = follower.goal(root(character));
        character.steer_to(Some(goal));
        character.advance(1.0 / fps);
        if k >= settle {
            distances.push(distance * unit);
        }
    }
    let mean =
        if distances.is_empty() { 0.0 } else { distances.iter().sum::<f32>() / distances.len() as f32 };
    PathRow {
        method: method.to_owned(),
        path: name.to_owned(),
        speed,
        mean_distance: mean,
        max_distance: distances.iter().copied().fold(0.0, f32::max),
        covered: (follower.progress() / length).min(1.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scenario_is_seeded_and_within_its_ranges() {
        let c = SteeringConfig::default();
        let a = c.goals((1.0, 3.0));
        assert_eq!(a, c.goals((1.0, 3.0)), "seeded");
        assert_ne!(a, SteeringConfig { seed: 2, ..c }.goals((1.0, 3.0)));
        assert_eq!(a[0].at_s, 0.0);
        assert_eq!(a[0].heading_deg, 0.0);
        for w in a.windows(2) {
            let gap = w[1].at_s - w[0].at_s;
            assert!((1.5..=4.0).contains(&gap), "{gap}");
        }
        assert!(a.iter().all(|g| (1.0..=3.0).contains(&g.speed) && g.heading_deg.abs() <= 180.0));
        assert!(a.last().unwrap().at_s < 120.0 && a.len() > 120 / 4);
    }
}
