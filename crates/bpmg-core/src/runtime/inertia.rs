//! Inertialized blending: at a jump the character switches to the new source at once and keeps
//! the difference between what it showed and what the new source shows as an *offset* that
//! decays to zero with a critically damped spring (Bollo, "Inertialization", GDC 2016; Holden,
//! "Dead Blending" and "Spring-It-On"). Only one source is ever sampled per part, and a jump
//! during a decay starts from what is shown — offsets accumulate — so the pose stays continuous
//! in position and velocity through any sequence of jumps.
//!
//! An offset is a 3-vector (a rotation as its scaled axis, or a translation) `x` with a velocity
//! `v`. The spring is evaluated in closed form from the offset and velocity stored at the jump
//! (`x0`, `v0`) and the time `t` since then:
//!
//! ```text
//! y = 2 ln 2 / halflife            (half the damping of a critically damped spring)
//! j = v0 + y x0
//! x(t) = e^(−y t) (x0 + j t)
//! v(t) = e^(−y t) (v0 − y j t)
//! ```
//!
//! so the result does not depend on how time is stepped, and it never oscillates: `x` crosses
//! zero at most once, and not at all when `v0` does not point away from zero faster than `y x0`.

use glam::{Quat, Vec3};

/// Half-lives after which an offset counts as gone (its size is then below 2·10⁻⁵ of what it
/// was, for any velocity that decays with it) and the part stops evaluating it.
const ACTIVE_HALFLIVES: f32 = 10.0;

/// The damping `y` of a half-life in seconds (a non-positive or non-finite half-life is taken
/// as the shortest one that is still a spring: one millisecond).
#[inline]
#[must_use]
pub(crate) fn damping(halflife_s: f32) -> f32 {
    let h = if halflife_s.is_finite() && halflife_s > 1e-3 { halflife_s } else { 1e-3 };
    2.0 * std::f32::consts::LN_2 / h
}

/// Seconds after which an offset that starts at rest (no velocity) has decayed to `fraction`
/// of its size under the spring of `halflife_s`: the `t` with `(1 + y t) e^(−y t) = fraction`,
/// found by bisection (the left side falls monotonically from 1).
pub(crate) fn settle_time(halflife_s: f32, fraction: f32) -> f32 {
    let left = |u: f32| (1.0 + u) * (-u).exp();
    let (mut lo, mut hi) = (0.0f32, 64.0f32);
    for _ in 0..48 {
        let mid = 0.5 * (lo + hi);
        if left(mid) > fraction { lo = mid } else { hi = mid }
    }
    0.5 * (lo + hi) / damping(halflife_s)
}

/// The spring `t` seconds after a jump, with its exponential taken once, for evaluating the
/// offsets of every joint of a part at that instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Decay {
    y: f32,
    t: f32,
    e: f32,
}

impl Decay {
    /// The spring of damping `y`, `t` seconds after its start.
    #[inline]
    pub(crate) fn at(y: f32, t: f32) -> Self {
        Self { y, t, e: (-y * t).exp() }
    }

    /// The offset that started as `(x0, v0)`.
    #[inline]
    pub(crate) fn offset(&self, x0: Vec3, v0: Vec3) -> Vec3 {
        self.e * (x0 + (v0 + self.y * x0) * self.t)
    }

    /// The offset's velocity.
    #[inline]
    pub(crate) fn velocity(&self, x0: Vec3, v0: Vec3) -> Vec3 {
        self.e * (v0 - (self.y * self.t) * (v0 + self.y * x0))
    }
}

/// Offset and velocity `t` seconds after starting from `(x0, v0)` with damping `y`.
#[inline]
#[must_use]
pub(crate) fn decay(x0: Vec3, v0: Vec3, y: f32, t: f32) -> (Vec3, Vec3) {
    let d = Decay::at(y, t);
    (d.offset(x0, v0), d.velocity(x0, v0))
}

/// The rotation of a scaled axis (angle × unit axis). Offsets are mostly small, and the pose
/// evaluates one per joint and tick, so below one radian the half-angle's cosine and sine come
/// from their Taylor series (to the 7th power: within 1e-6 of [`Quat::from_scaled_axis`], the
/// reference a test compares with) instead of a square root and a `sin_cos`.
#[inline]
#[must_use]
pub(crate) fn exp_rotation(x: Vec3) -> Quat {
    let t2 = x.length_squared();
    if t2 >= 1.0 {
        return Quat::from_scaled_axis(x);
    }
    let h2 = 0.25 * t2; // (θ/2)²
    let w = 1.0 - h2 * (0.5 - h2 * (1.0 / 24.0 - h2 * (1.0 / 720.0)));
    // sin(θ/2) / θ
    let s = 0.5 * (1.0 - h2 * (1.0 / 6.0 - h2 * (1.0 / 120.0 - h2 * (1.0 / 5040.0))));
    Quat::from_xyzw(x.x * s, x.y * s, x.z * s, w)
}

/// The scaled axis of a rotation, along the shorter arc (angle in `[0, π]`).
#[inline]
#[must_use]
pub(crate) fn log_rotation(q: Quat) -> Vec3 {
    let q = if q.w < 0.0 { -q } else { q };
    // `to_scaled_axis` divides by the sine of half the angle; a tiny rotation is its vector
    // part doubled (the first-order term), which also avoids 0/0 at the identity.
    let s = Vec3::new(q.x, q.y, q.z);
    if s.length_squared() < 1e-12 {
        return 2.0 * s;
    }
    q.normalize().to_scaled_axis()
}

/// The angular velocity (rad/s, scaled axis in the parent frame) that turns `a` into `b` over
/// `dt_s` seconds.
#[inline]
#[must_use]
pub(crate) fn angular_velocity(a: Quat, b: Quat, dt_s: f32) -> Vec3 {
    log_rotation(b * a.conjugate()) / dt_s
}

/// The offset that continues a rotation across a jump. Before the jump the joint showed
/// `exp(x) · qs`, turning at `v + ws` (offset velocity plus the old source's angular velocity);
/// the new source is `qd`, turning at `wd`. Returns the new offset and its velocity, with which
/// `exp(x') · qd` is what was shown and `v' + wd` the angular velocity it had. (Angular
/// velocities add in the parent frame; the offset's own rotation of `ws` is of second order in
/// the offset and left out, as in Bollo's and Holden's formulations.)
#[inline]
#[must_use]
pub(crate) fn carry_rotation(x: Vec3, v: Vec3, qs: Quat, ws: Vec3, qd: Quat, wd: Vec3) -> (Vec3, Vec3) {
    (log_rotation(exp_rotation(x) * qs * qd.conjugate()), v + ws - wd)
}

/// Two samples of a track one step apart around a jump — the source's last two (`to` the one
/// the jump leaves from) or the target's first two (`from` the one it lands on) — and the step's
/// seconds, `None` where the clip has no second sample (then the track stands still there).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Step<T> {
    pub(crate) from: T,
    pub(crate) to: T,
    pub(crate) dt_s: Option<f32>,
}

impl Step<Quat> {
    fn velocity(&self) -> Vec3 {
        self.dt_s.map_or(Vec3::ZERO, |dt| angular_velocity(self.from, self.to, dt))
    }
}

impl Step<Vec3> {
    fn velocity(&self) -> Vec3 {
        self.dt_s.map_or(Vec3::ZERO, |dt| (self.to - self.from) / dt)
    }
}

/// The rotation offset and its velocity that continue a joint showing offset `(x, v)` over
/// source `src` across a jump into `dst` ([`carry_rotation`]). The motion root's rotation is
/// shown under the old heading: `turn` (old yaw − new yaw about Y) re-expresses it under the
/// new one.
pub(crate) fn carry_joint(
    x: Vec3,
    v: Vec3,
    src: Step<Quat>,
    dst: Step<Quat>,
    turn: Option<Quat>,
) -> (Vec3, Vec3) {
    let (qs, qd) = (src.to, dst.from);
    let (ws, wd) = (src.velocity(), dst.velocity());
    match turn {
        Some(turn) => {
            let shown = turn * exp_rotation(x) * qs;
            (log_rotation(shown * qd.conjugate()), turn * (v + ws) - wd)
        }
        None => carry_rotation(x, v, qs, ws, qd, wd),
    }
}

/// The motion root's translation offset and velocity that continue what it showed (offset
/// `(x, v)` over `src`, in the ground frame `old`) across a jump into `dst`, in the new ground
/// frame `new`.
pub(crate) fn carry_translation(
    x: Vec3,
    v: Vec3,
    src: Step<Vec3>,
    dst: Step<Vec3>,
    old: crate::pose::Ground,
    new: crate::pose::Ground,
) -> (Vec3, Vec3) {
    let turn = Quat::from_rotation_y(old.yaw - new.yaw);
    let shown = new.inverse().apply(old.apply(src.to + x));
    (shown - dst.from, turn * (src.velocity() + v) - dst.velocity())
}

/// One part's inertialization clock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PartClock {
    /// Seconds since the part's last jump.
    pub(crate) elapsed_s: f32,
    /// Whether the part's offsets are still evaluated.
    pub(crate) active: bool,
}

/// Every offset of a character: one rotation offset per joint, and the motion root's
/// translation offset (in the root's clip frame, i.e. the ground frame of the current source).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Inertia {
    /// Per joint: rotation offset (scaled axis) and its angular velocity at the part's last jump.
    pub(crate) rot_x0: Vec<Vec3>,
    pub(crate) rot_v0: Vec<Vec3>,
    /// The motion root's translation offset and velocity at its part's last jump.
    pub(crate) pos_x0: Vec3,
    pub(crate) pos_v0: Vec3,
    /// Per part.
    pub(crate) clocks: Vec<PartClock>,
    /// Damping of the spring (see [`damping`]).
    pub(crate) y: f32,
    /// Seconds after a jump at which the offsets count as gone.
    pub(crate) active_s: f32,
}

impl Inertia {
    /// No offsets, for `joints` joints in `parts` parts, decaying with `halflife_s`.
    pub(crate) fn new(joints: usize, parts: usize, halflife_s: f32) -> Self {
        let y = damping(halflife_s);
        Self {
            rot_x0: vec![Vec3::ZERO; joints],
            rot_v0: vec![Vec3::ZERO; joints],
            pos_x0: Vec3::ZERO,
            pos_v0: Vec3::ZERO,
            clocks: vec![PartClock { elapsed_s: 0.0, active: false }; parts],
            y,
            active_s: ACTIVE_HALFLIVES * 2.0 * std::f32::consts::LN_2 / y,
        }
    }

    /// Prefetches the offsets ([`super::prefetch`]).
    #[inline]
    pub(crate) fn prefetch(&self) {
        use super::prefetch::slice;
        slice(&self.rot_x0);
        slice(&self.rot_v0);
        slice(&self.clocks);
    }

    /// Drops every offset (a teleport: nothing to continue from).
    pub(crate) fn clear(&mut self) {
        self.rot_x0.fill(Vec3::ZERO);
        self.rot_v0.fill(Vec3::ZERO);
        self.pos_x0 = Vec3::ZERO;
        self.pos_v0 = Vec3::ZERO;
        for c in &mut self.clocks {
            *c = PartClock { elapsed_s: 0.0, active: false };
        }
    }

    /// Lets `dt_s` seconds pass for part `p`.
    #[inline]
    pub(crate) fn advance(&mut self, p: usize, dt_s: f32) {
        let c = &mut self.clocks[p];
        if c.active {
            c.elapsed_s += dt_s;
            if c.elapsed_s >= self.active_s {
                c.active = false;
            }
        }
    }

    /// Whether part `p`'s offsets count now ([`part_decay`](Self::part_decay) is `Some`), without
    /// evaluating its spring.
    #[inline]
    pub(crate) fn part_active(&self, p: usize) -> bool {
        self.clocks[p].active
    }

    /// Part `p`'s spring now, while its offsets count.
    #[inline]
    pub(crate) fn part_decay(&self, p: usize) -> Option<Decay> {
        let c = self.clocks[p];
        c.active.then(|| Decay::at(self.y, c.elapsed_s))
    }

    /// Joint `j`'s rotation offset and angular velocity now (part `p`'s clock).
    #[inline]
    pub(crate) fn rotation(&self, p: usize, j: usize) -> (Vec3, Vec3) {
        let c = self.clocks[p];
        if !c.active {
            return (Vec3::ZERO, Vec3::ZERO);
        }
        decay(self.rot_x0[j], self.rot_v0[j], self.y, c.elapsed_s)
    }

    /// The root translation offset and velocity now (`p` the root's part).
    #[inline]
    pub(crate) fn translation(&self, p: usize) -> (Vec3, Vec3) {
        let c = self.clocks[p];
        if !c.active {
            return (Vec3::ZERO, Vec3::ZERO);
        }
        decay(self.pos_x0, self.pos_v0, self.y, c.elapsed_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settle_time_is_where_the_resting_offset_reaches_the_fraction() {
        for h in [0.05f32, 0.1, 0.3] {
            let t = settle_time(h, 0.05);
            let (x, _) = decay(Vec3::X, Vec3::ZERO, damping(h), t);
            assert!((x.x - 0.05).abs() < 1e-4, "h {h}: {}", x.x);
            // About 3.4 half-lives, and later for a smaller fraction.
            assert!((t / h - 3.42).abs() < 0.05, "{}", t / h);
            assert!(settle_time(h, 0.01) > t);
        }
    }

    #[test]
    fn the_spring_decays_below_one_percent_in_seven_halflives_without_overshoot() {
        for &h in &[0.05f32, 0.1, 0.3] {
            let y = damping(h);
            let x0 = Vec3::new(0.8, -0.3, 0.1);
            // Still, moving towards zero (up to the spring's own speed `y |x0|`: faster would
            // carry it past zero, as any critically damped spring does), and moving away.
            for k in [0.0f32, 0.5, 1.0, -0.5, -3.0] {
                let v0 = -k * y * x0;
                let mut last = x0.length();
                let steps = 700;
                for s in 1..=steps {
                    let t = 7.0 * h * s as f32 / steps as f32;
                    let (x, _) = decay(x0, v0, y, t);
                    // Along x0 only: never past zero.
                    assert!(x.dot(x0) >= -1e-6, "h {h} k {k} t {t}: overshoot {x}");
                    if k >= 0.0 {
                        assert!(x.length() <= last + 1e-6, "h {h} k {k} t {t}: grew");
                    }
                    last = x.length();
                }
                let (x, _) = decay(x0, v0, y, 7.0 * h);
                assert!(x.length() < 0.01 * x0.length(), "h {h} k {k}: {} left", x.length() / x0.length());
            }
        }
    }

    #[test]
    fn velocity_is_the_derivative_of_the_offset() {
        let y = damping(0.1);
        let (x0, v0) = (Vec3::new(0.2, 0.5, -1.0), Vec3::new(3.0, -1.0, 0.5));
        assert_eq!(decay(x0, v0, y, 0.0), (x0, v0));
        for t in [0.0f32, 0.01, 0.05, 0.2, 0.6] {
            let e = 1e-3;
            let (a, _) = decay(x0, v0, y, t);
            let (b, _) = decay(x0, v0, y, t + e);
            let (_, v) = decay(x0, v0, y, t + 0.5 * e);
            assert!(((b - a) / e - v).length() < 1e-2 * (1.0 + v.length()), "t {t}");
        }
    }

    #[test]
    fn log_and_exp_are_inverse_on_the_short_arc() {
        for k in 0..50 {
            let axis = Vec3::new((k as f32 * 0.7).sin(), (k as f32 * 1.3).cos(), 0.4).normalize();
            let angle = 3.1 * k as f32 / 50.0;
            let q = Quat::from_axis_angle(axis, angle);
            let x = log_rotation(q);
            assert!((x.length() - angle).abs() < 1e-4, "{k}");
            // q and −q are the same rotation.
            assert!(exp_rotation(log_rotation(-q)).dot(q).abs() > 1.0 - 1e-6);
            assert!(exp_rotation(x).dot(q).abs() > 1.0 - 1e-6);
        }
        assert_eq!(log_rotation(Quat::IDENTITY), Vec3::ZERO);
        let w = angular_velocity(Quat::IDENTITY, Quat::from_rotation_y(0.1), 0.5);
        assert!((w - Vec3::Y * 0.2).length() < 1e-5);
    }

    /// A jump continues what was shown: the pose to 1e-4 and the velocity exactly, also when it
    /// interrupts a decay still under way (offsets accumulate).
    #[test]
    fn a_jump_during_a_blend_is_continuous() {
        let y = damping(0.1);
        let q = |a: f32, b: f32, c: f32| Quat::from_euler(glam::EulerRot::YXZ, a, b, c);
        // A first jump from (qs, ws) to (qd, wd), then, 0.04 s into its decay, a second one to
        // (qe, we) while the first offset is far from gone.
        let (qs, ws) = (q(0.3, -0.2, 0.1), Vec3::new(1.0, 0.5, -2.0));
        let (qd, wd) = (q(-0.4, 0.5, 0.2), Vec3::new(-0.5, 0.2, 1.0));
        let (x0, v0) = carry_rotation(Vec3::ZERO, Vec3::ZERO, qs, ws, qd, wd);
        assert!(exp_rotation(x0).mul_quat(qd).dot(qs).abs() > 1.0 - 1e-6);
        assert!((v0 + wd - ws).length() < 1e-5);
        let (x, v) = decay(x0, v0, y, 0.04);
        assert!(x.length() > 0.1 * x0.length(), "still blending");
        // What the joint shows at the second jump (the old source moved on too).
        let qd_now = exp_rotation(wd * 0.04) * qd;
        let shown = exp_rotation(x) * qd_now;
        let shown_w = v + wd;
        let (qe, we) = (q(1.2, 0.1, -0.6), Vec3::new(0.0, -3.0, 0.4));
        let (x1, v1) = carry_rotation(x, v, qd_now, wd, qe, we);
        let after = exp_rotation(x1) * qe;
        let angle = (after * shown.conjugate()).to_axis_angle().1;
        let angle = angle.min(std::f32::consts::TAU - angle);
        assert!(angle < 1e-4, "pose steps by {angle} rad");
        assert!((v1 + we - shown_w).length() < 1e-4, "velocity steps");
    }

    #[test]
    fn the_fast_exponential_matches_the_reference() {
        let mut worst = 0.0f32;
        for k in 0..2000 {
            let f = k as f32;
            let dir = Vec3::new((f * 0.37).sin(), (f * 0.71).cos(), (f * 1.13).sin() + 0.2);
            let x = dir.normalize_or_zero() * (k % 400) as f32 * (2.5 / 400.0);
            let (fast, slow) = (exp_rotation(x), Quat::from_scaled_axis(x));
            worst = worst.max((fast - slow).length());
            assert!((fast.length() - 1.0).abs() < 1e-6, "{x}");
        }
        assert!(worst < 1e-6, "largest difference {worst}");
        assert_eq!(exp_rotation(Vec3::ZERO), Quat::IDENTITY);
    }

    #[test]
    fn a_clock_stops_after_the_active_span() {
        let mut i = Inertia::new(2, 1, 0.1);
        i.rot_x0[1] = Vec3::X;
        i.clocks[0] = PartClock { elapsed_s: 0.0, active: true };
        assert_eq!(i.rotation(0, 1).0, Vec3::X);
        i.advance(0, 0.5);
        assert!(i.clocks[0].active && i.rotation(0, 1).0.length() < 0.1);
        i.advance(0, 0.6);
        assert!(!i.clocks[0].active);
        assert_eq!(i.rotation(0, 1), (Vec3::ZERO, Vec3::ZERO));
        i.clear();
        assert_eq!(i.rot_x0[1], Vec3::ZERO);
    }
}
