//! Support shared by the tests, benches and examples of every bpmg crate (the one place for
//! test helpers that need no bpmg type): finding the shared CMU and Bandai clips, scratch
//! folders, a counting allocator.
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

/// `dir` when it is a folder; else `None` with a notice on stderr, or a panic under `CI=true`
/// (CI must run the data tests). `what` names the data, `hint` follows the path.
fn present(dir: PathBuf, what: &str, hint: &str) -> Option<PathBuf> {
    if dir.is_dir() {
        return Some(dir);
    }
    let ci = std::env::var("CI").is_ok_and(|v| v == "true" || v == "1");
    assert!(!ci, "{what} not found at {}{hint}; CI must run the data tests", dir.display());
    eprintln!("notice: {what} not found at {}{hint}; skipping", dir.display());
    None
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
    present(dir, "mocap data", &format!(" (set {MOCAP_ENV})"))
}

/// The CMU clips folder (`<mocap>/cmu`), or `None` as for [`mocap_dir`].
///
/// # Panics
/// When the folder is absent and `CI=true`.
#[must_use]
pub fn cmu_dir() -> Option<PathBuf> {
    present(mocap_dir()?.join("cmu"), "CMU clips", "")
}

/// CMU subject 16 in ASF/AMC (`<mocap>/cmu16`: 48 trials that go straight, veer and turn,
/// stop and jump), or `None` as for [`mocap_dir`].
///
/// # Panics
/// When the folder is absent and `CI=true`.
#[must_use]
pub fn cmu16_dir() -> Option<PathBuf> {
    present(mocap_dir()?.join("cmu16"), "CMU subject 16 (ASF/AMC)", "")
}

/// The Bandai Namco clips folder (`<mocap>/bandai`: 6 channels per joint, a static room root
/// above a moving `Hips`, bones along local X), or `None` as for [`mocap_dir`].
///
/// # Panics
/// When the folder is absent and `CI=true`.
#[must_use]
pub fn bandai_dir() -> Option<PathBuf> {
    present(mocap_dir()?.join("bandai"), "Bandai clips", "")
}

/// The layering clips folder (`<mocap>/bandai-layers`: a walk and standing arm actions, on
/// the Bandai layout), or `None` as for [`mocap_dir`].
///
/// # Panics
/// When the folder is absent and `CI=true`.
#[must_use]
pub fn bandai_layers_dir() -> Option<PathBuf> {
    present(mocap_dir()?.join("bandai-layers"), "Bandai layering clips", "")
}

/// The skinned characters folder (`../shared/characters`, beside the mocap folder: `xbot/`
/// glTF, `ybot/` FBX), or `None` as for [`mocap_dir`].
///
/// # Panics
/// When the folder is absent and `CI=true`.
#[must_use]
pub fn characters_dir() -> Option<PathBuf> {
    present(mocap_dir()?.parent()?.join("characters"), "skinned characters", "")
}

/// `../shared/characters/xbot/Xbot.glb`, or `None` as for [`characters_dir`].
///
/// # Panics
/// When the file is absent and `CI=true`.
#[must_use]
pub fn xbot() -> Option<PathBuf> {
    file_in(characters_dir()?.join("xbot").join("Xbot.glb"))
}

/// `../shared/characters/ybot/YBot.fbx` (Mixamo's Y Bot, skinned FBX), or `None` as for
/// [`characters_dir`].
///
/// # Panics
/// When the file is absent and `CI=true`.
#[must_use]
pub fn ybot() -> Option<PathBuf> {
    file_in(characters_dir()?.join("ybot").join("YBot.fbx"))
}

/// `../shared/mocap/mixamo` (Mixamo's "Walking", binary FBX, in place), or `None` as for
/// [`mocap_dir`].
///
/// # Panics
/// When the folder is absent and `CI=true`.
#[must_use]
pub fn mixamo_dir() -> Option<PathBuf> {
    present(mocap_dir()?.join("mixamo"), "Mixamo FBX clips", "")
}

/// `file` when it exists; else a notice and `None`, or a panic when `CI=true`.
fn file_in(file: PathBuf) -> Option<PathBuf> {
    let ci = std::env::var("CI").is_ok_and(|v| v == "true" || v == "1");
    if file.is_file() {
        return Some(file);
    }
    assert!(!ci, "{} not found; CI must run the data tests", file.display());
    eprintln!("notice: {} not found; skipping", file.display());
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

/// A counting global allocator for test and example binaries that measure heap use: it
/// forwards every call to the system allocator and counts allocations, live bytes and live
/// blocks. A binary installs it with
/// `#[global_allocator] static GLOBAL: bpmg_testing::alloc::Counting = bpmg_testing::alloc::Counting;`
/// and reads the counters before and after the code it measures.
#[allow(unsafe_code)] // `GlobalAlloc` is an unsafe trait; the impl only forwards and counts.
pub mod alloc {
    use std::alloc::{GlobalAlloc, Layout, System};
    use std::sync::atomic::{AtomicI64, AtomicU64, Ordering};

    /// The allocator (see the module).
    #[derive(Debug)]
    pub struct Counting;

    static LIVE: AtomicI64 = AtomicI64::new(0);
    static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
    static BLOCKS: AtomicI64 = AtomicI64::new(0);

    /// Allocations and reallocations so far, over the whole process.
    #[must_use]
    pub fn allocations() -> u64 {
        ALLOCATIONS.load(Ordering::Relaxed)
    }

    /// Bytes allocated and not yet freed.
    #[must_use]
    pub fn live_bytes() -> i64 {
        LIVE.load(Ordering::Relaxed)
    }

    /// Blocks allocated and not yet freed (a `realloc` moves a block, it does not add one).
    #[must_use]
    pub fn live_blocks() -> i64 {
        BLOCKS.load(Ordering::Relaxed)
    }

    // SAFETY: every call forwards to `System` with the same arguments; the counters are atomics.
    unsafe impl GlobalAlloc for Counting {
        unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
            BLOCKS.fetch_add(1, Ordering::Relaxed);
            LIVE.fetch_add(layout.size() as i64, Ordering::Relaxed);
            // SAFETY: same contract as the caller's.
            unsafe { System.alloc(layout) }
        }
        unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
            BLOCKS.fetch_sub(1, Ordering::Relaxed);
            LIVE.fetch_sub(layout.size() as i64, Ordering::Relaxed);
            // SAFETY: `ptr` was allocated by `System` with `layout` (every allocation goes there).
            unsafe { System.dealloc(ptr, layout) }
        }
        unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
            LIVE.fetch_add(new_size as i64 - layout.size() as i64, Ordering::Relaxed);
            // SAFETY: same contract as the caller's.
            unsafe { System.realloc(ptr, layout, new_size) }
        }
    }
}
