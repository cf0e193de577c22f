//! How a part plays: waiting, following its path, staying, playing its run, and the jumps
//! that move it (with their blends).

use super::posing::is_local_seam;
use super::*;

impl Character {
    /// Moves part `p` on by `tau` frames of time, through its plan's boundaries: each step
    /// plays the part's stage until its time runs out or the stage ends.
    pub(super) fn advance_part(&mut self, p: usize, mut tau: f32) {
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
    pub(super) fn play_wait(&mut self, p: usize, tau: &mut f32) {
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
    pub(super) fn play_path(&mut self, p: usize, step: u16, tau: &mut f32) {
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
    pub(super) fn play_stay(&mut self, p: usize, tau: &mut f32) {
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
    pub(super) fn play_run(&mut self, p: usize, tau: &mut f32) {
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
    pub(super) fn play(&mut self, p: usize, tau: &mut f32, frames: f32) -> bool {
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

    pub(super) fn finish_path(&mut self, p: usize) {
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
    pub(super) fn announces(&self, p: usize) -> bool {
        let group = &self.groups[self.group_of[p] as usize];
        matches!(group.state, PlanState::Following { kind: PlanKind::Request, .. })
    }

    /// The transition from `(clip, frame)` a part takes when it runs out of frames: into its
    /// own behaviour if possible, then the smallest distance.
    pub(super) fn emergency_transition(&self, p: usize, clip: usize, frame: u32) -> Option<Transition> {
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
    pub(super) fn spend(&mut self, p: usize, frames: f32) {
        self.inertia.advance(p, frames / self.fps);
    }

    #[inline]
    pub(super) fn move_by(&mut self, p: usize, frames: f32) {
        let c = &mut self.cursors[p];
        c.frame += frames;
        c.advance_fade(frames);
    }

    /// Jumps part `p` along `t` and starts the crossfade from the continuing source.
    pub(super) fn jump(&mut self, p: usize, t: &Transition) {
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
    pub(super) fn inertialize_jump(&mut self, p: usize, t: &Transition, old_ground: Ground) {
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
}
