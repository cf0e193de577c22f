//! Body roles (hips, spine, neck, head, each arm's clavicle/upper/lower/hand, each leg's
//! upper/lower/foot/toe), found on any skeleton from its topology and joint names, or given by
//! a table.
//!
//! The legs come from [`Feet::find`] (the chains below the pelvis; thigh and shin are the two
//! longest bones). The arms are the subtrees the name heuristic of the segmentation puts on
//! each side; along an arm's main chain the hand is the first joint named like a hand or a
//! wrist (else the end of the two longest bones), the lower and upper arm the two joints before
//! it, the clavicle the one before those when it is still an arm joint. The hips are the lowest
//! common ancestor of the two legs, the chest that of the two arms, the spine the joints
//! between them (the chest included), the head the first joint below the chest named like a
//! head (not a `HeadTop_End`), and the neck the joints between chest and head.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::RetargetError;
use crate::contact::{Feet, Side};
use crate::parts::{Segmentation, names};
use crate::skeleton::Skeleton;

/// The joints of one arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ArmRoles {
    /// The clavicle (`LeftShoulder`, `clavicle_l`), when the arm has one.
    pub clavicle: Option<usize>,
    /// The joint that swings the upper arm, at the shoulder (`LeftArm`, `upperarm_l`).
    pub upper: usize,
    /// The joint that swings the forearm, at the elbow (`LeftForeArm`, `lowerarm_l`).
    pub lower: usize,
    /// The hand, at the wrist (`LeftHand`, `hand_l`, ASF `lwrist`).
    pub hand: usize,
}

/// The joints of one leg.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct LegRoles {
    /// The joint that swings the thigh, at the hip (`LeftUpLeg`, `thigh_l`).
    pub upper: usize,
    /// The joint that swings the shin, at the knee (`LeftLeg`, `calf_l`).
    pub lower: usize,
    /// The foot, at the ankle.
    pub foot: usize,
    /// The ball of the foot, when there is one.
    pub toe: Option<usize>,
}

/// Which joint of a skeleton plays each body role. Sides are the character's: index 0 is the
/// left, 1 the right.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Roles {
    /// The pelvis: the joint the legs and the spine hang from.
    pub hips: usize,
    /// From just above the hips up to the chest (the joint the arms hang from), bottom up; may
    /// be empty.
    pub spine: Vec<usize>,
    /// Between the chest and the head, bottom up; may be empty.
    pub neck: Vec<usize>,
    /// The head, when found.
    pub head: Option<usize>,
    /// Left and right arm, when found.
    pub arms: [Option<ArmRoles>; 2],
    /// Left and right leg.
    pub legs: [LegRoles; 2],
}

/// One entry of a [`RoleTable`]: a joint name, or a list of them for the chains (`spine`,
/// `neck`).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum RoleNames {
    /// One joint.
    One(String),
    /// A chain, bottom up.
    Chain(Vec<String>),
}

/// Role names a user gives instead of (or on top of) the automatic ones: keys are
/// [`ROLE_NAMES`] (`hips`, `spine`, `left_upper_arm`, …), values joint names.
///
/// In a TOML file: `hips = "pelvis"`, `spine = ["spine_01", "spine_02"]`,
/// `left_hand = "hand_l"`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct RoleTable(pub BTreeMap<String, RoleNames>);

/// Every role a [`RoleTable`] may name.
pub const ROLE_NAMES: &[&str] = &[
    "hips",
    "spine",
    "neck",
    "head",
    "left_clavicle",
    "left_upper_arm",
    "left_lower_arm",
    "left_hand",
    "right_clavicle",
    "right_upper_arm",
    "right_lower_arm",
    "right_hand",
    "left_upper_leg",
    "left_lower_leg",
    "left_foot",
    "left_toe",
    "right_upper_leg",
    "right_lower_leg",
    "right_foot",
    "right_toe",
];

const SIDES: [&str; 2] = ["left", "right"];

impl Roles {
    /// Finds the roles of `skeleton` from its topology and names, then applies `table`.
    ///
    /// `what` names the skeleton in errors (`the target`, a file name).
    ///
    /// # Errors
    /// [`RetargetError::Roles`] when no left and right leg are found, or `table` names a role
    /// that does not exist or a joint the skeleton does not have.
    pub fn find(skeleton: &Skeleton, table: &RoleTable, what: &str) -> Result<Self, RetargetError> {
        let fail = |m: String| RetargetError::Roles { skeleton: what.to_owned(), message: m };
        let feet = Feet::find(skeleton, &Segmentation::whole_body(skeleton));
        let legs = match &feet {
            Ok(feet) => two_legs(skeleton, feet),
            Err(_) => None,
        };
        let mut roles = match legs {
            Some(legs) => auto(skeleton, legs),
            None if table.names_legs() => {
                let placeholder = LegRoles { upper: 0, lower: 0, foot: 0, toe: None };
                Self {
                    hips: 0,
                    spine: Vec::new(),
                    neck: Vec::new(),
                    head: None,
                    arms: [None; 2],
                    legs: [placeholder; 2],
                }
            }
            None => {
                let why = feet.err().map_or_else(|| "one leg only".to_owned(), |e| e.reason);
                return Err(fail(format!("no recognisable left and right legs ({why})")));
            }
        };
        roles.apply(skeleton, table).map_err(fail)?;
        roles.check(skeleton).map_err(fail)?;
        Ok(roles)
    }

    /// Every role with its joint, in [`ROLE_NAMES`] order; chains give one entry per joint.
    #[must_use]
    pub fn entries(&self) -> Vec<(&'static str, usize)> {
        let mut out = vec![("hips", self.hips)];
        out.extend(self.spine.iter().map(|&j| ("spine", j)));
        out.extend(self.neck.iter().map(|&j| ("neck", j)));
        out.extend(self.head.map(|j| ("head", j)));
        const ARM: [[&str; 4]; 2] = [
            ["left_clavicle", "left_upper_arm", "left_lower_arm", "left_hand"],
            ["right_clavicle", "right_upper_arm", "right_lower_arm", "right_hand"],
        ];
        const LEG: [[&str; 4]; 2] = [
            ["left_upper_leg", "left_lower_leg", "left_foot", "left_toe"],
            ["right_upper_leg", "right_lower_leg", "right_foot", "right_toe"],
        ];
        for (side, arm) in self.arms.iter().enumerate() {
            if let Some(a) = arm {
                out.extend(a.clavicle.map(|j| (ARM[side][0], j)));
                out.extend([(ARM[side][1], a.upper), (ARM[side][2], a.lower), (ARM[side][3], a.hand)]);
            }
        }
        for (side, l) in self.legs.iter().enumerate() {
            out.extend([(LEG[side][0], l.upper), (LEG[side][1], l.lower), (LEG[side][2], l.foot)]);
            out.extend(l.toe.map(|j| (LEG[side][3], j)));
        }
        out
    }

    fn apply(&mut self, skeleton: &Skeleton, table: &RoleTable) -> Result<(), String> {
        for (role, names) in &table.0 {
            let joint = |name: &String| {
                skeleton.find(name).ok_or_else(|| {
                    format!(
                        "the role table names joint `{name}` for `{role}`, which the skeleton does not have"
                    )
                })
            };
            let one = || match names {
                RoleNames::One(n) => joint(n),
                RoleNames::Chain(_) => Err(format!("`{role}` takes one joint name, not a list")),
            };
            let chain = || match names {
                RoleNames::One(n) => Ok(vec![joint(n)?]),
                RoleNames::Chain(list) => list.iter().map(joint).collect::<Result<Vec<_>, _>>(),
            };
            match role.as_str() {
                "hips" => self.hips = one()?,
                "spine" => self.spine = chain()?,
                "neck" => self.neck = chain()?,
                "head" => self.head = Some(one()?),
                other => {
                    let Some((side, limb)) = SIDES.iter().enumerate().find_map(|(s, p)| {
                        other.strip_prefix(p).and_then(|r| r.strip_prefix('_')).map(|r| (s, r))
                    }) else {
                        return Err(unknown_role(other));
                    };
                    let j = one()?;
                    match limb {
                        "clavicle" | "upper_arm" | "lower_arm" | "hand" => {
                            let arm = self.arms[side].get_or_insert(ArmRoles {
                                clavicle: None,
                                upper: j,
                                lower: j,
                                hand: j,
                            });
                            match limb {
                                "clavicle" => arm.clavicle = Some(j),
                                "upper_arm" => arm.upper = j,
                                "lower_arm" => arm.lower = j,
                                _ => arm.hand = j,
                            }
                        }
                        "upper_leg" => self.legs[side].upper = j,
                        "lower_leg" => self.legs[side].lower = j,
                        "foot" => self.legs[side].foot = j,
                        "toe" => self.legs[side].toe = Some(j),
                        _ => return Err(unknown_role(other)),
                    }
                }
            }
        }
        Ok(())
    }

    /// Every limb chain runs down the hierarchy (upper above lower above hand or foot).
    fn check(&self, skeleton: &Skeleton) -> Result<(), String> {
        let name = |j: usize| skeleton.joint(j).name.as_str();
        let below = |a: usize, b: usize, what: &str| {
            if a != b && skeleton.is_ancestor(a, b) {
                Ok(())
            } else {
                Err(format!("`{}` ({what}) is not below `{}`", name(b), name(a)))
            }
        };
        for (side, leg) in self.legs.iter().enumerate() {
            below(leg.upper, leg.lower, &format!("{} lower leg", SIDES[side]))?;
            below(leg.lower, leg.foot, &format!("{} foot", SIDES[side]))?;
            if let Some(t) = leg.toe {
                below(leg.foot, t, &format!("{} toe", SIDES[side]))?;
            }
        }
        for (side, arm) in self.arms.iter().enumerate() {
            if let Some(a) = arm {
                below(a.upper, a.lower, &format!("{} lower arm", SIDES[side]))?;
                below(a.lower, a.hand, &format!("{} hand", SIDES[side]))?;
            }
        }
        Ok(())
    }
}

impl RoleTable {
    /// Reads a table from TOML text (`left_hand = "hand_l"`); `file` names it in errors.
    ///
    /// # Errors
    /// A message naming the file and line when the TOML is malformed or a value is neither a
    /// string nor a list of strings.
    #[cfg(feature = "import")]
    pub fn from_toml(text: &str, file: &str) -> Result<Self, RetargetError> {
        toml::from_str::<Self>(text).map_err(|e| {
            let line = e.span().map_or(0, |s| text[..s.start.min(text.len())].lines().count().max(1));
            RetargetError::Table { file: file.to_owned(), line, message: e.message().to_owned() }
        })
    }

    fn names_legs(&self) -> bool {
        ["left", "right"].iter().all(|s| {
            ["upper_leg", "lower_leg", "foot"].iter().all(|l| self.0.contains_key(&format!("{s}_{l}")))
        })
    }
}

fn unknown_role(role: &str) -> String {
    format!("`{role}` is not a role (the roles are {})", ROLE_NAMES.join(", "))
}

/// The left and right legs: by the names' sides, else by which side of the pelvis they lie on
/// (+X is the left of a character facing +Z).
fn two_legs(skeleton: &Skeleton, feet: &Feet) -> Option<[LegRoles; 2]> {
    let legs = feet.legs();
    let rest = skeleton.rest_model_positions();
    let as_roles =
        |l: &crate::contact::Leg| LegRoles { upper: l.hip, lower: l.knee, foot: l.ankle, toe: l.toe };
    let left = legs.iter().find(|l| l.side == Some(Side::Left));
    let right = legs.iter().find(|l| l.side == Some(Side::Right));
    if let (Some(l), Some(r)) = (left, right) {
        return Some([as_roles(l), as_roles(r)]);
    }
    if legs.len() < 2 {
        return None;
    }
    let (a, b) = (&legs[0], &legs[1]);
    if rest[a.ankle].x >= rest[b.ankle].x {
        Some([as_roles(a), as_roles(b)])
    } else {
        Some([as_roles(b), as_roles(a)])
    }
}

fn lowest_common_ancestor(skeleton: &Skeleton, a: usize, b: usize) -> usize {
    let mut x = a;
    while !skeleton.is_ancestor(x, b) {
        match skeleton.parent(x) {
            Some(p) => x = p,
            None => return 0,
        }
    }
    x
}

/// Joints strictly below `top` down to `bottom` (included), top first; empty when `bottom` is
/// not below `top`.
fn path_down(skeleton: &Skeleton, top: usize, bottom: usize) -> Vec<usize> {
    let mut out = Vec::new();
    let mut j = bottom;
    while j != top {
        out.push(j);
        match skeleton.parent(j) {
            Some(p) => j = p,
            None => return Vec::new(),
        }
    }
    out.reverse();
    out
}

fn auto(skeleton: &Skeleton, legs: [LegRoles; 2]) -> Roles {
    let hips = lowest_common_ancestor(skeleton, legs[0].upper, legs[1].upper);
    let regions = names::regions(skeleton);
    let n = skeleton.len();
    let children: Vec<Vec<usize>> =
        (0..n).map(|j| (j + 1..n).filter(|&c| skeleton.parent(c) == Some(j)).collect()).collect();
    // The longest chain below each joint, by bone length, and the child it runs through.
    let bone: Vec<f32> = skeleton.joints().iter().map(|j| j.offset.length()).collect();
    let mut down = vec![0.0f32; n];
    let mut next = vec![None; n];
    for j in (0..n).rev() {
        for &c in &children[j] {
            if next[j].is_none() || bone[c] + down[c] > down[j] {
                down[j] = bone[c] + down[c];
                next[j] = Some(c);
            }
        }
    }
    let mut arms = [None; 2];
    let mut arm_tops = [None; 2];
    for (side, want) in [names::Side::Left, names::Side::Right].into_iter().enumerate() {
        let top = (0..n).find(|&j| {
            regions[j] == names::Region::Arm(want)
                && skeleton.parent(j).is_none_or(|p| regions[p] != names::Region::Arm(want))
        });
        let Some(top) = top else { continue };
        arm_tops[side] = Some(top);
        let mut chain = vec![top];
        while let Some(&j) = chain.last()
            && let Some(c) = next[j]
        {
            chain.push(c);
        }
        arms[side] = arm_on_chain(skeleton, &chain, &bone, &regions, want);
    }
    let chest = match arm_tops {
        [Some(l), Some(r)] => Some(lowest_common_ancestor(skeleton, l, r)),
        [Some(one), None] | [None, Some(one)] => skeleton.parent(one),
        [None, None] => None,
    }
    .filter(|&c| c != hips && skeleton.is_ancestor(hips, c));
    let is_head = |j: usize| {
        let w = names::words(&skeleton.joint(j).name);
        w.iter().any(|w| w == "head" || w == "skull")
            && !w.iter().any(|w| matches!(w.as_str(), "top" | "end" | "nub" | "tip"))
    };
    let spine = chest.map_or_else(Vec::new, |c| path_down(skeleton, hips, c));
    let from = chest.unwrap_or(hips);
    let head = (from + 1..n)
        .find(|&j| skeleton.is_ancestor(from, j) && regions[j] == names::Region::Trunk && is_head(j));
    let neck = head.map_or_else(Vec::new, |h| {
        let mut p = path_down(skeleton, from, h);
        p.pop();
        p
    });
    Roles { hips, spine, neck, head, arms, legs }
}

fn arm_on_chain(
    skeleton: &Skeleton,
    chain: &[usize],
    bone: &[f32],
    regions: &[names::Region],
    side: names::Side,
) -> Option<ArmRoles> {
    let named = |j: usize, keys: &[&str]| {
        let joined: String = names::words(&skeleton.joint(j).name)
            .iter()
            .filter(|w| w.len() > 1)
            .map(String::as_str)
            .collect();
        keys.iter().any(|k| joined.contains(k))
    };
    // The hand: the first joint named like one, not the first finger. Its two chain parents
    // swing the forearm and the upper arm.
    let by_name = chain
        .iter()
        .position(|&j| {
            named(j, &["hand", "wrist", "palm"])
                && !named(j, &["thumb", "index", "finger", "middle", "ring", "pinky"])
        })
        .filter(|&i| i >= 2);
    let hand_at = by_name.or_else(|| {
        // Else the joint ending the two longest consecutive bones (bone lengths sit on the
        // child: `bone[c]` is the bone into `c`).
        (2..chain.len()).max_by(|&a, &b| {
            let len = |i: usize| bone[chain[i]] + bone[chain[i - 1]];
            len(a).total_cmp(&len(b))
        })
    })?;
    let (upper, lower, hand) = (chain[hand_at - 2], chain[hand_at - 1], chain[hand_at]);
    let clavicle =
        (hand_at >= 3).then(|| chain[hand_at - 3]).filter(|&c| regions[c] == names::Region::Arm(side));
    Some(ArmRoles { clavicle, upper, lower, hand })
}
