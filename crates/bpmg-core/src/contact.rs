//! Feet and foot contacts: which joints are the legs, and when each foot is planted.
//!
//! [`Feet::find`] reads the legs from the skeleton's topology: the legs are the chains that hang
//! from the pelvis (the first joint at or below the motion root with several children) without
//! branching into long side chains as the spine does into arms and head; in each, the two
//! longest consecutive bones are thigh and shin, which gives hip, knee and ankle, and the next
//! joint is the toe. Bone lengths do not depend on the rest pose, so this works for skeletons
//! whose zero-rotation pose is not a standing pose (Bandai). Names are only a hint: they give
//! the side, break near ties in favour of a joint named like a foot, and place the legs when the
//! topology finds none.
//!
//! [`Contacts::detect`] marks, per clip, frame and foot, whether the foot is planted: the ankle
//! or the toe is near the clip's ground and nearly still horizontally ([`ContactConfig`]), then
//! a median filter removes flicker. One byte per frame holds up to [`MAX_FEET`] feet.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::motion::MotionSet;
use crate::parts::Segmentation;
use crate::parts::names;
use crate::skeleton::Skeleton;

/// The most feet a skeleton may have (one bit each in a frame's contact byte).
pub const MAX_FEET: usize = 8;

/// Which side of the body a leg is on, as its joint names say.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Side {
    /// The character's left.
    Left,
    /// The character's right.
    Right,
}

/// One leg: the joints two-bone IK turns and the joints contact detection watches.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Leg {
    /// The side, when the names say it.
    pub side: Option<Side>,
    /// The joint whose rotation swings the thigh; it sits at the hip (CMU `LeftUpLeg`, Bandai
    /// `UpperLeg_L`).
    pub hip: usize,
    /// The joint whose rotation swings the shin; it sits at the knee (`LeftLeg`, `LowerLeg_L`).
    pub knee: usize,
    /// The foot joint, at the ankle (`LeftFoot`, `Foot_L`).
    pub ankle: usize,
    /// The joint below the ankle (the ball of the foot: `LeftToeBase`, `Toes_L`), if any.
    pub toe: Option<usize>,
    /// The part of the segmentation that holds the ankle (its cursor decides the contact), if
    /// the segmentation covers it.
    pub part: Option<usize>,
    /// Hip-to-knee distance, file units.
    pub thigh: f32,
    /// Knee-to-ankle distance, file units.
    pub shin: f32,
    /// `hip` and every joint below it, ascending: the joints whose model transforms change when
    /// the leg is turned.
    pub subtree: Vec<usize>,
}

/// The legs of a skeleton, left first, then right, then any without a side.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Feet {
    legs: Vec<Leg>,
}

/// A skeleton without recognisable feet; the reason is a sentence for a log line.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("no feet found: {reason}")]
pub struct NoFeet {
    /// Why.
    pub reason: String,
}

/// A side chain longer than this fraction of a limb's main chain makes it a trunk (arms and
/// head off the spine), not a leg.
const SIDE_BRANCH: f32 = 0.3;
/// Thigh and shin together make at least this fraction of a leg's chain.
const THIGH_SHIN: f32 = 0.5;
/// A pair of bones whose combined length is within this factor of the longest pair wins when
/// its lower joint is named like a foot or an ankle.
const NAME_TIE: f32 = 0.9;

impl Feet {
    /// Finds the legs of `skeleton`, and for each the part of `segmentation` that holds its
    /// ankle.
    ///
    /// # Errors
    /// [`NoFeet`] when neither the topology nor the names give a leg with thigh and shin.
    pub fn find(skeleton: &Skeleton, segmentation: &Segmentation) -> Result<Self, NoFeet> {
        let tree = Tree::new(skeleton);
        let pelvis = tree.pelvis(skeleton.root());
        let mut legs: Vec<Leg> =
            tree.children[pelvis].iter().filter_map(|&top| tree.leg(skeleton, top, true)).collect();
        if legs.is_empty() {
            // The topology found no leg under the pelvis: fall back on the joints the names place
            // in a leg (the topmost of each leg subtree).
            let regions = names::regions(skeleton);
            legs = (0..skeleton.len())
                .filter(|&j| {
                    regions[j] == names::Region::Leg
                        && skeleton.parent(j).is_none_or(|p| regions[p] != names::Region::Leg)
                })
                .filter_map(|top| tree.leg(skeleton, top, false))
                .collect();
        }
        if legs.is_empty() {
            return Err(NoFeet {
                reason: format!(
                    "no chain below `{}` has a thigh and a shin, and no joint is named like a leg",
                    skeleton.joint(pelvis).name
                ),
            });
        }
        let rank = |s: Option<Side>| match s {
            Some(Side::Left) => 0,
            Some(Side::Right) => 1,
            None => 2,
        };
        legs.sort_by_key(|l| (rank(l.side), l.ankle));
        legs.truncate(MAX_FEET);
        for leg in &mut legs {
            leg.part = segmentation.parts().iter().position(|p| p.joints.binary_search(&leg.ankle).is_ok());
        }
        Ok(Self { legs })
    }

    /// The legs.
    #[inline]
    #[must_use]
    pub fn legs(&self) -> &[Leg] {
        &self.legs
    }

    /// Number of feet (at least 1).
    #[inline]
    #[must_use]
    pub fn len(&self) -> usize {
        self.legs.len()
    }

    /// Always false: [`Feet::find`] fails rather than find none.
    #[inline]
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.legs.is_empty()
    }
}

/// Children lists and the longest chain below every joint, by bone length.
struct Tree {
    children: Vec<Vec<usize>>,
    /// Length of the longest chain from each joint down to a leaf (sum of offset lengths).
    down: Vec<f32>,
    /// The child that chain goes through.
    next: Vec<Option<usize>>,
    bone: Vec<f32>,
}

impl Tree {
    fn new(skeleton: &Skeleton) -> Self {
        let n = skeleton.len();
        let mut children = vec![Vec::new(); n];
        for j in 1..n {
            if let Some(p) = skeleton.parent(j) {
                children[p].push(j);
            }
        }
        let bone: Vec<f32> = skeleton.joints().iter().map(|j| j.offset.length()).collect();
        let mut down = vec![0.0f32; n];
        let mut next = vec![None; n];
        for j in (0..n).rev() {
            for &c in &children[j] {
                let len = bone[c] + down[c];
                if next[j].is_none() || len > down[j] {
                    down[j] = len;
                    next[j] = Some(c);
                }
            }
        }
        Self { children, down, next, bone }
    }

    /// The first joint at or below `root` with more than one child.
    fn pelvis(&self, root: usize) -> usize {
        let mut j = root;
        while let [only] = self.children[j].as_slice() {
            j = *only;
        }
        j
    }

    /// The leg whose chain starts with the bone into `top`, if it looks like one: the longest
    /// chain below it, no long side chains (when `strict`), thigh and shin found.
    fn leg(&self, skeleton: &Skeleton, top: usize, strict: bool) -> Option<Leg> {
        let mut path = vec![top];
        while let Some(&j) = path.last()
            && let Some(c) = self.next[j]
        {
            path.push(c);
        }
        let main = self.bone[top] + self.down[top];
        if !(main > 0.0 && main.is_finite()) {
            return None;
        }
        if strict {
            for (i, &j) in path.iter().enumerate() {
                let on_path = path.get(i + 1).copied();
                let longest_side = self.children[j]
                    .iter()
                    .filter(|&&c| Some(c) != on_path)
                    .map(|&c| self.bone[c] + self.down[c])
                    .fold(0.0f32, f32::max);
                if longest_side > SIDE_BRANCH * main {
                    return None;
                }
            }
        }
        // The joints along the chain that end a bone of real length; zero-offset joints sit on
        // their parent and are not points of the leg.
        let eps = 1e-3 * main;
        let points: Vec<usize> = path.iter().copied().filter(|&j| self.bone[j] > eps).collect();
        let is_foot_name = |j: usize| {
            let words = names::words(&skeleton.joint(j).name);
            words.iter().any(|w| w.contains("foot") || w.contains("ankle"))
        };
        let pairs = points.windows(2).map(|w| (w[0], w[1], self.bone[w[0]] + self.bone[w[1]]));
        let best = pairs.clone().map(|p| p.2).fold(0.0f32, f32::max);
        if best.is_nan() || best < THIGH_SHIN * main {
            return None;
        }
        let (knee_point, ankle, _) = pairs
            .clone()
            .find(|&(_, a, len)| len >= NAME_TIE * best && is_foot_name(a))
            .or_else(|| pairs.clone().find(|p| p.2 >= best))?;
        // The joints whose rotations swing thigh and shin are the parents of the points that
        // end them (the deepest joint at the hip and at the knee).
        let hip = skeleton.parent(knee_point)?;
        let knee = skeleton.parent(ankle)?;
        let toe = points.iter().position(|&p| p == ankle).and_then(|i| points.get(i + 1)).copied();
        let side = [Some(ankle), Some(knee), Some(hip), Some(top)]
            .into_iter()
            .flatten()
            .find_map(|j| names::side_of(&names::words(&skeleton.joint(j).name)))
            .map(|s| match s {
                names::Side::Left => Side::Left,
                names::Side::Right => Side::Right,
            });
        let subtree = (hip..skeleton.len()).filter(|&j| skeleton.is_ancestor(hip, j)).collect();
        Some(Leg {
            side,
            hip,
            knee,
            ankle,
            toe,
            part: None,
            thigh: self.bone[knee_point],
            shin: self.bone[ankle],
            subtree,
        })
    }
}

/// Thresholds of contact detection. Heights and speeds are in rest heights
/// ([`Skeleton::rest_height`]), so one setting fits every skeleton's units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ContactConfig {
    /// A joint is low enough when it is less than this above its ground level, rest heights.
    /// Default 0.04 (7 cm on a 1.7 m figure). Measured (`tests::survey`): with the windowed
    /// ground, every value from 0.02 to 0.06 gives the same contacts on the CMU clips and the
    /// generated gaits (the speed decides), so the default sits in the middle of that range.
    pub height: f32,
    /// A joint is still enough when its horizontal speed is below this, rest heights per second.
    /// Default 0.25 (0.43 m/s on a 1.7 m figure). Measured: the planted share of the CMU clips
    /// grows quickly up to 0.2 (stance frames with jitter), hardly from 0.2 to 0.3, and again
    /// above 0.3 (heel strikes and push-offs that still slide); 0.25 sits on that plateau, and
    /// agrees with the generator's stance phases on 100 % of the frames away from phase changes.
    pub speed: f32,
    /// The ground level at a frame, for ankles and for toes, is this quantile of the heights of
    /// every leg's ankles (or toes) in the `ground_window_s` around the frame. Default 0.05.
    ///
    /// Every leg's, so that a foot held up all the time is not planted in the air; a window, not
    /// the whole clip, because capture floors are not level (the CMU long-step walk climbs 6 %
    /// of the rest height in 2.5 s).
    pub ground_quantile: f32,
    /// Length of the window the ground level is taken from, seconds. It should hold a stance of
    /// every foot: a gait cycle (about 1 s walking, 0.7 s running) is enough. Default 1.0.
    pub ground_window_s: f32,
    /// Length of the median filter, seconds; rounded to an odd number of frames (at least 1).
    /// Default 0.1 (7 frames at 60 fps, 3 at 30).
    pub filter_s: f32,
}

impl Default for ContactConfig {
    fn default() -> Self {
        Self { height: 0.04, speed: 0.25, ground_quantile: 0.05, ground_window_s: 1.0, filter_s: 0.1 }
    }
}

impl ContactConfig {
    /// Half the median filter's window at `fps`: the window is `2h + 1` frames.
    #[must_use]
    pub fn filter_half_window(&self, fps: f32) -> usize {
        half_window(self.filter_s, fps)
    }

    /// Half the ground window at `fps`: the window is `2h + 1` frames.
    #[must_use]
    pub fn ground_half_window(&self, fps: f32) -> usize {
        half_window(self.ground_window_s, fps)
    }
}

/// Half of `seconds` at `fps` rounded to an odd frame count. NaN and negatives become 0; the cap
/// keeps a silly value from doing harm.
fn half_window(seconds: f32, fps: f32) -> usize {
    let frames = (seconds * fps).round();
    let frames = if frames.is_finite() { frames.clamp(0.0, 10_000.0) as usize } else { 0 };
    frames / 2
}

/// Per clip, per frame, per foot: whether the foot is planted. Feet are numbered as
/// [`Feet::legs`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Contacts {
    feet: usize,
    /// Per clip, one byte per frame: bit `f` set when foot `f` is planted.
    clips: Vec<Vec<u8>>,
    /// Per clip, one byte per frame and foot (frame-major): how much foot `f` rolls about its
    /// toe rather than its ankle, 0 to 255 — while the toe is planted, the share of the ankle's
    /// in the squared horizontal speeds of ankle and toe (the still one is the pivot).
    #[serde(default)]
    toe_pivots: Vec<Vec<u8>>,
}

/// The joints contact detection watches: each leg's ankle and toe.
#[derive(Clone, Copy)]
enum Watch {
    Ankle,
    Toe,
}

/// World positions of the watched joints of one clip, frame-major, two per leg (NaN for a
/// leg without a toe).
struct Watched {
    positions: Vec<Vec3>,
    frames: usize,
    legs: usize,
}

impl Watched {
    /// Forward kinematics of every frame of `clip` with its root translation.
    fn of(skeleton: &crate::Skeleton, clip: &crate::Clip, legs: &[Leg]) -> Self {
        let (frames, n) = (clip.frames(), skeleton.len());
        let mut watched = vec![Vec3::ZERO; frames * legs.len() * 2];
        let mut translations = vec![Vec3::ZERO; n];
        let mut positions = vec![Vec3::ZERO; n];
        for f in 0..frames {
            clip.local_translations(skeleton, f, &mut translations);
            skeleton.local_to_model_positions(clip.rotations(f), &translations, &mut positions);
            for (l, leg) in legs.iter().enumerate() {
                let at = |j: Option<usize>| j.and_then(|j| positions.get(j)).copied();
                let base = (f * legs.len() + l) * 2;
                watched[base] = at(Some(leg.ankle)).unwrap_or(Vec3::NAN);
                watched[base + 1] = at(leg.toe).unwrap_or(Vec3::NAN);
            }
        }
        Self { positions: watched, frames, legs: legs.len() }
    }

    #[inline]
    fn at(&self, f: usize, l: usize, w: Watch) -> Vec3 {
        self.positions[(f * self.legs + l) * 2 + w as usize]
    }

    /// Horizontal speed of a watched joint at frame `f` (central difference; one-sided at the
    /// clip's ends), in units per second.
    fn speed(&self, f: usize, l: usize, w: Watch, fps: f32) -> f32 {
        let (before, after) = (f.saturating_sub(1), (f + 1).min(self.frames - 1));
        // Times the frame time, as detection always computed it (the same bits).
        let span = (after - before) as f32 * (1.0 / fps);
        if span > 0.0 { horizontal(self.at(after, l, w) - self.at(before, l, w)) / span } else { 0.0 }
    }

    /// Ground level per frame and kind of joint: the `quantile` of every leg's heights in the
    /// window of `half` frames either side of the frame (infinite where none is finite).
    fn ground_levels(&self, half: usize, quantile: f32) -> Vec<[f32; 2]> {
        let mut heights = Vec::with_capacity((2 * half + 1) * self.legs);
        let mut grounds = vec![[f32::INFINITY; 2]; self.frames];
        for (f, ground) in grounds.iter_mut().enumerate() {
            let window = f.saturating_sub(half)..(f + half + 1).min(self.frames);
            for w in [Watch::Ankle, Watch::Toe] {
                heights.clear();
                heights.extend(
                    window
                        .clone()
                        .flat_map(|i| (0..self.legs).map(move |l| (i, l)))
                        .map(|(i, l)| self.at(i, l, w).y),
                );
                heights.retain(|y| y.is_finite());
                if !heights.is_empty() {
                    let k = quantile_index(heights.len(), quantile);
                    ground[w as usize] = *heights.select_nth_unstable_by(k, f32::total_cmp).1;
                }
            }
        }
        grounds
    }
}

impl Contacts {
    /// Detects contacts in every clip of `motion` (see [`ContactConfig`]): per frame, a foot is
    /// planted when its ankle or its toe is less than `height` above the ground level of that
    /// kind of joint at that frame and moves horizontally slower than `speed`; each foot's
    /// sequence is then median-filtered. Where a toe is planted, the frame also records how much
    /// the foot rolls about it ([`toe_pivot`](Self::toe_pivot)).
    /// Positions come from forward kinematics of each frame with its root translation, so they
    /// are in the clip's world frame; speeds are central differences. Never panics; joints out
    /// of the clip's range are never planted.
    #[must_use]
    pub fn detect(motion: &MotionSet, feet: &Feet, config: &ContactConfig) -> Self {
        let skeleton = motion.skeleton();
        let scale = skeleton.rest_height();
        let legs = &feet.legs()[..feet.len().min(MAX_FEET)];
        let n = skeleton.len();
        let clips = motion
            .clips()
            .iter()
            .map(|clip| {
                if clip.joint_count() != n {
                    return (vec![0; clip.frames()], vec![0; clip.frames()]);
                }
                let watched = Watched::of(skeleton, clip, legs);
                let grounds =
                    watched.ground_levels(config.ground_half_window(clip.fps()), config.ground_quantile);
                let frames = watched.frames;
                let mut raw = vec![0u8; frames];
                let mut pivots = vec![0u8; frames * legs.len()];
                for f in 0..frames {
                    for l in 0..legs.len() {
                        let [(ankle, va), (toe, vt)] = [Watch::Ankle, Watch::Toe].map(|w| {
                            let height = watched.at(f, l, w).y - grounds[f][w as usize];
                            let speed = watched.speed(f, l, w, clip.fps());
                            (height < config.height * scale && speed < config.speed * scale, speed)
                        });
                        if ankle || toe {
                            raw[f] |= 1 << l;
                        }
                        if toe && va.is_finite() && vt.is_finite() {
                            let (a2, t2) = (va * va, vt * vt);
                            let share = if a2 + t2 > 0.0 { a2 / (a2 + t2) } else { 0.0 };
                            pivots[f * legs.len() + l] = (share * 255.0).round() as u8;
                        }
                    }
                }
                let half = config.filter_half_window(clip.fps());
                (median_filter(&raw, legs.len(), half), pivots)
            })
            .collect::<Vec<_>>();
        let (clips, toe_pivots) = clips.into_iter().unzip();
        Self { feet: legs.len(), clips, toe_pivots }
    }

    /// Number of feet.
    #[inline]
    #[must_use]
    pub fn feet(&self) -> usize {
        self.feet
    }

    /// Number of clips.
    #[inline]
    #[must_use]
    pub fn clips(&self) -> usize {
        self.clips.len()
    }

    /// Frames of clip `clip` (0 for a clip out of range).
    #[must_use]
    pub fn frames(&self, clip: usize) -> usize {
        self.clips.get(clip).map_or(0, Vec::len)
    }

    /// The contact byte of a frame: bit `f` set when foot `f` is planted (0 out of range).
    #[inline]
    #[must_use]
    pub fn mask(&self, clip: usize, frame: usize) -> u8 {
        self.clips.get(clip).and_then(|c| c.get(frame)).copied().unwrap_or(0)
    }

    /// Whether foot `foot` is planted in frame `frame` of clip `clip` (false out of range).
    #[inline]
    #[must_use]
    pub fn is_planted(&self, clip: usize, frame: usize, foot: usize) -> bool {
        foot < MAX_FEET && self.mask(clip, frame) & (1 << foot) != 0
    }

    /// How much foot `foot` rolls about its toe rather than its ankle in frame `frame` of clip
    /// `clip`, 0 to 1: 0 while the toe is not planted; while it is, the ankle's share of the
    /// squared horizontal speeds of ankle and toe, so a toe that stays while the heel lifts is
    /// near 1 and a flat foot near ½ (0 out of range).
    #[inline]
    #[must_use]
    pub fn toe_pivot(&self, clip: usize, frame: usize, foot: usize) -> f32 {
        let k = frame * self.feet + foot;
        let b =
            if foot < self.feet { self.toe_pivots.get(clip).and_then(|c| c.get(k)).copied() } else { None };
        f32::from(b.unwrap_or(0)) / 255.0
    }

    /// [`toe_pivot`](Self::toe_pivot) at a continuous frame position, interpolated as
    /// [`planted_weight`](Self::planted_weight) is.
    #[must_use]
    pub fn toe_pivot_weight(&self, clip: usize, frame: f32, foot: usize) -> f32 {
        self.weight(clip, frame, |f| self.toe_pivot(clip, f, foot))
    }

    /// How planted foot `foot` is at a continuous frame position (clamped to the clip): the
    /// contact of the two frames around it interpolated linearly, 0 to 1. A runtime that samples
    /// clips between frames can blend a lock in and out with it.
    #[must_use]
    pub fn planted_weight(&self, clip: usize, frame: f32, foot: usize) -> f32 {
        self.weight(clip, frame, |f| if self.is_planted(clip, f, foot) { 1.0 } else { 0.0 })
    }

    /// A per-frame flag of clip `clip` interpolated linearly at a continuous frame position.
    fn weight(&self, clip: usize, frame: f32, value: impl Fn(usize) -> f32) -> f32 {
        let frames = self.frames(clip);
        if frames == 0 {
            return 0.0;
        }
        let last = (frames - 1) as f32;
        let f = if frame.is_nan() { 0.0 } else { frame.clamp(0.0, last) };
        let f0 = f as usize; // f ≥ 0: truncation is the floor
        let f1 = (f0 + 1).min(frames - 1);
        let t = f - f0 as f32;
        value(f0) * (1.0 - t) + value(f1) * t
    }

    /// Fraction of clip `clip`'s frames in which foot `foot` is planted.
    #[must_use]
    pub fn planted_fraction(&self, clip: usize, foot: usize) -> f32 {
        let frames = self.frames(clip);
        if frames == 0 {
            return 0.0;
        }
        (0..frames).filter(|&f| self.is_planted(clip, f, foot)).count() as f32 / frames as f32
    }
}

/// Horizontal (XZ) length: Y is up.
#[inline]
fn horizontal(v: Vec3) -> f32 {
    Vec3::new(v.x, 0.0, v.z).length()
}

/// The index of quantile `q` in `n` sorted values (nearest rank below).
fn quantile_index(n: usize, q: f32) -> usize {
    let q = if q.is_nan() { 0.0 } else { q.clamp(0.0, 1.0) };
    ((q * (n.saturating_sub(1)) as f32).floor() as usize).min(n.saturating_sub(1))
}

/// Median (majority) filter of each foot's bit over `2 half + 1` frames, the clip's first and
/// last frames repeated beyond its ends. A running count per foot: O(frames).
fn median_filter(raw: &[u8], feet: usize, half: usize) -> Vec<u8> {
    let n = raw.len();
    if half == 0 || n == 0 {
        return raw.to_vec();
    }
    let mut out = vec![0u8; n];
    let at = |i: isize| raw[i.clamp(0, n as isize - 1) as usize];
    let h = half as isize;
    for foot in 0..feet {
        let bit = |i: isize| usize::from(at(i) >> foot & 1);
        let mut count: usize = (-h..=h).map(bit).sum();
        for (f, o) in out.iter_mut().enumerate() {
            if count > half {
                *o |= 1 << foot;
            }
            let f = f as isize;
            count = count + bit(f + h + 1) - bit(f - h);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::Clip;
    use crate::generate::{
        GenerateConfig, behaviour_params, cmu_like_skeleton, generate_gait, stance_phases,
    };
    use crate::skeleton::Joint;
    use glam::Quat;

    /// Contact detection with nothing clever: every position from its own forward kinematics,
    /// quantiles by counting, the filter by counting every window.
    fn detect_reference(motion: &MotionSet, feet: &Feet, config: &ContactConfig) -> Vec<Vec<Vec<bool>>> {
        let skeleton = motion.skeleton();
        let scale = skeleton.rest_height();
        let legs = feet.legs();
        let position = |clip: &Clip, frame: usize, joint: usize| {
            let mut tr = vec![Vec3::ZERO; skeleton.len()];
            let mut out = vec![Vec3::ZERO; skeleton.len()];
            clip.local_translations(skeleton, frame, &mut tr);
            skeleton.local_to_model_positions(clip.rotations(frame), &tr, &mut out);
            out[joint]
        };
        let mut result = Vec::new();
        for clip in motion.clips() {
            let n = clip.frames();
            let joints_of = |leg: &Leg| [Some(leg.ankle), leg.toe];
            let half = config.ground_half_window(clip.fps()) as isize;
            let mut grounds = vec![[f32::INFINITY; 2]; n];
            for (f, ground) in grounds.iter_mut().enumerate() {
                for (w, g) in ground.iter_mut().enumerate() {
                    let mut heights = Vec::new();
                    for i in f as isize - half..=f as isize + half {
                        if i < 0 || i >= n as isize {
                            continue;
                        }
                        for leg in legs {
                            if let Some(j) = joints_of(leg)[w] {
                                heights.push(position(clip, i as usize, j).y);
                            }
                        }
                    }
                    let k = quantile_index(heights.len(), config.ground_quantile);
                    // The value with at most k values below it and more than k at or below it.
                    for &h in &heights {
                        let below = heights.iter().filter(|&&x| x < h).count();
                        let at_or_below = heights.iter().filter(|&&x| x <= h).count();
                        if below <= k && k < at_or_below {
                            *g = h;
                        }
                    }
                }
            }
            let mut raw = vec![vec![false; legs.len()]; n];
            for (f, row) in raw.iter_mut().enumerate() {
                for (l, leg) in legs.iter().enumerate() {
                    for (w, joint) in joints_of(leg).into_iter().enumerate() {
                        let Some(j) = joint else { continue };
                        let (before, after) = (f.saturating_sub(1), (f + 1).min(n - 1));
                        let d = position(clip, after, j) - position(clip, before, j);
                        let time = (after - before) as f32 / clip.fps();
                        let speed = if time > 0.0 { (d.x * d.x + d.z * d.z).sqrt() / time } else { 0.0 };
                        let height = position(clip, f, j).y - grounds[f][w];
                        if height < config.height * scale && speed < config.speed * scale {
                            row[l] = true;
                        }
                    }
                }
            }
            let half = config.filter_half_window(clip.fps()) as isize;
            let filtered = (0..n)
                .map(|f| {
                    (0..legs.len())
                        .map(|l| {
                            let votes = (f as isize - half..=f as isize + half)
                                .filter(|&i| raw[i.clamp(0, n as isize - 1) as usize][l])
                                .count();
                            votes as isize > half
                        })
                        .collect()
                })
                .collect();
            result.push(filtered);
        }
        result
    }

    fn assert_matches_reference(motion: &MotionSet, feet: &Feet, config: &ContactConfig) {
        let fast = Contacts::detect(motion, feet, config);
        let slow = detect_reference(motion, feet, config);
        assert_eq!(fast.clips(), slow.len());
        for (c, clip) in slow.iter().enumerate() {
            assert_eq!(fast.frames(c), clip.len());
            for (f, row) in clip.iter().enumerate() {
                for (l, &want) in row.iter().enumerate() {
                    assert_eq!(fast.is_planted(c, f, l), want, "clip {c} frame {f} foot {l}");
                }
            }
        }
    }

    fn generated(behaviour: &str, fps: f32) -> (MotionSet, Vec<[bool; 2]>) {
        let config = GenerateConfig { seed: 7, cycles: 4, fps };
        let params = behaviour_params(behaviour).unwrap();
        let clip = generate_gait(behaviour, &params, &config).unwrap();
        let phases = stance_phases(behaviour, &params, &config).unwrap();
        (MotionSet::new(cmu_like_skeleton(), vec![clip]).unwrap(), phases)
    }

    fn cmu_like_feet() -> Feet {
        let s = cmu_like_skeleton();
        Feet::find(&s, &Segmentation::paper(&s).unwrap()).unwrap()
    }

    #[test]
    fn finds_the_cmu_legs() {
        let s = cmu_like_skeleton();
        let feet = cmu_like_feet();
        let name = |j: usize| s.joint(j).name.as_str();
        assert_eq!(feet.len(), 2);
        for (leg, side, prefix) in
            [(&feet.legs()[0], Side::Left, "Left"), (&feet.legs()[1], Side::Right, "Right")]
        {
            assert_eq!(leg.side, Some(side));
            assert_eq!(name(leg.hip), format!("{prefix}UpLeg"));
            assert_eq!(name(leg.knee), format!("{prefix}Leg"));
            assert_eq!(name(leg.ankle), format!("{prefix}Foot"));
            assert_eq!(leg.toe.map(name), Some(format!("{prefix}ToeBase").as_str()));
            assert_eq!(leg.part, Some(0), "the lower body");
            assert_eq!(leg.subtree, vec![leg.hip, leg.knee, leg.ankle, leg.toe.unwrap()]);
            assert!(leg.thigh > 6.0 && leg.shin > 6.0);
        }
        let whole = Feet::find(&s, &Segmentation::whole_body(&s)).unwrap();
        assert!(whole.legs().iter().all(|l| l.part == Some(0)));
    }

    /// A skeleton given as (name, parent, offset) rows.
    fn skeleton(rows: &[(&str, Option<usize>, [f32; 3])], root: usize) -> Skeleton {
        let joints = rows.iter().map(|(n, p, o)| Joint::new(*n, *p, Vec3::from_array(*o))).collect();
        Skeleton::new(joints, root).unwrap()
    }

    /// Bandai's layout: a static root above the moving hips, bones along local X (the
    /// zero-rotation pose is not a standing pose), legs straight off the hips.
    fn bandai_like() -> Skeleton {
        skeleton(
            &[
                ("joint_Root", None, [0.0, 0.0, 0.0]),
                ("Hips", Some(0), [-0.7, 93.3, -2.0]),
                ("Spine", Some(1), [15.7, 0.0, 0.0]),
                ("Chest", Some(2), [11.0, 0.0, 0.0]),
                ("Neck", Some(3), [26.0, 0.0, 0.0]),
                ("Head", Some(4), [9.0, 0.0, 0.0]),
                ("Shoulder_L", Some(3), [21.0, 3.0, 5.0]),
                ("UpperArm_L", Some(6), [12.0, 0.0, 0.0]),
                ("LowerArm_L", Some(7), [28.0, 0.0, 0.0]),
                ("Hand_L", Some(8), [23.0, 0.0, 0.0]),
                ("Shoulder_R", Some(3), [21.0, 3.0, -5.0]),
                ("UpperArm_R", Some(10), [12.0, 0.0, 0.0]),
                ("LowerArm_R", Some(11), [28.0, 0.0, 0.0]),
                ("Hand_R", Some(12), [23.0, 0.0, 0.0]),
                ("UpperLeg_L", Some(1), [-2.2, -6.5, 0.0]),
                ("LowerLeg_L", Some(14), [39.1, 0.0, 0.0]),
                ("Foot_L", Some(15), [41.0, 0.0, 0.0]),
                ("Toes_L", Some(16), [11.8, 0.0, 0.0]),
                ("UpperLeg_R", Some(1), [2.2, 6.5, 0.0]),
                ("LowerLeg_R", Some(18), [39.1, 0.0, 0.0]),
                ("Foot_R", Some(19), [41.0, 0.0, 0.0]),
                ("Toes_R", Some(20), [11.8, 0.0, 0.0]),
            ],
            1,
        )
    }

    fn describe(s: &Skeleton, feet: &Feet) -> Vec<String> {
        let n = |j: usize| s.joint(j).name.clone();
        feet.legs()
            .iter()
            .map(|l| format!("{} {} {} {}", n(l.hip), n(l.knee), n(l.ankle), l.toe.map_or("-".into(), n)))
            .collect()
    }

    #[test]
    fn finds_legs_by_topology() {
        let s = bandai_like();
        let feet = Feet::find(&s, &Segmentation::whole_body(&s)).unwrap();
        assert_eq!(
            describe(&s, &feet),
            ["UpperLeg_L LowerLeg_L Foot_L Toes_L", "UpperLeg_R LowerLeg_R Foot_R Toes_R"]
        );
        assert_eq!(feet.legs()[0].side, Some(Side::Left));

        // Names that say nothing: the topology alone, no sides.
        let anon = skeleton(
            &[
                ("a", None, [0.0, 0.0, 0.0]),
                ("b", Some(0), [1.0, -1.0, 0.0]),
                ("c", Some(1), [0.0, -8.0, 0.0]),
                ("d", Some(2), [0.0, -8.0, 0.0]),
                ("e", Some(3), [0.0, -1.0, 2.0]),
                ("f", Some(0), [-1.0, -1.0, 0.0]),
                ("g", Some(5), [0.0, -8.0, 0.0]),
                ("h", Some(6), [0.0, -8.0, 0.0]),
                ("i", Some(0), [0.0, 4.0, 0.0]),
                ("j", Some(8), [0.0, 6.0, 0.0]),
                ("k", Some(9), [0.0, 3.0, 0.0]),
                ("l", Some(9), [5.0, 0.0, 0.0]),
                ("m", Some(11), [8.0, 0.0, 0.0]),
                ("n", Some(9), [-5.0, 0.0, 0.0]),
                ("o", Some(13), [-8.0, 0.0, 0.0]),
            ],
            0,
        );
        let feet = Feet::find(&anon, &Segmentation::whole_body(&anon)).unwrap();
        assert_eq!(describe(&anon, &feet), ["b c d e", "f g h -"]);
        assert!(feet.legs().iter().all(|l| l.side.is_none()));

        // Mixamo: a static-free root whose legs end in a toe-end joint; a static root above.
        let mixamo = skeleton(
            &[
                ("Armature", None, [0.0, 0.0, 0.0]),
                ("mixamorig:Hips", Some(0), [0.0, 100.0, 0.0]),
                ("mixamorig:Spine", Some(1), [0.0, 10.0, 0.0]),
                ("mixamorig:Neck", Some(2), [0.0, 40.0, 0.0]),
                ("mixamorig:LeftArm", Some(2), [20.0, 35.0, 0.0]),
                ("mixamorig:LeftForeArm", Some(4), [28.0, 0.0, 0.0]),
                ("mixamorig:RightArm", Some(2), [-20.0, 35.0, 0.0]),
                ("mixamorig:RightForeArm", Some(6), [-28.0, 0.0, 0.0]),
                ("mixamorig:LeftUpLeg", Some(1), [9.0, -6.0, 0.0]),
                ("mixamorig:LeftLeg", Some(8), [0.0, -42.0, 0.0]),
                ("mixamorig:LeftFoot", Some(9), [0.0, -40.0, 0.0]),
                ("mixamorig:LeftToeBase", Some(10), [0.0, -7.0, 12.0]),
                ("mixamorig:LeftToe_End", Some(11), [0.0, 0.0, 8.0]),
                ("mixamorig:RightUpLeg", Some(1), [-9.0, -6.0, 0.0]),
                ("mixamorig:RightLeg", Some(13), [0.0, -42.0, 0.0]),
                ("mixamorig:RightFoot", Some(14), [0.0, -40.0, 0.0]),
                ("mixamorig:RightToeBase", Some(15), [0.0, -7.0, 12.0]),
                ("mixamorig:RightToe_End", Some(16), [0.0, 0.0, 8.0]),
            ],
            1,
        );
        let feet = Feet::find(&mixamo, &Segmentation::paper(&mixamo).unwrap()).unwrap();
        let d = describe(&mixamo, &feet);
        assert_eq!(d[0], "mixamorig:LeftUpLeg mixamorig:LeftLeg mixamorig:LeftFoot mixamorig:LeftToeBase");
        assert_eq!(feet.legs()[1].side, Some(Side::Right));

        // No legs: an arm-like chain and a spine.
        let none = skeleton(
            &[
                ("root", None, [0.0, 0.0, 0.0]),
                ("a", Some(0), [0.0, 1.0, 0.0]),
                ("b", Some(1), [0.0, 1.0, 0.0]),
            ],
            0,
        );
        let err = Feet::find(&none, &Segmentation::whole_body(&none)).unwrap_err();
        assert!(err.to_string().contains("no feet"), "{err}");
        let mut top = Joint::new("root", None, Vec3::ZERO);
        top.end_sites.push(Vec3::Y);
        let single = Skeleton::new(vec![top], 0).unwrap();
        assert!(Feet::find(&single, &Segmentation::whole_body(&single)).is_err());
    }

    #[test]
    fn finds_the_bandai_and_cmu_file_legs() {
        let Some(dir) = bpmg_testing::mocap_dir() else { return };
        for (set, file, want) in [
            ("bandai", "walk.bvh", "UpperLeg_L LowerLeg_L Foot_L Toes_L"),
            ("cmu", "walk.bvh", "LeftUpLeg LeftLeg LeftFoot LeftToeBase"),
        ] {
            let path = dir.join(set).join(file);
            if !path.is_file() {
                eprintln!("notice: {} absent; skipping", path.display());
                continue;
            }
            let (s, _) = crate::io::bvh::read_file(&path).unwrap();
            let feet = Feet::find(&s, &Segmentation::whole_body(&s)).unwrap();
            assert_eq!(feet.len(), 2, "{set}");
            assert_eq!(describe(&s, &feet)[0], want, "{set}");
            assert_eq!(feet.legs()[1].side, Some(Side::Right));
        }
    }

    /// Agreement of detected contacts with the generator's stance phases, leaving out `skip`
    /// frames either side of every phase change.
    fn agreement(contacts: &Contacts, phases: &[[bool; 2]], skip: usize) -> (usize, usize) {
        let n = phases.len();
        let (mut agree, mut total) = (0, 0);
        for foot in [0, 1] {
            for f in 0..n {
                let lo = f.saturating_sub(skip);
                let hi = (f + skip).min(n - 1);
                if (lo..=hi).any(|i| phases[i][foot] != phases[f][foot]) {
                    continue;
                }
                total += 1;
                agree += usize::from(contacts.is_planted(0, f, foot) == phases[f][foot]);
            }
        }
        (agree, total)
    }

    #[test]
    fn matches_the_generated_stance_phases() {
        let feet = cmu_like_feet();
        for fps in [60.0, 30.0, 120.0] {
            for behaviour in crate::generate::BEHAVIOURS {
                let (motion, phases) = generated(behaviour, fps);
                let contacts = Contacts::detect(&motion, &feet, &ContactConfig::default());
                let skip = (fps / 30.0).ceil() as usize; // two frames at 60 fps
                let (agree, total) = agreement(&contacts, &phases, skip);
                let share = agree as f32 / total as f32;
                let (all_agree, all) = agreement(&contacts, &phases, 0);
                let planned = phases.iter().filter(|p| p[0]).count() as f32 / phases.len() as f32;
                eprintln!(
                    "{behaviour} at {fps} fps: {:.1} % of {total} frames agree ({:.1} % of all {all}; left planted {:.0} % detected, {:.0} % planned)",
                    100.0 * share,
                    100.0 * all_agree as f32 / all as f32,
                    100.0 * contacts.planted_fraction(0, 0),
                    100.0 * planned
                );
                assert!(share >= 0.95, "{behaviour} at {fps} fps: {share}");
            }
        }
    }

    #[test]
    fn the_toe_becomes_the_pivot_as_the_heel_lifts() {
        let feet = cmu_like_feet();
        for behaviour in ["walk", "run", "slow_walk"] {
            let (motion, phases) = generated(behaviour, 60.0);
            let contacts = Contacts::detect(&motion, &feet, &ContactConfig::default());
            let frames = contacts.frames(0);
            assert!((0..frames).all(|f| (0.0..=1.0).contains(&contacts.toe_pivot(0, f, 0))));
            assert_eq!(contacts.toe_pivot(0, frames, 0), 0.0, "out of range");
            assert_eq!(contacts.toe_pivot(0, 0, 5), 0.0, "out of range");
            // Over each stance of the left foot, the first third rolls about the heel (or is
            // flat) and the last third about the toe.
            let (mut early, mut late) = ((0.0f32, 0), (0.0f32, 0));
            let mut f = 0;
            while f < frames {
                if !phases[f][0] {
                    f += 1;
                    continue;
                }
                let start = f;
                while f < frames && phases[f][0] {
                    f += 1;
                }
                let (len, third) = (f - start, (f - start) / 3);
                if start == 0 || f == frames || len < 6 {
                    continue; // a stance cut by the clip's ends
                }
                for k in start..start + third {
                    early = (early.0 + contacts.toe_pivot(0, k, 0), early.1 + 1);
                }
                for k in f - third..f {
                    late = (late.0 + contacts.toe_pivot(0, k, 0), late.1 + 1);
                }
            }
            let (early, late) = (early.0 / early.1.max(1) as f32, late.0 / late.1.max(1) as f32);
            eprintln!("{behaviour}: toe pivot {early:.2} early in stance, {late:.2} late");
            assert!(late > 0.6 && late > early + 0.2, "{behaviour}: early {early}, late {late}");
        }
    }

    #[test]
    fn fast_detection_matches_the_reference() {
        let feet = cmu_like_feet();
        for behaviour in ["walk", "run"] {
            let (motion, _) = generated(behaviour, 60.0);
            assert_matches_reference(&motion, &feet, &ContactConfig::default());
            let other = ContactConfig {
                height: 0.05,
                speed: 0.4,
                ground_quantile: 0.2,
                ground_window_s: 0.3,
                filter_s: 0.25,
            };
            assert_matches_reference(&motion, &feet, &other);
            let none = ContactConfig { filter_s: 0.0, ..ContactConfig::default() };
            assert_matches_reference(&motion, &feet, &none);
        }
        // Short clips: one, two and three frames.
        let (motion, _) = generated("walk", 60.0);
        let clip = &motion.clips()[0];
        let short: Vec<Clip> = (1..=3).map(|n| clip.slice(10..10 + n)).collect();
        let motion = MotionSet::new(motion.skeleton().clone(), short).unwrap();
        assert_matches_reference(&motion, &feet, &ContactConfig::default());
        let contacts = Contacts::detect(&motion, &feet, &ContactConfig::default());
        assert_eq!(contacts.frames(0), 1);
        assert!(contacts.is_planted(0, 0, 0) || !contacts.is_planted(0, 0, 0));
    }

    #[test]
    fn queries_are_safe_and_interpolate() {
        let (motion, _) = generated("walk", 60.0);
        let contacts = Contacts::detect(&motion, &cmu_like_feet(), &ContactConfig::default());
        assert!(
            !contacts.is_planted(5, 0, 0)
                && !contacts.is_planted(0, 1 << 20, 0)
                && !contacts.is_planted(0, 0, 9)
        );
        assert_eq!(contacts.planted_weight(3, 1.0, 0), 0.0);
        // Find a lift-off of the left foot and check the weight in between.
        let f = (0..contacts.frames(0) - 1)
            .find(|&f| contacts.is_planted(0, f, 0) && !contacts.is_planted(0, f + 1, 0))
            .unwrap();
        assert_eq!(contacts.planted_weight(0, f as f32, 0), 1.0);
        assert!((contacts.planted_weight(0, f as f32 + 0.25, 0) - 0.75).abs() < 1e-6);
        assert_eq!(contacts.planted_weight(0, f32::NAN, 0), contacts.planted_weight(0, 0.0, 0));
        assert_eq!(
            contacts.planted_weight(0, 1e9, 0),
            contacts.planted_weight(0, (contacts.frames(0) - 1) as f32, 0)
        );
    }

    #[test]
    fn median_filter_removes_flicker() {
        // Foot 0 flickers off for one frame, foot 1 on for two.
        let raw: Vec<u8> = (0..20).map(|f| u8::from(f != 7) | (u8::from(f == 12 || f == 13) << 1)).collect();
        let out = median_filter(&raw, 2, 3);
        assert!(out.iter().all(|b| b & 1 == 1));
        assert!(out.iter().all(|b| b & 2 == 0));
        assert_eq!(median_filter(&raw, 2, 0), raw);
        assert_eq!(median_filter(&[1], 1, 3), vec![1]);
        assert!(median_filter(&[], 1, 3).is_empty());
    }

    #[test]
    fn a_foot_held_up_is_not_planted() {
        // Left foot lifted by 5 % of the rest height all clip long: its quantile alone would call
        // it planted; the shared ground does not.
        let s = cmu_like_skeleton();
        let feet = cmu_like_feet();
        let frames = 30;
        let mut rotations = vec![Quat::IDENTITY; frames * s.len()];
        for f in 0..frames {
            rotations[f * s.len() + 3] = Quat::from_rotation_x(-0.9);
        }
        let clip = Clip::new(
            "stand",
            "stand",
            60.0,
            s.len(),
            vec![Vec3::new(0.0, 16.0, 0.0); frames],
            rotations,
            vec![],
        )
        .unwrap();
        let motion = MotionSet::new(s, vec![clip]).unwrap();
        let contacts = Contacts::detect(&motion, &feet, &ContactConfig::default());
        assert_eq!(contacts.planted_fraction(0, 0), 0.0, "lifted left foot");
        assert_eq!(contacts.planted_fraction(0, 1), 1.0, "standing right foot");
    }

    #[test]
    fn cmu_feet_alternate() {
        let Some(dir) = bpmg_testing::cmu_dir() else { return };
        check_alternation(&dir, 0.15);
    }

    #[test]
    fn bandai_feet_alternate() {
        let Some(dir) = bpmg_testing::mocap_dir().map(|d| d.join("bandai")) else { return };
        if !dir.is_dir() {
            eprintln!("notice: {} absent; skipping", dir.display());
            return;
        }
        check_alternation(&dir, 0.1);
    }

    /// Each foot of each walk or run clip in `dir` is planted a plausible share of the time (a
    /// run at least `run_low`), and the feet touch down in turn.
    fn check_alternation(dir: &std::path::Path, run_low: f32) {
        let motion = MotionSet::load_dir(dir).unwrap().set.resampled(60.0);
        let s = motion.skeleton();
        let feet = Feet::find(s, &Segmentation::whole_body(s)).unwrap();
        let config = ContactConfig::default();
        let contacts = Contacts::detect(&motion, &feet, &config);
        assert_matches_reference(&motion, &feet, &config);
        for (c, clip) in motion.clips().iter().enumerate() {
            let fractions = [0, 1].map(|f| contacts.planted_fraction(c, f));
            // Touchdowns in order: a foot planting after being up.
            let mut downs = Vec::new();
            for f in 1..contacts.frames(c) {
                for foot in 0..2 {
                    if contacts.is_planted(c, f, foot) && !contacts.is_planted(c, f - 1, foot) {
                        downs.push(foot);
                    }
                }
            }
            let repeats = downs.windows(2).filter(|w| w[0] == w[1]).count();
            eprintln!(
                "{}: planted left {:.0} %, right {:.0} %, touchdowns {downs:?}",
                clip.name,
                100.0 * fractions[0],
                100.0 * fractions[1]
            );
            let (lo, hi) = if clip.behaviour == "run" { (run_low, 0.6) } else { (0.25, 0.8) };
            for f in fractions {
                assert!((lo..=hi).contains(&f), "{}: planted {f}", clip.name);
            }
            assert!(downs.len() >= 2, "{}: {downs:?}", clip.name);
            assert_eq!(repeats, 0, "{}: touchdowns do not alternate: {downs:?}", clip.name);
        }
    }

    /// Threshold survey behind the defaults: `cargo test -p bpmg-core --lib contact::tests::survey
    /// -- --ignored --nocapture`.
    #[test]
    #[ignore = "prints a survey of thresholds; run by hand"]
    fn survey() {
        let feet = cmu_like_feet();
        let cmu = bpmg_testing::cmu_dir().map(|d| MotionSet::load_dir(&d).unwrap().set.resampled(60.0));
        let bandai = bpmg_testing::mocap_dir()
            .map(|d| d.join("bandai"))
            .filter(|d| d.is_dir())
            .map(|d| MotionSet::load_dir(&d).unwrap().set.resampled(60.0));
        if let Some(b) = &bandai {
            eprintln!("bandai rest height {}", b.skeleton().rest_height());
        }
        for height in [0.02, 0.03, 0.04, 0.05, 0.06] {
            for speed in [0.15, 0.2, 0.25, 0.3, 0.4] {
                let config = ContactConfig { height, speed, ..ContactConfig::default() };
                let mut line = format!("height {height:.2} speed {speed:.2}:");
                for behaviour in crate::generate::BEHAVIOURS {
                    let (motion, phases) = generated(behaviour, 60.0);
                    let contacts = Contacts::detect(&motion, &feet, &config);
                    let (a, t) = agreement(&contacts, &phases, 2);
                    line += &format!(" {behaviour} {:.1}", 100.0 * a as f32 / t as f32);
                }
                for cmu in cmu.iter().chain(&bandai) {
                    let s = cmu.skeleton();
                    let f = Feet::find(s, &Segmentation::paper(s).unwrap()).unwrap();
                    let contacts = Contacts::detect(cmu, &f, &config);
                    for (c, clip) in cmu.clips().iter().enumerate() {
                        line += &format!(
                            " | {} {:.0}/{:.0}",
                            clip.name,
                            100.0 * contacts.planted_fraction(c, 0),
                            100.0 * contacts.planted_fraction(c, 1)
                        );
                    }
                }
                eprintln!("{line}");
            }
        }
    }
}
