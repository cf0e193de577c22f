//! A placement on the ground: a heading about +Y and a position in XZ.

use glam::{Quat, Vec3};

use crate::clip::Clip;

/// A placement on the ground: a rotation about +Y by `yaw` radians, then a translation in XZ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Ground {
    pub(crate) yaw: f32,
    pub(crate) offset: Vec3,
}

impl Ground {
    pub(crate) const IDENTITY: Self = Self { yaw: 0.0, offset: Vec3::ZERO };

    #[inline]
    pub(crate) fn rotation(&self) -> Quat {
        Quat::from_rotation_y(self.yaw)
    }

    #[inline]
    pub(crate) fn apply(&self, p: Vec3) -> Vec3 {
        self.rotation() * p + self.offset
    }

    /// `self ∘ other`.
    #[inline]
    pub(crate) fn then(&self, other: &Ground) -> Ground {
        Ground { yaw: self.yaw + other.yaw, offset: self.apply(other.offset) }
    }

    #[inline]
    pub(crate) fn inverse(&self) -> Ground {
        let inv = Quat::from_rotation_y(-self.yaw);
        Ground { yaw: -self.yaw, offset: -(inv * self.offset) }
    }

    /// The ground frame of a clip's motion root at a continuous frame: its heading (the yaw of
    /// its forward +Z axis) and its XZ position.
    pub(crate) fn of_clip(clip: &Clip, root: usize, frame: f32) -> Ground {
        let q = clip.sample_root_rotation(root, frame);
        let fwd = q * Vec3::Z;
        let yaw = if fwd.x.abs() + fwd.z.abs() > 1e-6 { fwd.x.atan2(fwd.z) } else { 0.0 };
        let p = clip.sample_root_translation(frame);
        Ground { yaw, offset: Vec3::new(p.x, 0.0, p.z) }
    }
}

/// The ground frames of a clip smoothed over `half` frames each side (fewer near the clip's
/// ends, as many on both sides):
/// the mean position, and the heading of the mean facing vector. The motion root's own heading
/// swings with every step; features in its raw frame would weigh the gait's phase, not where
/// the body goes (Holden's demo uses a smoothed "simulation bone" for the same reason).
pub(crate) fn smoothed(raw: &[Ground], half: usize) -> Vec<Ground> {
    let n = raw.len();
    // Prefix sums of position and facing vector.
    let mut sum = Vec::with_capacity(n + 1);
    sum.push((glam::DVec3::ZERO, 0.0f64, 0.0f64));
    for g in raw {
        let (s, x, z) = sum[sum.len() - 1];
        sum.push((s + g.offset.as_dvec3(), x + f64::from(g.yaw.sin()), z + f64::from(g.yaw.cos())));
    }
    (0..n)
        .map(|f| {
            // Symmetric, so a steady motion keeps its speed near the clip's ends.
            let k = half.min(f).min(n - 1 - f);
            let (a, b) = (f - k, f + k + 1);
            let k = (b - a) as f64;
            let (s, x, z) = (sum[b].0 - sum[a].0, sum[b].1 - sum[a].1, sum[b].2 - sum[a].2);
            let yaw = if x.abs() + z.abs() > 1e-9 { x.atan2(z) as f32 } else { raw[f].yaw };
            Ground { yaw, offset: (s / k).as_vec3() }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ground_inverse_and_compose() {
        let a = Ground { yaw: 0.7, offset: Vec3::new(1.0, 0.0, -2.0) };
        let b = Ground { yaw: -0.3, offset: Vec3::new(0.5, 0.0, 3.0) };
        let p = Vec3::new(0.3, 1.0, 0.2);
        let id = a.then(&a.inverse());
        assert!(id.yaw.abs() < 1e-6 && id.offset.length() < 1e-5);
        assert!((a.then(&b).apply(p) - a.apply(b.apply(p))).length() < 1e-5);
    }
}
