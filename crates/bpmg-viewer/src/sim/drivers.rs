//! Builds what drives the characters of each method: the motion graphs (in the background
//! job), then one runtime character per method.

use std::sync::Arc;

use bpmg_core::graph::{BuildProgress, BuildStage, GraphBuilder};
use bpmg_core::runtime::{Character, CharacterConfig, MatchingCharacter, MatchingConfig};
use bpmg_core::{GraphSet, MotionSet, Segmentation};

use super::matching::MatchingDriver;
use super::runtime::RuntimeDriver;
use super::{Method, Player};
use crate::data::Data;

/// Characters at their start state, one per method; [`make`](Drivers::make) clones them.
#[derive(Clone, Debug)]
pub struct Drivers {
    smg: Character,
    bpmg: Character,
    /// Motion matching, when its database could be built (see `warnings` otherwise).
    mm: Option<MatchingCharacter>,
    joint_parts: Vec<&'static str>,
    /// Problems that did not stop the build (file and reason).
    pub warnings: Vec<String>,
}

fn static_part_name(name: &str) -> &'static str {
    use bpmg_core::parts::{LEFT_ARM, LOWER_BODY, RIGHT_ARM, TRUNK};
    [LOWER_BODY, TRUNK, RIGHT_ARM, LEFT_ARM].into_iter().find(|p| *p == name).unwrap_or(TRUNK)
}

/// Maps the builder's stages onto one fraction: distances dominate the time.
fn fraction(p: BuildProgress) -> (f32, &'static str) {
    let f = if p.total == 0 { 1.0 } else { p.done as f32 / p.total as f32 };
    match p.stage {
        BuildStage::Features => (0.1 * f, "features"),
        BuildStage::Distances => (0.1 + 0.75 * f, "window distances"),
        BuildStage::Graphs => (0.85 + 0.1 * f, "graphs"),
    }
}

/// A character on `graphs` starting in the first behaviour that has a start frame.
fn character(graphs: GraphSet, motion: &Arc<MotionSet>, what: &str) -> Result<Character, String> {
    let graphs = Arc::new(graphs);
    let mut last = String::from("no behaviours");
    for b in graphs.behaviours().to_vec() {
        match Character::new(graphs.clone(), motion.clone(), CharacterConfig::default(), &b) {
            Ok(c) => return Ok(c),
            Err(e) => last = e.to_string(),
        }
    }
    Err(format!("{what}: no behaviour can start at this threshold ({last}); try a higher threshold"))
}

impl Drivers {
    /// Builds SMG and BPMG graphs of `data` at `threshold` and a character on each;
    /// `progress(fraction, stage)` reports how far it got. The error says what could not be
    /// built and why. A skeleton the paper's segmentation cannot split gets a warning and a
    /// whole-body graph for both characters.
    pub fn build(
        data: Arc<Data>,
        threshold: f32,
        progress: &(dyn Fn(f32, &str) + Sync),
    ) -> Result<Self, String> {
        let skeleton = data.set.skeleton();
        let motion = Arc::new(data.set.clone());
        let report = |p: BuildProgress| {
            let (f, stage) = fraction(p);
            progress(f, stage);
        };
        let mut warnings = Vec::new();
        let source = data
            .set
            .sources()
            .first()
            .map_or_else(|| data.dir.display().to_string(), |p| p.display().to_string());
        let (bpmg, smg, joint_parts) = match Segmentation::paper(skeleton) {
            Ok(seg) => {
                let (bpmg, smg) = GraphBuilder::new(&data.set, &seg)
                    .threshold(threshold)
                    .progress(&report)
                    .build_with_smg()
                    .map_err(|e| format!("{}: {e}", data.dir.display()))?;
                let parts = (0..skeleton.len())
                    .map(|j| static_part_name(&seg.parts()[seg.part_of(j)].name))
                    .collect();
                (bpmg, smg, parts)
            }
            Err(e) => {
                warnings.push(format!(
                    "{source}: the skeleton cannot be split into body parts ({e}); BPMG falls back to the whole-body graph"
                ));
                let smg = GraphBuilder::whole_body(&data.set)
                    .threshold(threshold)
                    .progress(&report)
                    .build()
                    .map_err(|e| format!("{}: {e}", data.dir.display()))?;
                // Colours only: the core's name heuristic, joints it cannot place drawn as trunk.
                let parts = Segmentation::guess_parts(skeleton)
                    .into_iter()
                    .map(|p| p.unwrap_or(bpmg_core::parts::TRUNK))
                    .collect();
                (smg.clone(), smg, parts)
            }
        };
        progress(0.95, "characters");
        let smg = character(smg, &motion, "SMG")?;
        let bpmg = character(bpmg, &motion, "BPMG")?;
        let start = bpmg.behaviour().to_owned();
        let mm = match bpmg_core::matching::Database::build(
            &data.set,
            &bpmg_core::matching::DatabaseConfig::default(),
        )
        .map_err(|e| e.to_string())
        .and_then(|db| {
            MatchingCharacter::new(Arc::new(db), motion.clone(), MatchingConfig::default(), &start)
                .map_err(|e| e.to_string())
        }) {
            Ok(c) => Some(c),
            Err(e) => {
                warnings.push(format!("{source}: no motion matching: {e}"));
                None
            }
        };
        Ok(Self { smg, bpmg, mm, joint_parts, warnings })
    }

    /// A fresh character driven by `method` (`None` for motion matching when its database
    /// could not be built).
    #[must_use]
    pub fn make(&self, method: Method) -> Option<Player> {
        match method {
            Method::Smg => Some(Player::Graph(RuntimeDriver::new(self.smg.clone(), method))),
            Method::Bpmg => Some(Player::Graph(RuntimeDriver::new(self.bpmg.clone(), method))),
            Method::Mm => self.mm.clone().map(|c| Player::Matching(MatchingDriver::new(c))),
        }
    }

    /// A fresh character of every method that could be made, in the order SMG, BPMG, MM.
    #[must_use]
    pub fn make_all(&self) -> Vec<Player> {
        [Method::Smg, Method::Bpmg, Method::Mm].into_iter().filter_map(|m| self.make(m)).collect()
    }

    /// Part name of each joint (for colouring) under the BPMG segmentation.
    #[must_use]
    pub fn joint_parts(&self) -> Vec<&'static str> {
        self.joint_parts.clone()
    }
}
