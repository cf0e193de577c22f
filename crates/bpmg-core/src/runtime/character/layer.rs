//! Layered behaviours: requests for some parts.
//!
//! Every part belongs to one *group*: parts that play one behaviour and follow one plan at a
//! time (a character without layers has one group of every part). A request for some parts
//! ([`Character::request_parts`]) plans only them into the target behaviour — the multi-part
//! search restricted to them ([`crate::search::plan_parts`]): time window and time scaling
//! among them — and takes them out of their groups into a new one, so the other parts keep
//! their behaviour, their plan and their own looping. A later request for the same parts (or
//! the whole body) takes them again: the layer is replaced. When a group arrives in the
//! behaviour of another free group, and its parts play in step with that group's leader, the
//! two merge: the arms that return to the walk walk with the legs again.
//!
//! A layer returning to the lower body's behaviour (a request for it, or a one-shot's end)
//! first asks for a *join* ([`crate::search::Join`]): a path that lands in the lower body's
//! clip at the frame the lower body will be at, so the returning parts are in step when they
//! arrive; where no joining path exists within the horizon it lands where it can, and the
//! group loops on its own until a later plan puts it in step.
//!
//! Where a layered part hangs from a part of another group (the arms from the chest), its top
//! joint keeps the ground-relative seam by default; with
//! [`CharacterConfig::layer_ground_seams`] off it composes its local rotation under what the
//! part above shows (the arms' rotations local to the chest ride a walking trunk), which
//! measured rougher (see that field).
//!
//! [`CharacterConfig::layer_ground_seams`]: super::CharacterConfig::layer_ground_seams
//!
//! Groups live in a pool of one per part plus a spare (each with a plan buffer of one path per
//! part), so requests, loops, returns and merges never allocate after warm-up.

use super::{Character, CharacterError, GroupAsk, PlanKind, PlanState, PlanSummary, RequestError, Stage};
use crate::graph::GraphSet;
use crate::motion::MotionSet;
use crate::search::{Join, PartMask, TransitionPlan};

/// A group of parts playing one behaviour.
#[derive(Clone, Debug)]
pub(super) struct Group {
    /// Its parts (empty for a spare).
    pub(super) parts: PartMask,
    /// The behaviour it plays when free (it loops into it); while it follows a request, the
    /// parts' own behaviours are in `Character::part_behaviour`.
    pub(super) behaviour: usize,
    /// Its plan buffer: one entry per part of the character, those of its parts valid while
    /// it follows a plan.
    pub(super) plan: TransitionPlan,
    pub(super) state: PlanState,
}

/// What one behaviour may do in a request, resolved from the motion set's specs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct BehaviourRule {
    /// The parts it may drive.
    pub(super) allowed: PartMask,
    /// Whether a layer in it returns to the base behaviour at its clip's end.
    pub(super) one_shot: bool,
}

/// The parts named by `names` (part names of `graphs`' segmentation, or
/// [`crate::parts::ALIASES`]).
pub(crate) fn parts_named<S: AsRef<str>>(graphs: &GraphSet, names: &[S]) -> Result<PartMask, String> {
    crate::parts::mask_named(|n| graphs.parts().iter().position(|g| g.part == n), names)
}

/// The per-behaviour rules of `motion`'s specs, with their part names checked.
pub(super) fn rules(graphs: &GraphSet, motion: &MotionSet) -> Result<Vec<BehaviourRule>, CharacterError> {
    let all = PartMask::all(graphs.parts().len());
    graphs
        .behaviours()
        .iter()
        .map(|b| {
            let Some(spec) = motion.behaviour_spec(b) else {
                return Ok(BehaviourRule { allowed: all, one_shot: false });
            };
            let allowed = match &spec.parts {
                Some(names) => parts_named(graphs, names).map_err(|what| CharacterError::BadSpec {
                    behaviour: b.clone(),
                    what,
                    known: graphs.parts().iter().map(|g| g.part.clone()).collect(),
                })?,
                None => all,
            };
            Ok(BehaviourRule { allowed, one_shot: spec.one_shot })
        })
        .collect()
}

impl Character {
    /// Plans a transition to `behaviour` for the parts of `parts` only (a layer: the arms
    /// wave while the legs walk). They plan through their own graphs, synchronised among
    /// themselves — the multi-part search restricted to them, with the same response, time
    /// window and blending as a whole-body request — while the other parts keep their
    /// behaviour and loop on their own. A later request for the same parts, or the whole body
    /// ([`request`](Self::request)), replaces the layer; a layer in a one-shot behaviour (the
    /// manifest's `one_shot`) returns its parts to the lower body's behaviour when its clip
    /// ends. `parts` covering every part is a whole-body request. On an error nothing
    /// changes: the parts may not be the character's, the behaviour may not drive them (the
    /// manifest's `parts`), or the search finds no way.
    pub fn request_parts(&mut self, behaviour: &str, parts: PartMask) -> Result<PlanSummary, RequestError> {
        self.request_inner(behaviour, parts)
    }

    /// The parts named (part names, or the aliases `arms` and `upper`), for
    /// [`request_parts`](Self::request_parts).
    pub fn parts_named<S: AsRef<str>>(&self, names: &[S]) -> Result<PartMask, RequestError> {
        parts_named(&self.graphs, names)
            .map_err(|what| RequestError::BadParts { what, known: self.part_names() })
    }

    /// The name of every part, in part order.
    #[must_use]
    pub fn part_names(&self) -> Vec<String> {
        self.graphs.parts().iter().map(|g| g.part.clone()).collect()
    }

    /// The names of the parts of `parts`.
    fn names_of(&self, parts: PartMask) -> Vec<String> {
        parts.iter().filter_map(|p| self.graphs.parts().get(p)).map(|g| g.part.clone()).collect()
    }

    /// The behaviour part `p` plays (the previous one until its request arrives), or `None`
    /// for a part index out of range. [`behaviour`](Self::behaviour) is the lower body's.
    #[must_use]
    pub fn part_behaviour(&self, p: usize) -> Option<&str> {
        self.part_behaviour_index(p).map(|b| self.graphs.behaviours()[b].as_str())
    }

    /// Index of [`part_behaviour`](Self::part_behaviour).
    #[must_use]
    pub fn part_behaviour_index(&self, p: usize) -> Option<usize> {
        self.part_behaviour.get(p).map(|&b| usize::from(b))
    }

    /// Whether some parts play in a layer of their own (another group than the lower body's).
    #[must_use]
    pub fn layered(&self) -> bool {
        self.live > 1
    }

    /// The parts that play and plan together with part `p` (its layer, or the base): every
    /// part for a character without layers.
    #[must_use]
    pub fn group_of_part(&self, p: usize) -> PartMask {
        self.group_of.get(p).map_or(PartMask::EMPTY, |&g| self.groups[g as usize].parts)
    }

    /// Part `p`'s share of the requested plan it follows (a whole-body request or a layer's),
    /// if one is under way, with the plan's summary.
    #[must_use]
    pub fn part_plan(&self, p: usize) -> Option<(PlanSummary, &crate::search::PartPlan)> {
        let group = &self.groups[*self.group_of.get(p)? as usize];
        if !self.announces(p) {
            return None;
        }
        let plan = &group.plan;
        let summary = PlanSummary {
            behaviour: plan.target_behaviour as usize,
            time: plan.time,
            response: plan.response,
            target_clip: plan.target_clip as usize,
            sync_frame: plan.sync_frame,
            parts: group.parts,
        };
        Some((summary, &plan.parts[p]))
    }

    pub(super) fn request_inner(
        &mut self,
        behaviour: &str,
        parts: PartMask,
    ) -> Result<PlanSummary, RequestError> {
        let graphs = std::sync::Arc::clone(&self.graphs);
        let target = graphs.behaviour_index(behaviour).ok_or_else(|| RequestError::UnknownBehaviour {
            name: behaviour.to_owned(),
            known: graphs.behaviours().to_vec(),
        })?;
        let all = PartMask::all(self.cursors.len());
        if parts.is_empty() || !all.covers(parts) {
            return Err(RequestError::BadParts {
                what: format!(
                    "part mask {:#x} names none of the {} parts, or others",
                    parts.0,
                    self.cursors.len()
                ),
                known: self.part_names(),
            });
        }
        let allowed = self.shared.rules[target].allowed;
        if !allowed.covers(parts) {
            return Err(RequestError::PartsNotAllowed {
                behaviour: behaviour.to_owned(),
                requested: if parts == all { vec!["the whole body".into()] } else { self.names_of(parts) },
                allowed: self.names_of(allowed),
            });
        }
        // Plan into the spare group; on an error nothing else was touched.
        let spare = self.live;
        let config = self.config.search;
        let join = self.join_for(parts, target);
        let ask = GroupAsk { parts, stand_in: PartMask::EMPTY, join: None, target, config, landing: false };
        let joined =
            join.is_some_and(|j| self.plan_from_cursors(spare, GroupAsk { join: Some(j), ..ask }).is_ok());
        if !joined {
            self.plan_from_cursors(spare, ask).map_err(|fail| RequestError::Unreachable {
                behaviour: behaviour.to_owned(),
                source: fail.into_error(&graphs, target, &config),
            })?;
        }
        let g = self.adopt(parts, target);
        self.start_plan(g, PlanKind::Request);
        let p = &self.groups[g].plan;
        Ok(PlanSummary {
            behaviour: target,
            time: p.time,
            response: p.response,
            target_clip: p.target_clip as usize,
            sync_frame: p.sync_frame,
            parts,
        })
    }

    /// The join a request of `parts` into `target` should keep: landing in step with the lower
    /// body's group when it plays `target` freely and the request leaves it alone.
    fn join_for(&self, parts: PartMask, target: usize) -> Option<Join> {
        let root = self.shared.root_part;
        let base = &self.groups[self.group_of[root] as usize];
        if parts.contains(root) || base.state != PlanState::Free || base.behaviour != target {
            return None;
        }
        let (clip, frame) = self.cursors[root].node();
        let g = self.graphs.part(root);
        let run_end = self.shared.run_end[root][g.node(clip, frame)];
        // The base loops once it is within the margin of its run's end: land before that.
        let last = run_end.checked_sub(self.config.loop_margin_frames)?;
        (last > frame).then_some(Join { clip: clip as u32, frame, last })
    }

    /// Makes the spare group (whose plan was just made) the group of `parts`, taking them out
    /// of the groups they were in (a group left empty becomes a spare; one following a plan
    /// keeps following it with its other parts). Returns the new group's index.
    pub(super) fn adopt(&mut self, parts: PartMask, target: usize) -> usize {
        let new = self.live;
        self.live += 1;
        for g in 0..new {
            let group = &mut self.groups[g];
            group.parts = group.parts.without(parts);
        }
        let group = &mut self.groups[new];
        group.parts = parts;
        group.behaviour = target;
        group.state = PlanState::Free;
        let mut g = 0;
        let mut adopted = new;
        while g < self.live {
            if self.groups[g].parts.is_empty() {
                // Swap the last live group into its place (its buffers stay in the pool).
                self.live -= 1;
                self.groups.swap(g, self.live);
                if adopted == self.live {
                    adopted = g;
                }
            } else {
                g += 1;
            }
        }
        self.regroup();
        adopted
    }

    /// Group `g` (a layer in a one-shot behaviour, at its clip's end) plans its way back to
    /// the lower body's behaviour — in step with it where it can — as a request (its parts'
    /// starts and arrival are reported). Whether a plan was found.
    pub(super) fn plan_return(&mut self, g: usize) -> bool {
        let parts = self.groups[g].parts;
        let base = usize::from(self.part_behaviour[self.shared.root_part]);
        let config = self.config.search;
        let join = self.join_for(parts, base);
        let ask =
            GroupAsk { parts, stand_in: PartMask::EMPTY, join: None, target: base, config, landing: false };
        let ok = join.is_some_and(|j| self.plan_from_cursors(g, GroupAsk { join: Some(j), ..ask }).is_ok())
            || self.plan_from_cursors(g, ask).is_ok();
        if ok {
            self.start_plan(g, PlanKind::Request);
        }
        ok
    }

    /// Group `g`, a layer playing the lower body's behaviour out of its step (it came back
    /// where no joining path existed), loops into the lower body's step where a joining path
    /// exists now, silently; it then merges with the lower body's group. Whether it did.
    pub(super) fn plan_join_loop(&mut self, g: usize) -> bool {
        let (parts, behaviour) = (self.groups[g].parts, self.groups[g].behaviour);
        let Some(join) = self.join_for(parts, behaviour) else { return false };
        let config = crate::search::SearchConfig { allow_stay: false, ..self.config.search };
        let ask = GroupAsk {
            parts,
            stand_in: PartMask::EMPTY,
            join: Some(join),
            target: behaviour,
            config,
            landing: false,
        };
        let ok = self.plan_from_cursors(g, ask).is_ok();
        if ok {
            self.start_plan(g, PlanKind::Loop);
        }
        ok
    }

    /// Merges every free group into another free group in the same behaviour whose leader it
    /// plays in step with (same clip, within the phase lock's reach), so they plan and loop
    /// together again.
    pub(super) fn merge_groups(&mut self) {
        let mut merged = false;
        let mut a = 0;
        while a < self.live {
            let mut b = a + 1;
            while b < self.live {
                if self.in_step(a, b) {
                    let parts = self.groups[b].parts;
                    self.groups[a].parts = self.groups[a].parts.with(parts);
                    self.groups[b].parts = PartMask::EMPTY;
                    self.live -= 1;
                    self.groups.swap(b, self.live);
                    merged = true;
                } else {
                    b += 1;
                }
            }
            a += 1;
        }
        if merged {
            self.regroup();
        }
    }

    /// Whether groups `a` and `b` may merge: both free in one behaviour, every part of each
    /// on the other's leader's clip within [`super::MAX_PHASE_LAG`] frames.
    fn in_step(&self, a: usize, b: usize) -> bool {
        let (ga, gb) = (&self.groups[a], &self.groups[b]);
        if ga.state != PlanState::Free || gb.state != PlanState::Free || ga.behaviour != gb.behaviour {
            return false;
        }
        let lead = self.leader(ga.parts);
        let l = &self.cursors[lead];
        ga.parts.with(gb.parts).iter().all(|p| {
            let c = &self.cursors[p];
            c.clip == l.clip
                && (c.frame - l.frame).abs() <= super::MAX_PHASE_LAG
                && matches!(c.stage, Stage::Idle | Stage::InTarget)
        })
    }

    /// The part a group's others are kept in step with: the root's part, else its first.
    pub(super) fn leader(&self, parts: PartMask) -> usize {
        let root = self.shared.root_part;
        if parts.contains(root) { root } else { parts.iter().next().unwrap_or(root) }
    }

    /// Rebuilds `group_of` and the seams composed locally from the groups.
    fn regroup(&mut self) {
        for g in 0..self.live {
            for p in self.groups[g].parts.iter() {
                self.group_of[p] = g as u8;
            }
        }
        let mut local = 0u64;
        if !self.config.layer_ground_seams {
            for (k, (seam, &above)) in self.shared.seams.iter().zip(&self.shared.seam_above).enumerate() {
                if k < 64 && self.group_of[seam.part as usize] != self.group_of[above as usize] {
                    local |= 1 << k;
                }
            }
        }
        self.local_seams = local;
    }

    /// One group of every part, free in `behaviour` (no layers).
    pub(super) fn reset_groups(&mut self, behaviour: usize) {
        let n = self.cursors.len();
        self.live = 1;
        for (k, group) in self.groups.iter_mut().enumerate() {
            group.parts = if k == 0 { PartMask::all(n) } else { PartMask::EMPTY };
            group.behaviour = behaviour;
            group.state = PlanState::Free;
        }
        self.part_behaviour.iter_mut().for_each(|b| *b = behaviour as u16);
        self.regroup();
    }
}
