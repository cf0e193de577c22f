//! Root motion from the feet, for clips exported "in place".
//!
//! Mixamo and many game exporters offer clips "in place": the motion root (the hips) never
//! travels horizontally while the feet step, so a character that plays them walks on the spot.
//! [`detect_in_place`] tells such a clip from one that travels (or stands), and
//! [`root_motion_from_feet`] rebuilds the motion root's ground motion — horizontal translation
//! and yaw — from the planted feet.
//!
//! # Method
//!
//! Positions are world positions of forward kinematics (Y up), speeds are in rest heights per
//! second ([`Skeleton::rest_height`]).
//!
//! **Detection.** A foot is *low* when its ankle or toe is near the clip's ground (the height
//! test of [`Contacts::detect`], without its speed test). On a clip that travels, a low foot
//! stands still in the world; on an in-place clip it slides backwards at the walking speed while
//! the root does not travel. So [`InPlace::planted_speed`] is the median horizontal speed of the
//! low feet (the stiller of ankle and toe), [`InPlace::root_speed`] the median speed of the
//! motion root over one-second windows (a window's displacement, so the hips' sway within a
//! gait cycle cancels), and a clip is in place when its low feet move at least
//! [`STEP_SPEED`] and its root less than [`ROOT_SHARE`] of that. A standing clip (feet still)
//! is not in place.
//!
//! **Rebuilding.** The ground transform `M_t` of frame `t` (yaw about +Y, then a horizontal
//! translation; a [`GroundTransform`]) is chosen so that the planted feet stay put: `M_t = M_{t-1} · Δ_t`
//! with `Δ_t` solving `R(δθ) f_t + d = f_{t-1}` for the feet planted in both frames, in the
//! in-place pose. Each planted foot holds the point it rolls on, its lowest
//! ([`Pivot::Lowest`]): of the ankle, points of the sole from the heel (below the ankle) to
//! the toe joint, and the toe's end site, all carried by the foot's joints (the ankle's world
//! rotation), so the heel holds at heel strike, the sole while flat and the ball or tip of the
//! toe as the heel rises; `d` is the mean of `f_{t-1} − R(δθ) f_t`
//! over the planted feet (equal weights when both are down). `δθ` is the planted feet's change
//! of yaw (the ankle-to-toe direction), taken only while a foot stands flat (ankle and toe both
//! near the ground: a foot rolling onto its toe swings its heel) and averaged over
//! [`RootMotionConfig::turn_window_s`] (about a gait cycle), because the body turns on through
//! swing and flight. Frames with no planted foot (a run's flight) take the translation step
//! interpolated linearly between the neighbouring supported frames, each side's step averaged
//! over as many supported frames as the gap is long (touch-down and lift-off steps are off
//! the stance's). Optional median and moving
//! average filters smooth the steps (off by default: on the captures either one let planted
//! feet slide more). The result is `M_t` applied to the in-place world pose, so the hips' own
//! sway is kept.
//!
//! Contacts need a foot that is slow in the world, which an in-place foot is not. So the
//! rebuild starts from a provisional ground velocity — per frame, the opposite of the median
//! velocity of the low feet in a window of [`ContactConfig::ground_window_s`] — gives the clip
//! that provisional root motion, detects contacts on it with the regular [`ContactConfig`]
//! (allowing feet twice, then four times as fast where that finds none planted), rebuilds from
//! those, and repeats the detection and rebuild on the result ([`RootMotionConfig::rebuilds`]
//! times in all).
//!
//! **Limits.** The rebuild assumes planted feet neither slide nor turn on the ground. Captured
//! feet do a little: in CMU's walk the whole planted foot (ankle, heel, ball and tip alike)
//! creeps forwards by 3–5 % of the walking speed through mid-stance and faster as the heel
//! rises, so with [`RootMotionConfig::turning`] off the rebuilt walk is 7 % slower per gait
//! cycle than the capture (CMU's long-step walk, run and Bandai's gaits within 4 %); the
//! feet twist about +5° per stance, and in CMU's 90° turns the planted feet pivot with the body by 10–60°; the
//! rebuilt path is then that much slower, or turns that much less, than the capture's
//! (`tests/root_motion.rs` measures both). [`RootMotionConfig::turning`] off keeps the clip's
//! own heading, for in-place exports that keep the turn in the hips; the data-folder loaders
//! (`io::folder::apply_root_motion`, the manifest's `root_motion`) rebuild that way.
//!
//! The motion root may sit below a static file root (Bandai's BVH): the ground motion is done
//! in world space and converted back through the parent's transform.

use glam::{Affine3A, Quat, Vec2, Vec3};
use serde::{Deserialize, Serialize};

use crate::clip::Clip;
use crate::contact::{ContactConfig, Contacts, Feet, MAX_FEET};
use crate::error::ClipError;
use crate::motion::MotionSet;
use crate::skeleton::Skeleton;

/// A clip whose low feet move slower than this (rest heights per second) does not step: it is
/// not in place whatever its root does (standing clips). 0.1 is 0.17 m/s on a 1.7 m figure,
/// a quarter of the slowest walk in the data.
pub const STEP_SPEED: f32 = 0.1;

/// A stepping clip is in place when its root travels slower than this share of its low feet's
/// speed. On a clip that travels the ratio is far above 1 (the planted feet are still), on an
/// in-place clip near 0.
pub const ROOT_SHARE: f32 = 0.3;

/// What detection found in one clip (speeds in rest heights per second,
/// [`Skeleton::rest_height`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct InPlace {
    /// Median horizontal speed of the motion root over one-second windows (the whole clip when
    /// shorter).
    pub root_speed: f32,
    /// Median horizontal speed of the low feet (the stiller of ankle and toe), 0 when no foot
    /// is ever low.
    pub planted_speed: f32,
    /// Whether the clip steps in place: `planted_speed ≥ STEP_SPEED` and
    /// `root_speed < ROOT_SHARE · planted_speed`.
    pub in_place: bool,
}

/// Parameters of [`root_motion_from_feet`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RootMotionConfig {
    /// The contact detection the rebuild holds the feet by (its speed test runs on the
    /// provisional and rebuilt motion, never on the in-place clip). Default: the regular one.
    pub contact: ContactConfig,
    /// Length of the moving average over the per-frame ground steps `Δ`, seconds; rounded to
    /// an odd frame count, 0 for none. Default 0: on the CMU walks a 0.1 s average doubled the
    /// planted feet's slide (the steps change at every contact change, and the average spreads
    /// the change onto frames a foot holds).
    pub smoothing_s: f32,
    /// Length of the window whose median replaces each supported frame's translation step
    /// before gaps are filled, seconds (rounded to an odd frame count, 0 for none). It drops
    /// touch-down and lift-off spikes before a gap's interpolation carries them. Default 0: a
    /// 0.05 s median raised the generated run's planted-foot slide from 0.002 to 0.007 rest
    /// heights per second.
    pub median_s: f32,
    /// Length of the window over which the planted feet's turn rate is averaged, seconds (the
    /// yaw of every frame is the mean yaw step of the frames in the window that have a flat
    /// planted foot). Default 1.0, about a gait cycle.
    pub turn_window_s: f32,
    /// Contact detections and rebuilds after the provisional ground velocity, at least 1, at
    /// most 8. Default 4: each detection sees the motion the last rebuild made and catches
    /// contacts the one before missed; on the generated gaits the fourth still lowered the
    /// skate a little (the walk's by 5 %), and each costs one forward kinematics of the clip.
    pub rebuilds: usize,
    /// Whether the ground motion turns with the planted feet's yaw. Default true; false keeps
    /// the clip's heading and rebuilds the translation only (an export that keeps the turn in
    /// the hips, or captured feet that twist on the ground, see the module's limits).
    pub turning: bool,
    /// Which point of a planted foot holds the ground. Default [`Pivot::Lowest`].
    pub pivot: Pivot,
}

/// The point of a planted foot that [`root_motion_from_feet`] holds still.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Pivot {
    /// The lowest of the ankle, points along the sole from the heel (below the ankle) to the
    /// toe joint, and the toe's end site: the point the foot rolls on.
    #[default]
    Lowest,
    /// The toe joint while the heel rises ([`Contacts::toe_pivot`] above ½), else the ankle.
    Joints,
}

impl Default for RootMotionConfig {
    fn default() -> Self {
        Self {
            contact: ContactConfig::default(),
            smoothing_s: 0.0,
            median_s: 0.0,
            turn_window_s: 1.0,
            rebuilds: 4,
            turning: true,
            pivot: Pivot::Lowest,
        }
    }
}

/// Why [`root_motion_from_feet`] could not rebuild a clip's root motion.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RootMotionError {
    /// The clip, the skeleton and the feet do not fit together.
    #[error("clip `{clip}`: {what}")]
    Mismatch {
        /// Clip name.
        clip: String,
        /// What does not fit.
        what: String,
    },
    /// No foot is ever planted (never low, or never still under the provisional motion), so
    /// nothing holds the ground.
    #[error("clip `{clip}`: no foot is ever planted, nothing to rebuild the root motion from")]
    NoContacts {
        /// Clip name.
        clip: String,
    },
    /// The rebuilt clip is not a valid clip (non-finite values).
    #[error(transparent)]
    Clip(#[from] ClipError),
}

/// A ground transform: a yaw about +Y, then a horizontal translation. It maps a point `p` to
/// `R(yaw) p + (translation.x, 0, translation.y)`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GroundTransform {
    /// Rotation about +Y, radians (as [`Quat::from_rotation_y`]).
    pub yaw: f32,
    /// Horizontal translation: `x` is world X, `y` is world Z.
    pub translation: Vec2,
}

impl GroundTransform {
    /// No motion.
    pub const IDENTITY: Self = Self { yaw: 0.0, translation: Vec2::ZERO };

    /// The transform as a 3D affine map.
    #[inline]
    #[must_use]
    pub fn affine(&self) -> Affine3A {
        Affine3A::from_rotation_translation(
            Quat::from_rotation_y(self.yaw),
            Vec3::new(self.translation.x, 0.0, self.translation.y),
        )
    }

    /// `self · then`: `then` first, then `self`.
    #[inline]
    #[must_use]
    pub fn then(&self, then: &GroundTransform) -> GroundTransform {
        GroundTransform {
            yaw: self.yaw + then.yaw,
            translation: self.translation + rotate(self.yaw, then.translation),
        }
    }

    /// The inverse transform.
    #[inline]
    #[must_use]
    pub fn inverse(&self) -> GroundTransform {
        GroundTransform { yaw: -self.yaw, translation: -rotate(-self.yaw, self.translation) }
    }

    /// Applies the transform to a horizontal point (`x`, `z`).
    #[inline]
    #[must_use]
    pub fn apply(&self, p: Vec2) -> Vec2 {
        rotate(self.yaw, p) + self.translation
    }
}

/// Rotates a horizontal vector (`x`, `z`) by `yaw` about +Y, as [`Quat::from_rotation_y`] does.
#[inline]
#[must_use]
fn rotate(yaw: f32, v: Vec2) -> Vec2 {
    let (s, c) = yaw.sin_cos();
    Vec2::new(c * v.x + s * v.y, -s * v.x + c * v.y)
}

/// The yaw of a horizontal direction (`x`, `z`): the angle that turns +Z onto it.
#[inline]
#[must_use]
fn yaw_of(v: Vec2) -> f32 {
    v.x.atan2(v.y)
}

/// An angle wrapped into (−π, π].
#[inline]
#[must_use]
fn wrap(a: f32) -> f32 {
    let t = std::f32::consts::TAU;
    let r = a.rem_euclid(t);
    if r > std::f32::consts::PI { r - t } else { r }
}

#[inline]
fn xz(p: Vec3) -> Vec2 {
    Vec2::new(p.x, p.z)
}

/// World positions of each leg's ankle and toe in every frame of a clip, frame-major; and of
/// the motion root.
struct Tracks {
    frames: usize,
    legs: usize,
    ankles: Vec<Vec3>,
    /// NaN where the leg has no toe.
    toes: Vec<Vec3>,
    /// The ankle joint's world rotation, frame-major like `ankles`.
    ankle_rotations: Vec<Quat>,
    /// The toe's end site (the tip of the foot) in the world, NaN where the leg has no toe or
    /// its toe no end site.
    tips: Vec<Vec3>,
    /// Per leg, points of the sole in the ankle joint's frame, heel to toe (see
    /// [`Tracks::sole`]).
    soles: Vec<Vec<Vec3>>,
    root: Vec<Vec3>,
    /// GroundTransform levels of the ankles and of the toes: the 5 % quantile of every leg's heights
    /// over the clip.
    ground: [f32; 2],
    rest_height: f32,
}

impl Tracks {
    fn of(skeleton: &Skeleton, clip: &Clip, feet: &Feet) -> Result<Self, RootMotionError> {
        check(skeleton, clip, feet)?;
        let legs = &feet.legs()[..feet.len().min(MAX_FEET)];
        let (frames, n) = (clip.frames(), skeleton.len());
        let mut tracks = Self {
            frames,
            legs: legs.len(),
            ankles: Vec::with_capacity(frames * legs.len()),
            toes: Vec::with_capacity(frames * legs.len()),
            ankle_rotations: Vec::with_capacity(frames * legs.len()),
            tips: Vec::with_capacity(frames * legs.len()),
            soles: Vec::with_capacity(legs.len()),
            root: Vec::with_capacity(frames),
            ground: [0.0; 2],
            rest_height: skeleton.rest_height(),
        };
        let mut translations = vec![Vec3::ZERO; n];
        let mut model = vec![Affine3A::IDENTITY; n];
        // The tip of each toe: its end site farthest from it, if it has one of some length.
        let tips: Vec<Option<(usize, Vec3)>> = legs
            .iter()
            .map(|leg| {
                let toe = leg.toe?;
                let tip = skeleton
                    .joint(toe)
                    .end_sites
                    .iter()
                    .copied()
                    .max_by(|a, b| a.length_squared().total_cmp(&b.length_squared()))?;
                (tip.length() > 0.0).then_some((toe, tip))
            })
            .collect();
        for f in 0..frames {
            clip.local_translations(skeleton, f, &mut translations);
            skeleton.local_to_model(clip.rotations(f), &translations, &mut model);
            for (leg, tip) in legs.iter().zip(&tips) {
                let (_, rotation, ankle) = model[leg.ankle].to_scale_rotation_translation();
                tracks.ankles.push(ankle);
                tracks.ankle_rotations.push(rotation.normalize());
                tracks.toes.push(leg.toe.map_or(Vec3::NAN, |t| model[t].translation.into()));
                tracks.tips.push(tip.map_or(Vec3::NAN, |(toe, tip)| model[toe].transform_point3(tip)));
            }
            tracks.root.push(model[skeleton.root()].translation.into());
        }
        let level = |joints: &[Vec3]| {
            let mut heights: Vec<f32> = joints.iter().map(|p| p.y).filter(|y| y.is_finite()).collect();
            if heights.is_empty() {
                return f32::INFINITY;
            }
            let k = (heights.len() - 1) / 20;
            *heights.select_nth_unstable_by(k, f32::total_cmp).1
        };
        tracks.ground = [level(&tracks.ankles), level(&tracks.toes)];
        tracks.soles = (0..tracks.legs).map(|l| tracks.sole_of(l)).collect();
        Ok(tracks)
    }

    /// Points of leg `l`'s sole in its ankle joint's frame: the heel, three points between it
    /// and the toe joint, and the toe joint (none without a toe). The heel is the point
    /// straight below the ankle at the ground level of the toes (the tips' where the toes
    /// have them) in the frame where the foot lies flattest (the lowest ankle and toe together),
    /// carried into the ankle's frame.
    fn sole_of(&self, l: usize) -> Vec<Vec3> {
        let flat = (0..self.frames)
            .filter_map(|f| Some((f, self.ankle(f, l).y + self.toe(f, l)?.y)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let Some((f, _)) = flat else { return Vec::new() };
        let (ankle, toe) = (self.ankle(f, l), self.toe(f, l).unwrap_or(Vec3::NAN));
        let rotation = self.ankle_rotations[f * self.legs + l].inverse();
        let ground = if self.tips.iter().any(|t| t.is_finite()) {
            let mut heights: Vec<f32> = self.tips.iter().map(|p| p.y).filter(|y| y.is_finite()).collect();
            let k = (heights.len() - 1) / 20;
            *heights.select_nth_unstable_by(k, f32::total_cmp).1
        } else {
            self.ground[1]
        };
        let heel = rotation * Vec3::new(0.0, (ground - ankle.y).min(0.0), 0.0);
        let toe = rotation * (toe - ankle);
        if !(heel.is_finite() && toe.is_finite()) {
            return Vec::new();
        }
        (0..=4).map(|k| heel.lerp(toe, k as f32 / 4.0)).collect()
    }

    /// World positions at frame `f` of the points foot `l` may roll on: its ankle, its sole
    /// heel to toe (see [`Tracks::sole_of`]) and the tip of its toe.
    fn contact_points(&self, f: usize, l: usize, out: &mut Vec<Vec3>) {
        out.clear();
        let (ankle, rotation) = (self.ankle(f, l), self.ankle_rotations[f * self.legs + l]);
        out.push(ankle);
        out.extend(self.soles[l].iter().map(|p| ankle + rotation * *p));
        out.extend(Some(self.tips[f * self.legs + l]).filter(|t| t.is_finite()));
    }

    /// Whether foot `l` stands flat at frame `f`: ankle and toe both within `height` of their
    /// ground levels.
    fn is_flat(&self, f: usize, l: usize, height: f32) -> bool {
        let low = |p: Vec3, ground: f32| p.y - ground < height;
        low(self.ankle(f, l), self.ground[0]) && self.toe(f, l).is_some_and(|t| low(t, self.ground[1]))
    }

    #[inline]
    fn ankle(&self, f: usize, l: usize) -> Vec3 {
        self.ankles[f * self.legs + l]
    }

    #[inline]
    fn toe(&self, f: usize, l: usize) -> Option<Vec3> {
        Some(self.toes[f * self.legs + l]).filter(|t| t.is_finite())
    }

    /// Horizontal velocity of the stiller of foot `l`'s ankle and toe at frame `f` (central
    /// difference, one-sided at the ends), units per second.
    fn foot_velocity(&self, f: usize, l: usize, fps: f32) -> Vec2 {
        let (a, b) = (f.saturating_sub(1), (f + 1).min(self.frames - 1));
        if a == b {
            return Vec2::ZERO;
        }
        let scale = fps / (b - a) as f32;
        let ankle = xz(self.ankle(b, l) - self.ankle(a, l)) * scale;
        match (self.toe(a, l), self.toe(b, l)) {
            (Some(ta), Some(tb)) => {
                let toe = xz(tb - ta) * scale;
                if toe.length_squared() < ankle.length_squared() { toe } else { ankle }
            }
            _ => ankle,
        }
    }
}

fn check(skeleton: &Skeleton, clip: &Clip, feet: &Feet) -> Result<(), RootMotionError> {
    let n = skeleton.len();
    let mismatch = |what: String| Err(RootMotionError::Mismatch { clip: clip.name.clone(), what });
    if clip.joint_count() != n {
        return mismatch(format!("{} joints, the skeleton has {n}", clip.joint_count()));
    }
    if let Some(leg) = feet.legs().iter().find(|l| l.ankle >= n || l.toe.is_some_and(|t| t >= n)) {
        return mismatch(format!(
            "a leg's ankle {} or toe {:?} is not a joint of the skeleton",
            leg.ankle, leg.toe
        ));
    }
    Ok(())
}

/// Contacts of one clip on `skeleton` (the skeleton as it is: a set made with
/// [`MotionSet::new`] would measure its rest height again from this clip alone).
fn contacts_of(skeleton: &Skeleton, clip: &Clip, feet: &Feet, config: &ContactConfig) -> Contacts {
    let set = MotionSet {
        skeleton: skeleton.clone(),
        clips: vec![clip.clone()],
        sources: Vec::new(),
        behaviours: vec![clip.behaviour.clone()],
        specs: std::collections::BTreeMap::new(),
        metres_per_unit: None,
    };
    Contacts::detect(&set, feet, config)
}

/// The height test of contact detection alone.
fn low_config(config: &ContactConfig) -> ContactConfig {
    ContactConfig { speed: f32::INFINITY, ..*config }
}

/// The median of `values` (reordered), `None` when empty.
fn median(values: &mut [f32]) -> Option<f32> {
    if values.is_empty() {
        return None;
    }
    let k = values.len() / 2;
    Some(*values.select_nth_unstable_by(k, f32::total_cmp).1)
}

/// Tells an in-place clip (feet step, root stays) from one that travels or stands (see the
/// module's method). A clip that does not fit the skeleton or the feet, or of one frame, gives
/// zero speeds and `in_place: false`.
#[must_use]
pub fn detect_in_place(skeleton: &Skeleton, clip: &Clip, feet: &Feet) -> InPlace {
    let none = InPlace { root_speed: 0.0, planted_speed: 0.0, in_place: false };
    let Ok(tracks) = Tracks::of(skeleton, clip, feet) else { return none };
    if clip.frames() < 2 {
        return none;
    }
    let unit = 1.0 / skeleton.rest_height().max(f32::MIN_POSITIVE);
    let fps = clip.fps();
    let low = contacts_of(skeleton, clip, feet, &low_config(&ContactConfig::default()));
    let mut speeds: Vec<f32> = (0..tracks.frames)
        .flat_map(|f| (0..tracks.legs).map(move |l| (f, l)))
        .filter(|&(f, l)| low.is_planted(0, f, l))
        .map(|(f, l)| tracks.foot_velocity(f, l, fps).length() * unit)
        .collect();
    let planted_speed = median(&mut speeds).unwrap_or(0.0);
    let window = ((fps.round() as usize).max(1)).min(tracks.frames - 1);
    let mut root: Vec<f32> = (0..tracks.frames - window)
        .map(|f| xz(tracks.root[f + window] - tracks.root[f]).length() * fps / window as f32 * unit)
        .collect();
    let root_speed = median(&mut root).unwrap_or(0.0);
    let in_place = planted_speed >= STEP_SPEED && root_speed < ROOT_SHARE * planted_speed;
    InPlace { root_speed, planted_speed, in_place }
}

/// The clip with its motion root's ground motion (horizontal translation and yaw) rebuilt from
/// the planted feet (see the module's method): the in-place world pose of every frame moved by
/// the rebuilt [`GroundTransform`], which is the identity at frame 0. Name, behaviour, frame
/// rate, every other joint's rotation and the translation tracks are kept.
///
/// A clip of one frame is returned unchanged. On a clip that already travels the rebuilt
/// ground motion is what its planted feet slide and twist: nothing for clean data, but on
/// CMU's straight walk about half a metre sideways and 33° over 3.5 s — call it on clips that
/// [`detect_in_place`] calls in place.
///
/// # Errors
/// [`RootMotionError::Mismatch`] when clip, skeleton and feet do not fit;
/// [`RootMotionError::NoContacts`] when no foot is ever planted (nothing holds the ground: the
/// caller keeps the clip as it is); [`RootMotionError::Clip`] should the result not be finite.
pub fn root_motion_from_feet(
    skeleton: &Skeleton,
    clip: &Clip,
    feet: &Feet,
    config: &RootMotionConfig,
) -> Result<Clip, RootMotionError> {
    let grounds = ground_from_feet(skeleton, clip, feet, config)?;
    apply_ground(skeleton, clip, &grounds)
}

/// The ground transform of every frame that [`root_motion_from_feet`] applies (the identity at
/// frame 0; a single identity for a clip of one frame).
///
/// # Errors
/// As [`root_motion_from_feet`].
pub fn ground_from_feet(
    skeleton: &Skeleton,
    clip: &Clip,
    feet: &Feet,
    config: &RootMotionConfig,
) -> Result<Vec<GroundTransform>, RootMotionError> {
    let tracks = Tracks::of(skeleton, clip, feet)?;
    if clip.frames() < 2 {
        return Ok(vec![GroundTransform::IDENTITY; clip.frames()]);
    }
    let no_contacts = || RootMotionError::NoContacts { clip: clip.name.clone() };
    let low = contacts_of(skeleton, clip, feet, &low_config(&config.contact));
    let half = config.contact.ground_half_window(clip.fps());
    let velocity = provisional_velocity(&tracks, &low, clip.fps(), half).ok_or_else(no_contacts)?;
    let mut grounds = Vec::with_capacity(tracks.frames);
    let mut at = Vec2::ZERO;
    for (f, v) in velocity.iter().enumerate() {
        if f > 0 {
            at += (*v + velocity[f - 1]) * (0.5 / clip.fps());
        }
        grounds.push(GroundTransform { yaw: 0.0, translation: at });
    }
    for k in 0..config.rebuilds.clamp(1, 8) {
        let estimate = apply_ground(skeleton, clip, &grounds)?;
        // The provisional velocity is a median of every low foot, swing feet near the ground
        // included, so it can fall well short of the stance foot's (Bandai's run: 2 m/s for
        // 3); where the regular detection finds no foot planted on it, the first one allows
        // feet twice and four times as fast. Later detections see motion near right.
        let slacks: &[f32] = if k == 0 { &[1.0, 2.0, 4.0] } else { &[1.0] };
        let rebuilt = slacks.iter().find_map(|slack| {
            let detection = ContactConfig { speed: config.contact.speed * slack, ..config.contact };
            rebuild(&tracks, &contacts_of(skeleton, &estimate, feet, &detection), clip.fps(), config)
        });
        match rebuilt {
            Some(rebuilt) => grounds = rebuilt,
            None if k == 0 => return Err(no_contacts()),
            // A later detection found nothing planted: keep the last rebuild.
            None => break,
        }
    }
    Ok(grounds)
}

/// The provisional ground velocity of every frame, units per second: the opposite of the
/// median velocity (per component) of the low feet in the window of `half` frames either side,
/// or of the whole clip where that window has none. `None` when no foot is ever low.
fn provisional_velocity(tracks: &Tracks, low: &Contacts, fps: f32, half: usize) -> Option<Vec<Vec2>> {
    let per_frame: Vec<Vec<Vec2>> = (0..tracks.frames)
        .map(|f| {
            (0..tracks.legs)
                .filter(|&l| low.is_planted(0, f, l))
                .map(|l| -tracks.foot_velocity(f, l, fps))
                .collect()
        })
        .collect();
    let median_of = |vs: &mut dyn Iterator<Item = Vec2>| {
        let (mut xs, mut zs): (Vec<f32>, Vec<f32>) = vs.map(|v| (v.x, v.y)).unzip();
        Some(Vec2::new(median(&mut xs)?, median(&mut zs)?))
    };
    let whole = median_of(&mut per_frame.iter().flatten().copied())?;
    Some(
        (0..tracks.frames)
            .map(|f| {
                let window = f.saturating_sub(half)..(f + half + 1).min(tracks.frames);
                median_of(&mut per_frame[window].iter().flatten().copied()).unwrap_or(whole)
            })
            .collect(),
    )
}

/// The weighted mean of yaw changes `(change, weight)`, each wrapped; `None` without weight.
#[must_use]
fn mean_yaw(changes: &[(f32, f32)]) -> Option<f32> {
    let weight: f32 = changes.iter().map(|&(_, w)| w.max(0.0)).sum();
    let yaw = changes.iter().map(|&(d, w)| wrap(d) * w.max(0.0)).sum::<f32>() / weight;
    (weight > 0.0 && yaw.is_finite()).then_some(yaw)
}

/// The translation `d` of the step `R(yaw) cur + d ≈ prev` for the weighted point pairs
/// `(prev, cur, weight)`: the weighted mean of `prev − R(yaw) cur`. `None` without weight.
#[must_use]
fn solve_translation(points: &[(Vec2, Vec2, f32)], yaw: f32) -> Option<Vec2> {
    let weight: f32 = points.iter().map(|&(_, _, w)| w.max(0.0)).sum();
    if !(weight > 0.0 && weight.is_finite()) {
        return None;
    }
    let sum: Vec2 = points.iter().map(|&(prev, cur, w)| (prev - rotate(yaw, cur)) * w.max(0.0)).sum();
    Some(sum / weight).filter(|d| d.is_finite())
}

/// Each solved frame's step replaced by the median (per component) of the solved steps within
/// `half` frames either side: a contact's first and last frames (touch-down, lift-off) give
/// steps far off their neighbours', which a gap's interpolation would otherwise carry across
/// the whole gap.
#[must_use]
fn robust(deltas: &[Option<GroundTransform>], half: usize) -> Vec<Option<GroundTransform>> {
    let mut yaws = Vec::with_capacity(2 * half + 1);
    let mut xs = Vec::with_capacity(2 * half + 1);
    let mut zs = Vec::with_capacity(2 * half + 1);
    (0..deltas.len())
        .map(|i| {
            deltas[i]?;
            yaws.clear();
            xs.clear();
            zs.clear();
            for d in deltas[i.saturating_sub(half)..(i + half + 1).min(deltas.len())].iter().flatten() {
                yaws.push(d.yaw);
                xs.push(d.translation.x);
                zs.push(d.translation.y);
            }
            Some(GroundTransform {
                yaw: median(&mut yaws)?,
                translation: Vec2::new(median(&mut xs)?, median(&mut zs)?),
            })
        })
        .collect()
}

/// Every frame's yaw step: the mean of the known yaw steps within `half` frames either side
/// (the turn rate over about a gait cycle: the body turns on through swing and flight, and a
/// few noisy steps at the edge of the evidence must not be carried across a long gap); the
/// nearest known one's where the window holds none; 0 when none is known.
#[must_use]
fn windowed_mean(yaws: &[Option<GroundTransform>], half: usize) -> Vec<GroundTransform> {
    let known: Vec<(usize, f32)> =
        yaws.iter().enumerate().filter_map(|(i, y)| Some((i, (*y)?.yaw))).collect();
    let mut sums = Vec::with_capacity(known.len() + 1);
    sums.push(0.0f64);
    for &(_, y) in &known {
        sums.push(sums[sums.len() - 1] + f64::from(y));
    }
    (0..yaws.len())
        .map(|i| {
            let from = known.partition_point(|&(k, _)| k + half < i);
            let to = known.partition_point(|&(k, _)| k <= i + half);
            let yaw = if to > from {
                ((sums[to] - sums[from]) / (to - from) as f64) as f32
            } else if known.is_empty() {
                0.0
            } else {
                // The nearest known step: the last before i or the first after.
                let after = known.partition_point(|&(k, _)| k < i);
                let before = after.checked_sub(1);
                match (before, known.get(after)) {
                    (Some(b), Some(a)) if a.0 - i < i - known[b].0 => a.1,
                    (Some(b), _) => known[b].1,
                    (None, Some(a)) => a.1,
                    (None, None) => 0.0,
                }
            };
            GroundTransform { yaw, translation: Vec2::ZERO }
        })
        .collect()
}

/// Fills the frames without a solve: linear interpolation of yaw and translation between the
/// solved frames either side, each side's step the mean over as many of its solved frames next
/// to the gap as the gap is long (one frame's for a one-frame gap; about a stance's mean
/// across a run's flight, not its first or last step: touch-down and lift-off steps are off
/// the stance's, and on Bandai's run the edge steps carried across the flights made the
/// rebuild 7 % slower); the nearest solved frame's copy before the first and after the last.
/// Solved frames keep their own step. `None` when no frame is solved.
#[must_use]
fn fill_gaps(deltas: &[Option<GroundTransform>]) -> Option<Vec<GroundTransform>> {
    // Runs of solved frames: (first, last).
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut i = 0;
    while i < deltas.len() {
        if deltas[i].is_none() {
            i += 1;
            continue;
        }
        let first = i;
        while deltas.get(i).is_some_and(Option::is_some) {
            i += 1;
        }
        runs.push((first, i - 1));
    }
    let (&(first, _), &(_, last)) = (runs.first()?, runs.last()?);
    let at = |i: usize| deltas[i].unwrap_or_default();
    let mean = |range: std::ops::RangeInclusive<usize>| {
        let k = range.clone().count() as f32;
        let (yaw, translation) =
            range.map(at).fold((0.0, Vec2::ZERO), |(y, t), g| (y + g.yaw, t + g.translation));
        GroundTransform { yaw: yaw / k, translation: translation / k }
    };
    let mut out: Vec<GroundTransform> = (0..deltas.len())
        .map(|i| {
            if i <= first {
                at(first)
            } else if i >= last {
                at(last)
            } else {
                at(i)
            }
        })
        .collect();
    for pair in runs.windows(2) {
        let ((a0, a), (b, b1)) = (pair[0], pair[1]);
        let gap = b - a - 1;
        let ga = mean(a0.max((a + 1).saturating_sub(gap))..=a);
        let gb = mean(b..=b1.min(b + gap - 1));
        for (i, value) in out.iter_mut().enumerate().take(b).skip(a + 1) {
            let t = (i - a) as f32 / (b - a) as f32;
            *value = GroundTransform {
                yaw: ga.yaw + (gb.yaw - ga.yaw) * t,
                translation: ga.translation.lerp(gb.translation, t),
            };
        }
    }
    Some(out)
}

/// Centred moving average over `2 half + 1` values, the window cut at the ends.
#[must_use]
fn smooth(values: &[GroundTransform], half: usize) -> Vec<GroundTransform> {
    if half == 0 {
        return values.to_vec();
    }
    (0..values.len())
        .map(|i| {
            let window = &values[i.saturating_sub(half)..(i + half + 1).min(values.len())];
            let k = window.len() as f32;
            GroundTransform {
                yaw: window.iter().map(|g| g.yaw).sum::<f32>() / k,
                translation: window.iter().map(|g| g.translation).sum::<Vec2>() / k,
            }
        })
        .collect()
}

/// Half of `seconds` at `fps` rounded to an odd frame count (NaN and negatives: 0).
fn half_window(seconds: f32, fps: f32) -> usize {
    let frames = (seconds * fps).round();
    let frames = if frames.is_finite() { frames.clamp(0.0, 10_000.0) as usize } else { 0 };
    frames / 2
}

/// Point pairs `(prev, cur, weight)` of one step: where a planted point was in the frame
/// before and is in this one.
type Pairs = Vec<(Vec2, Vec2, f32)>;

/// The ground transforms that hold the feet planted in `contacts` (detected on the current
/// estimate of the motion) still, from the in-place positions of `tracks`. `None` when no frame
/// has a foot planted in it and the one before.
///
/// The yaw comes first (the flat planted feet's turn, averaged over the turn window), then the
/// translation with it.
fn rebuild(
    tracks: &Tracks,
    contacts: &Contacts,
    fps: f32,
    config: &RootMotionConfig,
) -> Option<Vec<GroundTransform>> {
    let height = config.contact.height * tracks.rest_height;
    // Per step t (frame t onto frame t - 1, stored at t - 1): the planted points and the flat
    // feet's yaw changes `(change, weight)`.
    let mut steps: Vec<(Pairs, Vec<(f32, f32)>)> = Vec::with_capacity(tracks.frames);
    let (mut before, mut after) = (Vec::new(), Vec::new());
    for t in 1..tracks.frames {
        let (mut points, mut yaws) = (Vec::new(), Vec::new());
        for l in 0..tracks.legs {
            if !(contacts.is_planted(0, t, l) && contacts.is_planted(0, t - 1, l)) {
                continue;
            }
            let (a0, a1) = (tracks.ankle(t - 1, l), tracks.ankle(t, l));
            match (tracks.toe(t - 1, l), tracks.toe(t, l)) {
                (Some(t0), Some(t1)) => {
                    // The foot rolls on its lowest point: the heel as it strikes, the sole,
                    // the ball and the tip of the toe as the heel rises. That point holds.
                    tracks.contact_points(t - 1, l, &mut before);
                    tracks.contact_points(t, l, &mut after);
                    let lowest = before
                        .iter()
                        .zip(&after)
                        .min_by(|a, b| (a.0.y + a.1.y).total_cmp(&(b.0.y + b.1.y)))
                        .map_or((a0, a1), |(p0, p1)| (*p0, *p1));
                    let (p0, p1) = match config.pivot {
                        Pivot::Lowest => lowest,
                        // The stiller joint holds the ground: the toe while the heel rises (its
                        // pivot share above ½), else the ankle.
                        Pivot::Joints if contacts.toe_pivot(0, t, l) > 0.5 => (t0, t1),
                        Pivot::Joints => (a0, a1),
                    };
                    points.push((xz(p0), xz(p1), 1.0));
                    // The foot's own yaw only while it stands flat, ankle and toe both down: as
                    // the heel rises the foot pivots about its toe and swings its heel.
                    if tracks.is_flat(t - 1, l, height) && tracks.is_flat(t, l, height) {
                        yaws.push((yaw_of(xz(t0 - a0)) - yaw_of(xz(t1 - a1)), 1.0));
                    }
                }
                _ => points.push((xz(a0), xz(a1), 1.0)),
            }
        }
        steps.push((points, yaws));
    }
    let as_ground = |yaw: f32| GroundTransform { yaw, translation: Vec2::ZERO };
    let yaw_raw: Vec<Option<GroundTransform>> = steps
        .iter()
        .map(|(_, yaws)| match config.turning {
            false => Some(as_ground(0.0)),
            true => mean_yaw(yaws).map(as_ground),
        })
        .collect();
    let median = half_window(config.median_s, fps);
    let yaws = windowed_mean(&yaw_raw, half_window(config.turn_window_s, fps));
    let moves: Vec<Option<GroundTransform>> = steps
        .iter()
        .zip(&yaws)
        .map(|((points, _), yaw)| {
            solve_translation(points, yaw.yaw).map(|d| GroundTransform { yaw: yaw.yaw, translation: d })
        })
        .collect();
    let moves = fill_gaps(&robust(&moves, median))?;
    // The yaw was filled on its own (a frame can hold its translation on a foot that rolls
    // onto its toe and take its yaw from the flat stances around it).
    let deltas: Vec<GroundTransform> = moves
        .iter()
        .zip(&yaws)
        .map(|(m, y)| GroundTransform { yaw: y.yaw, translation: m.translation })
        .collect();
    let deltas = smooth(&deltas, half_window(config.smoothing_s, fps));
    let mut grounds = Vec::with_capacity(tracks.frames);
    let mut ground = GroundTransform::IDENTITY;
    grounds.push(ground);
    for delta in &deltas {
        ground = ground.then(delta);
        grounds.push(ground);
    }
    Some(grounds)
}

/// The clip with frame `f`'s world pose moved by `grounds[f]` (as seen from the motion root's
/// parent, whose transform — a static file root — is taken from each frame), its name,
/// behaviour, rate and translation tracks kept. Frames past the end of `grounds` keep the last
/// one's ground; an empty `grounds` returns the clip unchanged.
///
/// # Errors
/// [`RootMotionError::Mismatch`] when the clip does not fit the skeleton;
/// [`RootMotionError::Clip`] when the result is not finite.
pub fn apply_ground(
    skeleton: &Skeleton,
    clip: &Clip,
    grounds: &[GroundTransform],
) -> Result<Clip, RootMotionError> {
    let n = skeleton.len();
    if clip.joint_count() != n {
        return Err(RootMotionError::Mismatch {
            clip: clip.name.clone(),
            what: format!("{} joints, the skeleton has {n}", clip.joint_count()),
        });
    }
    let Some(&last) = grounds.last() else { return Ok(clip.clone()) };
    let root = skeleton.root();
    let mut rotations = clip.all_rotations().to_vec();
    let mut root_translation = clip.root_translations().to_vec();
    let mut translations = vec![Vec3::ZERO; n];
    let mut model = vec![Affine3A::IDENTITY; n];
    for f in 0..clip.frames() {
        let parent = match skeleton.parent(root) {
            Some(p) => {
                clip.local_translations(skeleton, f, &mut translations);
                skeleton.local_to_model(clip.rotations(f), &translations, &mut model);
                model[p]
            }
            None => Affine3A::IDENTITY,
        };
        let ground = grounds.get(f).copied().unwrap_or(last);
        let local = Affine3A::from_rotation_translation(clip.rotations(f)[root], clip.root_translation(f));
        let moved = parent.inverse() * ground.affine() * parent * local;
        let (_, rotation, translation) = moved.to_scale_rotation_translation();
        rotations[f * n + root] = rotation;
        root_translation[f] = translation;
    }
    Ok(Clip::new(
        clip.name.clone(),
        clip.behaviour.clone(),
        clip.fps(),
        n,
        root_translation,
        rotations,
        clip.translation_tracks().to_vec(),
    )?)
}

#[cfg(test)]
mod tests;
