//! Steering a motion-matching character ([`MatchingCharacter::set_steer`]): the goal's speed
//! picks the gait as for the graph characters, the stick becomes the query's trajectory
//! (Holden's simulation: the speed and the facing each follow a critically damped spring
//! toward the goal), and the same bounded yaw correction turns what the matched clips leave.

use std::sync::Arc;

use super::MatchingCharacter;
use crate::matching::Trajectory;
use crate::runtime::inertia::damping;
use crate::runtime::steer::{
    Gaits, Steer, SteerConfig, SteerStats, SteerTables, Steering, turn_ground, wrap,
};
use crate::runtime::{MatchSummary, MatchingCharacterError};
use crate::search::LandingSet;

/// Integration steps per trajectory sample of the steered trajectory.
const STEPS_PER_SAMPLE: usize = 8;

impl MatchingCharacter {
    /// Steers toward `goal` (a ground velocity, world x and z, file units per second), held
    /// until changed; `None` stops steering. As [`Character::set_steer`](crate::runtime::Character::set_steer):
    /// the goal's speed picks the gait with hysteresis, a behaviour request wins over the gait
    /// until the next goal, and a goal too slow to have a direction keeps the last heading.
    pub fn set_steer(&mut self, goal: Option<Steer>) {
        let Some(goal) = goal.filter(Steer::is_finite) else {
            self.steer = None;
            return;
        };
        match &mut self.steer {
            Some(s) => s.set_goal(goal),
            None => {
                let tables = SteerTables::for_lookahead(
                    &self.shared.steering,
                    &self.motion,
                    self.steer_config.lookahead_s,
                );
                let facing = self.facing_with(&tables);
                self.steer = Some(Box::new(Steering::new(goal, tables, facing, LandingSet::new(0))));
            }
        }
    }

    /// The steering goal, if the character steers.
    #[must_use]
    pub fn steer(&self) -> Option<Steer> {
        self.steer.as_ref().map(|s| s.goal)
    }

    /// Sets how the character steers (default [`SteerConfig::default`]; the landing and
    /// replanning fields are the graph characters' and change nothing here).
    ///
    /// # Errors
    /// [`MatchingCharacterError::BadConfig`] for a field out of range; nothing changes then.
    pub fn set_steer_config(&mut self, config: SteerConfig) -> Result<(), MatchingCharacterError> {
        config.validate().map_err(|what| MatchingCharacterError::BadConfig { what })?;
        self.steer_config = config;
        let tables = SteerTables::for_lookahead(&self.shared.steering, &self.motion, config.lookahead_s);
        if let Some(s) = self.steer.as_deref_mut() {
            s.tables = tables;
        }
        Ok(())
    }

    /// How the character steers.
    #[must_use]
    pub fn steer_config(&self) -> &SteerConfig {
        &self.steer_config
    }

    /// What steering did since the goal was first set (`None` when not steering).
    #[must_use]
    pub fn steer_stats(&self) -> Option<SteerStats> {
        self.steer.as_ref().map(|s| s.stats())
    }

    /// The gaits a steering goal picks from: every behaviour that is not a one-shot, with its
    /// measured ground speed.
    #[must_use]
    pub fn gaits(&self) -> &Gaits {
        &self.steer_tables().gaits
    }

    /// The heading the body travels in now (radians, world, positive left of +Z), as
    /// [`Character::facing`](crate::runtime::Character::facing) measures it.
    #[must_use]
    pub fn facing(&self) -> f32 {
        self.facing_with(self.steer_tables())
    }

    /// The turn the clip playing makes over the coming lookahead (radians).
    #[must_use]
    pub fn coming_turn(&self) -> f32 {
        let c = &self.cursor[0];
        self.steer_tables().tracks.coming(c.clip as usize, c.frame)
    }

    fn facing_with(&self, tables: &SteerTables) -> f32 {
        let c = &self.cursor[0];
        wrap(self.ground.yaw + tables.tracks.heading(c.clip as usize, c.frame))
    }

    fn steer_tables(&self) -> &SteerTables {
        match &self.steer {
            Some(s) => &s.tables,
            None => self
                .shared
                .steering
                .get_or_init(|| Arc::new(SteerTables::measure(&self.motion, self.steer_config.lookahead_s))),
        }
    }

    /// The speed the desired-speed spring moves to: the goal's while steering, else the
    /// requested behaviour's median.
    pub(super) fn goal_speed(&self) -> f32 {
        match &self.steer {
            Some(s) => s.goal.speed(),
            None => self.db.median_speed(self.behaviour),
        }
    }

    /// Before a tick: the gait for the goal's speed, every replan interval.
    pub(super) fn steer_gait(&mut self, dt: f32) -> Option<MatchSummary> {
        let s = self.steer.as_deref_mut()?;
        s.timer_s -= dt;
        if s.timer_s > 0.0 || s.gait_paused {
            return None;
        }
        s.timer_s = self.steer_config.replan_interval_s;
        let speed = s.goal.speed();
        let gait = self.steer_tables().gaits.choose(self.behaviour, speed, self.steer_config.hysteresis)?;
        (gait != self.behaviour).then(|| self.request_index(gait))
    }

    /// The query's trajectory while steering toward a heading: positions where the speed
    /// spring carries the body while its facing turns toward the goal on its own spring,
    /// directions the facing then, in the ground frame of the frame playing.
    pub(super) fn steered_trajectory(&self) -> Option<Trajectory> {
        let s = self.steer.as_deref()?;
        let yaw = s.yaw?;
        let error = wrap(yaw - self.facing());
        let goal = s.goal.speed();
        let y = damping(self.config.velocity_halflife_s);
        let j0 = self.speed - goal;
        let j1 = self.speed_rate + j0 * y;
        let speed_at = |t: f32| goal + (-y * t).exp() * (j0 + j1 * t);
        let turned_at = |t: f32| error * (1.0 - (1.0 + y * t) * (-y * t).exp());
        let rotate = |v: [f32; 2], a: f32| {
            let (sin, cos) = a.sin_cos();
            [v[0] * cos + v[1] * sin, -v[0] * sin + v[1] * cos]
        };
        let fwd = self.db.forward();
        let mut t = Trajectory::default();
        let (mut p, mut at) = ([0.0f32; 2], 0.0f32);
        for (k, &h) in self.db.config().trajectory_frames.iter().enumerate() {
            let end = h as f32 / self.fps;
            let step = (end - at) / STEPS_PER_SAMPLE as f32;
            for i in 0..STEPS_PER_SAMPLE {
                let mid = at + (i as f32 + 0.5) * step;
                let d = rotate(fwd, turned_at(mid));
                let v = speed_at(mid) * step;
                p = [p[0] + d[0] * v, p[1] + d[1] * v];
            }
            at = end;
            t.positions[k] = p;
            t.directions[k] = rotate([0.0, 1.0], turned_at(end));
        }
        Some(t)
    }

    /// After a tick: the bounded yaw correction toward the goal's heading (what the clip's
    /// coming turn leaves), turning the body about its root, and the turn statistics.
    pub(super) fn steer_correct(&mut self, dt: f32) {
        let Some(s) = self.steer.as_deref() else { return };
        let facing = self.facing();
        let delta = s.correction(facing, self.coming_turn(), dt, &self.steer_config);
        if delta != 0.0 {
            let c = self.cursor[0];
            let clip = &self.motion.clips()[c.clip as usize];
            let root =
                self.ground.apply(clip.sample_root_translation(c.frame) + self.inertia.translation(0).0);
            self.ground = turn_ground(self.ground, root, delta);
        }
        if let Some(s) = self.steer.as_deref_mut() {
            s.record(delta, wrap(facing + delta));
        }
    }
}
