//! The [`Player`](super::Player) of a `bpmg_core::runtime::Character`: SMG (one whole-body part) or BPMG (the
//! paper's four parts), with the plan of the last request turned into timeline segments.

use bpmg_core::pose::Pose;
use bpmg_core::runtime::{Character, Gaits, Stage, Steer};
use bpmg_core::search::{PartPlan, TransitionPlan};

use super::{Method, PartActivity, PartTimeline, PartView, RequestOutcome, Segment, SegmentKind};

/// Frames of the target clip the timeline shows after the synchronisation frame.
const TARGET_TAIL: u32 = 30;

/// A runtime character and what the panels need from its last request.
#[derive(Clone, Debug)]
pub struct RuntimeDriver {
    character: Character,
    method: Method,
    timelines: Option<Vec<PartTimeline>>,
    /// Frames since the last request, and its transition time `T`.
    since_request: u32,
    plan_time: u32,
}

impl RuntimeDriver {
    /// Wraps `character`, labelled `method`.
    #[must_use]
    pub fn new(character: Character, method: Method) -> Self {
        Self { character, method, timelines: None, since_request: 0, plan_time: 0 }
    }

    fn clip_name(&self, clip: u32) -> String {
        self.character
            .graphs()
            .clips()
            .get(clip as usize)
            .map_or_else(|| format!("clip {clip}"), |c| c.name.clone())
    }
}

/// The timeline of one part's plan, in frames after the request.
#[must_use]
pub fn part_timeline(
    plan: &TransitionPlan,
    part: &PartPlan,
    clip_name: &dyn Fn(u32) -> String,
    blend_frames: &dyn Fn(u16) -> f32,
) -> PartTimeline {
    let mut segments = Vec::new();
    let target = clip_name(plan.target_clip);
    if part.stays {
        // Already in the target clip: it plays on, time-scaled, until the sync frame.
        segments.push(Segment { clip: target.clone(), start: 0, end: plan.time, kind: SegmentKind::Target });
    } else {
        if part.wait > 0 {
            segments.push(Segment {
                clip: clip_name(part.start_clip),
                start: 0,
                end: part.wait,
                kind: SegmentKind::Wait,
            });
        }
        let path_start = part.wait;
        let path_end = part.wait + part.scaled_length;
        segments.push(Segment {
            clip: target.clone(),
            start: path_start,
            end: path_end,
            kind: SegmentKind::Path,
        });
        // Each jump starts a blend window, as long in display frames as its blend (the
        // crossfade's window, or the inertialization's visible decay) at the path's rate.
        let frame_time = if part.length > 0 { part.scaled_length as f32 / part.length as f32 } else { 1.0 };
        for (at, t) in part.transition_times() {
            let start = at.round() as u32;
            let end = start + ((blend_frames(t.blend_frames) * frame_time).round() as u32).max(1);
            segments.push(Segment { clip: clip_name(t.to_clip), start, end, kind: SegmentKind::Blend });
        }
        if path_end < plan.time {
            segments.push(Segment {
                clip: target.clone(),
                start: path_end,
                end: plan.time,
                kind: SegmentKind::Target,
            });
        }
    }
    segments.push(Segment {
        clip: target,
        start: plan.time,
        end: plan.time + TARGET_TAIL,
        kind: SegmentKind::Target,
    });
    PartTimeline { segments, sync_frame: Some(plan.time) }
}

impl RuntimeDriver {
    /// [`Player::method`](super::Player::method).
    pub fn method(&self) -> Method {
        self.method
    }

    /// [`Player::request`](super::Player::request).
    pub fn request(&mut self, behaviour: usize) -> RequestOutcome {
        let Some(name) = self.character.graphs().behaviours().get(behaviour).cloned() else {
            return RequestOutcome::refused(behaviour, format!("no behaviour #{behaviour}"));
        };
        match self.character.request(&name) {
            Ok(summary) => {
                self.since_request = 0;
                self.plan_time = summary.time;
                if let Some(plan) = self.character.plan() {
                    let name = |c: u32| self.clip_name(c);
                    let (config, fps) = (*self.character.config(), self.character.graphs().config().fps);
                    let blend = |w: u16| config.visible_blend_frames(w, fps);
                    self.timelines =
                        Some(plan.parts.iter().map(|p| part_timeline(plan, p, &name, &blend)).collect());
                }
                RequestOutcome::planned(behaviour, summary.response, summary.time)
            }
            Err(e) => RequestOutcome::refused(behaviour, e.to_string()),
        }
    }

    /// [`Player::request_parts`](super::Player::request_parts).
    pub fn request_parts(&mut self, behaviour: usize, parts: &[String]) -> RequestOutcome {
        let Some(name) = self.character.graphs().behaviours().get(behaviour).cloned() else {
            return RequestOutcome::refused(behaviour, format!("no behaviour #{behaviour}"));
        };
        let served = self.character.parts_named(parts).and_then(|m| self.character.request_parts(&name, m));
        match served {
            Ok(summary) => {
                self.since_request = 0;
                self.plan_time = summary.time;
                // The layered parts' timelines change; the others keep theirs.
                let n = self.character.cursors().len();
                let (config, fps) = (*self.character.config(), self.character.graphs().config().fps);
                let blend = |w: u16| config.visible_blend_frames(w, fps);
                let mut timelines = self.timelines.take().unwrap_or_default();
                timelines.resize_with(n, PartTimeline::default);
                for p in summary.parts.iter() {
                    if let Some((s, pp)) = self.character.part_plan(p) {
                        let plan = TransitionPlan {
                            target_clip: s.target_clip as u32,
                            time: s.time,
                            ..TransitionPlan::default()
                        };
                        timelines[p] = part_timeline(&plan, pp, &|c| self.clip_name(c), &blend);
                    }
                }
                self.timelines = Some(timelines);
                RequestOutcome::planned(behaviour, summary.response, summary.time)
            }
            Err(e) => RequestOutcome::refused(behaviour, e.to_string()),
        }
    }

    /// [`Player::set_blend`](super::Player::set_blend).
    pub fn set_blend(&mut self, blend: bpmg_core::runtime::BlendMode) {
        self.character.set_blend(blend);
    }

    /// [`Player::set_foot_lock`](super::Player::set_foot_lock).
    pub fn set_foot_lock(&mut self, on: bool) {
        // A skeleton without legs has nothing to switch.
        let _ = self.character.set_foot_lock(on);
    }

    /// [`Player::set_steer`](super::Player::set_steer).
    pub fn set_steer(&mut self, goal: Option<Steer>) {
        self.character.set_steer(goal);
    }

    /// [`Player::steer`](super::Player::steer).
    pub fn steer(&self) -> Option<Steer> {
        self.character.steer()
    }

    /// [`Player::facing`](super::Player::facing).
    pub fn facing(&self) -> f32 {
        self.character.facing()
    }

    /// [`Player::gaits`](super::Player::gaits).
    pub fn gaits(&self) -> &Gaits {
        self.character.gaits()
    }

    /// [`Player::tick`](super::Player::tick).
    pub fn tick(&mut self, dt_s: f32) {
        self.character.tick(dt_s);
        self.since_request = self.since_request.saturating_add(1);
    }

    /// [`Player::pose`](super::Player::pose).
    pub fn pose(&self) -> &Pose {
        self.character.pose()
    }

    /// [`Player::behaviour`](super::Player::behaviour).
    pub fn behaviour(&self) -> usize {
        self.character.behaviour_index()
    }

    /// [`Player::parts`](super::Player::parts).
    pub fn parts(&self) -> Vec<PartView> {
        let graphs = self.character.graphs();
        let left = self.plan_time.saturating_sub(self.since_request);
        self.character
            .cursors()
            .iter()
            .enumerate()
            .map(|(p, c)| {
                let info = graphs.clips().get(c.clip as usize);
                let activity = match c.stage {
                    Stage::Idle if self.character.part_blending(p) => {
                        PartActivity::Transition { frames_left: 0, blending: true }
                    }
                    Stage::Idle => PartActivity::Playing,
                    Stage::Waiting => {
                        let origin =
                            self.character.part_plan(p).map_or(0.0, |(_, pp)| pp.origin_frame as f32);
                        PartActivity::Waiting { frames_left: (origin - c.frame).max(0.0).ceil() as u32 }
                    }
                    Stage::OnPath { .. } | Stage::Staying | Stage::InTarget => PartActivity::Transition {
                        frames_left: left,
                        blending: self.character.part_blending(p),
                    },
                };
                PartView {
                    name: graphs
                        .segmentation()
                        .parts()
                        .get(p)
                        .map_or_else(|| format!("part {p}"), |x| x.name.clone()),
                    behaviour: info.map_or(0, |i| i.behaviour_index as usize),
                    clip: info.map_or_else(String::new, |i| i.name.clone()),
                    frame: c.frame,
                    clip_frames: info.map_or(0, |i| i.frames),
                    activity,
                    timeline: self.timelines.as_ref().and_then(|t| t.get(p).cloned()),
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use bpmg_core::Transition;
    use bpmg_core::graph::CandidateSource;

    use super::*;

    fn edge(from: (u32, u32), to: (u32, u32)) -> Transition {
        Transition {
            from_clip: from.0,
            from_frame: from.1,
            to_clip: to.0,
            to_frame: to.1,
            distance: 0.1,
            blend_frames: 10,
            source: CandidateSource::Part,
        }
    }

    fn part(wait: u32, path: Vec<Transition>, length: u32, scaled_length: u32, stays: bool) -> PartPlan {
        PartPlan {
            part: 0,
            start_clip: 0,
            start_frame: 5,
            wait,
            origin_frame: 5 + wait,
            path,
            length,
            scaled_length,
            end_frame: 20,
            distance: 0.1,
            stays,
        }
    }

    #[test]
    fn timeline_has_wait_path_blends_and_sync() {
        let names = |c: u32| ["walk", "run", "jog"][c as usize].to_owned();
        // Wait 4, then walk → jog at once, 6 successor frames, jog → run; 8 edges at rate 0.5.
        let p = part(4, vec![edge((0, 9), (2, 30)), edge((2, 36), (1, 12))], 8, 16, false);
        let plan = TransitionPlan {
            target_behaviour: 1,
            target_clip: 1,
            sync_frame: 25,
            time: 24,
            response: 4,
            parts: vec![p.clone()],
        };
        let t = part_timeline(&plan, &p, &names, &|w| f32::from(w));
        assert_eq!(t.sync_frame, Some(24));
        let kinds: Vec<SegmentKind> = t.segments.iter().map(|s| s.kind).collect();
        use SegmentKind::*;
        assert_eq!(kinds, [Wait, Path, Blend, Blend, Target, Target]);
        let s = &t.segments;
        assert_eq!((s[0].start, s[0].end, s[0].clip.as_str()), (0, 4, "walk"));
        assert_eq!((s[1].start, s[1].end), (4, 20));
        // Blends start at the jumps: path frames 0 and 7 (1 + 6 successors), scaled ×2.
        assert_eq!((s[2].start, s[2].end, s[2].clip.as_str()), (4, 24, "jog"));
        assert_eq!((s[3].start, s[3].end, s[3].clip.as_str()), (18, 38, "run"));
        // In the target from the path's end until the sync frame, then the tail.
        assert_eq!((s[4].start, s[4].end), (20, 24));
        assert_eq!((s[5].start, s[5].clip.as_str()), (24, "run"));
    }

    #[test]
    fn staying_part_plays_the_target_until_sync() {
        let names = |c: u32| format!("clip{c}");
        let p = part(0, Vec::new(), 0, 0, true);
        let plan = TransitionPlan {
            target_behaviour: 0,
            target_clip: 0,
            sync_frame: 40,
            time: 12,
            response: 0,
            parts: vec![],
        };
        let t = part_timeline(&plan, &p, &names, &|w| f32::from(w));
        assert_eq!(t.segments.len(), 2);
        assert_eq!(
            (t.segments[0].kind, t.segments[0].start, t.segments[0].end),
            (SegmentKind::Target, 0, 12)
        );
        assert_eq!(t.sync_frame, Some(12));
    }
}
