//! The feet of a skeleton, world joint positions of source frames, and foot skate: the pieces
//! of motion measurement that [`super::quality`] and [`super::smoothness`] share.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::motion::MotionSet;
use crate::skeleton::Skeleton;
use crate::stats::percentile;

/// Joints whose rest height is within this many rest heights of the lowest joint are feet.
pub const FOOT_REST_BAND: f32 = 0.1;

/// The feet of a skeleton and their ground levels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Feet {
    /// Foot joint indices.
    pub joints: Vec<usize>,
    /// Ground level of each foot joint (world height, file units).
    pub ground: Vec<f32>,
    /// The skeleton's rest height (file units), the unit of every statistic.
    pub rest_height: f32,
    /// Joints left out of every statistic: those above the motion root (a static file root at
    /// the room origin is no body; the runtime carries it with the ground alignment).
    #[serde(default)]
    pub ignored: Vec<usize>,
}

impl Feet {
    /// Finds the feet of `set`'s skeleton — the ankles and toes of its legs
    /// ([`crate::contact::Feet::find`], from the skeleton's shape, so a zero-rotation pose that
    /// does not stand is no obstacle), or where no legs are found the joints within
    /// [`FOOT_REST_BAND`] of the lowest rest joint — and their ground levels (5th percentile of
    /// height over every source frame).
    #[must_use]
    pub fn of(set: &MotionSet) -> Self {
        let skeleton = set.skeleton();
        let rest = skeleton.rest_model_positions();
        let rest_height = skeleton.rest_height();
        let root = skeleton.root();
        let mut above = vec![false; skeleton.len()];
        let mut p = skeleton.parent(root);
        while let Some(j) = p {
            above[j] = true;
            p = skeleton.parent(j);
        }
        let ignored: Vec<usize> = (0..skeleton.len()).filter(|&j| above[j]).collect();
        let legs = crate::contact::Feet::find(skeleton, &crate::parts::Segmentation::whole_body(skeleton));
        let mut joints: Vec<usize> = match legs {
            Ok(feet) => feet.legs().iter().flat_map(|l| std::iter::once(l.ankle).chain(l.toe)).collect(),
            Err(_) => {
                let lowest = rest.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
                (0..rest.len()).filter(|&j| rest[j].y <= lowest + FOOT_REST_BAND * rest_height).collect()
            }
        };
        joints.sort_unstable();
        joints.dedup();
        let mut heights = vec![Vec::new(); joints.len()];
        let mut positions = vec![Vec3::ZERO; skeleton.len()];
        for clip in set.clips() {
            for f in 0..clip.frames() {
                clip_positions(skeleton, clip, f, &mut positions);
                for (h, &j) in heights.iter_mut().zip(&joints) {
                    h.push(positions[j].y);
                }
            }
        }
        let ground = heights.iter_mut().map(|h| percentile(h, 0.05).unwrap_or(0.0)).collect();
        Self { joints, ground, rest_height, ignored }
    }
}

/// World joint positions of `clip` at `frame` (the clip's own root motion).
pub(crate) fn clip_positions(skeleton: &Skeleton, clip: &crate::Clip, frame: usize, out: &mut [Vec3]) {
    let mut translations = vec![Vec3::ZERO; skeleton.len()];
    clip.local_translations(skeleton, frame, &mut translations);
    skeleton.local_to_model_positions(clip.rotations(frame), &translations, out);
}

/// The summed horizontal speed of the feet over the samples where they are in contact (at most
/// `contact.0` rest heights above their ground level and slower than `contact.1` rest heights
/// per second; speeds by central differences inside, one-sided at the ends), and how many foot
/// samples that is. `positions` as for [`window_stats`].
pub(crate) fn skating(
    positions: &[Vec3],
    joints: usize,
    fps: f32,
    feet: &Feet,
    (contact_height, contact_speed): (f32, f32),
) -> (f64, u64) {
    if joints == 0 {
        return (0.0, 0);
    }
    let n = positions.len() / joints;
    let at = |t: usize, j: usize| positions[t * joints + j];
    let unit = 1.0 / feet.rest_height.max(f32::MIN_POSITIVE);
    let (mut sum, mut contacts) = (0.0f64, 0u64);
    for t in 0..n {
        let (lo, hi) = (t.saturating_sub(1), (t + 1).min(n.saturating_sub(1)));
        if hi == lo {
            continue;
        }
        let span = (hi - lo) as f32 / fps;
        for (&j, &ground) in feet.joints.iter().zip(&feet.ground) {
            if j >= joints {
                continue;
            }
            let v = (at(hi, j) - at(lo, j)) / span * unit;
            let height = (at(t, j).y - ground) * unit;
            if height <= contact_height && v.length() <= contact_speed {
                sum += f64::from(v.truncate_y().length());
                contacts += 1;
            }
        }
    }
    (sum, contacts)
}

trait TruncateY {
    fn truncate_y(self) -> glam::Vec2;
}

impl TruncateY for Vec3 {
    /// The horizontal part (x, z) of a Y-up vector.
    #[inline]
    fn truncate_y(self) -> glam::Vec2 {
        glam::Vec2::new(self.x, self.z)
    }
}
