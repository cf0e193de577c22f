//! The glTF reader: the first skin's joints become a [`Skeleton`], each animation a [`Clip`].

use std::collections::HashSet;
use std::path::Path;

use glam::{Mat4, Quat, Vec3};
use gltf::json;
use json::accessor::{ComponentType, Type};
use json::animation::{Interpolation, Property};
use json::validation::Checked;

use super::{SAMPLE_FPS, accessor, gltf_error};
use crate::clip::{Clip, TranslationTrack, slerp_short};
use crate::error::LoadError;
use crate::limits::{
    MAX_DEPTH, MAX_FRAMES, MAX_GLTF_FRAMES_PER_KEY, MAX_JOINTS, MAX_VALUES, MIN_GLTF_FRAME_BUDGET,
};
use crate::skeleton::{Joint, Skeleton};

pub(super) fn parse(
    bytes: &[u8],
    path: &Path,
    base_dir: Option<&Path>,
) -> Result<(Skeleton, Vec<Clip>), LoadError> {
    let (json_bytes, blob) =
        if accessor::is_glb(bytes) { accessor::split_glb(bytes, path)? } else { (bytes, None) };
    if accessor::is_glb(json_bytes) {
        // `gltf::Gltf::from_slice` would take this for a GLB header again.
        return Err(gltf_error(path, "the JSON chunk starts with `glTF`, not JSON"));
    }
    let invalid = |e: gltf::Error| gltf_error(path, format!("invalid glTF: {e}"));
    let unchecked = gltf::Gltf::from_slice_without_validation(json_bytes).map_err(invalid)?;
    guard_validation(unchecked.document.as_json(), path)?;
    let document = gltf::Document::from_json(unchecked.document.into_json()).map_err(invalid)?;
    let root = document.as_json();
    let mut nodes = skeleton_nodes(root, path)?;
    let buffers = accessor::load_buffers(root, blob, base_dir, path)?;
    super::tips::add_leaf_end_sites(root, &buffers, &nodes.joint_of_node, &mut nodes.joints, path);
    let mut animations = Vec::with_capacity(root.animations.len());
    let mut ignored = Ignored::default();
    for (index, animation) in root.animations.iter().enumerate() {
        if let Some(sampled) = read_animation(root, &buffers, &nodes, index, animation, path, &mut ignored)? {
            animations.push(sampled);
        }
    }
    // One line per file: Blender writes a scale channel for every bone of every action.
    if ignored.scale + ignored.weights > 0 {
        tracing::warn!(
            file = %path.display(),
            "ignoring {} animation channel(s) the skeleton model has no place for: {} scale, {} morph-target weights",
            ignored.scale + ignored.weights,
            ignored.scale,
            ignored.weights
        );
    }
    let skeleton_error = |source| LoadError::Skeleton { path: path.to_owned(), source };
    let first = Skeleton::new(nodes.joints.clone(), 0).map_err(skeleton_error)?;
    let motion_root = choose_motion_root(&first, &animations);
    let skeleton = if motion_root == 0 {
        first
    } else {
        Skeleton::new(nodes.joints, motion_root).map_err(skeleton_error)?
    };
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("gltf");
    let clips = animations
        .into_iter()
        .map(|a| a.into_clip(&skeleton, stem))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|source| LoadError::Clip { path: path.to_owned(), source })?;
    Ok((skeleton, clips))
}

/// Rejects what would make the `gltf` crate's own validation panic: it indexes the accessor of
/// a primitive's POSITION before checking that the accessor exists.
pub(super) fn guard_validation(root: &json::Root, path: &Path) -> Result<(), LoadError> {
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            for accessor in primitive.attributes.values() {
                if accessor.value() >= root.accessors.len() {
                    return Err(gltf_error(
                        path,
                        format!(
                            "mesh {m} primitive {p} names accessor {}, which does not exist",
                            accessor.value()
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// The skeleton's joints and where each glTF node landed.
struct Nodes {
    joints: Vec<Joint>,
    /// Joint index of every node of the file, `None` for nodes outside the skeleton.
    joint_of_node: Vec<Option<usize>>,
}

pub(super) fn node_label(root: &json::Root, index: usize) -> String {
    match root.nodes.get(index).and_then(|n| n.name.as_deref()) {
        Some(name) => format!("node {index} (`{name}`)"),
        None => format!("node {index}"),
    }
}

/// Collects the first skin's joints, plus the nodes between them and their lowest common
/// ancestor, in depth-first order (parents first).
fn skeleton_nodes(root: &json::Root, path: &Path) -> Result<Nodes, LoadError> {
    let err = |m: String| gltf_error(path, m);
    let skin = root.skins.first().ok_or_else(|| {
        err("the file has no skin, so it has no skeleton (glTF joints are the nodes of a skin)".into())
    })?;
    if root.skins.len() > 1 {
        tracing::info!(file = %path.display(), skins = root.skins.len(), "reading the first skin only");
    }
    let parent = node_parents(root, path)?;
    if skin.joints.is_empty() {
        return Err(err("the skin has no joints".into()));
    }
    if skin.joints.len() > MAX_JOINTS {
        return Err(err(format!(
            "the skin has {} joints, more than the limit of {MAX_JOINTS}",
            skin.joints.len()
        )));
    }
    let chains = ancestor_chains(root, skin, &parent, path)?;
    let (top, order) = skeleton_order(root, &chains, path)?;
    let mut joint_of_node = vec![None; root.nodes.len()];
    let mut names = HashSet::new();
    let mut joints = Vec::with_capacity(order.len());
    for (index, &node) in order.iter().enumerate() {
        joint_of_node[node] = Some(index);
        let (offset, rest_rotation) = rest_transform(root, node, path)?;
        let name = joint_name(root, node, &mut names, path);
        let parent_joint = if node == top { None } else { parent[node].and_then(|p| joint_of_node[p]) };
        joints.push(Joint { rest_rotation, ..Joint::new(name, parent_joint, offset) });
    }
    Ok(Nodes { joints, joint_of_node })
}

/// The parent of every node, checking that children exist and have one parent each.
pub(super) fn node_parents(root: &json::Root, path: &Path) -> Result<Vec<Option<usize>>, LoadError> {
    let n = root.nodes.len();
    let mut parent: Vec<Option<usize>> = vec![None; n];
    for (i, node) in root.nodes.iter().enumerate() {
        for child in node.children.iter().flatten() {
            let c = child.value();
            if c >= n {
                let m = format!("{} has child {c}, which does not exist", node_label(root, i));
                return Err(gltf_error(path, m));
            }
            if c == i || parent[c].is_some() {
                return Err(gltf_error(path, format!("{} has more than one parent", node_label(root, c))));
            }
            parent[c] = Some(i);
        }
    }
    Ok(parent)
}

/// Each joint's ancestors from the top down, ending with the joint itself; checks that the
/// joints exist, are listed once, and are nested at most [`MAX_DEPTH`] deep.
pub(super) fn ancestor_chains(
    root: &json::Root,
    skin: &json::Skin,
    parent: &[Option<usize>],
    path: &Path,
) -> Result<Vec<Vec<usize>>, LoadError> {
    let err = |m: String| gltf_error(path, m);
    let mut seen = HashSet::new();
    let mut chains = Vec::with_capacity(skin.joints.len());
    for joint in &skin.joints {
        let j = joint.value();
        if j >= parent.len() {
            return Err(err(format!("the skin names node {j}, which does not exist")));
        }
        if !seen.insert(j) {
            return Err(err(format!("the skin lists {} twice", node_label(root, j))));
        }
        let mut chain = vec![j];
        let mut at = j;
        while let Some(p) = parent[at] {
            // Also stops a cycle of parents, which would otherwise loop for ever.
            if chain.len() > MAX_DEPTH {
                return Err(err(format!(
                    "{} is nested more than {MAX_DEPTH} levels deep (or its parents form a cycle)",
                    node_label(root, j)
                )));
            }
            chain.push(p);
            at = p;
        }
        chain.reverse();
        chains.push(chain);
    }
    Ok(chains)
}

/// The skeleton's nodes: the lowest common ancestor of the joints (`top`, returned first) and
/// every node on a chain below it, depth-first (parents first). `chains` is not empty.
pub(super) fn skeleton_order(
    root: &json::Root,
    chains: &[Vec<usize>],
    path: &Path,
) -> Result<(usize, Vec<usize>), LoadError> {
    let mut common = chains[0].clone();
    for chain in &chains[1..] {
        let shared = common.iter().zip(chain).take_while(|(a, b)| a == b).count();
        common.truncate(shared);
    }
    let Some(&top) = common.last() else {
        let m = "the skin's joints lie in separate node trees with no common ancestor";
        return Err(gltf_error(path, m));
    };
    let mut included = vec![false; root.nodes.len()];
    for chain in chains {
        for &node in &chain[common.len() - 1..] {
            included[node] = true;
        }
    }
    // Depth-first from the common ancestor; an explicit stack because the nesting depth comes
    // from the file.
    let mut order = Vec::new();
    let mut stack = vec![top];
    while let Some(node) = stack.pop() {
        order.push(node);
        if let Some(children) = &root.nodes[node].children {
            stack.extend(children.iter().rev().map(|c| c.value()).filter(|&c| included[c]));
        }
    }
    if order.len() > MAX_JOINTS {
        return Err(gltf_error(
            path,
            format!("the skeleton has {} joints, more than the limit of {MAX_JOINTS}", order.len()),
        ));
    }
    Ok((top, order))
}

/// The joint name of `node`: its own (trimmed) or `node<index>`, with `_2`, `_3`, … added when
/// an earlier joint (in `names`, which it joins) has it already.
fn joint_name(root: &json::Root, node: usize, names: &mut HashSet<String>, path: &Path) -> String {
    let base = match root.nodes[node].name.as_deref().map(str::trim) {
        Some(name) if !name.is_empty() => name.to_owned(),
        _ => format!("node{node}"),
    };
    let mut name = base.clone();
    let mut k = 2;
    while names.contains(&name) {
        name = format!("{base}_{k}");
        k += 1;
    }
    if name != base {
        tracing::warn!(file = %path.display(), node, "two joints are called `{base}`; renamed one `{name}`");
    }
    names.insert(name.clone());
    name
}

/// A node's local translation, rotation and scale as the file states them (its `matrix`
/// decomposed, else its TRS), unchecked but for a usable matrix.
pub(super) fn node_trs(
    root: &json::Root,
    index: usize,
    path: &Path,
) -> Result<(Vec3, Quat, Vec3), LoadError> {
    let node = &root.nodes[index];
    Ok(match node.matrix {
        Some(m) => {
            let m = Mat4::from_cols_array(&m);
            if !m.is_finite() || m.determinant().abs() < 1e-12 {
                let label = node_label(root, index);
                return Err(gltf_error(path, format!("{label} has a singular or non-finite matrix")));
            }
            let (s, r, t) = m.to_scale_rotation_translation();
            (t, r, s)
        }
        None => (
            node.translation.map_or(Vec3::ZERO, Vec3::from),
            node.rotation.map_or(Quat::IDENTITY, |q| Quat::from_array(q.0)),
            node.scale.map_or(Vec3::ONE, Vec3::from),
        ),
    })
}

/// A node's rest translation and rotation. Scale is not part of the skeleton model, so a
/// non-unit scale is dropped with a warning.
fn rest_transform(root: &json::Root, index: usize, path: &Path) -> Result<(Vec3, Quat), LoadError> {
    let label = node_label(root, index);
    let (translation, rotation, scale) = node_trs(root, index, path)?;
    let len = rotation.length();
    if !(translation.is_finite() && len.is_finite() && len > 1e-6) {
        return Err(gltf_error(path, format!("{label} has a non-finite translation or a zero rotation")));
    }
    // Written so that a NaN scale warns too.
    if (scale - Vec3::ONE).abs().max_element().is_nan() || (scale - Vec3::ONE).abs().max_element() > 1e-4 {
        tracing::warn!(file = %path.display(), node = %label, ?scale, "ignoring the non-unit scale of a joint node");
    }
    Ok((translation, rotation / len))
}

/// One animation sampled at [`SAMPLE_FPS`] on the skeleton's joints.
struct Sampled {
    index: usize,
    name: Option<String>,
    frames: usize,
    joints: usize,
    /// Frame-major, rest rotation where no channel animates the joint.
    rotations: Vec<Quat>,
    /// Per joint, one translation per frame where a channel animates it.
    translations: Vec<Option<Vec<Vec3>>>,
}

/// One rotation or translation channel on a skeleton joint.
struct Channel {
    joint: usize,
    rotation: bool,
    step: bool,
    times: Vec<f32>,
    /// 4 (rotation) or 3 (translation) values per key.
    values: Vec<f32>,
}

/// Animation channels of a file that were skipped, counted for one warning per file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct Ignored {
    /// Scale channels.
    pub(super) scale: usize,
    /// Morph-target weight channels.
    pub(super) weights: usize,
}

/// Reads channel `c` of an animation: the time of its last key and its key count (every
/// channel counts towards the clip's length and sampling budget), and the channel itself unless
/// it is one the skeleton does not take (scale, morph weights, a node outside the skeleton).
#[allow(clippy::too_many_arguments)]
fn read_channel(
    root: &json::Root,
    buffers: &[Vec<u8>],
    nodes: &Nodes,
    animation: &json::Animation,
    (c, channel): (usize, &json::animation::Channel),
    label: &str,
    path: &Path,
    ignored: &mut Ignored,
) -> Result<((f32, usize), Option<Channel>), LoadError> {
    let err = |m: String| gltf_error(path, format!("{label}: {m}"));
    let s = channel.sampler.value();
    let sampler =
        animation.samplers.get(s).ok_or_else(|| err(format!("channel {c} names missing sampler {s}")))?;
    let (Checked::Valid(interpolation), Checked::Valid(property)) =
        (sampler.interpolation, channel.target.path)
    else {
        return Err(err(format!("channel {c} has an unknown interpolation or target path")));
    };
    let times = read_times(root, buffers, sampler, c, &err)?;
    let span = (times[times.len() - 1], times.len());
    let node = channel.target.node.value();
    let rotation = match property {
        Property::Rotation => true,
        Property::Translation => false,
        Property::Scale => {
            ignored.scale += 1;
            return Ok((span, None));
        }
        Property::MorphTargetWeights => {
            ignored.weights += 1;
            return Ok((span, None));
        }
    };
    let Some(joint) = nodes.joint_of_node.get(node).copied().flatten() else {
        tracing::debug!(file = %path.display(), animation = %label, channel = c, node, "channel on a node outside the skeleton");
        return Ok((span, None));
    };
    let step = match interpolation {
        Interpolation::Linear => false,
        Interpolation::Step => true,
        Interpolation::CubicSpline => {
            return Err(err(format!(
                "channel {c} uses CUBICSPLINE interpolation, which is not supported (export with LINEAR or STEP)"
            )));
        }
    };
    let values = read_values(root, buffers, sampler, rotation, times.len(), c, &err)?;
    Ok((span, Some(Channel { joint, rotation, step, times, values })))
}

/// The key times of a sampler: at least one, finite and increasing.
fn read_times(
    root: &json::Root,
    buffers: &[Vec<u8>],
    sampler: &json::animation::Sampler,
    c: usize,
    err: &dyn Fn(String) -> LoadError,
) -> Result<Vec<f32>, LoadError> {
    let (times, _) =
        accessor::read_f32(root, buffers, sampler.input.value(), &[Type::Scalar], &[ComponentType::F32])
            .map_err(|m| err(format!("channel {c} input: {m}")))?;
    if times.is_empty() {
        return Err(err(format!("channel {c} has no keys")));
    }
    if times.iter().any(|t| !t.is_finite()) || times.windows(2).any(|w| w[1] < w[0]) {
        return Err(err(format!("channel {c}: key times are not finite and increasing")));
    }
    Ok(times)
}

/// The key values of a sampler, one per key: rotations (quaternions, float or normalised
/// integers) or translations, finite, no zero-length rotation.
fn read_values(
    root: &json::Root,
    buffers: &[Vec<u8>],
    sampler: &json::animation::Sampler,
    rotation: bool,
    keys: usize,
    c: usize,
    err: &dyn Fn(String) -> LoadError,
) -> Result<Vec<f32>, LoadError> {
    let (ty, comps): (Type, &[ComponentType]) = if rotation {
        (
            Type::Vec4,
            &[
                ComponentType::F32,
                ComponentType::I8,
                ComponentType::U8,
                ComponentType::I16,
                ComponentType::U16,
            ],
        )
    } else {
        (Type::Vec3, &[ComponentType::F32])
    };
    let (values, n) = accessor::read_f32(root, buffers, sampler.output.value(), &[ty], comps)
        .map_err(|m| err(format!("channel {c} output: {m}")))?;
    if values.len() != keys * n {
        return Err(err(format!(
            "channel {c} has {} key times but {} output values",
            keys,
            values.len() / n
        )));
    }
    if values.iter().any(|v| !v.is_finite())
        || (rotation && values.chunks_exact(4).any(|q| Quat::from_slice(q).length() < 1e-6))
    {
        return Err(err(format!("channel {c} has a non-finite value or a zero-length rotation")));
    }
    Ok(values)
}

fn read_animation(
    root: &json::Root,
    buffers: &[Vec<u8>],
    nodes: &Nodes,
    index: usize,
    animation: &json::Animation,
    path: &Path,
    ignored: &mut Ignored,
) -> Result<Option<Sampled>, LoadError> {
    let label = match &animation.name {
        Some(name) => format!("animation {index} (`{name}`)"),
        None => format!("animation {index}"),
    };
    let err = |m: String| gltf_error(path, format!("{label}: {m}"));
    let mut channels: Vec<Channel> = Vec::with_capacity(animation.channels.len());
    let mut end_s = 0.0f32;
    let mut max_keys = 0usize;
    for (c, channel) in animation.channels.iter().enumerate() {
        let ((last, keys), read) =
            read_channel(root, buffers, nodes, animation, (c, channel), &label, path, ignored)?;
        end_s = end_s.max(last);
        max_keys = max_keys.max(keys);
        let Some(channel) = read else { continue };
        if channels.iter().any(|k| k.joint == channel.joint && k.rotation == channel.rotation) {
            tracing::warn!(file = %path.display(), animation = %label, channel = c, "a second channel for the same joint and path replaces the first");
            channels.retain(|k| !(k.joint == channel.joint && k.rotation == channel.rotation));
        }
        channels.push(channel);
    }
    if channels.is_empty() {
        tracing::warn!(file = %path.display(), animation = %label, "no rotation or translation channel on the skeleton; skipped");
        return Ok(None);
    }
    let joints = nodes.joints.len();
    let frames_f = f64::from(end_s) * f64::from(SAMPLE_FPS);
    // A small tolerance so that a last key at exactly k / fps gives frame k.
    let frames =
        if frames_f < (MAX_FRAMES - 1) as f64 { (frames_f + 1e-3).floor() as usize + 1 } else { usize::MAX };
    if frames > MAX_FRAMES || frames.saturating_mul(joints).saturating_mul(4) > MAX_VALUES {
        return Err(err(format!("lasts {end_s} s, more frames than the limit")));
    }
    // Samples are bounded by what the file holds, so that a few keys hours apart cannot expand
    // a tiny file into gigabytes (found while fuzzing).
    let budget = max_keys.saturating_mul(MAX_GLTF_FRAMES_PER_KEY).max(MIN_GLTF_FRAME_BUDGET);
    if frames > budget {
        return Err(err(format!(
            "lasts {end_s} s with at most {max_keys} keys per channel: sampling it at {SAMPLE_FPS} fps needs {frames} frames, more than the limit of {budget} ({MAX_GLTF_FRAMES_PER_KEY} per key)"
        )));
    }
    let (rotations, translations) = sample_channels(nodes, &channels, frames);
    Ok(Some(Sampled { index, name: animation.name.clone(), frames, joints, rotations, translations }))
}

/// Samples `channels` at [`SAMPLE_FPS`] for `frames` frames: every joint's rotation per frame
/// (the rest rotation where no channel drives it) and, per joint, its translations if a channel
/// drives them.
#[allow(clippy::type_complexity)]
fn sample_channels(
    nodes: &Nodes,
    channels: &[Channel],
    frames: usize,
) -> (Vec<Quat>, Vec<Option<Vec<Vec3>>>) {
    let joints = nodes.joints.len();
    let mut rotations = Vec::with_capacity(frames * joints);
    for _ in 0..frames {
        rotations.extend(nodes.joints.iter().map(|j| j.rest_rotation));
    }
    let mut translations = vec![None; joints];
    for channel in channels {
        if channel.rotation {
            for f in 0..frames {
                rotations[f * joints + channel.joint] = channel.rotation_at(f as f32 / SAMPLE_FPS);
            }
        } else {
            translations[channel.joint] =
                Some((0..frames).map(|f| channel.translation_at(f as f32 / SAMPLE_FPS)).collect());
        }
    }
    (rotations, translations)
}

impl Channel {
    /// The keys around `time_s` and the blend weight between them (0 for STEP), clamped to the
    /// first and last key as glTF specifies.
    fn bracket(&self, time_s: f32) -> (usize, usize, f32) {
        let last = self.times.len() - 1;
        let k1 = self.times.partition_point(|&t| t <= time_s);
        if k1 == 0 {
            return (0, 0, 0.0);
        }
        if k1 > last {
            return (last, last, 0.0);
        }
        let (t0, t1) = (self.times[k1 - 1], self.times[k1]);
        let alpha = if self.step || t1 <= t0 { 0.0 } else { (time_s - t0) / (t1 - t0) };
        (k1 - 1, k1, alpha)
    }

    fn rotation_at(&self, time_s: f32) -> Quat {
        let (k0, k1, alpha) = self.bracket(time_s);
        let key = |k: usize| Quat::from_slice(&self.values[4 * k..4 * k + 4]).normalize();
        slerp_short(key(k0), key(k1), alpha)
    }

    fn translation_at(&self, time_s: f32) -> Vec3 {
        let (k0, k1, alpha) = self.bracket(time_s);
        let key = |k: usize| Vec3::from_slice(&self.values[3 * k..3 * k + 3]);
        key(k0).lerp(key(k1), alpha)
    }
}

impl Sampled {
    fn rotation(&self, frame: usize, joint: usize) -> Quat {
        self.rotations[frame * self.joints + joint]
    }

    fn translation_varies(&self, joint: usize, eps: f32) -> bool {
        self.translations[joint].as_ref().is_some_and(|v| v.iter().any(|p| (*p - v[0]).length() > eps))
    }

    fn rotation_varies(&self, joint: usize) -> bool {
        let first = self.rotation(0, joint);
        (1..self.frames).any(|f| self.rotation(f, joint).dot(first).abs() < 1.0 - 1e-6)
    }

    fn into_clip(self, skeleton: &Skeleton, stem: &str) -> Result<Clip, crate::error::ClipError> {
        let (name, behaviour) = match &self.name {
            Some(n) if !n.trim().is_empty() => (format!("{stem}#{n}"), n.trim().to_lowercase()),
            _ => (format!("{stem}#{}", self.index), stem.to_owned()),
        };
        let root = skeleton.root();
        let eps = 1e-6 * skeleton.rest_height();
        let Sampled { frames, joints, rotations, mut translations, .. } = self;
        let root_translation =
            translations[root].take().unwrap_or_else(|| vec![skeleton.joint(root).offset; frames]);
        // Tracks are kept only where they leave the rest offset, as the BVH reader does.
        let tracks = translations
            .into_iter()
            .enumerate()
            .filter_map(|(joint, values)| {
                let values = values?;
                let offset = skeleton.joint(joint).offset;
                values
                    .iter()
                    .any(|v| (*v - offset).length() > eps)
                    .then_some(TranslationTrack { joint, values })
            })
            .collect();
        Clip::new(name, behaviour, SAMPLE_FPS, joints, root_translation, rotations, tracks)
    }
}

/// Joint 0, unless it never moves in any animation while a joint below it is translated: then
/// the topmost such joint (the rule of the BVH reader for a static `ROOT` above a moving
/// `Hips`).
fn choose_motion_root(skeleton: &Skeleton, animations: &[Sampled]) -> usize {
    let eps = 1e-5 * skeleton.rest_height();
    if animations.iter().any(|a| a.translation_varies(0, eps) || a.rotation_varies(0)) {
        return 0;
    }
    let mut depth = vec![0usize; skeleton.len()];
    for j in 1..skeleton.len() {
        depth[j] = skeleton.parent(j).map_or(0, |p| depth[p] + 1);
    }
    (1..skeleton.len())
        .filter(|&j| animations.iter().any(|a| a.translation_varies(j, eps)))
        .min_by_key(|&j| (depth[j], j))
        .unwrap_or(0)
}
