//! A small hand-made data set for the runtime tests: a five-joint skeleton split into the four
//! paper parts, a walk and a run clip, and graphs whose transitions join matching phases.

#![allow(dead_code, clippy::unwrap_used)]

use std::sync::Arc;

use bpmg_core::graph::{CandidateSource, ClipInfo, PartGraph, PartStats, Transition};
use bpmg_core::parts::{Anchor, Part};
use bpmg_core::{BuildConfig, Clip, GraphSet, Joint, MotionSet, Segmentation, Skeleton};
use glam::{Quat, Vec3};

pub const FRAMES: u32 = 120;
pub const PERIOD: f32 = 40.0;

fn skeleton() -> Skeleton {
    Skeleton::new(
        vec![
            Joint::new("hips", None, Vec3::new(0.0, 1.0, 0.0)),
            Joint::new("leg", Some(0), Vec3::new(0.0, -0.9, 0.0)),
            Joint::new("spine", Some(0), Vec3::new(0.0, 0.5, 0.0)),
            Joint::new("rarm", Some(2), Vec3::new(-0.4, 0.2, 0.0)),
            Joint::new("larm", Some(2), Vec3::new(0.4, 0.2, 0.0)),
        ],
        0,
    )
    .unwrap()
}

/// A periodic gait: every joint swings with the phase `2π f / PERIOD`; the root walks along +Z.
fn clip(name: &str, behaviour: &str, amplitude: f32, speed: f32) -> Clip {
    let mut rot = Vec::new();
    let mut root = Vec::new();
    for f in 0..FRAMES {
        let ph = std::f32::consts::TAU * f as f32 / PERIOD;
        root.push(Vec3::new(0.0, 1.0 + 0.02 * (2.0 * ph).sin(), speed * f as f32));
        rot.push(Quat::from_rotation_y(0.05 * ph.sin()));
        rot.push(Quat::from_rotation_x(amplitude * ph.sin()));
        rot.push(Quat::from_rotation_z(0.1 * amplitude * ph.cos()));
        rot.push(Quat::from_rotation_x(-amplitude * ph.sin()));
        rot.push(Quat::from_rotation_x(amplitude * ph.sin()));
    }
    Clip::new(name, behaviour, 60.0, 5, root, rot, vec![]).unwrap()
}

pub fn motion() -> MotionSet {
    MotionSet::new(skeleton(), vec![clip("walk", "walk", 0.4, 0.02), clip("run", "run", 0.6, 0.05)]).unwrap()
}

/// Per part: transitions at the same phase, with the trunk and arms denser than the legs, and
/// loops back by two periods inside each clip. Every frame is in the component.
pub fn graphs(motion: &MotionSet, parts: usize) -> GraphSet {
    let skel = motion.skeleton();
    let seg = if parts == 1 {
        Segmentation::whole_body(skel)
    } else {
        let part = |name: &str, joints: Vec<usize>, anchor| Part {
            name: name.into(),
            feature_joints: joints.clone(),
            joints,
            anchor,
        };
        Segmentation::new(
            skel,
            vec![
                part("lower_body", vec![0, 1], Anchor::Ground),
                part("trunk", vec![2], Anchor::Root),
                part("right_arm", vec![3], Anchor::Joint(2)),
                part("left_arm", vec![4], Anchor::Joint(2)),
            ],
        )
        .unwrap()
    };
    let frames = [FRAMES, FRAMES];
    let graphs = (0..seg.len())
        .map(|p| {
            let step = if p == 0 { 20 } else { 5 };
            let mut t = Vec::new();
            let mut edge = |a: u32, i: u32, b: u32, j: u32| {
                t.push(Transition {
                    from_clip: a,
                    from_frame: i,
                    to_clip: b,
                    to_frame: j,
                    distance: 0.02 + 0.001 * (i % 7) as f32,
                    blend_frames: 8,
                    source: CandidateSource::Part,
                });
            };
            for i in (0..FRAMES - 12).step_by(step) {
                edge(0, i, 1, i + 1);
                edge(1, i, 0, i + 1);
            }
            for i in (2 * PERIOD as u32..FRAMES - 1).step_by(step) {
                edge(0, i, 0, i - 2 * PERIOD as u32 + 1);
                edge(1, i, 1, i - 2 * PERIOD as u32 + 1);
            }
            PartGraph::new(
                seg.parts()[p].name.clone(),
                &frames,
                vec![true; 2 * FRAMES as usize],
                t,
                PartStats::default(),
            )
        })
        .collect();
    let clips = motion
        .clips()
        .iter()
        .enumerate()
        .map(|(k, c)| ClipInfo {
            name: c.name.clone(),
            behaviour: c.behaviour.clone(),
            behaviour_index: k as u32,
            frames: FRAMES,
        })
        .collect();
    GraphSet::new(
        BuildConfig { fps: 60.0, window: 8, ..BuildConfig::default() },
        seg,
        skel.structure_hash(),
        clips,
        vec!["walk".into(), "run".into()],
        graphs,
    )
    .unwrap()
}

pub fn toy(parts: usize) -> (Arc<GraphSet>, Arc<MotionSet>) {
    let m = motion();
    let g = graphs(&m, parts);
    (Arc::new(g), Arc::new(m))
}

/// Largest per-frame displacement of any joint (model space, root motion included) in the data.
pub fn max_joint_step(motion: &MotionSet) -> f32 {
    let skel = motion.skeleton();
    let n = skel.len();
    let mut best = 0.0f32;
    let (mut r, mut t) = (vec![Quat::IDENTITY; n], vec![Vec3::ZERO; n]);
    let (mut a, mut b) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]);
    for c in motion.clips() {
        for f in 0..c.frames() {
            c.sample(skel, f as f32, &mut r, &mut t);
            skel.local_to_model_positions(&r, &t, &mut b);
            if f > 0 {
                for k in 0..n {
                    best = best.max((b[k] - a[k]).length());
                }
            }
            std::mem::swap(&mut a, &mut b);
        }
    }
    best
}
