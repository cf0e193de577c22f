//! An explicit segmentation in a TOML or JSON file, for skeletons the name heuristic does not
//! split the way one wants.
//!
//! ```toml
//! [[parts]]
//! name = "lower_body"
//! joints = ["Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "RightUpLeg", "RightLeg", "RightFoot"]
//! anchor = "ground"                 # "ground", "root", or the name of a joint
//!
//! [[parts]]
//! name = "upper_body"
//! joints = ["Spine", "Head", "LeftArm", "LeftHand", "RightArm", "RightHand"]
//! anchor = "root"
//! exclude_from_features = ["Spine"] # optional
//! ```

#[cfg(feature = "import")]
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{Anchor, Part, Segmentation, SegmentationError, default_feature_joints};
use crate::skeleton::Skeleton;

/// A segmentation written out by joint names: the serde form of a [`Segmentation`].
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentationConfig {
    /// The parts, in order; together they must hold every joint exactly once.
    pub parts: Vec<PartConfig>,
}

/// One part of a [`SegmentationConfig`].
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartConfig {
    /// Part name, unique within the config.
    pub name: String,
    /// Names of the part's joints.
    pub joints: Vec<String>,
    /// The frame the part's features are expressed in: `"ground"` (the root's ground projection,
    /// heading removed, plus root velocity), `"root"` (the motion root's frame), or the name of a
    /// joint (its frame). The keywords win over joints that happen to be called `ground` or `root`.
    pub anchor: String,
    /// Joints whose positions make up the features. When absent, the default choice of
    /// [`default_feature_joints`] (no fingers or thumbs, no joints sitting on their parent), or
    /// every joint of the part where that would leave none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub features: Option<Vec<String>>,
    /// Joints to leave out of the features (applied after `features` or the default).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub exclude_from_features: Vec<String>,
}

/// Keyword of [`Anchor::Ground`] in a config.
const GROUND: &str = "ground";
/// Keyword of [`Anchor::Root`] in a config.
const ROOT: &str = "root";

impl SegmentationConfig {
    #[cfg(feature = "import")]
    /// Reads a config from a `.toml` or `.json` file (chosen by extension).
    ///
    /// # Errors
    /// [`SegmentationError::Config`] when the file cannot be read or has another extension;
    /// [`SegmentationError::ConfigSyntax`] with the line and column of a syntax or schema error.
    pub fn load(path: &Path) -> Result<Self, SegmentationError> {
        let shown = path.display().to_string();
        let config_err = |message: String| SegmentationError::Config { path: shown.clone(), message };
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let is_toml = match ext.as_deref() {
            Some("toml") => true,
            Some("json") => false,
            _ => return Err(config_err("a segmentation config must end in .toml or .json".into())),
        };
        let size = std::fs::metadata(path).map_err(|e| config_err(e.to_string()))?.len();
        if size > crate::limits::MAX_FILE_BYTES {
            return Err(config_err(format!("file is {size} bytes, more than the limit")));
        }
        let bytes = std::fs::read(path).map_err(|e| config_err(e.to_string()))?;
        let text = String::from_utf8(bytes).map_err(|e| config_err(format!("not UTF-8: {e}")))?;
        if is_toml { Self::parse_toml(&text, &shown) } else { Self::parse_json(&text, &shown) }
    }

    #[cfg(feature = "import")]
    /// Parses TOML text; `path` only names the source in errors.
    ///
    /// # Errors
    /// [`SegmentationError::ConfigSyntax`] with the one-based line and column of the error.
    pub fn parse_toml(text: &str, path: &str) -> Result<Self, SegmentationError> {
        toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map_or((0, 0), |s| line_column(text, s.start));
            SegmentationError::ConfigSyntax {
                path: path.to_owned(),
                line,
                column,
                message: e.message().trim().to_owned(),
            }
        })
    }

    #[cfg(feature = "import")]
    /// Parses JSON text; `path` only names the source in errors.
    ///
    /// # Errors
    /// [`SegmentationError::ConfigSyntax`] with the one-based line and column of the error.
    pub fn parse_json(text: &str, path: &str) -> Result<Self, SegmentationError> {
        serde_json::from_str(text).map_err(|e| SegmentationError::ConfigSyntax {
            path: path.to_owned(),
            line: e.line(),
            column: e.column(),
            message: strip_json_position(&e.to_string()),
        })
    }

    #[cfg(feature = "import")]
    /// The config as TOML text.
    ///
    /// # Errors
    /// [`SegmentationError::Config`] if serialisation fails (it does not for valid names).
    pub fn to_toml(&self) -> Result<String, SegmentationError> {
        toml::to_string(self)
            .map_err(|e| SegmentationError::Config { path: "<toml>".into(), message: e.to_string() })
    }

    #[cfg(feature = "import")]
    /// The config as pretty-printed JSON text.
    ///
    /// # Errors
    /// [`SegmentationError::Config`] if serialisation fails (it does not for valid names).
    pub fn to_json(&self) -> Result<String, SegmentationError> {
        serde_json::to_string_pretty(self)
            .map_err(|e| SegmentationError::Config { path: "<json>".into(), message: e.to_string() })
    }

    /// Writes `segmentation` out by joint names, with explicit feature joints, so that
    /// [`Segmentation::from_config`] gives it back unchanged.
    ///
    /// # Panics
    /// If `segmentation` does not belong to `skeleton` (a joint index out of range).
    #[must_use]
    pub fn from_segmentation(skeleton: &Skeleton, segmentation: &Segmentation) -> Self {
        let names = |js: &[usize]| js.iter().map(|&j| skeleton.joint(j).name.clone()).collect();
        let parts = segmentation
            .parts()
            .iter()
            .map(|p| PartConfig {
                name: p.name.clone(),
                joints: names(&p.joints),
                anchor: match p.anchor {
                    Anchor::Ground => GROUND.to_owned(),
                    Anchor::Root => ROOT.to_owned(),
                    Anchor::Joint(j) => skeleton.joint(j).name.clone(),
                },
                features: Some(names(&p.feature_joints)),
                exclude_from_features: Vec::new(),
            })
            .collect();
        Self { parts }
    }
}

impl Segmentation {
    /// The segmentation a config describes.
    ///
    /// # Errors
    /// [`SegmentationError::UnknownJoint`] for a name the skeleton lacks (in `joints`, `anchor`,
    /// `features` or `exclude_from_features`); the errors of [`Segmentation::new`] for parts that
    /// overlap, leave joints out or are empty; [`SegmentationError::BadPart`] when the feature
    /// list ends up empty.
    pub fn from_config(skeleton: &Skeleton, config: &SegmentationConfig) -> Result<Self, SegmentationError> {
        let mut parts = Vec::with_capacity(config.parts.len());
        for pc in &config.parts {
            let find = |name: &str| {
                skeleton.find(name).ok_or_else(|| SegmentationError::UnknownJoint {
                    joint: name.to_owned(),
                    part: pc.name.clone(),
                })
            };
            let joints = pc.joints.iter().map(|n| find(n)).collect::<Result<Vec<_>, _>>()?;
            let anchor = match pc.anchor.as_str() {
                GROUND => Anchor::Ground,
                ROOT => Anchor::Root,
                name => Anchor::Joint(find(name)?),
            };
            let excluded = pc.exclude_from_features.iter().map(|n| find(n)).collect::<Result<Vec<_>, _>>()?;
            let mut feature_joints = match &pc.features {
                Some(list) => list.iter().map(|n| find(n)).collect::<Result<Vec<_>, _>>()?,
                None => {
                    let d = default_feature_joints(skeleton, &joints);
                    if d.is_empty() { joints.clone() } else { d }
                }
            };
            feature_joints.retain(|j| !excluded.contains(j));
            if feature_joints.is_empty() && !joints.is_empty() {
                return Err(SegmentationError::BadPart {
                    part: pc.name.clone(),
                    reason: "no feature joints are left after `features` and `exclude_from_features`".into(),
                });
            }
            parts.push(Part { name: pc.name.clone(), joints, feature_joints, anchor });
        }
        if parts.is_empty() {
            return Err(SegmentationError::BadPart {
                part: String::new(),
                reason: "the config has no parts".into(),
            });
        }
        Self::new(skeleton, parts)
    }
}

#[cfg(feature = "import")]
/// One-based line and column of byte offset `at` in `text`.
fn line_column(text: &str, at: usize) -> (usize, usize) {
    let at = at.min(text.len());
    let before = text.get(..at).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

#[cfg(feature = "import")]
/// serde_json appends " at line L column C" to its messages; the error carries them as fields.
fn strip_json_position(message: &str) -> String {
    match message.rfind(" at line ") {
        Some(i) => message[..i].to_owned(),
        None => message.to_owned(),
    }
}
