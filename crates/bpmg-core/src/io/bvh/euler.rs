//! Rotation channels: composing a joint's axis rotations in file order, and the inverse for the
//! writer's ZYX order. Both work in f64 so that a write–read round trip loses less than the
//! printed decimals.

use glam::{DQuat, Quat};

/// A coordinate axis of a rotation channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Axis {
    X,
    Y,
    Z,
}

/// The rotation of one axis channel, `degrees` about `axis`.
#[inline]
pub(crate) fn axis_rotation(axis: Axis, degrees: f64) -> DQuat {
    let radians = degrees.to_radians();
    match axis {
        Axis::X => DQuat::from_rotation_x(radians),
        Axis::Y => DQuat::from_rotation_y(radians),
        Axis::Z => DQuat::from_rotation_z(radians),
    }
}

/// The product of axis rotations in the order given (`R_1 · R_2 · …`), which is how BVH reads a
/// `CHANNELS` line: the first rotation listed is the outermost.
#[cfg(test)]
pub(crate) fn compose_degrees(rotations: &[(Axis, f64)]) -> Quat {
    rotations.iter().fold(DQuat::IDENTITY, |q, &(axis, deg)| q * axis_rotation(axis, deg)).as_quat()
}

/// Angles `[z, y, x]` in degrees with `Rz(z) · Ry(y) · Rx(x) = q`, `y` in [-90°, 90°].
///
/// At gimbal lock (`|y| = 90°`) only `z ∓ x` is determined; `x` is then 0.
#[must_use]
pub(crate) fn to_zyx_degrees(q: Quat) -> [f64; 3] {
    let q = q.as_dquat().normalize();
    let (x, y, z, w) = (q.x, q.y, q.z, q.w);
    // The rotation matrix entries that the ZYX angles are read from.
    let r00 = 1.0 - 2.0 * (y * y + z * z);
    let r01 = 2.0 * (x * y - w * z);
    let r10 = 2.0 * (x * y + w * z);
    let r11 = 1.0 - 2.0 * (x * x + z * z);
    let r20 = 2.0 * (x * z - w * y);
    let r21 = 2.0 * (y * z + w * x);
    let r22 = 1.0 - 2.0 * (x * x + y * y);
    // atan2 with the cosine keeps y accurate near ±90°, where asin loses half its digits.
    let cos_y = r21.hypot(r22);
    let ry = (-r20).atan2(cos_y);
    let (rz, rx) = if cos_y > 1e-12 {
        (r10.atan2(r00), r21.atan2(r22))
    } else {
        // Rz(z)·Ry(±90°): the x rotation folds into z.
        ((-r01).atan2(r11), 0.0)
    };
    [rz.to_degrees(), ry.to_degrees(), rx.to_degrees()]
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a failed unwrap is a failed test
mod tests {
    use glam::{EulerRot, Vec3};

    use super::*;

    fn close(a: Quat, b: Quat, tol: f32) -> bool {
        a.dot(b).abs() > 1.0 - tol
    }

    /// A slow reference: the product of 3×3 axis rotation matrices, in f64.
    fn matrix_reference(rotations: &[(Axis, f64)]) -> glam::DMat3 {
        rotations.iter().fold(glam::DMat3::IDENTITY, |m, &(axis, deg)| {
            let r = deg.to_radians();
            m * match axis {
                Axis::X => glam::DMat3::from_rotation_x(r),
                Axis::Y => glam::DMat3::from_rotation_y(r),
                Axis::Z => glam::DMat3::from_rotation_z(r),
            }
        })
    }

    #[test]
    fn composition_matches_glam_intrinsic_euler_orders() {
        let (a, b, c) = (31.0_f64, -47.0, 112.0);
        let rad = |d: f64| d.to_radians() as f32;
        let cases = [
            ([Axis::Z, Axis::Y, Axis::X], EulerRot::ZYX),
            ([Axis::X, Axis::Y, Axis::Z], EulerRot::XYZ),
            ([Axis::Y, Axis::X, Axis::Z], EulerRot::YXZ),
            ([Axis::Z, Axis::X, Axis::Y], EulerRot::ZXY),
            ([Axis::Y, Axis::Z, Axis::X], EulerRot::YZX),
            ([Axis::X, Axis::Z, Axis::Y], EulerRot::XZY),
        ];
        for (axes, rot) in cases {
            let ours = compose_degrees(&[(axes[0], a), (axes[1], b), (axes[2], c)]);
            let glam = Quat::from_euler(rot, rad(a), rad(b), rad(c));
            assert!(close(ours, glam, 1e-6), "{axes:?}: {ours} vs {glam}");
        }
    }

    #[test]
    fn composition_matches_hand_composed_quaternions_and_matrices() {
        // "Zrotation Yrotation Xrotation" is Rz·Ry·Rx: x is applied to a vector first.
        let q = compose_degrees(&[(Axis::Z, 90.0), (Axis::Y, 0.0), (Axis::X, 90.0)]);
        let hand = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2)
            * Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
        assert!(close(q, hand, 1e-6));
        // Rx(90) takes +Y to +Z, then Rz(90) leaves +Z alone.
        assert!((q * Vec3::Y - Vec3::Z).length() < 1e-6);
        // Against the matrix product for a few orders with repeated and two-axis lists.
        let lists: [&[(Axis, f64)]; 4] = [
            &[(Axis::Y, 10.0), (Axis::X, 20.0), (Axis::Z, 30.0)],
            &[(Axis::X, -170.0), (Axis::Z, 45.0)],
            &[(Axis::Z, 400.0)],
            &[],
        ];
        for list in lists {
            let m = matrix_reference(list).as_mat3();
            let q = compose_degrees(list);
            for v in [Vec3::X, Vec3::Y, Vec3::Z, Vec3::new(0.3, -0.5, 0.8)] {
                assert!((q * v - m * v).length() < 1e-5, "{list:?}");
            }
        }
    }

    #[test]
    fn zyx_extraction_inverts_composition_including_gimbal_lock() {
        let mut worst = 0.0_f32;
        for &z in &[-179.0, -90.0, -30.0, 0.0, 12.5, 90.0, 179.9] {
            for &y in &[-90.0, -89.9999, -60.0, -1.0, 0.0, 33.0, 89.99, 90.0] {
                for &x in &[-179.0, -45.0, 0.0, 0.001, 80.0, 180.0] {
                    let q = compose_degrees(&[(Axis::Z, z), (Axis::Y, y), (Axis::X, x)]);
                    let [ez, ey, ex] = to_zyx_degrees(q);
                    assert!((-90.0..=90.0).contains(&ey));
                    let back = compose_degrees(&[(Axis::Z, ez), (Axis::Y, ey), (Axis::X, ex)]);
                    worst = worst.max(1.0 - back.dot(q).abs());
                }
            }
        }
        assert!(worst < 1e-6, "worst 1 - |dot| = {worst}");
        // Away from gimbal lock the angles themselves come back.
        let [z, y, x] =
            to_zyx_degrees(compose_degrees(&[(Axis::Z, -4.2204), (Axis::Y, -4.9739), (Axis::X, 0.1861)]));
        assert!((z + 4.2204).abs() < 1e-6 && (y + 4.9739).abs() < 1e-6 && (x - 0.1861).abs() < 1e-6);
    }
}
