//! The motion data characters play: a graph set and the motion set it was built from.

use std::path::Path;
use std::sync::Arc;

use bevy::ecs::resource::Resource;
use bpmg_core::graph::{BuildError, GraphFileError, ThresholdRange};
use bpmg_core::parts::SegmentationError;
use bpmg_core::runtime::{Character, CharacterConfig, CharacterError};
use bpmg_core::{GraphBuilder, GraphSet, LoadError, MotionSet, Segmentation};

/// Frame rate the graphs are built at (the core's default).
const BUILD_FPS: f32 = 60.0;

/// The body height assumed where the motion data does not say its unit, metres (the core's,
/// as the `bpmg` command line assumes it).
pub const ASSUMED_BODY_M: f32 = bpmg_core::motion::ASSUMED_BODY_HEIGHT_M;

/// Why motion data could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DataError {
    /// The clip folder could not be read.
    #[error("cannot load the motion data: {0}")]
    Load(#[from] LoadError),
    /// The skeleton cannot be split into the paper's four body parts.
    #[error("cannot split the skeleton into body parts: {0}")]
    Segmentation(#[from] SegmentationError),
    /// The graphs could not be built.
    #[error("cannot build the graphs: {0}")]
    Build(#[from] BuildError),
    /// The graph file could not be read.
    #[error("cannot read the graph file {path}: {source}")]
    GraphFile {
        /// The file.
        path: String,
        /// Why.
        #[source]
        source: GraphFileError,
    },
    /// The graphs do not belong to the motion, or no character can start on them.
    #[error("cannot make a character: {0}")]
    Character(#[from] CharacterError),
}

/// Which kind of graph set to build.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// One graph per body part (the paper's four-part split).
    Bpmg,
    /// A standard motion graph over the whole body.
    Smg,
}

/// A graph set and the motion set it was built from, with the configuration its characters
/// play with. Cloning shares everything (`Arc`s and one prototype character whose search
/// tables and loop plans every character made from it shares).
///
/// It is a [`Resource`] for convenience (one data set per game); several can live side by
/// side (e.g. BPMG and SMG over the same clips) as plain values.
#[derive(Clone, Debug, Resource)]
pub struct BpmgData {
    prototype: Character,
}

impl BpmgData {
    /// Data from graphs built (or loaded) elsewhere. `motion` must be the set the graphs were
    /// built from, at the graphs' frame rate.
    ///
    /// # Errors
    /// [`DataError::Character`] when the graphs do not belong to the motion set, the
    /// configuration is invalid or the first behaviour has no frame in every part's graph.
    pub fn new(
        graphs: Arc<GraphSet>,
        motion: Arc<MotionSet>,
        config: CharacterConfig,
    ) -> Result<Self, DataError> {
        let first = graphs.behaviours().first().cloned().unwrap_or_default();
        let prototype = Character::new(graphs, motion, config, &first)?;
        Ok(Self { prototype })
    }

    /// Loads the clips of `dir` (see [`MotionSet::load_dir`]), resamples them to 60 fps and
    /// builds the graphs of `method` at the lowest threshold that covers every behaviour (at
    /// least half its frames in every part graph it plays in, `BuildConfig::coverage_floor`),
    /// or at the default threshold when none does.
    ///
    /// # Errors
    /// Any [`DataError`] of loading, splitting, building or starting a character.
    pub fn build_dir(dir: &Path, method: Method, config: CharacterConfig) -> Result<Self, DataError> {
        let motion = MotionSet::load_dir(dir)?.set.resampled(BUILD_FPS);
        Self::build(motion, method, config)
    }

    /// Builds the graphs of `method` over `motion` (already at the graphs' frame rate) at the
    /// lowest threshold that covers every behaviour (at least half its frames in every part
    /// graph it plays in, `BuildConfig::coverage_floor`), or the default threshold when none does.
    ///
    /// # Errors
    /// Any [`DataError`] of splitting, building or starting a character.
    pub fn build(motion: MotionSet, method: Method, config: CharacterConfig) -> Result<Self, DataError> {
        let parts = match method {
            Method::Bpmg => Segmentation::paper(motion.skeleton())?,
            Method::Smg => Segmentation::whole_body(motion.skeleton()),
        };
        let builder = GraphBuilder::new(&motion, &parts);
        let graphs = match builder.clone().lowest_connecting(ThresholdRange::default()).build() {
            Err(BuildError::NotConnected { .. }) => builder.build()?,
            built => built?,
        };
        Self::new(Arc::new(graphs), Arc::new(motion), config)
    }

    /// Loads a `.bpmg` graph file (written by `bpmg build`) and the clips of `dir` it was built
    /// from, resampled to the graphs' frame rate.
    ///
    /// # Errors
    /// [`DataError::GraphFile`] when the file cannot be read or belongs to another skeleton;
    /// any other [`DataError`] of loading the clips or starting a character.
    pub fn load(graph_file: &Path, dir: &Path, config: CharacterConfig) -> Result<Self, DataError> {
        let graph_error = |source| DataError::GraphFile { path: graph_file.display().to_string(), source };
        let graphs = GraphSet::load_file(graph_file).map_err(graph_error)?;
        let loaded = MotionSet::load_dir(dir)?.set;
        graphs.check_skeleton(loaded.skeleton()).map_err(graph_error)?;
        let motion = loaded.resampled(graphs.config().fps);
        Self::new(Arc::new(graphs), Arc::new(motion), config)
    }

    /// The graphs.
    #[must_use]
    pub fn graphs(&self) -> &Arc<GraphSet> {
        self.prototype.graphs()
    }

    /// The motion the graphs were built from.
    #[must_use]
    pub fn motion(&self) -> &Arc<MotionSet> {
        self.prototype.motion()
    }

    /// Metres per file unit of the motion: what its files or manifest say
    /// ([`MotionSet::metres_per_unit`]), else the unit that makes the skeleton's rest height
    /// [`ASSUMED_BODY_M`] (1.75 m; check `self.motion().metres_per_unit().is_none()` to know
    /// it was assumed).
    ///
    /// Scale a character's entity by it (`Transform::from_scale(Vec3::splat(m))`) for a body of
    /// its real size in a Bevy world in metres: then the world speed of a gait is its
    /// [`Gaits`](bpmg_core::runtime::Gaits) speed (file units per second) times it, which is
    /// what a [`BpmgSteer`](crate::BpmgSteer) asks in.
    #[must_use]
    pub fn metres_per_unit(&self) -> f32 {
        self.motion().metres_per_unit_or_assumed().0
    }

    /// The behaviours, in the graph set's order (keys 1–9 in the `keys` example).
    #[must_use]
    pub fn behaviours(&self) -> &[String] {
        self.graphs().behaviours()
    }

    /// A new character playing `behaviour`. It shares the prototype's tables (a clone), so
    /// making many is cheap; it starts in the middle-most frame of the behaviour's first clip
    /// that lies in every part's graph.
    ///
    /// # Errors
    /// [`CharacterError::UnknownBehaviour`] for a name the graphs do not have;
    /// [`CharacterError::NoStart`] when no frame of it lies in every part's graph.
    pub fn character(&self, behaviour: &str) -> Result<Character, CharacterError> {
        let graphs = self.graphs();
        let index = graphs.behaviour_index(behaviour).ok_or_else(|| CharacterError::UnknownBehaviour {
            name: behaviour.to_owned(),
            known: graphs.behaviours().to_vec(),
        })?;
        let mut character = self.prototype.clone();
        if character.behaviour_index() == index {
            return Ok(character);
        }
        let (clip, frame) = start_frame(graphs, index)
            .ok_or_else(|| CharacterError::NoStart { behaviour: behaviour.to_owned() })?;
        character.warp(clip, frame)?;
        Ok(character)
    }
}

/// The frame closest to the middle of the first clip of `behaviour` that lies in every part's
/// graph.
fn start_frame(graphs: &GraphSet, behaviour: usize) -> Option<(usize, u32)> {
    graphs.clips().iter().enumerate().filter(|(_, c)| c.behaviour_index as usize == behaviour).find_map(
        |(clip, info)| {
            let middle = info.frames / 2;
            (0..=middle)
                .flat_map(|d| [middle.checked_sub(d), middle.checked_add(d)])
                .flatten()
                .find(|&frame| frame < info.frames && graphs.parts().iter().all(|g| g.contains(clip, frame)))
                .map(|frame| (clip, frame))
        },
    )
}
