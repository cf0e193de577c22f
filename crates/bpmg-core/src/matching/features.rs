//! The raw features of every frame and their normalisation (see the module docs of
//! [`super`]).

use glam::{Quat, Vec3};

use super::DatabaseConfig;
use crate::motion::MotionSet;
use crate::pose::{Ground, smoothed};

/// Values per row.
pub const DIMS: usize = 27;

/// A group of feature dimensions, normalised together and weighted by one weight.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Group {
    /// Left and right ankle positions (x, y, z each).
    FootPosition,
    /// Left and right ankle velocities.
    FootVelocity,
    /// The motion root's velocity.
    HipVelocity,
    /// The ground position (x, z) at each trajectory sample.
    TrajectoryPosition,
    /// The facing direction (x, z) at each trajectory sample.
    TrajectoryDirection,
}

impl Group {
    /// Every group, in row order.
    pub const ALL: [Group; 5] = [
        Group::FootPosition,
        Group::FootVelocity,
        Group::HipVelocity,
        Group::TrajectoryPosition,
        Group::TrajectoryDirection,
    ];

    /// Its dimensions in a row.
    #[must_use]
    pub fn range(self) -> std::ops::Range<usize> {
        match self {
            Group::FootPosition => 0..6,
            Group::FootVelocity => 6..12,
            Group::HipVelocity => 12..15,
            Group::TrajectoryPosition => 15..21,
            Group::TrajectoryDirection => 21..27,
        }
    }

    /// Its name in messages.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Group::FootPosition => "the foot positions",
            Group::FootVelocity => "the foot velocities",
            Group::HipVelocity => "the hips velocity",
            Group::TrajectoryPosition => "the trajectory positions",
            Group::TrajectoryDirection => "the trajectory directions",
        }
    }
}

/// A future trajectory in a ground frame: where the body is and which way it faces at each of
/// the three trajectory samples (x, z; directions of unit length).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Trajectory {
    /// Ground positions, file units.
    pub positions: [[f32; 2]; 3],
    /// Facing directions.
    pub directions: [[f32; 2]; 3],
}

impl Trajectory {
    /// The raw trajectory features in row order (positions, then directions).
    #[must_use]
    pub fn raw(&self) -> [f32; 12] {
        let mut out = [0.0; 12];
        for k in 0..3 {
            out[2 * k] = self.positions[k][0];
            out[2 * k + 1] = self.positions[k][1];
            out[6 + 2 * k] = self.directions[k][0];
            out[6 + 2 * k + 1] = self.directions[k][1];
        }
        out
    }
}

/// Every frame's raw features and what the database derives from them.
pub(crate) struct RawFeatures {
    /// Rows × [`DIMS`].
    pub(crate) rows: Vec<f32>,
    /// Per clip, per frame: the ground speed (file units per second).
    pub(crate) speeds: Vec<Vec<f32>>,
    /// The mean direction of the furthest trajectory sample (unit x, z).
    pub(crate) forward: [f32; 2],
}

/// The raw features of every frame of `motion`, clip after clip.
pub(crate) fn raw_features(motion: &MotionSet, feet: [usize; 2], config: &DatabaseConfig) -> RawFeatures {
    let skeleton = motion.skeleton();
    let root = skeleton.root();
    let n = skeleton.len();
    let mut rows = Vec::with_capacity(motion.total_frames() * DIMS);
    let mut speeds = Vec::with_capacity(motion.clips().len());
    let mut translations = vec![Vec3::ZERO; n];
    let mut fwd_sum = [0.0f64; 2];
    for clip in motion.clips() {
        let frames = clip.frames();
        let fps = clip.fps();
        // World positions (clip space) of the feet and the root, and the ground frames.
        let mut pos = vec![[Vec3::ZERO; 3]; frames];
        let mut model = vec![Vec3::ZERO; n];
        for (f, p) in pos.iter_mut().enumerate() {
            clip.local_translations(skeleton, f, &mut translations);
            skeleton.local_to_model_positions(clip.rotations(f), &translations, &mut model);
            *p = [model[feet[0]], model[feet[1]], model[root]];
        }
        let raw: Vec<Ground> = (0..frames).map(|f| Ground::of_clip(clip, root, f as f32)).collect();
        let half = (config.smoothing_s * fps).round().max(0.0) as usize;
        let grounds = smoothed(&raw, half);
        let last = frames - 1;
        // The closing ground velocity (over up to 10 frames), for samples past the end.
        let k = last.min(10);
        let end_velocity =
            if k > 0 { (grounds[last].offset - grounds[last - k].offset) / k as f32 } else { Vec3::ZERO };
        let ground_at = |t: usize| -> Ground {
            if t <= last {
                grounds[t]
            } else {
                Ground {
                    yaw: grounds[last].yaw,
                    offset: grounds[last].offset + end_velocity * (t - last) as f32,
                }
            }
        };
        let mut clip_speeds = Vec::with_capacity(frames);
        for f in 0..frames {
            let g = grounds[f];
            let to_local = Quat::from_rotation_y(-g.yaw);
            let (a, b) = if f > 0 { (f - 1, f) } else { (0, 1.min(last)) };
            let vel = |i: usize| to_local * (pos[b][i] - pos[a][i]) * fps;
            let local = |i: usize| to_local * (pos[f][i] - g.offset);
            let (l, r) = (local(0), local(1));
            let (vl, vr, vh) = (vel(0), vel(1), vel(2));
            rows.extend_from_slice(&[l.x, l.y, l.z, r.x, r.y, r.z]);
            rows.extend_from_slice(&[vl.x, vl.y, vl.z, vr.x, vr.y, vr.z, vh.x, vh.y, vh.z]);
            let mut traj = Trajectory::default();
            for (s, &h) in config.trajectory_frames.iter().enumerate() {
                let gt = ground_at(f + h as usize);
                let p = to_local * (gt.offset - g.offset);
                let d = to_local * (Quat::from_rotation_y(gt.yaw) * Vec3::Z);
                traj.positions[s] = [p.x, p.z];
                traj.directions[s] = [d.x, d.z];
            }
            let far = traj.positions[2];
            let len = (far[0] * far[0] + far[1] * far[1]).sqrt();
            if len > 1e-6 {
                fwd_sum[0] += f64::from(far[0] / len);
                fwd_sum[1] += f64::from(far[1] / len);
            }
            rows.extend_from_slice(&traj.raw());
            let step = (grounds[b].offset - grounds[a].offset).length() * fps;
            clip_speeds.push(step);
        }
        speeds.push(clip_speeds);
    }
    let len = (fwd_sum[0] * fwd_sum[0] + fwd_sum[1] * fwd_sum[1]).sqrt();
    let forward =
        if len > 1e-9 { [(fwd_sum[0] / len) as f32, (fwd_sum[1] / len) as f32] } else { [0.0, 1.0] };
    RawFeatures { rows, speeds, forward }
}

/// Per dimension, the offset (mean over rows) and scale (the group's standard deviation, the
/// mean of its dimensions', divided by the group's weight) of the normalisation. A group that
/// does not vary, or weighs 0, gets a scale that leaves it (near) out of every distance.
pub(crate) fn normalisation(rows: &[f32], config: &DatabaseConfig) -> (Vec<f32>, Vec<f32>) {
    let n = (rows.len() / DIMS).max(1) as f64;
    let mut mean = [0.0f64; DIMS];
    for row in rows.chunks_exact(DIMS) {
        for (m, &x) in mean.iter_mut().zip(row) {
            *m += f64::from(x);
        }
    }
    for m in &mut mean {
        *m /= n;
    }
    let mut var = [0.0f64; DIMS];
    for row in rows.chunks_exact(DIMS) {
        for ((v, &x), m) in var.iter_mut().zip(row).zip(&mean) {
            let d = f64::from(x) - m;
            *v += d * d;
        }
    }
    let mut scale = vec![1.0f32; DIMS];
    for g in Group::ALL {
        let r = g.range();
        let std = r.clone().map(|d| (var[d] / n).sqrt()).sum::<f64>() / r.len() as f64;
        let w = f64::from(config.weight(g));
        // A group that never varies adds nothing to any distance; a zero weight takes it out.
        let s = if w <= 0.0 {
            f64::from(f32::MAX).sqrt()
        } else if std > 1e-12 {
            std / w
        } else {
            1.0 / w
        };
        for d in r {
            scale[d] = s as f32;
        }
    }
    (mean.iter().map(|&m| m as f32).collect(), scale)
}
