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
    /// Default 0.04 (7 cm on a 1.7 m figure). With the windowed ground, a wide range of values
    /// gives the same contacts on the CMU clips and the generated gaits (the speed decides), so
    /// the default sits in the middle of that range (measurements: docs/tuning.md, section
    /// "Contact height").
    pub height: f32,
    /// A joint is still enough when its horizontal speed is below this, rest heights per second.
    /// Default 0.25 (0.43 m/s on a 1.7 m figure). As the threshold rises, the planted share of
    /// the CMU clips first grows quickly (stance frames with jitter), then hardly at all, then
    /// again (heel strikes and push-offs that still slide); the default sits on that plateau,
    /// and agrees with the generator's stance phases on every frame away from phase changes
    /// (measurements: docs/tuning.md, section "Contact speed").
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
mod tests;
