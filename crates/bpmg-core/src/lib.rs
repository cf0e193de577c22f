//! # bpmg-core
//!
//! Body part motion graphs (BPMG): real-time character animation that reacts at once when the
//! player changes behaviour. A standard motion graph (SMG) waits until the whole body matches a
//! transition point; BPMG builds one graph per body part (lower body, trunk, right arm, left
//! arm), lets each part start its own transition as soon as it can, and time-scales the parts so
//! that they land in the target clip together.
//!
//! Data flows one way through the modules: [`skeleton`] and [`clip`] hold the motion,
//! [`io`] reads and writes it, [`motion`] gathers a folder into a [`MotionSet`], [`parts`]
//! splits the skeleton into body parts.
//!
//! The crate has no global state, no engine dependency, and its types are `Send + Sync`.

#![warn(missing_docs)]

pub mod clip;
pub mod distance;
pub mod error;
pub mod features;
pub mod generate;
pub mod graph;
pub mod io;
pub mod limits;
pub mod metrics;
pub mod motion;
pub mod parts;
pub mod runtime;
pub mod search;
pub mod skeleton;
#[doc(hidden)]
pub mod testing;

pub use clip::Clip;
pub use error::{ClipError, LoadError, SkeletonError};
pub use graph::{BuildConfig, GraphSet, PartGraph, Transition};
pub use motion::{Loaded, MotionSet};
pub use parts::{Part, Segmentation};
pub use skeleton::{Joint, Skeleton};
