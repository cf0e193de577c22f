//! Turning clips: the straight gait's ground plane bent along a curve.
//!
//! The gait model plans everything along +Z. A [`Bend`] maps that plane onto a curve whose
//! heading changes smoothly (a quintic ease, so curvature, and with it the lean into the turn,
//! starts and ends at zero) by the turn's angle over its arc length. Points move with the
//! curve's frame at their own forward coordinate; a planted foot moves with one fixed frame (its
//! foothold's) through the whole stance, so it stays exactly where it was put, and a swinging
//! foot passes from the frame of one foothold to the next.

use glam::{Quat, Vec3};

/// Samples of the curve through the turn (cubic Hermite between them, tangents exact).
const SAMPLES: usize = 256;

/// A turn in a generated clip: the heading changes by `degrees` (positive to the left, the
/// crate's yaw sense) over `duration_s`, centred in the clip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Turn {
    /// The change of heading, degrees; positive turns left.
    pub degrees: f32,
    /// How long the turn takes at the gait's speed, seconds.
    pub duration_s: f32,
}

impl Turn {
    /// A veer: ±40° over 1.2 s.
    #[must_use]
    pub fn veer(left: bool) -> Self {
        Self { degrees: if left { 40.0 } else { -40.0 }, duration_s: 1.2 }
    }

    /// A right-angle turn: ±90° over 1.8 s.
    #[must_use]
    pub fn right_angle(left: bool) -> Self {
        Self { degrees: if left { 90.0 } else { -90.0 }, duration_s: 1.8 }
    }

    /// What is wrong with it, if anything.
    pub(crate) fn check(&self) -> Result<(), String> {
        if !(self.degrees.is_finite() && self.degrees.abs() <= 180.0) {
            return Err(format!("turn of {} degrees is outside [-180, 180]", self.degrees));
        }
        if !(self.duration_s.is_finite() && self.duration_s >= 0.3 && self.duration_s <= 60.0) {
            return Err(format!("turn duration {} s is outside [0.3, 60]", self.duration_s));
        }
        Ok(())
    }
}

/// The heading of the curve as a function of the straight plane's forward coordinate (arc
/// length), and the curve itself.
#[derive(Clone, Debug)]
pub(crate) struct Bend {
    /// Where the turn starts (forward units).
    z0: f32,
    /// Its arc length (units).
    len: f32,
    /// The whole turn, radians.
    angle: f32,
    /// Curve points at `z0 + len * i / (SAMPLES - 1)`.
    table: Vec<Vec3>,
}

impl Bend {
    /// A turn by `angle` radians over `[z0, z0 + len]` of forward travel.
    pub(crate) fn new(z0: f32, len: f32, angle: f32) -> Self {
        let len = len.max(1e-3);
        let h = len / (SAMPLES - 1) as f32;
        let mut table = Vec::with_capacity(SAMPLES);
        let mut p = Vec3::new(0.0, 0.0, z0);
        table.push(p);
        // Simpson's rule per sample interval on the unit tangent.
        let tangent = |z: f32| {
            let a = heading_at(z, z0, len, angle);
            Vec3::new(a.sin(), 0.0, a.cos())
        };
        for i in 1..SAMPLES {
            let a = z0 + h * (i - 1) as f32;
            p += (tangent(a) + 4.0 * tangent(a + 0.5 * h) + tangent(a + h)) * (h / 6.0);
            table.push(p);
        }
        Self { z0, len, angle, table }
    }

    /// Heading of the curve at forward coordinate `z`, radians.
    pub(crate) fn heading(&self, z: f32) -> f32 {
        heading_at(z, self.z0, self.len, self.angle)
    }

    /// Curvature (heading change per unit of forward travel) at `z`.
    pub(crate) fn curvature(&self, z: f32) -> f32 {
        let u = (z - self.z0) / self.len;
        if (0.0..=1.0).contains(&u) {
            self.angle / self.len * 30.0 * u * u * (1.0 - u) * (1.0 - u)
        } else {
            0.0
        }
    }

    /// The curve's point (on the ground) at forward coordinate `z`.
    pub(crate) fn point(&self, z: f32) -> Vec3 {
        let dir = |a: f32| Vec3::new(a.sin(), 0.0, a.cos());
        if z <= self.z0 {
            return Vec3::new(0.0, 0.0, z);
        }
        let end = self.z0 + self.len;
        let last = *self.table.last().unwrap_or(&Vec3::ZERO);
        if z >= end {
            return last + dir(self.angle) * (z - end);
        }
        let h = self.len / (SAMPLES - 1) as f32;
        let x = (z - self.z0) / h;
        let i = (x.floor() as usize).min(SAMPLES - 2);
        let u = x - i as f32;
        let (za, zb) = (self.z0 + h * i as f32, self.z0 + h * (i + 1) as f32);
        let (h00, h10, h01, h11) = hermite(u);
        self.table[i] * h00
            + dir(self.heading(za)) * (h * h10)
            + self.table[i + 1] * h01
            + dir(self.heading(zb)) * (h * h11)
    }

    /// The rigid frame of the curve at forward coordinate `z`: the rotation and where the
    /// straight plane's point `(0, 0, z)` goes.
    pub(crate) fn frame(&self, z: f32) -> (Quat, Vec3) {
        (Quat::from_rotation_y(self.heading(z)), self.point(z))
    }

    /// Moves `p` (straight plane) with the curve's frame at forward coordinate `at`.
    pub(crate) fn carry(&self, at: f32, p: Vec3) -> Vec3 {
        let (r, o) = self.frame(at);
        o + r * Vec3::new(p.x, p.y, p.z - at)
    }

    /// Maps `p` with the frame at its own forward coordinate.
    pub(crate) fn map(&self, p: Vec3) -> Vec3 {
        self.carry(p.z, p)
    }
}

/// The heading of a quintic ease from 0 to `angle` over `[z0, z0 + len]`.
fn heading_at(z: f32, z0: f32, len: f32, angle: f32) -> f32 {
    let u = ((z - z0) / len).clamp(0.0, 1.0);
    angle * u * u * u * (u * (6.0 * u - 15.0) + 10.0)
}

/// Cubic Hermite basis functions at `u`.
pub(crate) fn hermite(u: f32) -> (f32, f32, f32, f32) {
    let u2 = u * u;
    let u3 = u2 * u;
    (2.0 * u3 - 3.0 * u2 + 1.0, u3 - 2.0 * u2 + u, -2.0 * u3 + 3.0 * u2, u3 - u2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_curve_is_straight_outside_the_turn_and_turns_by_the_angle() {
        let b = Bend::new(10.0, 30.0, std::f32::consts::FRAC_PI_2);
        assert_eq!(b.point(5.0), Vec3::new(0.0, 0.0, 5.0));
        assert!((b.heading(40.0) - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
        // After the turn it heads along +X (a left turn), one unit per unit.
        let d = b.point(51.0) - b.point(50.0);
        assert!((d - Vec3::X).length() < 1e-4, "{d}");
        // Unit speed everywhere: arc length is preserved.
        let mut len = 0.0;
        let mut last = b.point(0.0);
        for i in 1..=6000 {
            let p = b.point(i as f32 * 0.01);
            len += (p - last).length();
            last = p;
        }
        assert!((len - 60.0).abs() < 1e-2, "{len}");
        // The interpolated curve is smooth: its numeric heading agrees with the analytic one.
        for z in [12.0f32, 20.0, 25.0, 33.0, 39.0] {
            let d = b.point(z + 1e-2) - b.point(z - 1e-2);
            let a = d.x.atan2(d.z);
            assert!((a - b.heading(z)).abs() < 1e-3, "at {z}: {a} vs {}", b.heading(z));
        }
    }

    #[test]
    fn a_carried_point_keeps_its_distance_and_curvature_integrates_to_the_angle() {
        let b = Bend::new(0.0, 20.0, -1.0);
        let p = Vec3::new(1.5, 2.0, 8.0);
        let q = b.carry(8.0, p);
        assert!(((q - b.point(8.0)).length() - Vec3::new(1.5, 2.0, 0.0).length()).abs() < 1e-5);
        let total: f32 = (0..2000).map(|i| b.curvature((i as f32 + 0.5) * 0.01) * 0.01).sum();
        assert!((total + 1.0).abs() < 1e-3, "{total}");
        assert!(Turn::veer(true).check().is_ok());
        assert!(Turn { degrees: 200.0, duration_s: 1.0 }.check().is_err());
        assert!(Turn { degrees: 20.0, duration_s: f32::NAN }.check().is_err());
    }
}
