//! Chooses what drives the characters of each method.

use std::sync::Arc;

use bpmg_core::Segmentation;

use super::clip_player::ClipPlayer;
use super::{Driver, Method};
use crate::data::Data;

/// Makes characters for one motion set at one threshold.
#[derive(Clone, Debug)]
pub struct Drivers {
    set: Arc<bpmg_core::MotionSet>,
    joint_parts: Vec<&'static str>,
    /// Problems that did not stop the build (file and reason).
    pub warnings: Vec<String>,
}

fn static_part_name(name: &str) -> &'static str {
    use bpmg_core::parts::{LEFT_ARM, LOWER_BODY, RIGHT_ARM, TRUNK};
    [LOWER_BODY, TRUNK, RIGHT_ARM, LEFT_ARM].into_iter().find(|p| *p == name).unwrap_or(TRUNK)
}

impl Drivers {
    /// Prepares drivers for `data` at `threshold`; `progress(fraction, stage)` reports how far
    /// it got. The error says what could not be built and why.
    pub fn build(data: Arc<Data>, threshold: f32, progress: &dyn Fn(f32, &str)) -> Result<Self, String> {
        let _ = threshold;
        let skeleton = data.set.skeleton();
        let mut warnings = Vec::new();
        let joint_parts = match Segmentation::paper(skeleton) {
            Ok(seg) => {
                (0..skeleton.len()).map(|j| static_part_name(&seg.parts()[seg.part_of(j)].name)).collect()
            }
            Err(e) => {
                let source = data
                    .set
                    .sources()
                    .first()
                    .map_or_else(|| data.dir.display().to_string(), |p| p.display().to_string());
                warnings.push(format!("{source}: the skeleton cannot be split into body parts: {e}"));
                (0..skeleton.len()).map(|j| crate::figure::guess_part(skeleton, j)).collect()
            }
        };
        progress(1.0, "clip player");
        Ok(Self { set: Arc::new(data.set.clone()), joint_parts, warnings })
    }

    /// A fresh character driven by `method`.
    #[must_use]
    pub fn make(&self, method: Method) -> Box<dyn Driver> {
        Box::new(ClipPlayer::new(self.set.clone(), method))
    }

    /// Part name of each joint (for colouring) under the BPMG segmentation.
    #[must_use]
    pub fn joint_parts(&self) -> Vec<&'static str> {
        self.joint_parts.clone()
    }
}
