//! A simple [`Driver`]: plays the clips of a motion set, crossfading into the first clip of a
//! requested behaviour at once and looping with root-motion alignment. It is the baseline the
//! viewer falls back to when no motion graph could be built.

use std::sync::Arc;

use bpmg_core::{Clip, MotionSet};
use glam::{Affine3A, Quat, Vec3};

use super::{Driver, Method, PartActivity, PartTimeline, PartView, RequestOutcome, Segment, SegmentKind};

/// Crossfade length in frames (the default blend window W).
const BLEND_FRAMES: f32 = 10.0;

#[derive(Clone, Copy, Debug)]
struct Cursor {
    clip: usize,
    frame: f32,
    /// Maps the clip's space into the world: a yaw and a ground translation.
    align: Affine3A,
}

/// Plays clips with crossfades; see the module docs.
#[derive(Clone, Debug)]
pub struct ClipPlayer {
    set: Arc<MotionSet>,
    method: Method,
    current: Cursor,
    /// The cursor being faded out and the fade's progress in frames.
    fading: Option<(Cursor, f32)>,
    behaviour: usize,
    timeline: Option<PartTimeline>,
    since_request: u32,
    rotations: Vec<Quat>,
    translations: Vec<Vec3>,
    fade_rotations: Vec<Quat>,
    fade_translations: Vec<Vec3>,
    transforms: Vec<Affine3A>,
}

impl ClipPlayer {
    /// Starts on the first clip of `set`. `method` is only the label it reports.
    ///
    /// # Panics
    /// Never for a valid motion set (it has at least one clip).
    #[must_use]
    pub fn new(set: Arc<MotionSet>, method: Method) -> Self {
        let n = set.skeleton().len();
        let behaviour = set.clips().first().and_then(|c| set.behaviour_index(&c.behaviour)).unwrap_or(0);
        let mut player = Self {
            current: Cursor { clip: 0, frame: 0.0, align: Affine3A::IDENTITY },
            set,
            method,
            fading: None,
            behaviour,
            timeline: None,
            since_request: 0,
            rotations: vec![Quat::IDENTITY; n],
            translations: vec![Vec3::ZERO; n],
            fade_rotations: vec![Quat::IDENTITY; n],
            fade_translations: vec![Vec3::ZERO; n],
            transforms: vec![Affine3A::IDENTITY; n],
        };
        player.current.align = player.ground(0, 0.0).inverse();
        player.update_pose();
        player
    }

    fn clip(&self, clip: usize) -> &Clip {
        &self.set.clips()[clip]
    }

    /// The clip's root ground frame at `frame`: horizontal root position and heading.
    fn ground(&self, clip: usize, frame: f32) -> Affine3A {
        let c = self.clip(clip);
        let root = self.set.skeleton().root();
        let p = c.sample_root_translation(frame);
        let forward = c.sample_root_rotation(root, frame) * Vec3::Z;
        let yaw = forward.x.atan2(forward.z);
        Affine3A::from_rotation_translation(Quat::from_rotation_y(yaw), Vec3::new(p.x, 0.0, p.z))
    }

    fn advance(&self, cursor: &mut Cursor, frames: f32) {
        cursor.frame += frames;
        let last = (self.clip(cursor.clip).frames().max(2) - 1) as f32;
        while cursor.frame > last {
            // Loop: the clip's start continues where its end left the character.
            cursor.align =
                cursor.align * self.ground(cursor.clip, last) * self.ground(cursor.clip, 0.0).inverse();
            cursor.frame -= last;
        }
    }

    fn sample_world(&self, cursor: &Cursor, rotations: &mut [Quat], translations: &mut [Vec3]) {
        let skeleton = self.set.skeleton();
        self.clip(cursor.clip).sample(skeleton, cursor.frame, rotations, translations);
        let root = skeleton.root();
        let (_, yaw, shift) = cursor.align.to_scale_rotation_translation();
        rotations[root] = yaw * rotations[root];
        translations[root] = yaw * translations[root] + shift;
    }

    fn update_pose(&mut self) {
        let mut rot = std::mem::take(&mut self.rotations);
        let mut tr = std::mem::take(&mut self.translations);
        self.sample_world(&self.current, &mut rot, &mut tr);
        if let Some((from, progress)) = self.fading {
            let mut frot = std::mem::take(&mut self.fade_rotations);
            let mut ftr = std::mem::take(&mut self.fade_translations);
            self.sample_world(&from, &mut frot, &mut ftr);
            // Smoothstep weight: no velocity jump at either end of the fade.
            let t = (progress / BLEND_FRAMES).clamp(0.0, 1.0);
            let w = t * t * (3.0 - 2.0 * t);
            for (r, f) in rot.iter_mut().zip(&frot) {
                *r = bpmg_core::clip::slerp_short(*f, *r, w);
            }
            for (p, f) in tr.iter_mut().zip(&ftr) {
                *p = f.lerp(*p, w);
            }
            self.fade_rotations = frot;
            self.fade_translations = ftr;
        }
        self.set.skeleton().local_to_model(&rot, &tr, &mut self.transforms);
        self.rotations = rot;
        self.translations = tr;
    }
}

impl Driver for ClipPlayer {
    fn method(&self) -> Method {
        self.method
    }

    fn request(&mut self, behaviour: usize) -> RequestOutcome {
        let refused = |why: String| RequestOutcome {
            behaviour,
            response_frames: None,
            transition_frames: None,
            refused: Some(why),
        };
        if behaviour == self.behaviour {
            return refused("already playing it".into());
        }
        let Some(name) = self.set.behaviours().get(behaviour) else {
            return refused(format!("no behaviour #{behaviour}"));
        };
        let Some(clip) = self.set.clips().iter().position(|c| &c.behaviour == name) else {
            return refused(format!("no clip of `{name}`"));
        };
        let from = self.current;
        let align = from.align * self.ground(from.clip, from.frame) * self.ground(clip, 0.0).inverse();
        self.current = Cursor { clip, frame: 0.0, align };
        self.fading = Some((from, 0.0));
        self.behaviour = behaviour;
        self.since_request = 0;
        let clip_name = self.clip(clip).name.clone();
        let blend = BLEND_FRAMES as u32;
        self.timeline = Some(PartTimeline {
            segments: vec![
                Segment { clip: clip_name.clone(), start: 0, end: blend, kind: SegmentKind::Blend },
                Segment { clip: clip_name, start: blend, end: blend + 60, kind: SegmentKind::Target },
            ],
            sync_frame: Some(blend),
        });
        self.update_pose();
        RequestOutcome { behaviour, response_frames: Some(0), transition_frames: Some(blend), refused: None }
    }

    fn tick(&mut self, dt_s: f32) {
        let frames = dt_s * self.clip(self.current.clip).fps();
        let mut current = self.current;
        self.advance(&mut current, frames);
        self.current = current;
        if let Some((mut from, progress)) = self.fading {
            self.advance(&mut from, frames);
            let progress = progress + frames;
            self.fading = (progress < BLEND_FRAMES).then_some((from, progress));
        }
        self.since_request = self.since_request.saturating_add(1);
        self.update_pose();
    }

    fn joint_transforms(&self) -> &[Affine3A] {
        &self.transforms
    }

    fn behaviour(&self) -> usize {
        self.behaviour
    }

    fn parts(&self) -> Vec<PartView> {
        let clip = self.clip(self.current.clip);
        let activity = match self.fading {
            Some((_, progress)) => PartActivity::Transition {
                frames_left: (BLEND_FRAMES - progress).max(0.0) as u32,
                blending: true,
            },
            None => PartActivity::Playing,
        };
        vec![PartView {
            name: bpmg_core::parts::WHOLE_BODY.into(),
            behaviour: self.behaviour,
            clip: clip.name.clone(),
            frame: self.current.frame,
            clip_frames: clip.frames() as u32,
            activity,
            timeline: self.timeline.clone(),
        }]
    }

    fn boxed_clone(&self) -> Box<dyn Driver> {
        Box::new(self.clone())
    }
}
