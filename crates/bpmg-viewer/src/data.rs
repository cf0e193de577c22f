//! Finding and loading the motion data the viewer shows.

use std::path::{Path, PathBuf};

use bpmg_core::MotionSet;

/// The frame rate everything is resampled to (the graphs' rate).
pub const FPS: f32 = 60.0;

/// The default data folder: `assets/turning` (the steerable data: straight gaits with their captured turns) of the workspace this binary was built from,
/// else `assets/turning` under the current directory.
#[must_use]
pub fn default_data_dir() -> PathBuf {
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/turning");
    if let Ok(built) = built.canonicalize()
        && built.is_dir()
    {
        return built;
    }
    PathBuf::from("assets/turning")
}

/// A motion set ready for the viewer, with the load's warnings.
#[derive(Clone, Debug)]
pub struct Data {
    /// Where it came from.
    pub dir: PathBuf,
    /// The clips at [`FPS`].
    pub set: MotionSet,
    /// Warnings from loading (file and message).
    pub warnings: Vec<String>,
}

/// Loads every clip of `dir` and resamples to [`FPS`]. The error names the file and reason.
pub fn load(dir: &Path) -> Result<Data, String> {
    if !dir.is_dir() {
        return Err(format!("{}: not a readable folder", dir.display()));
    }
    let loaded = MotionSet::load_dir(dir).map_err(|e| e.to_string())?;
    let warnings = loaded.warnings.iter().map(|w| format!("{}: {}", w.path.display(), w.message)).collect();
    let set = loaded.set.resampled(FPS);
    if set.behaviours().is_empty() {
        return Err(format!("{}: no behaviour labels", dir.display()));
    }
    Ok(Data { dir: dir.to_owned(), set, warnings })
}
