//! [`PartMask`]: a set of a segmentation's parts, and the part names and aliases that name one.

use serde::{Deserialize, Serialize};

use super::Segmentation;

/// A set of parts (bit `p` = part `p`): the parts a request plans for
/// ([`crate::search::PlanRequest::parts`]) and the parts a behaviour plays in
/// ([`crate::GraphSet::plays_in`]). At most 64 parts; the search serves at most 64 anyway.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct PartMask(pub u64);

impl PartMask {
    /// No part.
    pub const EMPTY: Self = Self(0);

    /// Every one of `parts` parts (`parts ≤ 64`; more are cut at 64).
    #[inline]
    #[must_use]
    pub fn all(parts: usize) -> Self {
        if parts >= 64 { Self(u64::MAX) } else { Self((1u64 << parts) - 1) }
    }

    /// The one part `p` (`p < 64`; the empty mask otherwise).
    #[inline]
    #[must_use]
    pub fn one(p: usize) -> Self {
        if p < 64 { Self(1u64 << p) } else { Self::EMPTY }
    }

    /// The parts listed (indices of 64 and above are left out).
    #[must_use]
    pub fn of(parts: impl IntoIterator<Item = usize>) -> Self {
        parts.into_iter().fold(Self::EMPTY, |m, p| m.with(Self::one(p)))
    }

    /// Whether part `p` is in the set.
    #[inline]
    #[must_use]
    pub fn contains(self, p: usize) -> bool {
        p < 64 && self.0 >> p & 1 == 1
    }

    /// The union.
    #[inline]
    #[must_use]
    pub fn with(self, other: Self) -> Self {
        Self(self.0 | other.0)
    }

    /// The parts of `self` not in `other`.
    #[inline]
    #[must_use]
    pub fn without(self, other: Self) -> Self {
        Self(self.0 & !other.0)
    }

    /// The parts in both.
    #[inline]
    #[must_use]
    pub fn and(self, other: Self) -> Self {
        Self(self.0 & other.0)
    }

    /// Whether no part is in the set.
    #[inline]
    #[must_use]
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// How many parts are in the set.
    #[inline]
    #[must_use]
    pub fn len(self) -> usize {
        self.0.count_ones() as usize
    }

    /// Whether every part of `other` is in `self`.
    #[inline]
    #[must_use]
    pub fn covers(self, other: Self) -> bool {
        other.0 & !self.0 == 0
    }

    /// The part indices, in increasing order.
    #[inline]
    pub fn iter(self) -> impl Iterator<Item = usize> {
        let mut bits = self.0;
        std::iter::from_fn(move || {
            (bits != 0).then(|| {
                let p = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                p
            })
        })
    }
}

/// The aliases of part names a request or a manifest may use: `arms` (both arms), `upper`
/// (trunk and both arms), in the paper's segmentation names.
pub const ALIASES: [(&str, &[&str]); 2] =
    [("arms", &["right_arm", "left_arm"]), ("upper", &["trunk", "right_arm", "left_arm"])];

impl Segmentation {
    /// The parts named by `names`: part names of this segmentation, or the [`ALIASES`] `arms`
    /// and `upper`. An unknown name, an alias whose members are missing, or no name at all is
    /// an error that says which.
    pub fn parts_named<S: AsRef<str>>(&self, names: &[S]) -> Result<PartMask, String> {
        mask_named(|n| self.part_index(n), names)
    }
}

/// The parts named by `names`, where `index` finds a part by its name (aliases as in
/// [`Segmentation::parts_named`]).
pub(crate) fn mask_named<S: AsRef<str>>(
    index: impl Fn(&str) -> Option<usize>,
    names: &[S],
) -> Result<PartMask, String> {
    let mut mask = PartMask::EMPTY;
    for name in names {
        let name = name.as_ref().trim();
        if let Some(p) = index(name) {
            mask = mask.with(PartMask::one(p));
        } else if let Some((_, members)) = ALIASES.iter().find(|(a, _)| *a == name) {
            for m in *members {
                let p = index(m)
                    .ok_or_else(|| format!("the alias `{name}` needs a part `{m}`, which is missing"))?;
                mask = mask.with(PartMask::one(p));
            }
        } else {
            return Err(format!("`{name}` is not a part"));
        }
    }
    if mask.is_empty() {
        return Err("no part named".into());
    }
    Ok(mask)
}
