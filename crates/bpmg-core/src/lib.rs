//! # bpmg-core
//!
//! Body part motion graphs (BPMG): real-time character animation that reacts at once when the
//! player changes behaviour. A standard motion graph (SMG) waits until the whole body matches a
//! transition point; BPMG builds one graph per body part (lower body, trunk, right arm, left
//! arm), lets each part start its own transition as soon as it can, and time-scales the parts so
//! that they land in the target clip together.
//!
//! Data flows one way through the modules (no two modules depend on each other; a test reads
//! the sources and fails on a cycle): [`skeleton`] and [`clip`] hold the motion, [`pose`] the
//! pose every player writes and the jobs that make it, [`io`] reads and writes motion (and
//! records poses), [`motion`] gathers a folder into a [`MotionSet`], [`parts`] splits the
//! skeleton into body parts, [`root_motion`] gives clips exported "in place" their ground motion
//! back from the planted feet, and a [`GraphBuilder`] turns them into the immutable [`GraphSet`]
//! of [`graph`] (the offline step).
//!
//! [`search`] plans a transition (the conditioned multi-part search, one [`search::PlanRequest`]
//! per plan) and [`runtime`] plays it on a [`runtime::Character`]; [`metrics`] measures both.
//!
//! ## Layers
//!
//! The runtime — skeletons and clips, [`pose`], [`graph::GraphSet`] and its file, [`search`],
//! [`matching::Database`], [`runtime`], BVH reading and recording — is always built, on glam,
//! rayon, serde, postcard, thiserror and tracing. Four Cargo features, all on by default, add
//! the rest:
//!
//! | feature | adds |
//! | --- | --- |
//! | `build` | the offline graph build: `GraphBuilder`, features, window distances, candidates, compaction, thresholds |
//! | `import` | glTF reading and the glb export, ASF/AMC, data folders with their manifest (`MotionSet::load_dir`), segmentation config files |
//! | `fbx` | FBX reading, motion and skinned characters, through the ufbx C loader (needs `import`) |
//! | `eval` | `metrics`, `generate`, the reference searches (needs `build`) |
//!
//! An engine that ships prebuilt graph files can take `default-features = false`: read the
//! clips with [`io::bvh::read_file`], make a [`MotionSet::new`], load the graphs with
//! [`GraphSet::load_for`] and play them as below. The layers depend downwards only: the runtime
//! compiles alone (`scripts/test` checks it).
//!
//! ## Embedding
//!
//! The same steps as `examples/embed.rs`: load a folder, build the graphs, create a character,
//! request a behaviour, tick at whatever rate the engine runs, read the joint transforms.
//!
//! ```no_run
//! use std::sync::Arc;
//! use bpmg_core::graph::ThresholdRange;
//! use bpmg_core::runtime::{Character, CharacterConfig, Event};
//! use bpmg_core::{GraphBuilder, MotionSet, Segmentation};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let motion = MotionSet::load_dir("assets/locomotion".as_ref())?.set.resampled(60.0);
//! let parts = Segmentation::paper(motion.skeleton())?;
//! // The lowest threshold (fraction of rest height) at which every behaviour is reachable.
//! let graphs = GraphBuilder::new(&motion, &parts).lowest_connecting(ThresholdRange::default()).build()?;
//! let graphs = Arc::new(graphs);
//! let mut hero = Character::new(graphs, Arc::new(motion), CharacterConfig::default(), "walk")?;
//! let plan = hero.request("run")?; // response and transition time, in frames
//! println!("running in {} frames", plan.time);
//! for dt in [1.0 / 60.0, 1.0 / 144.0, 1.0 / 30.0] {
//!     let arrived = hero.tick(dt).iter().any(|e| matches!(e, Event::Arrived { .. }));
//!     if arrived {
//!         println!("now {}", hero.behaviour());
//!     }
//!     let joints: &[glam::Affine3A] = hero.pose().model_transforms(); // world space, one per joint
//!     let _ = joints;
//! }
//! # Ok(())
//! # }
//! ```
//!
//! The crate has no global state, no engine dependency, and its types are `Send + Sync`.

#![warn(missing_docs)]

pub mod clip;
pub mod contact;
#[cfg(feature = "build")]
pub(crate) mod distance;
pub mod error;
#[cfg(feature = "build")]
pub(crate) mod features;
#[cfg(feature = "eval")]
pub mod generate;
pub mod graph;
pub mod io;
pub mod limits;
pub mod matching;
#[cfg(feature = "eval")]
pub mod metrics;
pub mod motion;
pub mod parts;
pub mod pose;
pub mod retarget;
pub mod root_motion;
pub mod runtime;
pub mod search;
pub mod skeleton;
pub mod stance;
pub(crate) mod stats;

pub use clip::Clip;
pub use error::{ClipError, LoadError, SkeletonError};
#[cfg(feature = "build")]
pub use graph::GraphBuilder;
pub use graph::{BuildConfig, GraphSet, PartGraph, Transition};
#[cfg(feature = "import")]
pub use io::Loaded;
pub use motion::MotionSet;
pub use parts::{Part, Segmentation};
pub use skeleton::{Joint, RestInfo, RestSource, Skeleton};
