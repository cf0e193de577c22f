//! FBX reading (binary and ASCII, FBX 6 and 7) through the ufbx loader.
//!
//! [`read_file`] / [`parse`] load a file's skeleton (its bones) as a [`Skeleton`] and each take
//! (animation stack) that animates it as a [`Clip`], sampled at the file's frame rate.
//! [`read_character`] reads a skinned FBX (Mixamo's characters) as a character to retarget onto
//! and draw, and [`summary`] says what a file holds (takes, units, axes) for `bpmg info`.
//!
//! Units and axes are brought to the crate's: ufbx turns the scene to Y up (right-handed, +Z
//! front) and metres, so a set read from FBX files knows its unit (one metre per unit). The
//! transform of the nodes above the skeleton (Mixamo's armature, the centimetre scale) is folded
//! into the skeleton, and bones' pre- and post-rotations, pivots and offsets are honoured: every
//! joint's world transform per frame is what ufbx evaluates for the node, and the skeleton's
//! local rotations and translations are taken from those, so world joint positions are the
//! file's. Scale is not part of the skeleton model: a uniform scale is folded into the lengths;
//! a non-uniform one is ignored with a warning naming the joint.
//!
//! The loader trusts nothing: ufbx checks the file, and every failure is a [`LoadError::Fbx`]
//! naming the file and what is wrong; no input makes it panic.

mod character;

use std::collections::HashSet;
use std::path::Path;

use glam::{DAffine3, DMat3, DQuat, DVec3, Quat, Vec3};

use crate::clip::{Clip, TranslationTrack};
use crate::error::LoadError;
use crate::limits::{MAX_FBX_FRAMES_PER_KEY, MAX_FRAMES, MAX_JOINTS, MAX_VALUES, MIN_GLTF_FRAME_BUDGET};
use crate::skeleton::{Joint, Skeleton};

pub use character::{parse_character, read_character};

/// The first bytes of a binary FBX file.
const BINARY_MAGIC: &[u8] = b"Kaydara FBX Binary";

/// Reads an `.fbx` file: its skeleton and every take that animates it.
///
/// # Errors
/// [`LoadError::Fbx`] naming the file: not an FBX file, no bones, no take with curves on the
/// bones, a malformed file; [`LoadError::Io`] and [`LoadError::TooLarge`] from reading it.
pub fn read_file(path: &Path) -> Result<(Skeleton, Vec<Clip>), LoadError> {
    let bytes = crate::io::read_bytes(path)?;
    parse(&bytes, path)
}

/// Parses FBX bytes; `path` names the file in errors and gives clip names their stem.
///
/// The skeleton is the largest tree of bones (FBX `LimbNode`s) with the nodes between them and
/// their top bone. Each take whose curves move a bone becomes a clip named `stem#take`, sampled
/// at the file's frame rate from the take's start to its end; its behaviour is the file stem
/// when the file has one such take, else the take's name in lower case. Takes without curves on
/// the bones are skipped with a warning (an error when no take has any).
///
/// # Errors
/// As [`read_file`].
pub fn parse(bytes: &[u8], path: &Path) -> Result<(Skeleton, Vec<Clip>), LoadError> {
    let scene = load(bytes, path, false)?;
    let bones = Bones::find(&scene, path)?;
    let fps = frame_rate(&scene, path)?;
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("fbx");
    let mut report = Report::default();
    let rest = bones.rest_pose(&mut report);
    let mut takes = Vec::new();
    let mut empty = Vec::new();
    for stack in scene.anim_stacks.iter() {
        if !bones.animated_by(stack) {
            empty.push(stack.element.name.to_string());
            continue;
        }
        takes.push(bones.sample(&scene, stack, fps, path, &mut report)?);
    }
    if takes.is_empty() {
        let which = if empty.is_empty() {
            "the file has no takes (animation stacks)".to_owned()
        } else {
            format!("no take moves a bone: {} has no animation curves on the skeleton", quoted(&empty))
        };
        return Err(fbx_error(path, which));
    }
    if !empty.is_empty() {
        tracing::warn!(file = %path.display(), "skipping take(s) without curves on the skeleton: {}", quoted(&empty));
    }
    report.warn(path, &bones.names);
    let skeleton_error = |source| LoadError::Skeleton { path: path.to_owned(), source };
    let joints = bones.joints(&rest);
    let first = Skeleton::new(joints.clone(), 0).map_err(skeleton_error)?;
    let root = motion_root(&first, &takes);
    let skeleton = if root == 0 { first } else { Skeleton::new(joints, root).map_err(skeleton_error)? };
    let single = takes.len() == 1;
    let clips = takes
        .into_iter()
        .map(|t| t.into_clip(&skeleton, stem, single))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|source| LoadError::Clip { path: path.to_owned(), source })?;
    Ok((skeleton, clips))
}

/// What an FBX file holds, as `bpmg info` prints it.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FbxSummary {
    /// `binary FBX 7700` or `ASCII FBX 7400`.
    pub format: String,
    /// The application that wrote it.
    pub creator: String,
    /// The file's length unit in metres (FBX `UnitScaleFactor` / 100).
    pub file_unit_m: f64,
    /// The file's up axis as it says (`+Y`; Mixamo's clips do not say), converted to +Y at load.
    pub file_up: String,
    /// Frames per second (FBX `TimeMode`).
    pub fps: f64,
    /// Bones of the skeleton read.
    pub bones: usize,
    /// Skinned meshes (a character to retarget onto has at least one).
    pub skinned_meshes: usize,
    /// The takes.
    pub takes: Vec<TakeSummary>,
}

/// One take of an [`FbxSummary`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TakeSummary {
    /// Its name (`mixamo.com`).
    pub name: String,
    /// Start and end, seconds.
    pub start_s: f64,
    /// End, seconds.
    pub end_s: f64,
    /// Frames sampled at the file's rate.
    pub frames: usize,
    /// Whether its curves move a bone (takes that do not are skipped).
    pub animates_skeleton: bool,
}

/// Reads what an FBX file holds without sampling its takes.
///
/// # Errors
/// As [`read_file`], but a file without takes is not an error here.
pub fn summary(path: &Path) -> Result<FbxSummary, LoadError> {
    let bytes = crate::io::read_bytes(path)?;
    let scene = load(&bytes, path, true)?;
    let bones = Bones::find(&scene, path)?;
    let fps = frame_rate(&scene, path)?;
    let meta = &scene.metadata;
    let settings = &scene.settings;
    let takes = scene
        .anim_stacks
        .iter()
        .map(|s| TakeSummary {
            name: s.element.name.to_string(),
            start_s: s.time_begin,
            end_s: s.time_end,
            frames: frame_count(s.time_begin, s.time_end, fps),
            animates_skeleton: bones.animated_by(s),
        })
        .collect();
    Ok(FbxSummary {
        format: format!("{} FBX {}", if meta.ascii { "ASCII" } else { "binary" }, meta.version),
        creator: meta.creator.to_string(),
        file_unit_m: settings.original_unit_meters,
        file_up: axis_name(settings.original_axis_up),
        fps,
        bones: bones.nodes.len(),
        skinned_meshes: scene.meshes.iter().filter(|m| !m.skin_deformers.is_empty()).count(),
        takes,
    })
}

/// A [`LoadError::Fbx`] for `path`.
fn fbx_error(path: &Path, message: impl Into<String>) -> LoadError {
    LoadError::Fbx { path: path.to_owned(), message: message.into() }
}

fn quoted(names: &[String]) -> String {
    names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
}

/// Loads a scene in the crate's axes (Y up, right-handed) and metres. `geometry` keeps the
/// meshes (characters); motion reading skips them.
fn load(bytes: &[u8], path: &Path, geometry: bool) -> Result<ufbx::SceneRoot, LoadError> {
    if bytes.is_empty() {
        return Err(fbx_error(path, "the file is empty"));
    }
    if !bytes.starts_with(BINARY_MAGIC) && !looks_like_ascii_fbx(bytes) {
        return Err(fbx_error(
            path,
            "not an FBX file: it starts neither with `Kaydara FBX Binary` nor with ASCII FBX text",
        ));
    }
    // Memory in proportion to the file: a small file that claims huge arrays is refused.
    let limit = bytes.len().saturating_mul(64).saturating_add(256 << 20);
    let allocator = || ufbx::AllocatorOpts { memory_limit: limit, ..Default::default() };
    let opts = ufbx::LoadOpts {
        temp_allocator: allocator(),
        result_allocator: allocator(),
        ignore_geometry: !geometry,
        ignore_embedded: true,
        load_external_files: false,
        file_format: ufbx::FileFormat::Fbx,
        no_format_from_content: true,
        no_format_from_extension: true,
        target_axes: ufbx::CoordinateAxes::right_handed_y_up(),
        target_unit_meters: 1.0,
        inherit_mode_handling: ufbx::InheritModeHandling::Compensate,
        ..Default::default()
    };
    ufbx::load_memory(bytes, opts).map_err(|e| {
        let info = e.info();
        let what =
            if info.is_empty() { e.description.to_string() } else { format!("{}: {info}", e.description) };
        fbx_error(path, format!("not a readable FBX file: {what}"))
    })
}

/// Whether `bytes` start like an ASCII FBX file: text whose first non-blank character opens a
/// `;` comment or an FBX node (`FBXHeaderExtension:`).
fn looks_like_ascii_fbx(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(4096)];
    let text = String::from_utf8_lossy(head);
    let text = text.trim_start_matches('\u{feff}').trim_start();
    text.starts_with(';') || text.starts_with("FBXHeaderExtension")
}

/// The file's frame rate, checked.
fn frame_rate(scene: &ufbx::Scene, path: &Path) -> Result<f64, LoadError> {
    let fps = scene.settings.frames_per_second;
    if fps.is_finite() && fps > 0.0 && fps <= 10_000.0 {
        Ok(fps)
    } else {
        Err(fbx_error(
            path,
            format!("the file's frame rate {fps} is not a positive number of frames per second"),
        ))
    }
}

/// Frames from `begin` to `end` (both included) at `fps`; at least one.
fn frame_count(begin: f64, end: f64, fps: f64) -> usize {
    let span = (end - begin) * fps;
    if span.is_finite() && span > 0.0 {
        (span.round() as usize).saturating_add(1).min(MAX_FRAMES + 1)
    } else {
        1
    }
}

fn axis_name(axis: ufbx::CoordinateAxis) -> String {
    use ufbx::CoordinateAxis as A;
    match axis {
        A::PositiveX => "+X",
        A::NegativeX => "-X",
        A::PositiveY => "+Y",
        A::NegativeY => "-Y",
        A::PositiveZ => "+Z",
        A::NegativeZ => "-Z",
        _ => "not stated (FBX's default, +Y)",
    }
    .to_owned()
}

pub(crate) fn affine(m: &ufbx::Matrix) -> DAffine3 {
    DAffine3 {
        matrix3: DMat3::from_cols(
            DVec3::new(m.m00, m.m10, m.m20),
            DVec3::new(m.m01, m.m11, m.m21),
            DVec3::new(m.m02, m.m12, m.m22),
        ),
        translation: DVec3::new(m.m03, m.m13, m.m23),
    }
}

fn transform_affine(t: &ufbx::Transform) -> DAffine3 {
    let r = DQuat::from_xyzw(t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w);
    let r = if r.length_squared() > 0.0 { r.normalize() } else { DQuat::IDENTITY };
    DAffine3::from_scale_rotation_translation(
        DVec3::new(t.scale.x, t.scale.y, t.scale.z),
        r,
        DVec3::new(t.translation.x, t.translation.y, t.translation.z),
    )
}

/// The bones at or below `node` (0 for a node out of the scene's list).
fn below(bones_below: &[usize], node: &ufbx::Node) -> usize {
    bones_below.get(node.element.typed_id as usize).copied().unwrap_or(0)
}

/// The skeleton's nodes in the scene.
struct Bones<'s> {
    /// Joint order: parents first.
    nodes: Vec<&'s ufbx::Node>,
    /// Per joint, its parent joint.
    parents: Vec<Option<usize>>,
    /// The nodes above the top joint, from the scene root down.
    above: Vec<&'s ufbx::Node>,
    /// Joint names, unique.
    names: Vec<String>,
    /// Element ids of the joints and the nodes above (whose curves move the skeleton).
    moving: HashSet<u32>,
    /// Whether every node keeps the normal inheritance of its parent's scale (so that world
    /// transforms are products of local ones).
    plain_inheritance: bool,
}

impl<'s> Bones<'s> {
    /// The largest tree of bones, with the non-bone nodes between a tree's top bone and its
    /// bones.
    fn find(scene: &'s ufbx::Scene, path: &Path) -> Result<Self, LoadError> {
        let is_bone = |n: &ufbx::Node| n.bone.is_some() || n.attrib_type == ufbx::ElementType::Bone;
        let count = scene.nodes.len();
        // Per node (by typed id): parent, whether it or a descendant is a bone, bones below.
        let mut parent = vec![None; count];
        for node in scene.nodes.iter() {
            let id = node.element.typed_id as usize;
            if id < count {
                parent[id] = node.parent.as_ref().map(|p| p.element.typed_id as usize).filter(|&p| p < count);
            }
        }
        let mut bones_below = vec![0usize; count];
        for node in scene.nodes.iter().filter(|n| is_bone(n)) {
            let mut at = Some(node.element.typed_id as usize);
            let mut steps = 0;
            while let Some(i) = at.filter(|&i| i < count) {
                bones_below[i] += 1;
                at = parent[i];
                steps += 1;
                if steps > crate::limits::MAX_DEPTH {
                    return Err(fbx_error(path, "the node hierarchy is nested too deep"));
                }
            }
        }
        // A top bone: a bone whose parent is not a bone.
        let top = scene
            .nodes
            .iter()
            .filter(|n| is_bone(n) && !n.parent.as_ref().is_some_and(|p| is_bone(p)))
            .max_by_key(|n| (below(&bones_below, n), std::cmp::Reverse(n.element.typed_id)))
            .ok_or_else(|| fbx_error(path, "the file has no skeleton: no node is a bone (FBX `LimbNode`)"))?;
        let mut nodes: Vec<&ufbx::Node> = Vec::new();
        let mut parents = Vec::new();
        let mut stack: Vec<(&ufbx::Node, Option<usize>)> = vec![(top, None)];
        while let Some((node, p)) = stack.pop() {
            if nodes.len() >= MAX_JOINTS {
                return Err(fbx_error(
                    path,
                    format!("the skeleton has more than the limit of {MAX_JOINTS} joints"),
                ));
            }
            let index = nodes.len();
            nodes.push(node);
            parents.push(p);
            // Children in reverse so that the first child comes out first (file order).
            for child in node.children.iter().rev() {
                if below(&bones_below, child) > 0 {
                    stack.push((child, Some(index)));
                }
            }
        }
        let mut above = Vec::new();
        let mut at = top.parent.as_ref();
        while let Some(p) = at {
            above.push(&**p);
            at = p.parent.as_ref();
        }
        above.reverse();
        let mut seen = HashSet::new();
        let names = nodes
            .iter()
            .enumerate()
            .map(|(i, n)| {
                let base = match n.element.name.trim() {
                    "" => format!("node{i}"),
                    name => name.to_owned(),
                };
                let mut name = base.clone();
                let mut k = 2;
                while !seen.insert(name.clone()) {
                    name = format!("{base}_{k}");
                    k += 1;
                }
                if name != base {
                    tracing::warn!(file = %path.display(), "two bones are called `{base}`; renamed one `{name}`");
                }
                name
            })
            .collect();
        let moving = nodes.iter().chain(&above).map(|n| n.element.element_id).collect();
        let plain_inheritance =
            nodes.iter().chain(&above).all(|n| n.inherit_mode == ufbx::InheritMode::Normal);
        Ok(Self { nodes, parents, above, names, moving, plain_inheritance })
    }

    /// Whether a take has keys on a transform of a joint or a node above.
    fn animated_by(&self, stack: &ufbx::AnimStack) -> bool {
        self.keys(stack) > 0
    }

    /// The keys of a take's curves on the transforms of the joints and the nodes above.
    fn keys(&self, stack: &ufbx::AnimStack) -> usize {
        stack
            .layers
            .iter()
            .flat_map(|layer| layer.anim_props.iter())
            .filter(|prop| {
                self.moving.contains(&prop.element.element_id)
                    && matches!(&*prop.prop_name, "Lcl Translation" | "Lcl Rotation" | "Lcl Scaling")
            })
            .flat_map(|prop| prop.anim_value.curves.iter().flatten())
            .map(|c| c.keyframes.len())
            .sum()
    }

    /// World transforms of the joints in the scene's own (unanimated) state.
    fn rest_pose(&self, report: &mut Report) -> Pose {
        let world: Vec<DAffine3> = self.nodes.iter().map(|n| affine(&n.node_to_world)).collect();
        Pose::from_world(&world, &self.parents, report)
    }

    /// Every frame of a take: the joints' world transforms evaluated by ufbx, turned into
    /// local rotations and translations.
    fn sample(
        &self,
        scene: &ufbx::Scene,
        stack: &ufbx::AnimStack,
        fps: f64,
        path: &Path,
        report: &mut Report,
    ) -> Result<Take, LoadError> {
        let frames = frame_count(stack.time_begin, stack.time_end, fps);
        let n = self.nodes.len();
        let keys = self.keys(stack);
        let budget = keys.saturating_mul(MAX_FBX_FRAMES_PER_KEY).max(MIN_GLTF_FRAME_BUDGET);
        if frames > budget {
            return Err(fbx_error(
                path,
                format!(
                    "take `{}` spans {frames} frames ({:.0} s) for {} keys on the skeleton: more than {MAX_FBX_FRAMES_PER_KEY} frames per key",
                    stack.element.name,
                    stack.time_end - stack.time_begin,
                    keys
                ),
            ));
        }
        if frames > MAX_FRAMES || frames.saturating_mul(n) > MAX_VALUES / 8 {
            return Err(fbx_error(
                path,
                format!(
                    "take `{}` runs {frames} frames of {n} joints, more than the reader's limits",
                    stack.element.name
                ),
            ));
        }
        let mut rotations = Vec::with_capacity(frames * n);
        let mut translations = Vec::with_capacity(frames * n);
        let mut world = vec![DAffine3::IDENTITY; n];
        for f in 0..frames {
            let time = stack.time_begin + f as f64 / fps;
            if self.plain_inheritance {
                self.world_at(&stack.anim, time, &mut world);
            } else {
                self.world_at_reference(scene, &stack.anim, time, &mut world, path)?;
            }
            let pose = Pose::from_world(&world, &self.parents, report);
            rotations.extend(pose.rotations);
            translations.extend(pose.translations);
        }
        Ok(Take { name: stack.element.name.to_string(), frames, joints: n, rotations, translations, fps })
    }

    /// World transforms at `time` as products of the nodes' local transforms (ufbx evaluates
    /// each node's curves with its pre- and post-rotation, pivots and offsets).
    fn world_at(&self, anim: &ufbx::Anim, time: f64, world: &mut [DAffine3]) {
        let above = self
            .above
            .iter()
            .fold(DAffine3::IDENTITY, |m, n| m * transform_affine(&n.evaluate_transform(anim, time)));
        for (j, node) in self.nodes.iter().enumerate() {
            let local = transform_affine(&node.evaluate_transform(anim, time));
            world[j] = self.parents[j].map_or(above, |p| world[p]) * local;
        }
    }

    /// The reference for [`world_at`](Self::world_at): ufbx evaluates the whole scene at `time`
    /// (every inheritance mode honoured) and the joints' world matrices are read off it. Slow
    /// (a scene copy per frame); used for files whose nodes do not inherit scale plainly, and
    /// by the tests.
    fn world_at_reference(
        &self,
        scene: &ufbx::Scene,
        anim: &ufbx::Anim,
        time: f64,
        world: &mut [DAffine3],
        path: &Path,
    ) -> Result<(), LoadError> {
        let evaluated = ufbx::evaluate_scene(scene, anim, time, ufbx::EvaluateOpts::default())
            .map_err(|e| fbx_error(path, format!("evaluating the scene at {time} s: {}", e.description)))?;
        for (j, node) in self.nodes.iter().enumerate() {
            let id = node.element.typed_id as usize;
            let m = evaluated.nodes.get(id).map(|n| affine(&n.node_to_world));
            world[j] = m.ok_or_else(|| fbx_error(path, "the evaluated scene lost a node"))?;
        }
        Ok(())
    }

    /// The skeleton's joints: rest translations and rotations from `rest`.
    fn joints(&self, rest: &Pose) -> Vec<Joint> {
        (0..self.nodes.len())
            .map(|j| Joint {
                rest_rotation: rest.rotations[j],
                ..Joint::new(self.names[j].clone(), self.parents[j], rest.translations[j])
            })
            .collect()
    }
}

/// Warnings gathered over a file's frames, given once.
#[derive(Default)]
struct Report {
    /// The first joint with a non-uniform scale, and the ratio of its axes' scales.
    non_uniform: Option<(usize, f64)>,
    /// The first joint whose world transform mirrors.
    mirrored: Option<usize>,
}

impl Report {
    fn warn(&self, path: &Path, names: &[String]) {
        if let Some((j, ratio)) = self.non_uniform {
            tracing::warn!(
                file = %path.display(),
                "bone `{}` (and maybe others) is scaled non-uniformly (axes differ by ×{ratio:.3}): the skeleton has no place for it, lengths follow the mean scale",
                names[j]
            );
        }
        if let Some(j) = self.mirrored {
            tracing::warn!(
                file = %path.display(),
                "bone `{}` (and maybe others) is mirrored by a negative scale: its rotation is read without the mirror",
                names[j]
            );
        }
    }
}

/// One pose in the skeleton model: local rotations, and local translations in world units.
struct Pose {
    rotations: Vec<Quat>,
    translations: Vec<Vec3>,
}

impl Pose {
    /// Local rotations and translations that put each joint at its world position with its
    /// world rotation (scale taken out of the rotations and into the lengths).
    fn from_world(world: &[DAffine3], parents: &[Option<usize>], report: &mut Report) -> Self {
        let rot: Vec<DQuat> = world
            .iter()
            .enumerate()
            .map(|(j, m)| {
                let cols = [m.matrix3.x_axis, m.matrix3.y_axis, m.matrix3.z_axis];
                let lengths = cols.map(DVec3::length);
                let (lo, hi) =
                    lengths.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &l| (lo.min(l), hi.max(l)));
                if !(lo > 1e-12 && lo.is_finite() && hi.is_finite()) {
                    return DQuat::IDENTITY;
                }
                if hi / lo > 1.001 && report.non_uniform.is_none() {
                    report.non_uniform = Some((j, hi / lo));
                }
                let mut axes = [cols[0] / lengths[0], cols[1] / lengths[1], cols[2] / lengths[2]];
                if axes[0].cross(axes[1]).dot(axes[2]) < 0.0 {
                    report.mirrored.get_or_insert(j);
                    axes[2] = -axes[2];
                }
                let q = DQuat::from_mat3(&DMat3::from_cols(axes[0], axes[1], axes[2]));
                if q.is_finite() && q.length_squared() > 0.0 { q.normalize() } else { DQuat::IDENTITY }
            })
            .collect();
        let mut rotations = Vec::with_capacity(world.len());
        let mut translations = Vec::with_capacity(world.len());
        for (j, m) in world.iter().enumerate() {
            let (q, t) = match parents[j] {
                None => (rot[j], m.translation),
                Some(p) => {
                    let inv = rot[p].conjugate();
                    (inv * rot[j], inv * (m.translation - world[p].translation))
                }
            };
            let t = t.as_vec3();
            rotations.push(q.as_quat().normalize());
            translations.push(if t.is_finite() { t } else { Vec3::ZERO });
        }
        Self { rotations, translations }
    }
}

/// One take, sampled.
struct Take {
    name: String,
    frames: usize,
    joints: usize,
    fps: f64,
    /// Frame-major local rotations.
    rotations: Vec<Quat>,
    /// Frame-major local translations.
    translations: Vec<Vec3>,
}

impl Take {
    fn translation(&self, frame: usize, joint: usize) -> Vec3 {
        self.translations[frame * self.joints + joint]
    }

    fn into_clip(
        self,
        skeleton: &Skeleton,
        stem: &str,
        single: bool,
    ) -> Result<Clip, crate::error::ClipError> {
        let name = format!("{stem}#{}", self.name);
        let behaviour = if single || self.name.trim().is_empty() {
            stem.to_owned()
        } else {
            self.name.trim().to_lowercase()
        };
        let root = skeleton.root();
        let eps = 1e-5 * skeleton.rest_height();
        let root_translation = (0..self.frames).map(|f| self.translation(f, root)).collect();
        let tracks = (0..self.joints)
            .filter(|&j| j != root)
            .filter_map(|j| {
                let offset = skeleton.joint(j).offset;
                let values: Vec<Vec3> = (0..self.frames).map(|f| self.translation(f, j)).collect();
                values
                    .iter()
                    .any(|v| (*v - offset).length() > eps)
                    .then_some(TranslationTrack { joint: j, values })
            })
            .collect();
        Clip::new(name, behaviour, self.fps as f32, self.joints, root_translation, self.rotations, tracks)
    }
}

/// Joint 0, unless it never moves in any take while a joint below it is translated: then the
/// topmost such joint (the BVH and glTF readers' rule for a static root above moving hips).
fn motion_root(skeleton: &Skeleton, takes: &[Take]) -> usize {
    let eps = 1e-5 * skeleton.rest_height();
    let varies = |t: &Take, j: usize| {
        let first = t.translation(0, j);
        (1..t.frames).any(|f| (t.translation(f, j) - first).length() > eps)
    };
    let turns = |t: &Take| {
        let first = t.rotations[0];
        (1..t.frames).any(|f| t.rotations[f * t.joints].dot(first).abs() < 1.0 - 1e-9)
    };
    if takes.iter().any(|t| varies(t, 0) || turns(t)) {
        return 0;
    }
    let mut depth = vec![0usize; skeleton.len()];
    for j in 1..skeleton.len() {
        depth[j] = skeleton.parent(j).map_or(0, |p| depth[p] + 1);
    }
    (1..skeleton.len())
        .filter(|&j| takes.iter().any(|t| varies(t, j)))
        .min_by_key(|&j| (depth[j], j))
        .unwrap_or(0)
}

#[cfg(test)]
mod tests;
