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
