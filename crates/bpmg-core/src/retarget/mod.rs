//! Retargeting: playing the motion of one skeleton on another — the user's own character, with
//! other joint names, another joint count, another bind pose, other proportions, and scales
//! and rotations on the node path.
//!
//! - [`TargetSkeleton`] is the character's skeleton: its joints' bind transforms (scale
//!   included), the fixed transform above them, the skin's joints and inverse bind matrices.
//!   [`crate::io::gltf::read_character`] reads one from a skinned glTF.
//! - [`Roles`] finds which joint plays each body role (hips, spine, neck, head, each arm's
//!   clavicle/upper/lower/hand, each leg's upper/lower/foot/toe) on either skeleton, from the
//!   topology and the names; a [`RoleTable`] names them where the guess fails.
//! - [`RetargetMap`] pairs the roles and fixes, per target joint, the constant rotation between
//!   the source joint's frame and its own (from the two rest postures, each bone aligned onto
//!   its counterpart), and the scale between the two.
//! - [`Retargeter`] turns each source pose into a target pose: world rotation changes copied,
//!   the hips' path scaled, feet planted by two-bone IK where the source's are planted. It
//!   allocates nothing after [`Retargeter::new`].
//!
//! ```no_run
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! use std::sync::Arc;
//! use bpmg_core::retarget::{RetargetConfig, RetargetMap, Retargeter, RoleTable};
//! let motion = bpmg_core::MotionSet::load_dir("assets/turning".as_ref())?.set;
//! let xbot = bpmg_core::io::gltf::read_character("Xbot.glb".as_ref())?;
//! let map = Arc::new(RetargetMap::new(&motion, xbot.skeleton, &RoleTable::default(), &RoleTable::default())?);
//! let mut onto = Retargeter::new(map, RetargetConfig::default());
//! # let source_pose: Vec<glam::Affine3A> = Vec::new();
//! // Each tick, after the character's: its world joint transforms in, the target's out.
//! let target_world = onto.apply(&source_pose, 1.0 / 60.0);
//! # let _ = target_world;
//! # Ok(())
//! # }
//! ```

mod map;
mod rig;
mod roles;
#[cfg(test)]
mod tests;

pub use map::{RetargetConfig, RetargetMap, Retargeter};
pub use rig::{TargetJoint, TargetSkeleton};
pub use roles::{ArmRoles, LegRoles, ROLE_NAMES, RoleNames, RoleTable, Roles};

/// Why a retarget map could not be made.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RetargetError {
    /// The target skeleton is malformed.
    #[error("target skeleton: {0}")]
    Target(String),
    /// The roles of a skeleton could not be found or a table is wrong for it.
    #[error("{skeleton}: {message}")]
    Roles {
        /// Which skeleton (`the target skeleton`, `the motion's skeleton`).
        skeleton: String,
        /// What is wrong.
        message: String,
    },
    /// A role table file is malformed.
    #[error("{file}:{line}: {message}")]
    Table {
        /// The file.
        file: String,
        /// One-based line (0 when unknown).
        line: usize,
        /// What is wrong.
        message: String,
    },
}
