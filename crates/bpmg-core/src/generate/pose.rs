//! One frame of the gait: pelvis and root from the gait phase, legs by analytic two-bone IK onto
//! the planned feet, trunk lean and counter-rotation, a level head, swinging arms.

use std::f32::consts::{FRAC_PI_2, TAU};

use glam::{Mat3, Quat, Vec3};

use super::gait::{Foot, FootPlanner, FootPose, GaitParams, Timeline};
use super::skel::{self, FootGeometry, JOINTS};

/// Largest hip-to-ankle distance used, as a fraction of thigh + shin: a fully straight knee
/// makes the knee direction undefined.
const MAX_REACH: f32 = 0.999;
/// Below this height (units) a swinging foot is placed exactly where planned.
const SLACK_FREE_HEIGHT: f32 = 0.25;
/// Allowance per unit of height above that.
const SLACK_PER_HEIGHT: f32 = 2.0;
/// The most a swinging foot may pass above its planned path, in units.
const MAX_SLACK: f32 = 2.0;
/// Gravity in skeleton units per second squared.
const GRAVITY_UNITS: f32 = 9.81 / super::METRES_PER_UNIT;
/// How far ahead along the path the head looks in a turn, seconds.
const LOOK_AHEAD_S: f32 = 0.4;
/// The share of the lean into a turn that moves the hips toward the inside (the rest of the
/// body's tilt is in the trunk).
const BANK_SHIFT: f32 = 0.8;
/// The share of the lean the pelvis takes; the trunk takes the rest.
const PELVIS_BANK: f32 = 0.4;
/// Sharpness of the soft minimum that keeps the hips low enough for both legs (units).
const SOFTMIN_K: f32 = 0.1;

/// A rotation that takes the rest frame (bone direction `rest_dir`, forward +Z) to the frame with
/// bone direction `dir` and hinge axis `hinge` (perpendicular to `dir`).
fn bone_rotation(rest_dir: Vec3, dir: Vec3, hinge: Vec3) -> Quat {
    let p0 = (Vec3::Z - rest_dir * rest_dir.dot(Vec3::Z)).normalize();
    let rest = Mat3::from_cols(rest_dir, p0, rest_dir.cross(p0));
    let target = Mat3::from_cols(dir, hinge.cross(dir), hinge);
    Quat::from_mat3(&(target * rest.transpose())).normalize()
}

/// Analytic two-bone IK: world rotations of thigh and shin that put the ankle at `target` (or as
/// close as the leg reaches) with the knee bending toward `pole`.
pub(crate) fn leg_ik(hip: Vec3, target: Vec3, pole: Vec3, foot: Foot) -> (Quat, Quat) {
    let (l1, l2) = skel::leg_lengths();
    let (mut rest_thigh, mut rest_shin) = skel::leg_rest_dirs();
    if foot == Foot::Right {
        rest_thigh = skel::mirror_x(rest_thigh);
        rest_shin = skel::mirror_x(rest_shin);
    }
    let v = target - hip;
    let u = v.normalize_or(Vec3::NEG_Y);
    let d = v.length().clamp((l1 - l2).abs() + 1e-3, MAX_REACH * (l1 + l2));
    // The knee bends toward the pole direction, perpendicular to the hip-ankle line.
    let w = (pole - u * pole.dot(u)).normalize_or(u.any_orthonormal_vector());
    let cos_a = ((l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d)).clamp(-1.0, 1.0);
    let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
    let knee = hip + l1 * (cos_a * u + sin_a * w);
    let ankle = hip + d * u;
    let hinge = u.cross(w);
    let thigh = bone_rotation(rest_thigh, (knee - hip) / l1, hinge);
    let shin = bone_rotation(rest_shin, (ankle - knee).normalize_or(u), hinge);
    (thigh, shin)
}

/// The hip joint of `foot` relative to the root, for pelvis rotation `pelvis`.
fn hip_offset(pelvis: Quat, foot: Foot) -> Vec3 {
    let off = skel::hip_offset();
    pelvis * if foot == Foot::Right { skel::mirror_x(off) } else { off }
}

/// The highest root height at which the leg still reaches the planned ankle.
fn max_root_height(root_xz: Vec3, pelvis: Quat, foot: Foot, ankle: Vec3) -> f32 {
    let (l1, l2) = skel::leg_lengths();
    let off = hip_offset(pelvis, foot);
    let hip = root_xz + Vec3::new(off.x, 0.0, off.z);
    let dh = Vec3::new(ankle.x - hip.x, 0.0, ankle.z - hip.z).length();
    let reach = MAX_REACH * (l1 + l2) * 0.9995;
    ankle.y + (reach * reach - dh * dh).max(0.0).sqrt() - off.y
}

/// A smooth minimum below all of `values` (log-sum-exp), so the hips never rise out of reach.
fn softmin(values: &[f32]) -> f32 {
    let m = values.iter().copied().fold(f32::INFINITY, f32::min);
    let sum: f32 = values.iter().map(|v| (-(v - m) / SOFTMIN_K).exp()).sum();
    m - SOFTMIN_K * sum.ln()
}

/// Straight-leg standing height of the root above the ground.
fn standing_height() -> f32 {
    let (l1, l2) = skel::leg_lengths();
    -skel::hip_offset().y + l1 + l2 + FootGeometry::new(1.0).ankle_height
}

/// What a frame needs before its hip height is known.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FramePlan {
    sigma: f32,
    /// Gait-cycle phase: 0 at left heel strike, 0.5 at right heel strike.
    phase: f32,
    lean: f32,
    yaw: f32,
    list: f32,
    tilt: f32,
    pelvis: Quat,
    root_xz: Vec3,
    /// Turning clips: the heading of the path at the root and a little ahead (where the head
    /// looks), and the lean into the turn (radians, positive toward +X, the left).
    heading: f32,
    look: f32,
    bank: f32,
    feet: [FootPose; 2],
    /// The hip height the gait asks for.
    pub(crate) wanted: f32,
    /// The highest hip height at which both legs reach their feet.
    pub(crate) limit: f32,
}

/// Plans the frame at step coordinate `sigma`: pelvis, root on the ground plane, both feet.
pub(crate) fn plan(
    params: &GaitParams,
    timeline: &Timeline,
    planner: &FootPlanner<'_>,
    sigma: f32,
) -> FramePlan {
    let beta = params.duty_factor;
    let phase = (sigma / 2.0).rem_euclid(1.0);
    let cycle = |shift: f32| (TAU * (phase - shift)).cos();
    let lean = (params.trunk_lean_deg + timeline.lean_offset_deg(sigma)).to_radians();

    // Pelvis: the swing-side hip goes forward and drops a little.
    let yaw = -params.pelvis_yaw_deg.to_radians() * cycle(0.0);
    let list = params.pelvis_list_deg.to_radians() * (TAU * phase).sin();
    let tilt = 0.3 * lean;
    let pelvis = Quat::from_rotation_y(yaw) * Quat::from_rotation_x(tilt) * Quat::from_rotation_z(list);

    // The hips shift over the stance foot (mid-stance of the left foot at phase β/2).
    let x = params.sway * cycle(beta / 2.0);
    let mut root_xz = Vec3::new(x, 0.0, timeline.root_z(sigma));
    let (mut pelvis, mut heading, mut look, mut bank) = (pelvis, 0.0, 0.0, 0.0);
    if let Some(bend) = planner.bend {
        // Leaning into the turn as a body balancing its centripetal acceleration does: the
        // hips move toward the inside, the pelvis and (more) the trunk tilt with them.
        let z = root_xz.z;
        let v = params.speed_units();
        bank = (v * v * bend.curvature(z) / GRAVITY_UNITS).atan();
        heading = bend.heading(z);
        look = bend.heading(z + LOOK_AHEAD_S * v);
        root_xz.x += BANK_SHIFT * standing_height() * bank.tan();
        pelvis = Quat::from_rotation_y(heading) * Quat::from_rotation_z(-PELVIS_BANK * bank) * pelvis;
        root_xz = bend.map(root_xz);
    }
    let planned = [Foot::Left, Foot::Right].map(|f| planner.pose(f, sigma));
    let feet = planned.map(|p| p.0);
    // Walking vaults over the stance leg (hips highest at mid-stance); running is lowest at
    // mid-stance and highest in flight.
    let bob = params.bob * (2.0 * TAU * (phase - beta / 2.0)).cos();
    let wanted = standing_height() - params.crouch + if params.flight { -bob } else { bob };
    // A foot high in its swing need not be reached exactly: rather than pull the hips down for
    // it, the leg straightens and the foot passes a little above its path (the reachable point
    // lies between hip and target, so never lower). Near the ground the allowance vanishes.
    let limit_of = |foot: Foot, (pose, swing): (FootPose, Option<f32>)| {
        let slack = swing.map_or(0.0, |_| {
            let lowest = FootGeometry::new(foot.sign()).lowest(pose.ankle, pose.foot, pose.toe);
            (SLACK_PER_HEIGHT * (lowest - SLACK_FREE_HEIGHT)).clamp(0.0, MAX_SLACK)
        });
        max_root_height(root_xz, pelvis, foot, pose.ankle) + slack
    };
    let limit = limit_of(Foot::Left, planned[0]).min(limit_of(Foot::Right, planned[1]));
    FramePlan {
        sigma,
        phase,
        lean,
        yaw,
        list,
        tilt,
        pelvis,
        root_xz,
        heading,
        look,
        bank,
        feet,
        wanted,
        limit,
    }
}

/// Largest vertical acceleration of the hips used to dip ahead of a long reach, units/s²:
/// about 0.35 g walking, 0.9 g running.
fn max_accel(params: &GaitParams) -> f32 {
    if params.flight { 150.0 } else { 60.0 }
}

/// Hip heights for consecutive frames: as wanted, but below what the legs reach, dipping early
/// and smoothly (bounded acceleration) where a foot is far away, rather than dropping in the
/// last frames before a heel strike.
pub(crate) fn hip_heights(params: &GaitParams, plans: &[FramePlan], fps: f32) -> Vec<f32> {
    let accel = max_accel(params);
    let n = plans.len();
    let window = (0.4 * fps).ceil() as usize;
    let dt = 1.0 / fps;
    // Lower envelope of parabolas hung from every frame's limit: never above a limit, and its
    // curvature is bounded by the acceleration.
    let envelope: Vec<f32> = (0..n)
        .map(|i| {
            let lo = i.saturating_sub(window);
            let hi = (i + window + 1).min(n);
            (lo..hi)
                .map(|j| {
                    let t = (i as f32 - j as f32) * dt;
                    plans[j].limit + 0.5 * accel * t * t
                })
                .fold(f32::INFINITY, f32::min)
        })
        .collect();
    // Binomial smoothing takes out the corners where the envelope switches parabolas; the
    // margin keeps the smoothed curve under the limits it was hung from.
    let taps = [1.0, 4.0, 6.0, 4.0, 1.0];
    (0..n)
        .map(|i| {
            let (mut sum, mut weight) = (0.0, 0.0);
            for (k, w) in taps.iter().enumerate() {
                if let Some(v) = (i + k).checked_sub(2).and_then(|j| envelope.get(j)) {
                    sum += w * v;
                    weight += w;
                }
            }
            let smooth = sum / weight - 0.02;
            softmin(&[plans[i].wanted, smooth]).min(plans[i].limit)
        })
        .collect()
}

/// Root translation and local rotations of all joints for a planned frame at hip height `y`.
pub(crate) fn solve(
    params: &GaitParams,
    timeline: &Timeline,
    plan: &FramePlan,
    y: f32,
    rotations: &mut [Quat; JOINTS],
) -> Vec3 {
    let FramePlan { sigma, phase, lean, yaw, list, tilt, pelvis, root_xz, heading, look, bank, .. } = *plan;
    let cycle = |shift: f32| (TAU * (phase - shift)).cos();
    let root = root_xz + Vec3::Y * y;
    let feet = [(Foot::Left, plan.feet[0]), (Foot::Right, plan.feet[1])];
    rotations.fill(Quat::IDENTITY);
    rotations[skel::HIPS] = pelvis;
    for (foot, pose) in feet {
        let hip = root + hip_offset(pelvis, foot);
        let (thigh, shin) = leg_ik(hip, pose.ankle, pose.forward, foot);
        let (up, leg, ft, toe) = match foot {
            Foot::Left => (skel::L_UP_LEG, skel::L_LEG, skel::L_FOOT, skel::L_TOE),
            Foot::Right => (skel::R_UP_LEG, skel::R_LEG, skel::R_FOOT, skel::R_TOE),
        };
        // The hip joints (LHipJoint, RHipJoint) stay at identity, as in CMU data.
        rotations[up] = (pelvis.inverse() * thigh).normalize();
        rotations[leg] = (thigh.inverse() * shin).normalize();
        rotations[ft] = (shin.inverse() * pose.foot).normalize();
        rotations[toe] = pose.toe;
    }

    // Trunk: forward lean, the shoulders turning against the pelvis, the list taken out so the
    // shoulders stay level. Spread over the three spine joints.
    let thorax_yaw = 0.7 * params.pelvis_yaw_deg.to_radians() * cycle(0.0);
    let spine_yaw = (thorax_yaw - yaw) / 3.0;
    let spine_pitch = (lean - tilt) / 3.0;
    let mut spine_roll = -0.8 * list / 3.0;
    if bank != 0.0 {
        spine_roll -= (1.0 - PELVIS_BANK) * bank / 3.0;
    }
    let spine = Quat::from_rotation_y(spine_yaw)
        * Quat::from_rotation_x(spine_pitch)
        * Quat::from_rotation_z(spine_roll);
    for j in [skel::LOWER_BACK, skel::SPINE, skel::SPINE1] {
        rotations[j] = spine;
    }
    // The head looks ahead, level: whatever the chest does, neck and head take out.
    let chest = pelvis * spine * spine * spine;
    let mut head_target = Quat::from_rotation_x(0.25 * lean);
    if heading != 0.0 || look != 0.0 || bank != 0.0 {
        // Into the turn: the head looks where the path goes and tilts with half the lean.
        head_target = Quat::from_rotation_y(look) * Quat::from_rotation_z(-0.5 * bank) * head_target;
    }
    let half = Quat::IDENTITY.slerp((chest.inverse() * head_target).normalize(), 0.5);
    rotations[skel::NECK1] = half;
    rotations[skel::HEAD] = half;

    // Arms swing against the legs (the left arm forward with the right leg, phase 0.5), a little
    // late; the elbow bends more when the arm is forward. Angles relative to the chest, with the
    // trunk lean taken out so that the arms hang vertically on average.
    let scale = timeline.arm_scale(sigma);
    let swing_amp = params.arm_swing_deg.to_radians() * scale;
    let lag = 0.04;
    for (shift, sign, arm, fore, hand) in [
        (0.5 + lag, 1.0f32, skel::L_ARM, skel::L_FORE_ARM, skel::L_HAND),
        (lag, -1.0f32, skel::R_ARM, skel::R_FORE_ARM, skel::R_HAND),
    ] {
        let c = cycle(shift);
        let flexion = params.arm_forward_deg.to_radians() + swing_amp * c - lean;
        let hang = FRAC_PI_2 - params.arm_abduction_deg.to_radians();
        // From the T-pose (arm along ±X) down to the side, then forward about the lateral axis.
        rotations[arm] = Quat::from_rotation_x(-flexion) * Quat::from_rotation_z(-sign * hang);
        let elbow = (params.elbow_deg + params.elbow_swing_deg * 0.5 * (1.0 + c) * scale).to_radians();
        rotations[fore] = Quat::from_rotation_y(-sign * elbow);
        // A relaxed wrist that trails the swing.
        let wrist = (4.0 + 3.0 * cycle(shift + 0.1)).to_radians();
        rotations[hand] = Quat::from_rotation_y(-sign * wrist);
    }
    // Shoulders (clavicles) shrug slightly with the swing; fingers and thumbs stay at rest (CMU
    // records nothing there either).
    rotations[skel::L_SHOULDER] = Quat::from_rotation_y(-0.1 * swing_amp * cycle(0.5 + lag));
    rotations[skel::R_SHOULDER] = Quat::from_rotation_y(0.1 * swing_amp * cycle(lag));
    root
}
