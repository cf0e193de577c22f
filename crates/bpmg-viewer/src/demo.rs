//! A small procedural figure (CMU joint names, two gaits) for the viewer's own tests and for a
//! first look when no data folder is at hand (`--demo`). Real data comes from
//! `assets/locomotion` or `--data`.

use bpmg_core::{Clip, Joint, MotionSet, Skeleton};
use glam::{Quat, Vec3};

/// Joints: (name, parent, offset in metres).
const JOINTS: [(&str, Option<usize>, [f32; 3]); 19] = [
    ("Hips", None, [0.0, 0.95, 0.0]),
    ("LeftUpLeg", Some(0), [0.10, -0.05, 0.0]),
    ("LeftLeg", Some(1), [0.0, -0.42, 0.0]),
    ("LeftFoot", Some(2), [0.0, -0.42, 0.0]),
    ("RightUpLeg", Some(0), [-0.10, -0.05, 0.0]),
    ("RightLeg", Some(4), [0.0, -0.42, 0.0]),
    ("RightFoot", Some(5), [0.0, -0.42, 0.0]),
    ("Spine", Some(0), [0.0, 0.12, 0.0]),
    ("Spine1", Some(7), [0.0, 0.22, 0.0]),
    ("Neck", Some(8), [0.0, 0.20, 0.0]),
    ("Head", Some(9), [0.0, 0.10, 0.02]),
    ("LeftShoulder", Some(8), [0.06, 0.16, 0.0]),
    ("LeftArm", Some(11), [0.14, 0.0, 0.0]),
    ("LeftForeArm", Some(12), [0.0, -0.28, 0.0]),
    ("LeftHand", Some(13), [0.0, -0.26, 0.0]),
    ("RightShoulder", Some(8), [-0.06, 0.16, 0.0]),
    ("RightArm", Some(15), [-0.14, 0.0, 0.0]),
    ("RightForeArm", Some(16), [0.0, -0.28, 0.0]),
    ("RightHand", Some(17), [0.0, -0.26, 0.0]),
];

/// The demo skeleton.
///
/// # Panics
/// Never: the table above is a valid hierarchy (checked by the tests).
#[must_use]
pub fn skeleton() -> Skeleton {
    let mut joints: Vec<Joint> =
        JOINTS.iter().map(|(n, p, o)| Joint::new(*n, *p, Vec3::from_array(*o))).collect();
    joints[3].end_sites.push(Vec3::new(0.0, -0.06, 0.14));
    joints[6].end_sites.push(Vec3::new(0.0, -0.06, 0.14));
    joints[10].end_sites.push(Vec3::new(0.0, 0.16, 0.0));
    #[allow(clippy::expect_used)] // A constant table, not input.
    Skeleton::new(joints, 0).expect("the demo skeleton is valid")
}

/// Gait parameters.
struct Gait {
    name: &'static str,
    speed_m_s: f32,
    cadence_hz: f32,
    hip_swing: f32,
    knee_bend: f32,
    arm_swing: f32,
    elbow_bend: f32,
    lean: f32,
}

const GAITS: [Gait; 3] = [
    Gait {
        name: "walk",
        speed_m_s: 1.3,
        cadence_hz: 0.9,
        hip_swing: 0.45,
        knee_bend: 0.6,
        arm_swing: 0.35,
        elbow_bend: 0.25,
        lean: 0.04,
    },
    Gait {
        name: "run",
        speed_m_s: 3.2,
        cadence_hz: 1.4,
        hip_swing: 0.7,
        knee_bend: 1.4,
        arm_swing: 0.6,
        elbow_bend: 1.4,
        lean: 0.18,
    },
    Gait {
        name: "stand",
        speed_m_s: 0.0,
        cadence_hz: 0.25,
        hip_swing: 0.0,
        knee_bend: 0.05,
        arm_swing: 0.05,
        elbow_bend: 0.1,
        lean: 0.0,
    },
];

fn clip(skeleton: &Skeleton, gait: &Gait) -> Clip {
    let fps = 60.0;
    // Whole cycles, so the clip loops without a jump.
    let cycles = (2.0 * gait.cadence_hz).round().max(1.0);
    let frames = (cycles / gait.cadence_hz * fps).round() as usize + 1;
    let n = skeleton.len();
    let mut rotations = Vec::with_capacity(frames * n);
    let mut root = Vec::with_capacity(frames);
    for f in 0..frames {
        let t = f as f32 / fps;
        let phase = std::f32::consts::TAU * gait.cadence_hz * t;
        let bob = 0.02 * (2.0 * phase).cos() * gait.speed_m_s.min(1.0) - 0.03 * gait.knee_bend;
        root.push(Vec3::new(0.0, 0.95 + bob, gait.speed_m_s * t));
        let mut r = [Quat::IDENTITY; 19];
        // Legs swing forward (+Z) for negative X rotations; knees bend backwards.
        let left = phase.sin();
        r[1] = Quat::from_rotation_x(-gait.hip_swing * left);
        r[4] = Quat::from_rotation_x(gait.hip_swing * left);
        r[2] = Quat::from_rotation_x(gait.knee_bend * (0.5 + 0.5 * (phase + 1.2).sin()).powi(2));
        r[5] = Quat::from_rotation_x(gait.knee_bend * (0.5 - 0.5 * (phase + 1.2).sin()).powi(2));
        r[7] = Quat::from_rotation_x(gait.lean) * Quat::from_rotation_y(0.08 * left * gait.hip_swing);
        r[9] = Quat::from_rotation_x(-gait.lean);
        // Arms swing against the legs.
        r[12] = Quat::from_rotation_x(gait.arm_swing * left);
        r[16] = Quat::from_rotation_x(-gait.arm_swing * left);
        r[13] = Quat::from_rotation_x(-gait.elbow_bend);
        r[17] = Quat::from_rotation_x(-gait.elbow_bend);
        if gait.speed_m_s == 0.0 {
            r[0] = Quat::from_rotation_y(0.05 * phase.sin());
        }
        rotations.extend_from_slice(&r[..n]);
    }
    #[allow(clippy::expect_used)] // Generated finite data of the right shape.
    Clip::new(gait.name, gait.name, fps, n, root, rotations, Vec::new()).expect("the demo clip is valid")
}

/// The demo motion set: `walk`, `run`, `stand`.
///
/// # Panics
/// Never (see [`skeleton`]).
#[must_use]
pub fn motion_set() -> MotionSet {
    let skeleton = skeleton();
    let clips = GAITS.iter().map(|g| clip(&skeleton, g)).collect();
    #[allow(clippy::expect_used)] // Clips built for this skeleton.
    MotionSet::new(skeleton, clips).expect("the demo clips fit the skeleton")
}

#[cfg(test)]
mod tests {
    #[test]
    fn demo_is_valid() {
        let set = super::motion_set();
        assert_eq!(set.behaviours(), ["walk", "run", "stand"]);
        assert!(set.clips().iter().all(|c| c.frames() > 60));
    }
}
