//! Reading and writing motion files: BVH ([`bvh`]), glTF 2.0 ([`gltf`]), reading CMU's ASF/AMC
//! ([`acclaim`]) and FBX ([`fbx`], feature `fbx`), folders of them
//! with their manifest ([`folder`]), and recording a playing character for export ([`record`]).

#[cfg(feature = "import")]
pub mod acclaim;
pub mod bvh;
#[cfg(feature = "fbx")]
pub mod fbx;
#[cfg(feature = "import")]
pub mod folder;
#[cfg(feature = "import")]
pub mod gltf;
pub mod record;

#[cfg(feature = "import")]
pub use folder::{
    LoadWarning, Loaded, MANIFEST_FILE, Manifest, RootMotion, apply_root_motion, is_motion_file,
    read_motion_file, read_motion_file_with, skeleton_for_amc,
};

use std::path::Path;

#[cfg(feature = "import")]
use crate::io::gltf::SkinnedCharacter;

use crate::error::LoadError;
use crate::limits::MAX_FILE_BYTES;

/// Cuts a word for an error message, so that a megabyte-long "word" does not become one.
pub(crate) fn shown(text: &str) -> String {
    const MAX: usize = 40;
    match text.char_indices().nth(MAX) {
        Some((cut, _)) => format!("{}…", &text[..cut]),
        None => text.to_owned(),
    }
}

/// Reads a whole file, refusing files larger than [`MAX_FILE_BYTES`].
pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>, LoadError> {
    let io = |source| LoadError::Io { path: path.to_owned(), source };
    let size = std::fs::metadata(path).map_err(io)?.len();
    if size > MAX_FILE_BYTES {
        return Err(LoadError::TooLarge { path: path.to_owned(), size, limit: MAX_FILE_BYTES });
    }
    std::fs::read(path).map_err(io)
}

/// Reads a skinned character to retarget onto: `.glb`/`.gltf` ([`gltf::read_character`]) or,
/// with the `fbx` feature, `.fbx` ([`fbx::read_character`]), by extension.
///
/// # Errors
/// The reader's errors, naming the file; [`LoadError::Io`] for another extension.
#[cfg(feature = "import")]
pub fn read_character(path: &Path) -> Result<SkinnedCharacter, LoadError> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        #[cfg(feature = "fbx")]
        Some("fbx") => fbx::read_character(path),
        Some("glb" | "gltf") => gltf::read_character(path),
        _ => Err(LoadError::Io {
            path: path.to_owned(),
            source: std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                if cfg!(feature = "fbx") {
                    "a character is a skinned .glb, .gltf or .fbx file"
                } else {
                    "a character is a skinned .glb or .gltf file (FBX needs the `fbx` feature)"
                },
            ),
        }),
    }
}
