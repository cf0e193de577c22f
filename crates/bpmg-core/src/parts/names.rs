//! The joint-name heuristic behind [`Segmentation::paper`](super::Segmentation::paper).
//!
//! A name is reduced to words (namespace prefixes such as `mixamorig:` dropped, split at
//! `_ . - :` spaces, digits-to-letters and camel-case boundaries), from which a side (left or
//! right) and a body region (pelvis, leg, arm, trunk) are read. The hierarchy then does the rest:
//! an arm or a leg is the whole subtree below its topmost arm or leg joint, and a joint whose
//! name says nothing follows its nearest ancestor.

use crate::skeleton::Skeleton;

/// Which side of the body a name says a joint is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Side {
    /// The character's left (+X for CMU and Mixamo skeletons, which face +Z).
    Left,
    /// The character's right.
    Right,
}

/// What a joint's name alone says about it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Category {
    /// Hips or pelvis without a side: the root region of the lower body.
    Pelvis,
    /// A leg joint (hip joint with a side, thigh, knee, foot, toe …).
    Leg,
    /// An arm joint (clavicle, shoulder, arm, hand, finger …), with its side if the name gives one.
    Arm(Option<Side>),
    /// Spine, chest, neck, head and the like.
    Trunk,
    /// Nothing recognisable.
    Unknown,
}

/// Where the heuristic put a joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Region {
    /// The motion root, the joints above it and pelvis joints next to it (lower body).
    Root,
    /// A leg subtree (lower body).
    Leg,
    /// The trunk.
    Trunk,
    /// An arm subtree.
    Arm(Side),
    /// Not placed.
    Unplaced,
}

/// Splits a joint name into lower-case words.
///
/// `mixamorig:LeftUpLeg` → `left up leg`; `LHipJoint` → `l hip joint`; `upper_arm.R` →
/// `upper arm r`; `Bip01 L Thigh` → `bip 01 l thigh`.
pub(crate) fn words(name: &str) -> Vec<String> {
    // Namespaces (`mixamorig:`, `Armature|`) carry no body information.
    let base = name.rsplit([':', '|']).next().unwrap_or(name);
    let chars: Vec<char> = base.chars().collect();
    let mut out = Vec::new();
    let mut cur = String::new();
    for (i, &c) in chars.iter().enumerate() {
        if !c.is_alphanumeric() {
            if !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
            continue;
        }
        if let Some(&prev) = cur.chars().last().as_ref() {
            let next = chars.get(i + 1).copied();
            let boundary = (c.is_uppercase() && (prev.is_lowercase() || prev.is_numeric()))
                || (c.is_uppercase() && prev.is_uppercase() && next.is_some_and(char::is_lowercase))
                || (c.is_numeric() != prev.is_numeric());
            if boundary {
                out.push(std::mem::take(&mut cur));
            }
        }
        cur.extend(c.to_lowercase());
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    // Acclaim (CMU ASF) names glue the side to the bone: `lfemur`, `rclavicle`, `lhipjoint`.
    out.into_iter().flat_map(split_side_prefix).collect()
}

/// `lfemur` → `l femur`: a word of a side letter followed by a limb word (the limb keys, a hip,
/// or an anatomical bone name) splits in two; `lowerback`, `root` and `radius` stay whole.
fn split_side_prefix(word: String) -> Vec<String> {
    const LIMB: &[&str] = &["hip", "femur", "tibia", "fibula", "humerus", "radius", "ulna"];
    let glued = word.len() > 3
        && (word.starts_with('l') || word.starts_with('r'))
        && word.chars().all(|c| c.is_ascii_lowercase());
    if glued {
        let rest = &word[1..];
        if ARM_KEYS.iter().chain(LEG_KEYS).chain(LIMB).any(|k| rest.starts_with(k)) {
            return vec![word[..1].to_owned(), rest.to_owned()];
        }
    }
    vec![word]
}

/// The side a name states, if any.
pub(crate) fn side_of(words: &[String]) -> Option<Side> {
    let mut side = None;
    for w in words {
        let found = match w.as_str() {
            "l" | "lf" | "lft" => Some(Side::Left),
            "r" | "rt" | "rgt" => Some(Side::Right),
            w if w.starts_with("left") || w.ends_with("left") => Some(Side::Left),
            w if w.starts_with("right") || w.ends_with("right") => Some(Side::Right),
            _ => None,
        };
        if found.is_some() {
            side = found;
            // The first side word wins: `LeftHand_R` is unusual enough not to guess further.
            break;
        }
    }
    side
}

const ARM_KEYS: &[&str] = &[
    "clavicle", "collar", "shoulder", "scapula", "arm", "elbow", "hand", "wrist", "finger", "thumb", "index",
    "middle", "ring", "pinky", "little", "palm", "carpal", "humerus", "radius", "ulna",
];
const LEG_KEYS: &[&str] = &[
    "thigh", "upleg", "leg", "calf", "shin", "knee", "foot", "ankle", "toe", "ball", "heel", "femur",
    "tibia", "fibula",
];
const TRUNK_KEYS: &[&str] = &[
    "spine", "chest", "back", "torso", "abdomen", "belly", "thorax", "waist", "neck", "head", "skull", "jaw",
    "eye", "breast",
];

/// Classifies one joint name.
pub(crate) fn categorise(name: &str) -> Category {
    let words = words(name);
    let side = side_of(&words);
    // Match against the joined words so that `UpLeg`, `upper_arm` and `forearm` all look alike;
    // single-letter side words are dropped first so that they cannot glue onto a keyword.
    let joined: String = words.iter().filter(|w| w.len() > 1).map(String::as_str).collect();
    let has = |keys: &[&str]| keys.iter().any(|k| joined.contains(k));
    if has(ARM_KEYS) {
        return Category::Arm(side);
    }
    if has(LEG_KEYS) {
        return Category::Leg;
    }
    if joined.contains("hip") || joined.contains("pelvis") {
        // A hip with a side is the top of a leg (CMU `LHipJoint`, `hip.L`); without one it is
        // the pelvis (`Hips`, `mixamorig:Hips`).
        return if side.is_some() { Category::Leg } else { Category::Pelvis };
    }
    if has(TRUNK_KEYS) {
        return Category::Trunk;
    }
    if joined == "root" {
        return Category::Pelvis;
    }
    Category::Unknown
}

/// Places every joint of `skeleton` in a region.
pub(crate) fn regions(skeleton: &Skeleton) -> Vec<Region> {
    let n = skeleton.len();
    let cats: Vec<Category> = skeleton.joints().iter().map(|j| categorise(&j.name)).collect();
    // Bottom-up: which named regions lie below each joint, for joints whose own name says
    // nothing (a bone between the pelvis and the spine is part of the trunk).
    let mut below_trunk = vec![false; n];
    let mut below_leg = vec![false; n];
    for j in (0..n).rev() {
        below_trunk[j] |= cats[j] == Category::Trunk;
        below_leg[j] |= cats[j] == Category::Leg;
        if let Some(p) = skeleton.parent(j) {
            below_trunk[p] |= below_trunk[j];
            below_leg[p] |= below_leg[j];
        }
    }
    let rest = skeleton.rest_model_positions();
    let root = skeleton.root();
    let side_eps = 1e-3 * skeleton.rest_height();
    let mut out = vec![Region::Unplaced; n];
    for j in 0..n {
        if skeleton.is_ancestor(j, root) {
            out[j] = Region::Root;
            continue;
        }
        // Every non-top joint has a parent (checked by `Skeleton::new`); 0 is the top.
        let parent = skeleton.parent(j).map_or(Region::Root, |p| out[p]);
        out[j] = match parent {
            Region::Arm(s) => Region::Arm(s),
            Region::Leg => Region::Leg,
            Region::Root | Region::Trunk | Region::Unplaced => match cats[j] {
                Category::Arm(side) => {
                    // A side-less arm name (`Shoulder`) takes its side from the rest pose: these
                    // skeletons face +Z with the left at +X.
                    let dx = rest[j].x - rest[root].x;
                    let side = side.or(if dx > side_eps {
                        Some(Side::Left)
                    } else if dx < -side_eps {
                        Some(Side::Right)
                    } else {
                        None
                    });
                    side.map_or(Region::Unplaced, Region::Arm)
                }
                Category::Leg => Region::Leg,
                Category::Trunk => Region::Trunk,
                Category::Pelvis if parent == Region::Root => Region::Root,
                Category::Pelvis | Category::Unknown => match parent {
                    Region::Trunk => Region::Trunk,
                    Region::Root if below_trunk[j] => Region::Trunk,
                    Region::Root if below_leg[j] => Region::Leg,
                    _ => Region::Unplaced,
                },
            },
        };
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn w(name: &str) -> Vec<String> {
        words(name)
    }

    #[test]
    fn splits_names_into_words() {
        assert_eq!(w("mixamorig:LeftUpLeg"), ["left", "up", "leg"]);
        assert_eq!(w("LHipJoint"), ["l", "hip", "joint"]);
        assert_eq!(w("upper_arm.R"), ["upper", "arm", "r"]);
        assert_eq!(w("Bip01 L Thigh"), ["bip", "01", "l", "thigh"]);
        assert_eq!(w("RightHandIndex1"), ["right", "hand", "index", "1"]);
        assert_eq!(w("RThumb"), ["r", "thumb"]);
        assert_eq!(w("hand_l"), ["hand", "l"]);
    }

    /// CMU's Acclaim (ASF) names: the side glued to the bone.
    #[test]
    fn reads_acclaim_names() {
        use Category::*;
        assert_eq!(w("lfemur"), ["l", "femur"]);
        assert_eq!(w("rhipjoint"), ["r", "hipjoint"]);
        for name in ["lowerback", "root", "radius", "ring", "lowerneck", "rightarm"] {
            assert_eq!(w(name).len(), 1, "{name} stays one word");
        }
        let cases = [
            ("root", Pelvis),
            ("lhipjoint", Leg),
            ("lfemur", Leg),
            ("rtibia", Leg),
            ("lfoot", Leg),
            ("rtoes", Leg),
            ("lowerback", Trunk),
            ("upperback", Trunk),
            ("thorax", Trunk),
            ("lowerneck", Trunk),
            ("upperneck", Trunk),
            ("head", Trunk),
            ("lclavicle", Arm(Some(Side::Left))),
            ("rhumerus", Arm(Some(Side::Right))),
            ("lradius", Arm(Some(Side::Left))),
            ("rwrist", Arm(Some(Side::Right))),
            ("lhand", Arm(Some(Side::Left))),
            ("rfingers", Arm(Some(Side::Right))),
            ("lthumb", Arm(Some(Side::Left))),
        ];
        for (name, want) in cases {
            assert_eq!(categorise(name), want, "{name}");
        }
    }

    #[test]
    fn reads_sides() {
        assert_eq!(side_of(&w("LHipJoint")), Some(Side::Left));
        assert_eq!(side_of(&w("RightShoulder")), Some(Side::Right));
        assert_eq!(side_of(&w("thigh.L")), Some(Side::Left));
        assert_eq!(side_of(&w("upperarm_r")), Some(Side::Right));
        assert_eq!(side_of(&w("Root")), None);
        assert_eq!(side_of(&w("Spine1")), None);
    }

    #[test]
    fn categorises_common_names() {
        use Category::*;
        let cases = [
            ("Hips", Pelvis),
            ("mixamorig:Hips", Pelvis),
            ("pelvis", Pelvis),
            ("LHipJoint", Leg),
            ("LeftUpLeg", Leg),
            ("shin.R", Leg),
            ("calf_l", Leg),
            ("RightToeBase", Leg),
            ("LowerBack", Trunk),
            ("Spine1", Trunk),
            ("Neck1", Trunk),
            ("HeadTop_End", Trunk),
            ("LeftShoulder", Arm(Some(Side::Left))),
            ("upper_arm.R", Arm(Some(Side::Right))),
            ("forearm.L", Arm(Some(Side::Left))),
            ("RThumb", Arm(Some(Side::Right))),
            ("clavicle_l", Arm(Some(Side::Left))),
            ("mixamorig:RightHandIndex3", Arm(Some(Side::Right))),
            ("Shoulder", Arm(None)),
            ("foo", Unknown),
        ];
        for (name, want) in cases {
            assert_eq!(categorise(name), want, "{name}");
        }
    }
}
