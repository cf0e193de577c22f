//! The parametric gait model: per-behaviour parameters, a timeline of steps with seeded
//! variation, and the planned trajectory of each foot (planted in stance, rolling over the heel
//! and the toes, arcing through the swing).

use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

use super::METRES_PER_UNIT;
use super::bend::{Bend, hermite};
use super::rng::SplitMix64;
use super::skel::FootGeometry;

/// The parameters of one behaviour's gait. Lengths are in skeleton units (CMU: 1 unit ≈
/// 0.0564 m), angles in degrees.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaitParams {
    /// Mean forward speed, metres per second.
    pub speed_mps: f32,
    /// Steps per minute (two steps make one gait cycle).
    pub cadence_spm: f32,
    /// Fraction of a gait cycle a foot is on the ground, in (0.2, 0.8): above 0.5 both feet are
    /// down together for a while (double support, walking), below 0.5 both are up (flight,
    /// running).
    pub duty_factor: f32,
    /// How far the hips sit below the straight-leg standing height, in units (knee bend).
    pub crouch: f32,
    /// Amplitude of the vertical oscillation of the hips, in units.
    pub bob: f32,
    /// Whether the hips are highest in flight and lowest at mid-stance (running) rather than
    /// highest at mid-stance (walking, an inverted pendulum).
    pub flight: bool,
    /// Forward lean of the trunk.
    pub trunk_lean_deg: f32,
    /// Amplitude of the arm swing at the shoulder (forward and back).
    pub arm_swing_deg: f32,
    /// Mean shoulder flexion about which the arm swings.
    pub arm_forward_deg: f32,
    /// How far the arms hang out from the body.
    pub arm_abduction_deg: f32,
    /// Mean elbow flexion.
    pub elbow_deg: f32,
    /// Extra elbow flexion when the arm is forward.
    pub elbow_swing_deg: f32,
    /// Amplitude of the pelvis rotation about the vertical (the swing-side hip goes forward).
    pub pelvis_yaw_deg: f32,
    /// Amplitude of the pelvis drop on the swing side.
    pub pelvis_list_deg: f32,
    /// Amplitude of the side-to-side shift of the hips over the stance foot, in units.
    pub sway: f32,
    /// Peak lift of the swing ankle above its path, in units.
    pub foot_lift: f32,
    /// Lift of the swing ankle late in the swing (peak at two thirds), in units: the foot comes
    /// down onto the ground instead of skimming it.
    pub late_lift: f32,
    /// Toe-up angle of the foot when the heel strikes.
    pub heel_strike_deg: f32,
    /// Toe-down angle of the foot when the toes leave the ground.
    pub toe_off_deg: f32,
    /// Fraction of stance spent rolling over the heel before the foot is flat.
    pub heel_rocker: f32,
    /// Fraction of stance at which the heel starts to rise.
    pub heel_off: f32,
    /// Distance of each foot from the line of progression, in units.
    pub step_width: f32,
    /// Outward turn of the feet.
    pub toe_out_deg: f32,
    /// How far ahead of its hip joint the ankle is when the heel strikes, in units. With the
    /// speed and duty factor it fixes where the trailing foot leaves the ground.
    pub strike_reach: f32,
    /// Relative cycle-to-cycle variation of step time, step length, arm swing and foot lift
    /// (0 for identical cycles; about 0.02 is natural).
    pub variation: f32,
}

impl GaitParams {
    /// Normal walk: about 1.3 m/s at 108 steps/min (CMU 16_47).
    #[must_use]
    pub fn walk() -> Self {
        Self {
            speed_mps: 1.32,
            cadence_spm: 108.0,
            duty_factor: 0.6,
            crouch: 0.45,
            bob: 0.35,
            flight: false,
            trunk_lean_deg: 4.0,
            arm_swing_deg: 17.0,
            arm_forward_deg: 2.0,
            arm_abduction_deg: 8.0,
            elbow_deg: 18.0,
            elbow_swing_deg: 10.0,
            pelvis_yaw_deg: 5.0,
            pelvis_list_deg: 4.0,
            sway: 0.45,
            foot_lift: 1.4,
            late_lift: 0.3,
            heel_strike_deg: 18.0,
            toe_off_deg: 55.0,
            heel_rocker: 0.14,
            heel_off: 0.52,
            step_width: 1.15,
            toe_out_deg: 6.0,
            strike_reach: 6.0,
            variation: 0.02,
        }
    }

    /// Run (jog): about 2.7 m/s at 150 steps/min with a flight phase (CMU 16_36).
    #[must_use]
    pub fn run() -> Self {
        Self {
            speed_mps: 2.67,
            cadence_spm: 150.0,
            duty_factor: 0.35,
            crouch: 0.8,
            bob: 0.5,
            flight: true,
            trunk_lean_deg: 9.0,
            arm_swing_deg: 30.0,
            arm_forward_deg: 12.0,
            arm_abduction_deg: 12.0,
            elbow_deg: 82.0,
            elbow_swing_deg: 14.0,
            pelvis_yaw_deg: 7.0,
            pelvis_list_deg: 3.0,
            sway: 0.25,
            foot_lift: 3.5,
            late_lift: 1.2,
            heel_strike_deg: 8.0,
            toe_off_deg: 50.0,
            heel_rocker: 0.1,
            heel_off: 0.4,
            step_width: 0.8,
            toe_out_deg: 4.0,
            strike_reach: 4.5,
            variation: 0.02,
        }
    }

    /// Long-step walk: about 1.6 m/s with long steps at about 106 steps/min (CMU 08_05).
    #[must_use]
    pub fn long_step_walk() -> Self {
        Self {
            speed_mps: 1.61,
            cadence_spm: 106.0,
            duty_factor: 0.56,
            crouch: 0.6,
            bob: 0.4,
            flight: false,
            trunk_lean_deg: 5.0,
            arm_swing_deg: 24.0,
            arm_forward_deg: 3.0,
            arm_abduction_deg: 9.0,
            elbow_deg: 22.0,
            elbow_swing_deg: 14.0,
            pelvis_yaw_deg: 9.0,
            pelvis_list_deg: 4.5,
            sway: 0.4,
            foot_lift: 1.6,
            late_lift: 0.4,
            heel_strike_deg: 22.0,
            toe_off_deg: 60.0,
            heel_rocker: 0.16,
            heel_off: 0.5,
            step_width: 1.1,
            toe_out_deg: 6.0,
            strike_reach: 7.3,
            variation: 0.02,
        }
    }

    /// Slow walk: about 0.7 m/s at about 90 steps/min (the slow part of CMU 16_33).
    #[must_use]
    pub fn slow_walk() -> Self {
        Self {
            speed_mps: 0.71,
            cadence_spm: 90.0,
            duty_factor: 0.66,
            crouch: 0.3,
            bob: 0.2,
            flight: false,
            trunk_lean_deg: 2.5,
            arm_swing_deg: 8.0,
            arm_forward_deg: 0.0,
            arm_abduction_deg: 7.0,
            elbow_deg: 14.0,
            elbow_swing_deg: 5.0,
            pelvis_yaw_deg: 3.0,
            pelvis_list_deg: 3.0,
            sway: 0.55,
            foot_lift: 1.1,
            late_lift: 0.25,
            heel_strike_deg: 12.0,
            toe_off_deg: 40.0,
            heel_rocker: 0.12,
            heel_off: 0.56,
            step_width: 1.2,
            toe_out_deg: 7.0,
            strike_reach: 4.5,
            variation: 0.02,
        }
    }

    /// Speed in skeleton units per second.
    #[must_use]
    pub fn speed_units(&self) -> f32 {
        self.speed_mps / METRES_PER_UNIT
    }

    /// Duration of one step (half a gait cycle), seconds.
    #[must_use]
    pub fn step_s(&self) -> f32 {
        60.0 / self.cadence_spm
    }

    /// Whether the parameters describe a gait the model can produce; returns what is wrong.
    pub(crate) fn check(&self) -> Result<(), String> {
        let finite = [
            self.speed_mps,
            self.cadence_spm,
            self.duty_factor,
            self.crouch,
            self.bob,
            self.foot_lift,
            self.late_lift,
            self.variation,
            self.heel_rocker,
            self.heel_off,
        ];
        if finite.iter().any(|v| !v.is_finite()) {
            return Err("a parameter is not finite".into());
        }
        if !(self.speed_mps > 0.0 && self.speed_mps < 12.0) {
            return Err(format!("speed {} m/s is outside (0, 12)", self.speed_mps));
        }
        if !(self.cadence_spm >= 30.0 && self.cadence_spm <= 240.0) {
            return Err(format!("cadence {} steps/min is outside [30, 240]", self.cadence_spm));
        }
        if !(self.duty_factor > 0.2 && self.duty_factor < 0.8) {
            return Err(format!("duty factor {} is outside (0.2, 0.8)", self.duty_factor));
        }
        if !(0.0 < self.heel_rocker && self.heel_rocker < self.heel_off && self.heel_off < 1.0) {
            return Err("need 0 < heel_rocker < heel_off < 1".into());
        }
        if !(0.0..=0.2).contains(&self.variation) {
            return Err(format!("variation {} is outside [0, 0.2]", self.variation));
        }
        Ok(())
    }
}

/// One planned step: the time from one foot's touchdown to the other's.
#[derive(Clone, Copy, Debug)]
struct Step {
    start_s: f32,
    duration_s: f32,
    /// Forward position of the root at the start of the step.
    z: f32,
    /// Forward root speed at the start of the step (Hermite tangent).
    speed: f32,
    /// Multipliers and offsets of this step's style, drawn from the seed.
    arm: f32,
    lift: f32,
    lean_deg: f32,
    width: f32,
    toe_out_deg: f32,
}

/// The steps of a clip, with padding before and after so that every frame has a previous and a
/// next foothold for both feet.
#[derive(Clone, Debug)]
pub(crate) struct Timeline {
    /// Index of the first step (negative: padding before the clip).
    first: i64,
    steps: Vec<Step>,
    /// Duration of the clip proper (steps 0 .. 2 × cycles), seconds.
    pub(crate) duration_s: f32,
}

/// Steps of padding on each side of the clip.
const PAD: i64 = 4;

impl Timeline {
    pub(crate) fn new(params: &GaitParams, cycles: usize, rng: &mut SplitMix64) -> Self {
        let n = 2 * cycles as i64;
        let first = -PAD;
        let count = (n + 2 * PAD) as usize;
        let var = params.variation;
        let mean_len = params.speed_units() * params.step_s();
        let mut raw: Vec<(f32, f32, Step)> = Vec::with_capacity(count);
        for _ in 0..count {
            // Time and length vary independently, so speed varies a little too.
            let d = params.step_s() * (1.0 + var * rng.symmetric());
            let l = mean_len * (1.0 + 1.25 * var * rng.symmetric());
            let style = Step {
                start_s: 0.0,
                duration_s: d,
                z: 0.0,
                speed: 0.0,
                arm: 1.0 + 4.0 * var * rng.symmetric(),
                lift: 1.0 + 4.0 * var * rng.symmetric(),
                lean_deg: 25.0 * var * rng.symmetric(),
                width: 1.0 + 4.0 * var * rng.symmetric(),
                toe_out_deg: 60.0 * var * rng.symmetric(),
            };
            raw.push((d, l, style));
        }
        // Step 0 starts at t = 0, z = 0.
        let zero = PAD as usize;
        let mut steps: Vec<Step> = raw.iter().map(|r| r.2).collect();
        let (mut t, mut z) = (0.0f32, 0.0f32);
        for k in zero..count {
            steps[k].start_s = t;
            steps[k].z = z;
            t += raw[k].0;
            z += raw[k].1;
        }
        let (mut t, mut z) = (0.0f32, 0.0f32);
        for k in (0..zero).rev() {
            t -= raw[k].0;
            z -= raw[k].1;
            steps[k].start_s = t;
            steps[k].z = z;
        }
        for k in 0..count {
            let here = raw[k].1 / raw[k].0;
            let before = if k > 0 { raw[k - 1].1 / raw[k - 1].0 } else { here };
            steps[k].speed = 0.5 * (here + before);
        }
        let end = zero + n as usize;
        let duration_s = steps.get(end).map_or(t, |s| s.start_s);
        Self { first, steps, duration_s }
    }

    fn step(&self, k: i64) -> &Step {
        let i = (k - self.first).clamp(0, self.steps.len() as i64 - 1) as usize;
        &self.steps[i]
    }

    /// The continuous step coordinate at time `t_s`: step `k` spans `[k, k + 1)`.
    pub(crate) fn sigma(&self, t_s: f32) -> f32 {
        let i = self.steps.partition_point(|s| s.start_s <= t_s).saturating_sub(1);
        let s = &self.steps[i];
        (i as i64 + self.first) as f32 + ((t_s - s.start_s) / s.duration_s).clamp(0.0, 1.0)
    }

    /// Forward root position at step coordinate `sigma` (a cubic Hermite through the step
    /// boundaries, so that the speed changes smoothly between steps).
    pub(crate) fn root_z(&self, sigma: f32) -> f32 {
        let k = sigma.floor() as i64;
        let u = sigma - k as f32;
        let (a, b) = (self.step(k), self.step(k + 1));
        let d = a.duration_s;
        let (h00, h10, h01, h11) = hermite(u);
        h00 * a.z + h10 * d * a.speed + h01 * b.z + h11 * d * b.speed
    }

    /// A style value interpolated smoothly between step centres.
    fn style(&self, sigma: f32, f: impl Fn(&Step) -> f32) -> f32 {
        let x = sigma - 0.5;
        let k = x.floor() as i64;
        let w = smoothstep(x - k as f32);
        f(self.step(k)) * (1.0 - w) + f(self.step(k + 1)) * w
    }

    pub(crate) fn arm_scale(&self, sigma: f32) -> f32 {
        self.style(sigma, |s| s.arm)
    }

    pub(crate) fn lean_offset_deg(&self, sigma: f32) -> f32 {
        self.style(sigma, |s| s.lean_deg)
    }
}

/// 3u² − 2u³ on [0, 1], clamped.
pub(crate) fn smoothstep(u: f32) -> f32 {
    let u = u.clamp(0.0, 1.0);
    u * u * (3.0 - 2.0 * u)
}

/// Which foot: the left touches down at even steps, the right at odd ones.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Foot {
    Left,
    Right,
}

impl Foot {
    fn offset(self) -> i64 {
        match self {
            Foot::Left => 0,
            Foot::Right => 1,
        }
    }
    /// +1 for the left (+X), −1 for the right.
    pub(crate) fn sign(self) -> f32 {
        match self {
            Foot::Left => 1.0,
            Foot::Right => -1.0,
        }
    }
}

/// The planned pose of one foot at one instant.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FootPose {
    /// Target position of the ankle (the foot joint).
    pub(crate) ankle: Vec3,
    /// World rotation of the foot.
    pub(crate) foot: Quat,
    /// Local rotation of the toe joint relative to the foot.
    pub(crate) toe: Quat,
    /// The direction the knee should point (the foot's heading).
    pub(crate) forward: Vec3,
}

/// Plans both feet from the timeline.
#[derive(Clone, Debug)]
pub(crate) struct FootPlanner<'a> {
    pub(crate) params: &'a GaitParams,
    pub(crate) timeline: &'a Timeline,
    /// Forward offset of the hip joints from the root (CMU: 0.73 units).
    pub(crate) hip_z: f32,
    /// The curve the straight plan is bent along (turning clips).
    pub(crate) bend: Option<&'a Bend>,
}

impl FootPlanner<'_> {
    /// Ankle position, heading and pivot points of the flat foot for contact `m` of `foot`
    /// (touchdown at step `2m + offset`).
    fn foothold(&self, foot: Foot, m: i64) -> (Vec3, Quat) {
        let k = 2 * m + foot.offset();
        let step = *self.timeline.step(k);
        let p = self.params;
        let g = FootGeometry::new(foot.sign());
        let yaw = foot.sign() * (p.toe_out_deg + step.toe_out_deg).to_radians();
        let heading = Quat::from_rotation_y(yaw);
        // Placed so that at heel strike (foot pitched toe-up about the heel) the ankle is
        // `strike_reach` ahead of the hip joint.
        let strike = heading * Quat::from_rotation_x(-p.heel_strike_deg.to_radians());
        let strike_shift = heading * g.heel - strike * g.heel;
        let z = self.timeline.root_z(k as f32) + self.hip_z + p.strike_reach - strike_shift.z;
        let x = foot.sign() * p.step_width * step.width;
        (Vec3::new(x, g.ankle_height, z), heading)
    }

    /// Ankle position and foot rotation during stance, at stance fraction `u` ∈ [0, 1].
    fn stance(&self, foot: Foot, m: i64, u: f32) -> (Vec3, Quat, Quat) {
        let p = self.params;
        let (flat, heading) = self.foothold(foot, m);
        let g = &FootGeometry::new(foot.sign());
        if u < p.heel_rocker {
            // Rolling onto the foot about the heel, which stays where it struck.
            let pitch = -p.heel_strike_deg.to_radians() * (1.0 - smoothstep(u / p.heel_rocker));
            let heel = flat + heading * g.heel;
            let rot = heading * Quat::from_rotation_x(pitch);
            (heel - rot * g.heel, rot, Quat::IDENTITY)
        } else if u <= p.heel_off {
            (flat, heading, Quat::IDENTITY)
        } else {
            // The heel rises about the toe joint, the toes stay flat on the ground. Quadratic
            // ease-in: the foot leaves the ground moving, as it does in human gait.
            let e = (u - p.heel_off) / (1.0 - p.heel_off);
            let pitch = p.toe_off_deg.to_radians() * e * e;
            let toe = flat + heading * g.toe;
            let rot = heading * Quat::from_rotation_x(pitch);
            (toe - rot * g.toe, rot, Quat::from_rotation_x(-pitch))
        }
    }

    /// The planned pose of `foot` at step coordinate `sigma`, and its progress through the
    /// swing (`None` in stance, `Some(s)` with `s` ∈ [0, 1) in the swing).
    pub(crate) fn pose(&self, foot: Foot, sigma: f32) -> (FootPose, Option<f32>) {
        let p = self.params;
        let local = sigma - foot.offset() as f32;
        let m = (local / 2.0).floor() as i64;
        let w = local - 2.0 * m as f32;
        let stance_len = 2.0 * p.duty_factor;
        let (ankle, foot_rot, toe, swing) = if w < stance_len {
            let (a, r, t) = self.stance(foot, m, w / stance_len);
            (a, r, t, None)
        } else {
            let s = (w - stance_len) / (2.0 - stance_len);
            let (a, r, t) = self.swing(foot, m, s);
            (a, r, t, Some(s))
        };
        let forward = self.foothold(foot, m).1 * Vec3::Z;
        let Some(bend) = self.bend else {
            return (FootPose { ankle, foot: foot_rot, toe, forward }, swing);
        };
        // A planted foot moves with its foothold's frame, so it stays put; a swinging one passes
        // from its last foothold's frame to its next, starting and ending at rest.
        let z0 = self.foothold(foot, m).0.z;
        let (ankle, yaw) = match swing {
            None => (bend.carry(z0, ankle), bend.heading(z0)),
            Some(s) => {
                let z1 = self.foothold(foot, m + 1).0.z;
                let w = smoothstep(s);
                (
                    bend.carry(z0, ankle).lerp(bend.carry(z1, ankle), w),
                    bend.heading(z0) * (1.0 - w) + bend.heading(z1) * w,
                )
            }
        };
        let turn = Quat::from_rotation_y(yaw);
        (FootPose { ankle, foot: (turn * foot_rot).normalize(), toe, forward: turn * forward }, swing)
    }

    /// The swing from toe-off of contact `m` to heel strike of contact `m + 1`, at `s` ∈ [0, 1].
    fn swing(&self, foot: Foot, m: i64, s: f32) -> (Vec3, Quat, Quat) {
        let p = self.params;
        let k0 = 2 * m + foot.offset();
        let stance_len = 2.0 * p.duty_factor;
        let swing_steps = 2.0 - stance_len;
        let geometry = FootGeometry::new(foot.sign());
        let (a0, _, _) = self.stance(foot, m, 1.0);
        let (a1, _, _) = self.stance(foot, m + 1, 0.0);
        let heading0 = self.foothold(foot, m).1;
        let heading1 = self.foothold(foot, m + 1).1;
        // At toe-off the foot turns about the toe joint at 2θ/(1 − heel_off) per unit of stance.
        // The swing starts with the same pitch rate and ankle velocity, so the toes leave the
        // ground without a jerk or a slide (d(R_x(θ) v)/dθ = R_x(θ) (x̂ × v)).
        let theta0 = p.toe_off_deg.to_radians();
        let theta1 = -p.heel_strike_deg.to_radians();
        let rate0 = 2.0 * theta0 / (1.0 - p.heel_off) * (swing_steps / stance_len);
        let r0 = heading0 * Quat::from_rotation_x(theta0);
        let v0 = -(r0 * Vec3::X.cross(geometry.toe)) * rate0;
        let (h00, h10, h01, _) = hermite(s);
        // Pitch and ankle arrive at heel strike at rest along the path (the leg swings forward
        // and down onto the heel).
        let pitch = h00 * theta0 + h10 * rate0 + h01 * theta1;
        let mut ankle = a0 * h00 + v0 * h10 + a1 * h01;
        let lift = p.foot_lift * self.timeline.step(k0).lift;
        // Peaks at a third of the swing: the knee bends early, then the shank swings forward.
        let bump = 6.75 * s * (1.0 - s) * (1.0 - s);
        let late = 6.75 * s * s * (1.0 - s);
        ankle.y += lift * bump + p.late_lift * late;
        let rot = heading0.slerp(heading1, smoothstep(s)) * Quat::from_rotation_x(pitch);
        // The toes, flat on the ground at toe-off, come back in line with the foot in the first
        // half of the swing, starting at rest so the toe tip does not flick.
        let toe = Quat::from_rotation_x(-pitch * (1.0 - smoothstep(s / 0.5)));
        // Keep every point of the foot clear of the ground (and a little above it mid-swing).
        let clearance = 0.25 * 16.0 * s * s * (1.0 - s) * (1.0 - s);
        let lowest = geometry.lowest(ankle, rot, toe);
        if lowest < clearance {
            ankle.y += clearance - lowest;
        }
        (ankle, rot, toe)
    }
}
