//! Conversions between the core's glam (0.34) and Bevy's (0.32).
//!
//! The two glam versions are different crates whose types do not mix; both store the same
//! floats in the same order, so each conversion is a copy through an array.

use bevy::math as bevy_math;
use bevy::transform::components::Transform;

/// A core quaternion as Bevy's.
#[inline]
#[must_use]
pub fn quat(q: glam::Quat) -> bevy_math::Quat {
    bevy_math::Quat::from_array(q.to_array())
}

/// A core vector as Bevy's.
#[inline]
#[must_use]
pub fn vec3(v: glam::Vec3) -> bevy_math::Vec3 {
    bevy_math::Vec3::from_array(v.to_array())
}

/// A Bevy quaternion as the core's.
#[inline]
#[must_use]
pub fn quat_to_core(q: bevy_math::Quat) -> glam::Quat {
    glam::Quat::from_array(q.to_array())
}

/// A Bevy vector as the core's.
#[inline]
#[must_use]
pub fn vec3_to_core(v: bevy_math::Vec3) -> glam::Vec3 {
    glam::Vec3::from_array(v.to_array())
}

/// A core affine transform as Bevy's.
#[inline]
#[must_use]
pub fn affine(a: glam::Affine3A) -> bevy_math::Affine3A {
    bevy_math::Affine3A::from_cols_array(&a.to_cols_array())
}

/// A Bevy affine transform as the core's.
#[inline]
#[must_use]
pub fn affine_to_core(a: bevy_math::Affine3A) -> glam::Affine3A {
    glam::Affine3A::from_cols_array(&a.to_cols_array())
}

/// A core affine transform (rotation, translation and scale, no shear) as a Bevy [`Transform`].
#[inline]
#[must_use]
pub fn transform(a: glam::Affine3A) -> Transform {
    let (scale, rotation, translation) = a.to_scale_rotation_translation();
    Transform { translation: vec3(translation), rotation: quat(rotation), scale: vec3(scale) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_keep_every_component() {
        let q = glam::Quat::from_euler(glam::EulerRot::YXZ, 0.3, -1.1, 2.0);
        let t = glam::Vec3::new(1.5, -2.0, 0.25);
        assert_eq!(quat(q).to_array(), q.to_array());
        assert_eq!(vec3(t).to_array(), t.to_array());
        assert_eq!(quat_to_core(quat(q)), q);
        assert_eq!(vec3_to_core(vec3(t)), t);
        let a = glam::Affine3A::from_rotation_translation(q, t);
        assert_eq!(affine(a).to_cols_array(), a.to_cols_array());
        assert_eq!(affine_to_core(affine(a)), a);
        let back = transform(a);
        assert!(back.translation.abs_diff_eq(vec3(t), 1e-6));
        assert!(back.rotation.abs_diff_eq(quat(q), 1e-6) || back.rotation.abs_diff_eq(-quat(q), 1e-6));
        assert!(back.scale.abs_diff_eq(bevy_math::Vec3::ONE, 1e-6));
    }
}
