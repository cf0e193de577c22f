//! Loading a folder or a list of motion files into a [`MotionSet`]: the `behaviours.toml`
//! manifest, the file kinds (by extension), the up axis, the reference skeleton and the
//! retargeting of files with other bone lengths.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::clip::Clip;
use crate::error::LoadError;
use crate::io;
use crate::motion::{MotionSet, behaviour_order};
use crate::skeleton::{RestSource, Skeleton};
use crate::stance::UpAxis;

/// The manifest file name looked for in a data folder.
pub const MANIFEST_FILE: &str = "behaviours.toml";

/// Something worth telling the user about a load that still succeeded.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadWarning {
    /// The file concerned.
    pub path: PathBuf,
    /// What happened, as a sentence.
    pub message: String,
}

/// A loaded set with the warnings produced on the way.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The motion set.
    pub set: MotionSet,
    /// Retargeted clips and similar notices (also logged with `tracing::warn!`).
    pub warnings: Vec<LoadWarning>,
    /// Per clip of the set: whether its ground motion was rebuilt from its planted feet
    /// ([`RootMotion`]).
    pub root_motion_from_feet: Vec<bool>,
}

/// The contents of `behaviours.toml`.
///
/// ```toml
/// reference = "walk.bvh"            # optional: whose skeleton the set uses
/// order = ["walk", "run"]            # optional: behaviour order (keys 1–9 in the viewer)
/// exclude = ["warmup.bvh"]           # optional: files to skip
/// up = "z"                          # optional: the axis the bodies stand along (x, y, z,
///                                    # -x, -y, -z); default: found from the poses
/// skeleton = "16.asf"               # optional: the ASF skeleton of the folder's .amc files
/// fps = 120                          # optional: the frame rate of the .amc files (default 120)
/// root_motion = "feet"              # optional: ground motion from the planted feet ("feet") or
///                                    # the files ("file"); default: from the feet for clips
///                                    # that step in place (Mixamo's "In Place"), else the files
/// metres_per_unit = 0.056444         # optional: the files' length unit (ASF and FBX files say
///                                    # theirs)
/// [clips]                            # optional: file (or "file.glb#Animation", "file.fbx#take")
///                                    # -> behaviour
/// "16_15_walk.bvh" = "walk"
/// [behaviours]                       # optional: what a behaviour may do in a layered request
/// wave_both_hands = { parts = ["right_arm", "left_arm"], one_shot = false }
/// raise_both_hands = { parts = ["arms"], one_shot = true }
/// jog = { speed = 42.0 }             # a gait's speed for steering, file units/s (default:
///                                    # measured from its clips)
/// ```
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// File whose skeleton becomes the set's reference skeleton.
    pub reference: Option<String>,
    /// Behaviour order; behaviours not listed follow in order of appearance.
    #[serde(default)]
    pub order: Vec<String>,
    /// Files in the folder to leave out.
    #[serde(default)]
    pub exclude: Vec<String>,
    /// Behaviour of each file (or `file#animation` for glTF files with several animations, and
    /// `file#take` for FBX takes, also as Blender names them: `Walking.fbx#Armature|mixamo.com|Layer0`).
    #[serde(default)]
    pub clips: BTreeMap<String, String>,
    /// The axis the bodies of the files stand along; they are turned to Y-up at load. Without
    /// it the axis is found from the poses ([`crate::stance::UpEvidence`]).
    pub up: Option<UpAxis>,
    /// Per behaviour: the parts it may drive when requested alone, and whether it plays once
    /// ([`crate::motion::BehaviourSpec`]).
    #[serde(default)]
    pub behaviours: BTreeMap<String, crate::motion::BehaviourSpec>,
    /// The ASF skeleton of the folder's `.amc` files; without it, the only `.asf` of the folder,
    /// else `NN.asf` for `NN_MM.amc`.
    pub skeleton: Option<String>,
    /// The frame rate of the folder's `.amc` files (they do not say; default
    /// [`crate::io::acclaim::DEFAULT_AMC_FPS`]).
    pub fps: Option<f32>,
    /// Metres per file unit ([`MotionSet::metres_per_unit`]), over what ASF skeletons say
    /// (BVH and glTF files do not say).
    pub metres_per_unit: Option<f32>,
    /// Where the clips' ground motion comes from ([`RootMotion`]): `"feet"` or `"file"`;
    /// without it, from the feet for clips found in place, else from the file.
    #[serde(default)]
    pub root_motion: RootMotion,
}

/// Where the ground motion (horizontal travel) of a folder's clips comes from: the manifest's
/// `root_motion`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RootMotion {
    /// From the planted feet for the clips whose root does not travel while their feet step
    /// ([`crate::root_motion::detect_in_place`]: Mixamo's "in place" exports), from the file
    /// for the others.
    #[default]
    Detect,
    /// From the planted feet for every clip ([`crate::root_motion::root_motion_from_feet`]).
    Feet,
    /// As the files have it.
    File,
}

/// How the loader rebuilds ground motion from the feet: translation only, the clip's own
/// heading kept (in-place exports keep the turn in the hips; the planted feet of captures twist
/// on the ground by several degrees a stance, which turning by them would add to every cycle).
fn root_motion_config() -> crate::root_motion::RootMotionConfig {
    crate::root_motion::RootMotionConfig { turning: false, ..Default::default() }
}

/// One file's clips with their ground motion taken as `policy` says, on the file's own
/// skeleton (Y up, its rest measured: what [`MotionSet::load_files`] has before putting files
/// on one skeleton). Returns per clip whether its ground motion now comes from its feet, and
/// one warning naming the clips that were found in place.
///
/// # Errors
/// [`LoadError::RootMotion`] naming the file when `policy` is [`RootMotion::Feet`] and the
/// skeleton has no legs or a clip never plants a foot.
pub fn apply_root_motion(
    path: &Path,
    skeleton: &Skeleton,
    clips: &mut [Clip],
    policy: RootMotion,
) -> Result<(Vec<bool>, Option<LoadWarning>), LoadError> {
    use crate::root_motion::{detect_in_place, root_motion_from_feet};
    let mut from_feet = vec![false; clips.len()];
    if policy == RootMotion::File || clips.is_empty() {
        return Ok((from_feet, None));
    }
    let error = |message: String| LoadError::RootMotion { path: path.to_owned(), message };
    let feet = crate::parts::Segmentation::paper(skeleton)
        .map_err(|e| e.to_string())
        .and_then(|s| crate::contact::Feet::find(skeleton, &s).map_err(|e| e.to_string()));
    let feet = match (feet, policy) {
        (Ok(feet), _) => feet,
        (Err(e), RootMotion::Feet) => return Err(error(format!("no feet to take root motion from: {e}"))),
        (Err(_), _) => return Ok((from_feet, None)),
    };
    let mut found = Vec::new();
    for (k, clip) in clips.iter_mut().enumerate() {
        let detected = detect_in_place(skeleton, clip, &feet);
        if policy == RootMotion::Detect && !detected.in_place {
            continue;
        }
        match root_motion_from_feet(skeleton, clip, &feet, &root_motion_config()) {
            Ok(rebuilt) => {
                *clip = rebuilt;
                from_feet[k] = true;
                if detected.in_place {
                    found.push(format!(
                        "`{}` (its root travels {:.2} body heights/s while its low feet slide {:.2})",
                        clip.name, detected.root_speed, detected.planted_speed
                    ));
                }
            }
            Err(e) if policy == RootMotion::Feet => return Err(error(e.to_string())),
            Err(e) => tracing::warn!(file = %path.display(), "{e}: keeping the file's root motion"),
        }
    }
    if found.is_empty() {
        return Ok((from_feet, None));
    }
    let message = format!(
        "in place: {}; ground motion rebuilt from the planted feet (`root_motion = \"file\"` in {MANIFEST_FILE} keeps the file's)",
        found.join(", ")
    );
    tracing::warn!(path = %path.display(), "{message}");
    Ok((from_feet, Some(LoadWarning { path: path.to_owned(), message })))
}

/// How the `.amc` files of a load are read: their skeleton (else found by the folder rule of
/// [`skeleton_for_amc`]) and frame rate.
#[derive(Clone, Debug, Default)]
struct AmcOptions {
    skeleton: Option<PathBuf>,
    fps: Option<f32>,
}

/// The ASF skeleton of `amc`: `given` (a manifest's `skeleton`), else the only `.asf` in its
/// folder, else `NN.asf` for `NN_MM.amc`; an error naming the `.amc` and the candidates
/// otherwise.
pub fn skeleton_for_amc(amc: &Path, given: Option<&Path>) -> Result<PathBuf, LoadError> {
    if let Some(g) = given {
        return Ok(g.to_owned());
    }
    let dir = amc.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let io_err = |source| LoadError::Io { path: dir.to_owned(), source };
    let mut asfs: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io_err)?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.is_file() && has_extension(p, "asf"))
        .collect();
    asfs.sort();
    if let [only] = asfs.as_slice() {
        return Ok(only.clone());
    }
    let stem = amc.file_stem().and_then(|s| s.to_str()).unwrap_or_default();
    if let Some((subject, _)) = stem.split_once('_') {
        let named = asfs.iter().find(|p| p.file_stem().and_then(|s| s.to_str()) == Some(subject));
        if let Some(named) = named {
            return Ok(named.clone());
        }
    }
    let candidates = if asfs.is_empty() {
        format!("{} holds no .asf file", dir.display())
    } else {
        format!(
            "{} holds {} .asf files ({}) and none is named after the trial's subject; name one with `skeleton = \"….asf\"` in {MANIFEST_FILE} or `--skeleton`",
            dir.display(),
            asfs.len(),
            asfs.iter().filter_map(|p| p.file_name().and_then(|n| n.to_str())).collect::<Vec<_>>().join(", ")
        )
    };
    Err(LoadError::NoSkeleton { path: amc.to_owned(), reason: candidates })
}

fn has_extension(path: &Path, ext: &str) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

impl Manifest {
    /// Parses a manifest, with errors naming `path` and the line.
    pub fn parse(text: &str, path: &Path) -> Result<Self, LoadError> {
        toml::from_str(text).map_err(|e| {
            let line = e.span().map_or(0, |s| text[..s.start.min(text.len())].matches('\n').count() + 1);
            LoadError::Manifest { path: path.to_owned(), line, message: e.message().to_owned() }
        })
    }

    /// The manifest of folder `dir` ([`MANIFEST_FILE`]) with its text, or the empty manifest
    /// (and no text) when the folder has none.
    pub fn read_in(dir: &Path) -> Result<(Self, String), LoadError> {
        let path = dir.join(MANIFEST_FILE);
        if !path.is_file() {
            return Ok((Self::default(), String::new()));
        }
        let bytes = io::read_bytes(&path)?;
        let text = String::from_utf8(bytes).map_err(|e| LoadError::Manifest {
            path: path.clone(),
            line: 0,
            message: format!("not UTF-8: {e}"),
        })?;
        Ok((Self::parse(&text, &path)?, text))
    }

    fn line_of(text: &str, needle: &str) -> usize {
        text.lines().position(|l| l.contains(needle)).map_or(0, |i| i + 1)
    }

    /// The line of `key = …` in the `[behaviours]` table (bare or quoted key), else the first
    /// line that mentions `key`.
    fn behaviour_line(text: &str, key: &str) -> usize {
        let quoted = format!("\"{key}\"");
        let mut inside = false;
        for (i, line) in text.lines().enumerate() {
            let l = line.trim_start();
            if l.starts_with('[') {
                inside = l.trim_end() == "[behaviours]";
                continue;
            }
            let rest = l.strip_prefix(key).or_else(|| l.strip_prefix(quoted.as_str()));
            if inside && rest.is_some_and(|r| r.trim_start().starts_with('=')) {
                return i + 1;
            }
        }
        Self::line_of(text, key)
    }
}

/// Whether `path` names a motion file the loader reads (by extension: `.bvh`, `.gltf`, `.glb`,
/// `.amc`, and `.fbx` with the `fbx` feature).
pub fn is_motion_file(path: &Path) -> bool {
    matches!(
        path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref(),
        Some("bvh" | "gltf" | "glb" | "amc")
    ) || (cfg!(feature = "fbx") && has_extension(path, "fbx"))
}

/// Reads one motion file into its skeleton and clips (one for BVH and AMC, one per animation
/// for glTF). Behaviours are the file stem (BVH, AMC) or the animation name (glTF). An `.amc`
/// file's skeleton is found as [`skeleton_for_amc`] says, and it plays at
/// [`crate::io::acclaim::DEFAULT_AMC_FPS`].
pub fn read_motion_file(path: &Path) -> Result<(Skeleton, Vec<Clip>), LoadError> {
    read_with(path, &AmcOptions::default(), &mut BTreeMap::new())
}

/// [`read_motion_file`] with an `.amc` file's skeleton given (`skeleton`; else found as
/// [`skeleton_for_amc`] says) and its frame rate (`amc_fps`; else
/// [`crate::io::acclaim::DEFAULT_AMC_FPS`]). Other files ignore both.
pub fn read_motion_file_with(
    path: &Path,
    skeleton: Option<&Path>,
    amc_fps: Option<f32>,
) -> Result<(Skeleton, Vec<Clip>), LoadError> {
    let amc = AmcOptions { skeleton: skeleton.map(Path::to_path_buf), fps: amc_fps };
    read_with(path, &amc, &mut BTreeMap::new())
}

/// [`read_motion_file`] with the `.amc` options, parsing each ASF once (`asfs`).
fn read_with(
    path: &Path,
    amc: &AmcOptions,
    asfs: &mut BTreeMap<PathBuf, io::acclaim::Asf>,
) -> Result<(Skeleton, Vec<Clip>), LoadError> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("bvh") => io::bvh::read_file(path).map(|(s, c)| (s, vec![c])),
        Some("gltf" | "glb") => io::gltf::read_file(path),
        #[cfg(feature = "fbx")]
        Some("fbx") => io::fbx::read_file(path),
        Some("amc") => {
            let asf = match asfs.entry(skeleton_for_amc(path, amc.skeleton.as_deref())?) {
                std::collections::btree_map::Entry::Occupied(e) => e.into_mut(),
                std::collections::btree_map::Entry::Vacant(v) => {
                    let asf = io::acclaim::Asf::read_file(v.key())?;
                    v.insert(asf)
                }
            };
            let clip = asf.read_amc(path, amc.fps.unwrap_or(io::acclaim::DEFAULT_AMC_FPS))?;
            Ok((asf.skeleton().clone(), vec![clip]))
        }
        _ => Err(LoadError::Io {
            path: path.to_owned(),
            source: std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                if cfg!(feature = "fbx") {
                    "not a .bvh, .gltf, .glb, .amc or .fbx file"
                } else {
                    "not a .bvh, .gltf, .glb or .amc file (FBX needs the `fbx` feature)"
                },
            ),
        }),
    }
}

impl MotionSet {
    /// Loads every `.bvh`, `.gltf`, `.glb`, `.amc` and `.fbx` file directly inside `dir` (not
    /// recursively), in file-name order, labelled by `behaviours.toml` if present, else by file
    /// stem. An `.amc` file plays on the manifest's `skeleton`, else on the only `.asf` of the
    /// folder, else on `NN.asf` for `NN_MM.amc`, at the manifest's `fps` (default 120).
    pub fn load_dir(dir: &Path) -> Result<Loaded, LoadError> {
        let io_err = |source| LoadError::Io { path: dir.to_owned(), source };
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(io_err)?
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| p.is_file() && is_motion_file(p))
            .collect();
        files.sort();
        let manifest_path = dir.join(MANIFEST_FILE);
        let (manifest, manifest_text) = Manifest::read_in(dir)?;
        let file_name = |p: &Path| p.file_name().and_then(|n| n.to_str()).unwrap_or_default().to_owned();
        if let Some(fps) = manifest.fps
            && !(fps.is_finite() && fps > 0.0)
        {
            return Err(LoadError::Manifest {
                path: manifest_path.clone(),
                line: Manifest::line_of(&manifest_text, "fps"),
                message: format!("fps = {fps} is not a positive frame rate"),
            });
        }
        let mentioned = manifest
            .reference
            .iter()
            .chain(&manifest.skeleton)
            .chain(&manifest.exclude)
            .chain(manifest.clips.keys())
            .map(|k| k.split('#').next().unwrap_or(k));
        for name in mentioned {
            if !dir.join(name).is_file() {
                return Err(LoadError::Manifest {
                    path: manifest_path.clone(),
                    line: Manifest::line_of(&manifest_text, name),
                    message: format!("`{name}` is not a file in {}", dir.display()),
                });
            }
        }
        files.retain(|p| !manifest.exclude.contains(&file_name(p)));
        if files.is_empty() {
            return Err(LoadError::NoClips { path: dir.to_owned() });
        }
        let reference =
            manifest.reference.as_ref().and_then(|r| files.iter().position(|p| &file_name(p) == r));
        let amc = AmcOptions { skeleton: manifest.skeleton.as_ref().map(|s| dir.join(s)), fps: manifest.fps };
        let mut loaded = Self::load_files_inner(&files, reference, manifest.up, &amc, manifest.root_motion)?;
        for (clip, source) in loaded.set.clips.iter_mut().zip(&loaded.set.sources) {
            let file = file_name(source);
            let animation = clip.name.split_once('#').map(|(_, a)| a);
            let by_animation = animation.and_then(|a| {
                manifest.clips.iter().find_map(|(key, b)| {
                    let (f, named) = key.split_once('#')?;
                    (f == file && names_take(named, a)).then_some(b)
                })
            });
            if let Some(b) = by_animation.or_else(|| manifest.clips.get(&file)) {
                clip.behaviour = b.clone();
            }
        }
        loaded.set.behaviours = behaviour_order(&loaded.set.clips, &manifest.order);
        for (name, spec) in &manifest.behaviours {
            if !loaded.set.behaviours.contains(name) {
                return Err(LoadError::Manifest {
                    path: manifest_path.clone(),
                    line: Manifest::behaviour_line(&manifest_text, name),
                    message: format!(
                        "[behaviours] names `{name}`, which no clip plays; behaviours: {}",
                        loaded.set.behaviours.join(", ")
                    ),
                });
            }
            if spec.parts.as_ref().is_some_and(Vec::is_empty) {
                return Err(LoadError::Manifest {
                    path: manifest_path.clone(),
                    line: Manifest::behaviour_line(&manifest_text, name),
                    message: format!("behaviour `{name}`: `parts` is empty; leave it out to allow any parts"),
                });
            }
            if let Some(speed) = spec.speed
                && !(speed.is_finite() && speed > 0.0)
            {
                return Err(LoadError::Manifest {
                    path: manifest_path.clone(),
                    line: Manifest::behaviour_line(&manifest_text, name),
                    message: format!(
                        "behaviour `{name}`: `speed` {speed} is not a positive number of file units per second"
                    ),
                });
            }
        }
        loaded.set.specs = manifest.behaviours;
        if let Some(m) = manifest.metres_per_unit {
            if !(m.is_finite() && m > 0.0) {
                return Err(LoadError::Manifest {
                    path: manifest_path.clone(),
                    line: Manifest::line_of(&manifest_text, "metres_per_unit"),
                    message: format!("metres_per_unit = {m} is not a positive number of metres"),
                });
            }
            loaded.set.metres_per_unit = Some(m);
        }
        Ok(loaded)
    }

    /// Loads the given files into one set. The reference skeleton is the one shared (same bone
    /// lengths) by the most files, the earliest file winning ties; a file with the same topology
    /// but other bone lengths is put on it (root motion scaled by the ratio of leg lengths) with
    /// a warning naming the file; another topology is an error naming both files.
    pub fn load_files(files: &[PathBuf]) -> Result<Loaded, LoadError> {
        Self::load_files_with_reference(files, None)
    }

    /// As [`load_files`](Self::load_files), with the reference skeleton taken from
    /// `files[reference]` when given.
    pub fn load_files_with_reference(
        files: &[PathBuf],
        reference: Option<usize>,
    ) -> Result<Loaded, LoadError> {
        Self::load_files_with(files, reference, None)
    }

    /// As [`load_files_with_reference`](Self::load_files_with_reference), with the up axis of
    /// the files given (`Some`) or found from their poses (`None`). A set whose bodies stand
    /// along another axis than +Y is turned to Y-up ([`crate::stance::convert_to_y_up`]) with
    /// one warning for the set saying so.
    pub fn load_files_with(
        files: &[PathBuf],
        reference: Option<usize>,
        up: Option<UpAxis>,
    ) -> Result<Loaded, LoadError> {
        Self::load_files_inner(files, reference, up, &AmcOptions::default(), RootMotion::Detect)
    }

    /// [`load_files_with`](Self::load_files_with) with the options of `.amc` files and where
    /// ground motion comes from.
    fn load_files_inner(
        files: &[PathBuf],
        reference: Option<usize>,
        up: Option<UpAxis>,
        amc: &AmcOptions,
        root_motion: RootMotion,
    ) -> Result<Loaded, LoadError> {
        let mut read: Read<'_> = Vec::with_capacity(files.len());
        let mut asfs = BTreeMap::new();
        for path in files {
            let (skeleton, clips) = read_with(path, amc, &mut asfs)?;
            read.push((path, skeleton, clips));
        }
        if read.is_empty() {
            return Err(LoadError::NoClips { path: PathBuf::from(".") });
        }
        let mut warnings = Vec::new();
        warnings.extend(turn_to_y_up(&mut read, up)?);
        let mut from_feet = Vec::new();
        for (path, skeleton, clips) in &mut read {
            // Each file's own standing height and leg length (for the retarget ratio below).
            *skeleton = crate::stance::measure_rest(skeleton.clone(), clips);
            // Ground motion from the feet where the clips step in place, on the file's own
            // skeleton (before another file's bone lengths could put its feet off the ground).
            let (flags, warning) = apply_root_motion(path, skeleton, clips, root_motion)?;
            from_feet.extend(flags);
            warnings.extend(warning);
        }
        for (path, skeleton, _) in &read[1..] {
            if let Some(detail) = read[0].1.topology_difference(skeleton) {
                return Err(LoadError::Topology {
                    reference: read[0].0.clone(),
                    other: (*path).clone(),
                    detail,
                });
            }
        }
        let reference = reference.filter(|&r| r < read.len()).unwrap_or_else(|| most_shared_bones(&read));
        let ref_skel = read[reference].1.clone();
        let ref_path = read[reference].0.clone();
        let mut clips = Vec::new();
        let mut sources = Vec::new();
        for (path, skeleton, file_clips) in read {
            let retarget = !same_bones(&ref_skel, &skeleton);
            let scale = crate::stance::retarget_scale(&ref_skel, &skeleton);
            if retarget {
                let message = format!(
                    "same joints as {} but other bone lengths: rotations kept, root motion scaled by {scale:.3} (ratio of leg lengths{})",
                    ref_path.display(),
                    if ref_skel.rest_info().source == RestSource::ZeroPose
                        && skeleton.rest_info().source == RestSource::ZeroPose
                    {
                        ""
                    } else {
                        " from bone lengths, as the zero poses do not stand"
                    }
                );
                tracing::warn!(path = %path.display(), "{message}");
                warnings.push(LoadWarning { path: path.clone(), message });
            }
            for mut clip in file_clips {
                if retarget {
                    clip.scale_translations(scale);
                }
                sources.push(path.clone());
                clips.push(clip);
            }
        }
        let behaviours = behaviour_order(&clips, &[]);
        // One standing height for the whole set, measured over every clip on the reference
        // skeleton, so that thresholds mean the same for every clip.
        let ref_skel = crate::stance::measure_rest(ref_skel, &clips);
        Ok(Loaded {
            set: MotionSet {
                skeleton: ref_skel,
                clips,
                sources,
                behaviours,
                specs: BTreeMap::new(),
                metres_per_unit: files_metres(files, &asfs),
            },
            warnings,
            root_motion_from_feet: from_feet,
        })
    }
}

/// Whether a manifest's `file#name` names animation `animation` of the file: the same name, or
/// for FBX takes Blender's name of the action, `Armature|take|layer`.
fn names_take(named: &str, animation: &str) -> bool {
    named == animation
        || named.split('|').nth(1).is_some_and(|take| take == animation && named.split('|').count() == 3)
}

/// Metres per unit of a set whose files all say their unit, alike: `.amc` files whose ASF
/// skeletons share one `:units length` (1 unit = 1/length inch), `.fbx` files (read in
/// metres); else `None`.
fn files_metres(files: &[PathBuf], asfs: &BTreeMap<PathBuf, io::acclaim::Asf>) -> Option<f32> {
    let is = |ext: &str| files.iter().all(|p| has_extension(p, ext));
    if cfg!(feature = "fbx") && is("fbx") {
        return Some(1.0);
    }
    let mut units = asfs.values().map(io::acclaim::Asf::length_unit);
    let first = units.next()?;
    (is("amc") && units.all(|u| u == first) && first.is_finite() && first > 0.0)
        .then(|| (0.0254 / first) as f32)
}

/// The files read: path, skeleton, clips.
type Read<'a> = Vec<(&'a PathBuf, Skeleton, Vec<Clip>)>;

/// Turns every file of `read` to Y-up when their bodies stand along another axis (`up`, or
/// found from their poses), returning the one warning that says so.
fn turn_to_y_up(read: &mut Read<'_>, up: Option<UpAxis>) -> Result<Option<LoadWarning>, LoadError> {
    let (up, how) = match up {
        Some(up) => (up, "as the manifest's `up` says"),
        None => {
            let mut evidence = crate::stance::UpEvidence::default();
            for (_, skeleton, clips) in read.iter() {
                evidence.add(skeleton, clips);
            }
            (evidence.up().unwrap_or(UpAxis::Y), "found from the poses: head above feet")
        }
    };
    if up != UpAxis::Y {
        for (path, skeleton, clips) in read.iter_mut() {
            *skeleton = crate::stance::convert_to_y_up(skeleton, clips, up)
                .map_err(|source| LoadError::Skeleton { path: (*path).clone(), source })?;
        }
        let message = format!(
            "the bodies stand along {} ({how}): turned to Y-up for all {} file(s)",
            up.name(),
            read.len()
        );
        tracing::warn!(path = %read[0].0.display(), "{message}");
        return Ok(Some(LoadWarning { path: read[0].0.clone(), message }));
    }
    Ok(None)
}

/// Whether two skeletons have the same root and bone lengths (to 1e-4 of the first's height).
fn same_bones(a: &Skeleton, b: &Skeleton) -> bool {
    a.root() == b.root()
        && a.joints()
            .iter()
            .zip(b.joints())
            .all(|(x, y)| (x.offset - y.offset).length() <= 1e-4 * a.rest_height())
}

/// The file whose skeleton the most files share (same bone lengths), the earliest on ties.
fn most_shared_bones(read: &Read<'_>) -> usize {
    let votes: Vec<usize> =
        read.iter().map(|(_, s, _)| read.iter().filter(|(_, t, _)| same_bones(s, t)).count()).collect();
    let best = votes.iter().copied().max().unwrap_or(0);
    votes.iter().position(|&v| v == best).unwrap_or(0)
}
