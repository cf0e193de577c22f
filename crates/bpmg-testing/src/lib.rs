//! Support shared by the tests, benches and examples of every bpmg crate (the one place for
//! test helpers that need no bpmg type): finding the shared CMU and Bandai clips, scratch
//! folders, comparisons.
//!
//! The clips live outside the repository (`../shared/mocap`). [`mocap_dir`] finds them through
//! the environment variable `BPMG_MOCAP_DIR` (default `../shared/mocap` relative to the
//! workspace root). When they are absent a test prints a notice and skips — except under
//! `CI=true`, where their absence is a failure, so CI always runs them.

use std::path::PathBuf;

/// The environment variable that points at the mocap folder.
pub const MOCAP_ENV: &str = "BPMG_MOCAP_DIR";

/// The workspace root (two levels above this crate's manifest).
#[must_use]
pub fn workspace_root() -> PathBuf {
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    here.parent().and_then(|p| p.parent()).map_or(here.clone(), PathBuf::from)
}

/// Relative difference `|a − b| / max(|a|, |b|, 1e-12)`.
#[must_use]
pub fn relative_difference(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-12)
}

/// The mocap folder, or `None` (with a notice on stderr) when it is absent outside CI.
///
/// # Panics
/// When the folder is absent and `CI=true`.
#[must_use]
pub fn mocap_dir() -> Option<PathBuf> {
    let dir = std::env::var_os(MOCAP_ENV)
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("..").join("shared").join("mocap"));
    if dir.is_dir() {
        return Some(dir);
    }
    let ci = std::env::var("CI").is_ok_and(|v| v == "true" || v == "1");
    assert!(!ci, "mocap data not found at {} (set {MOCAP_ENV}); CI must run the data tests", dir.display());
    eprintln!("notice: mocap data not found at {} (set {MOCAP_ENV}); skipping", dir.display());
    None
}

/// The CMU clips folder (`<mocap>/cmu`), or `None` as for [`mocap_dir`].
#[must_use]
pub fn cmu_dir() -> Option<PathBuf> {
    let dir = mocap_dir()?.join("cmu");
    let ci = std::env::var("CI").is_ok_and(|v| v == "true" || v == "1");
    if dir.is_dir() {
        return Some(dir);
    }
    assert!(!ci, "CMU clips not found at {}", dir.display());
    eprintln!("notice: CMU clips not found at {}; skipping", dir.display());
    None
}

/// The Bandai Namco clips folder (`<mocap>/bandai`: 6 channels per joint, a static room root
/// above a moving `Hips`, bones along local X), or `None` as for [`mocap_dir`].
#[must_use]
pub fn bandai_dir() -> Option<PathBuf> {
    let dir = mocap_dir()?.join("bandai");
    let ci = std::env::var("CI").is_ok_and(|v| v == "true" || v == "1");
    if dir.is_dir() {
        return Some(dir);
    }
    assert!(!ci, "Bandai clips not found at {}", dir.display());
    eprintln!("notice: Bandai clips not found at {}; skipping", dir.display());
    None
}

/// `../shared/assets-src` (glTF samples), or `None` as for [`mocap_dir`].
#[must_use]
pub fn assets_src_dir() -> Option<PathBuf> {
    let dir = mocap_dir()?.parent()?.join("assets-src");
    dir.is_dir().then_some(dir)
}

/// A fresh folder under the system temp dir for one test, named after the test and the
/// process, and removed when dropped — unless the thread is panicking (a failing test), in
/// which case it is kept and its path printed, to look at.
#[derive(Debug)]
pub struct ScratchDir {
    path: PathBuf,
}

impl ScratchDir {
    /// Creates (or empties) `<temp>/bpmg-<name>-<pid>`.
    ///
    /// # Panics
    /// When the folder cannot be created.
    #[must_use]
    pub fn new(name: &str) -> Self {
        let path = std::env::temp_dir().join(format!("bpmg-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        if let Err(e) = std::fs::create_dir_all(&path) {
            panic!("cannot create the scratch folder {}: {e}", path.display());
        }
        Self { path }
    }

    /// The folder.
    #[must_use]
    pub fn path(&self) -> &std::path::Path {
        &self.path
    }
}

impl std::ops::Deref for ScratchDir {
    type Target = std::path::Path;

    fn deref(&self) -> &std::path::Path {
        &self.path
    }
}

impl Drop for ScratchDir {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept the scratch folder of the failing test: {}", self.path.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}
