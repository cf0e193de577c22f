//! Steering a graph character ([`Character::set_steer`]): the goal's speed picks the gait, a
//! request with a landing set takes the body into frames whose coming turn suits the goal
//! (through the same search as every request: time and response first, among the plans that
//! land there), loops land on frames that keep the heading, and a bounded yaw correction turns
//! what the data leaves.

use std::sync::Arc;

use super::{Character, CharacterError, GroupAsk, PlanKind, PlanState, loop_searches};
use crate::runtime::steer::{
    Gaits, Steer, SteerConfig, SteerStats, SteerTables, Steering, turn_ground, wrap,
};
use crate::search::{LandingSet, PartMask};

impl Character {
    /// Steers toward `goal` (a ground velocity, world x and z, file units per second), held
    /// until changed; `None` stops steering (the character keeps its behaviour and heading).
    /// The goal's speed picks the gait ([`gaits`](Self::gaits)) with hysteresis; a behaviour
    /// [`request`](Self::request) wins over the gait until the next goal. A goal too slow to
    /// have a direction keeps the last heading.
    pub fn set_steer(&mut self, goal: Option<Steer>) {
        let Some(goal) = goal.filter(Steer::is_finite) else {
            self.steer = None;
            return;
        };
        match &mut self.steer {
            Some(s) => s.set_goal(goal),
            None => {
                let (facing, tables) = (self.facing(), self.tables_for(self.steer_config.lookahead_s));
                let landing = LandingSet::for_graphs(&self.graphs);
                self.steer = Some(Box::new(Steering::new(goal, tables, facing, landing)));
            }
        }
    }

    /// The steering goal, if the character steers.
    #[must_use]
    pub fn steer(&self) -> Option<Steer> {
        self.steer.as_ref().map(|s| s.goal)
    }

    /// Sets how the character steers (default [`SteerConfig::default`]).
    ///
    /// # Errors
    /// [`CharacterError::BadSteer`] for a field out of range; nothing changes then.
    pub fn set_steer_config(&mut self, config: SteerConfig) -> Result<(), CharacterError> {
        config.validate().map_err(|reason| CharacterError::BadSteer { reason })?;
        self.steer_config = config;
        let tables = self.tables_for(config.lookahead_s);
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

    /// The heading the body travels in now (radians, world, positive left of +Z): the facing
    /// of the clip the motion root plays, smoothed over a stride, placed by the root motion.
    #[must_use]
    pub fn facing(&self) -> f32 {
        let c = &self.cursors[self.shared.root_part];
        wrap(self.ground.yaw + self.steer_tables().tracks.heading(c.clip as usize, c.frame))
    }

    /// The turn the clip the motion root plays makes over the coming lookahead (radians).
    #[must_use]
    pub fn coming_turn(&self) -> f32 {
        let c = &self.cursors[self.shared.root_part];
        self.steer_tables().tracks.coming(c.clip as usize, c.frame)
    }

    /// The steering tables in use: the goal's, else the shared ones (made on first use).
    pub(super) fn steer_tables(&self) -> &SteerTables {
        match &self.steer {
            Some(s) => &s.tables,
            None => self
                .shared
                .steering
                .get_or_init(|| Arc::new(SteerTables::measure(&self.motion, self.steer_config.lookahead_s))),
        }
    }

    fn tables_for(&self, lookahead_s: f32) -> Arc<SteerTables> {
        SteerTables::for_lookahead(&self.shared.steering, &self.motion, lookahead_s)
    }

    /// The root's group: the parts that carry the motion root and steer.
    fn root_group(&self) -> usize {
        self.group_of[self.shared.root_part] as usize
    }

    /// The behaviour the root's group plays or is heading for.
    fn root_gait(&self) -> usize {
        let g = &self.groups[self.root_group()];
        match g.state {
            PlanState::Following { kind: PlanKind::Request, .. } => g.plan.target_behaviour as usize,
            _ => g.behaviour,
        }
    }

    /// Before a tick's sub-steps: the gait for the goal's speed, and a turn through the data
    /// when the coming heading error is large.
    pub(super) fn steer_plan_step(&mut self, dt: f32) {
        let Some(s) = self.steer.as_deref_mut() else { return };
        s.timer_s -= dt;
        if s.timer_s > 0.0 {
            return;
        }
        let (goal, yaw, paused) = (s.goal, s.yaw, s.gait_paused);
        s.timer_s = self.steer_config.replan_interval_s;
        let config = self.steer_config;
        let current = self.root_gait();
        if !paused
            && let Some(gait) = self.steer_tables().gaits.choose(current, goal.speed(), config.hysteresis)
            && gait != current
        {
            // A gait change lands where the coming turn suits the goal if it can, anywhere if not.
            let keep = self.heading_keep(yaw);
            if self.steer_into(gait, keep, PlanKind::Request)
                || self.steer_into(gait, None, PlanKind::Request)
            {
                return;
            }
        }
        let g = &self.groups[self.root_group()];
        let free = matches!(
            g.state,
            PlanState::Free | PlanState::LoopBlocked | PlanState::Following { kind: PlanKind::Loop, .. }
        );
        let Some(yaw) = yaw else { return };
        if !free {
            return;
        }
        let now = wrap(yaw - self.facing());
        let coming = wrap(now - self.coming_turn());
        if coming.abs() <= config.replan_error {
            return;
        }
        // Frames whose coming turn leaves less than half of the error now, and less than
        // continuing would.
        let bound = (0.5 * now.abs()).min(coming.abs());
        let behaviour = self.groups[self.root_group()].behaviour;
        self.steer_into(behaviour, Some((now, bound)), PlanKind::Loop);
    }

    /// The landing rule for heading `yaw`: `(error now, bound)` keeps frames whose coming turn
    /// leaves at most `bound` of the error (at least the replan error, so going straight lands
    /// on frames that go straight).
    fn heading_keep(&self, yaw: Option<f32>) -> Option<(f32, f32)> {
        let now = wrap(yaw? - self.facing());
        Some((now, (0.5 * now.abs()).max(self.steer_config.replan_error)))
    }

    /// Fills the landing set with the frames of `behaviour` that `keep` keeps; whether any.
    fn fill_landing(&mut self, behaviour: usize, (now, bound): (f32, f32)) -> bool {
        let Some(s) = self.steer.as_deref_mut() else { return false };
        let tables = Arc::clone(&s.tables);
        s.landing.clear();
        let g0 = &self.graphs.parts()[0];
        let coming = tables.tracks.coming_per_node();
        let mut any = false;
        for (c, info) in self.graphs.clips().iter().enumerate() {
            if info.behaviour_index as usize != behaviour {
                continue;
            }
            let first = g0.node(c, 0);
            for f in 0..info.frames as usize {
                if wrap(now - coming[first + f]).abs() <= bound {
                    s.landing.insert(first + f);
                    any = true;
                }
            }
        }
        any
    }

    /// Plans the root's group into `behaviour` (landing by `keep` when set) and follows the
    /// plan as `kind`; whether a plan was found.
    fn steer_into(&mut self, behaviour: usize, keep: Option<(f32, f32)>, kind: PlanKind) -> bool {
        if let Some(k) = keep
            && !self.fill_landing(behaviour, k)
        {
            return false;
        }
        let parts = self.groups[self.root_group()].parts;
        if !self.shared.rules[behaviour].allowed.covers(parts) {
            return false;
        }
        let spare = self.live;
        let ask = |config| GroupAsk {
            parts,
            stand_in: PartMask::EMPTY,
            join: None,
            target: behaviour,
            config,
            landing: keep.is_some(),
        };
        // A turn inside the behaviour is planned as its loops are; a gait change as a request.
        let found = match kind {
            PlanKind::Loop => {
                let config = self.config;
                loop_searches(&config).any(|c| self.plan_from_cursors(spare, ask(c)).is_ok())
            }
            PlanKind::Request => self.plan_from_cursors(spare, ask(self.config.search)).is_ok(),
        };
        if !found {
            return false;
        }
        let g = self.adopt(parts, behaviour);
        self.start_plan(g, kind);
        true
    }

    /// A loop of the root's group while steering: into frames of its behaviour whose coming
    /// turn suits the goal. Whether it started one.
    pub(super) fn steer_loop(&mut self, g: usize) -> bool {
        let Some(yaw) = self.steer.as_ref().and_then(|s| s.yaw) else { return false };
        if g != self.root_group() {
            return false;
        }
        let Some(keep) = self.heading_keep(Some(yaw)) else { return false };
        // The precomputed loop from here, when it lands on a frame that suits the goal, is
        // the loop to take (no search).
        let (clip, f) = self.cursors[self.shared.root_part].node();
        let g0 = &self.graphs.parts()[0];
        if f < g0.clip_frames(clip)
            && let Some(plan) = &self.shared.loops[g0.node(clip, f)]
        {
            let landing = g0.node(plan.target_clip as usize, plan.sync_frame);
            let coming = self.steer_tables().tracks.coming_per_node().get(landing).copied().unwrap_or(0.0);
            if wrap(keep.0 - coming).abs() <= keep.1 {
                return false;
            }
        }
        let behaviour = self.groups[g].behaviour;
        if !self.fill_landing(behaviour, keep) {
            return false;
        }
        let parts = self.groups[g].parts;
        let all = PartMask::all(self.cursors.len());
        let ask = |config| GroupAsk {
            parts: all,
            stand_in: all.without(parts),
            join: None,
            target: behaviour,
            config,
            landing: true,
        };
        let config = self.config;
        if !loop_searches(&config).any(|c| self.plan_from_cursors(g, ask(c)).is_ok()) {
            return false;
        }
        self.start_plan(g, PlanKind::Loop);
        true
    }

    /// After a tick's sub-steps: the bounded yaw correction toward the goal's heading (what the
    /// clip's coming turn leaves), turning the body about its root, and the turn statistics.
    pub(super) fn steer_correct(&mut self, dt: f32) {
        let Some(s) = self.steer.as_deref() else { return };
        let facing = self.facing();
        let delta = s.correction(facing, self.coming_turn(), dt, &self.steer_config);
        if delta != 0.0 {
            let root = self.ground.apply(self.root_translation());
            self.ground = turn_ground(self.ground, root, delta);
        }
        if let Some(s) = self.steer.as_deref_mut() {
            s.record(delta, wrap(facing + delta));
        }
    }

    /// A behaviour request pauses the goal's gait choice until the next goal.
    pub(super) fn steer_pause_gait(&mut self) {
        if let Some(s) = self.steer.as_deref_mut() {
            s.gait_paused = true;
        }
    }
}
