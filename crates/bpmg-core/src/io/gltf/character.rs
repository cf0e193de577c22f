//! Skinned characters: the skeleton, meshes and skin of a glTF to retarget onto and draw, and
//! the same file written back with new animation on its joints.

use std::path::{Path, PathBuf};

use glam::{Affine3A, Mat4, Quat, Vec3};
use gltf::json;
use json::accessor::{ComponentType, Type};
use serde_json::{Value, json};

use super::write::{Bin, assemble_glb};
use super::{accessor, gltf_error, read};
use crate::error::LoadError;
use crate::limits::MAX_VALUES;
use crate::retarget::{TargetJoint, TargetSkeleton};

/// A skinned character read from a glTF file.
#[derive(Clone, Debug)]
pub struct SkinnedCharacter {
    /// The file it came from.
    pub path: PathBuf,
    /// Its first skin's skeleton (world space = the file's scene space).
    pub skeleton: TargetSkeleton,
    /// The meshes skinned by that skin.
    pub meshes: Vec<SkinnedMesh>,
}

/// One skinned triangle mesh (one glTF primitive), its joint indices into
/// [`TargetSkeleton::skin_joints`].
#[derive(Clone, Debug, PartialEq)]
pub struct SkinnedMesh {
    /// Mesh name and primitive index (`Beta_Surface/0`).
    pub name: String,
    /// Bind-pose positions (the skin's bind space).
    pub positions: Vec<Vec3>,
    /// Normals, one per position (computed from the triangles when the file has none).
    pub normals: Vec<Vec3>,
    /// Up to four skin joints per vertex.
    pub joints: Vec<[u16; 4]>,
    /// Their weights, summing to 1.
    pub weights: Vec<[f32; 4]>,
    /// Triangle list.
    pub indices: Vec<u32>,
    /// The material's base colour (linear RGBA).
    pub color: [f32; 4],
}

/// Reads the first skin of a `.glb` or `.gltf` file as a character to retarget onto.
///
/// The skeleton holds the skin's joints and the nodes between them and their lowest common
/// ancestor, with full transforms (scale included); the nodes above fold into
/// [`TargetSkeleton::base`]. The bind pose is the nodes' rest transforms, checked against the
/// inverse bind matrices: where they disagree, the inverse bind matrices win (with a warning).
///
/// # Errors
/// [`LoadError::Gltf`] naming the file: no skin, no meshes skinned by it, malformed accessors,
/// joint indices past the skin.
pub fn read_character(path: &Path) -> Result<SkinnedCharacter, LoadError> {
    let bytes = crate::io::read_bytes(path)?;
    let base = path.parent().map(|p| if p.as_os_str().is_empty() { Path::new(".") } else { p });
    parse_character(&bytes, path, base)
}

/// [`read_character`] on bytes; `base_dir` resolves external buffers (`None` refuses them).
///
/// # Errors
/// As [`read_character`].
pub fn parse_character(
    bytes: &[u8],
    path: &Path,
    base_dir: Option<&Path>,
) -> Result<SkinnedCharacter, LoadError> {
    let (root, buffers) = document(bytes, path, base_dir)?;
    let skeleton = skeleton(&root, &buffers, path)?;
    let meshes = meshes(&root, &buffers, &skeleton, path)?;
    Ok(SkinnedCharacter { path: path.to_owned(), skeleton, meshes })
}

fn document(
    bytes: &[u8],
    path: &Path,
    base_dir: Option<&Path>,
) -> Result<(json::Root, Vec<Vec<u8>>), LoadError> {
    let (json_bytes, blob) =
        if accessor::is_glb(bytes) { accessor::split_glb(bytes, path)? } else { (bytes, None) };
    if accessor::is_glb(json_bytes) {
        return Err(gltf_error(path, "the JSON chunk starts with `glTF`, not JSON"));
    }
    let invalid = |e: gltf::Error| gltf_error(path, format!("invalid glTF: {e}"));
    let unchecked = gltf::Gltf::from_slice_without_validation(json_bytes).map_err(invalid)?;
    read::guard_validation(unchecked.document.as_json(), path)?;
    let document = gltf::Document::from_json(unchecked.document.into_json()).map_err(invalid)?;
    let root = document.into_json();
    let buffers = accessor::load_buffers(&root, blob, base_dir, path)?;
    Ok((root, buffers))
}

/// A node's local transform with its scale, refused when not finite or degenerate.
fn local_transform(root: &json::Root, index: usize, path: &Path) -> Result<(Vec3, Quat, Vec3), LoadError> {
    let label = read::node_label(root, index);
    let (t, r, s) = read::node_trs(root, index, path)?;
    let len = r.length();
    if !(t.is_finite() && s.is_finite() && len.is_finite() && len > 1e-6) || s.min_element().abs() < 1e-12 {
        return Err(gltf_error(path, format!("{label} has a non-finite or degenerate transform")));
    }
    Ok((t, r / len, s))
}

fn skeleton(root: &json::Root, buffers: &[Vec<u8>], path: &Path) -> Result<TargetSkeleton, LoadError> {
    let err = |m: String| gltf_error(path, m);
    let skin = root.skins.first().ok_or_else(|| {
        err("the file has no skin: a character to retarget onto needs a skinned mesh and its joints".into())
    })?;
    if skin.joints.is_empty() {
        return Err(err("the skin has no joints".into()));
    }
    let parent = read::node_parents(root, path)?;
    let chains = read::ancestor_chains(root, skin, &parent, path)?;
    let (top, order) = read::skeleton_order(root, &chains, path)?;
    let mut base = Affine3A::IDENTITY;
    let mut above = Vec::new();
    let mut at = parent[top];
    while let Some(p) = at {
        above.push(p);
        at = parent[p];
    }
    for &node in above.iter().rev() {
        let (t, r, s) = local_transform(root, node, path)?;
        base *= Affine3A::from_scale_rotation_translation(s, r, t);
    }
    let mut joint_of_node = vec![None; root.nodes.len()];
    let mut joints = Vec::with_capacity(order.len());
    let mut names = std::collections::HashSet::new();
    for (index, &node) in order.iter().enumerate() {
        joint_of_node[node] = Some(index);
        let (translation, rotation, scale) = local_transform(root, node, path)?;
        let mut name = root.nodes[node]
            .name
            .as_deref()
            .map(str::trim)
            .filter(|n| !n.is_empty())
            .map_or_else(|| format!("node{node}"), str::to_owned);
        while !names.insert(name.clone()) {
            name.push('_');
        }
        let parent_joint = if node == top { None } else { parent[node].and_then(|p| joint_of_node[p]) };
        joints.push(TargetJoint { name, parent: parent_joint, translation, rotation, scale, node });
    }
    let skin_joints: Vec<usize> = skin
        .joints
        .iter()
        .map(|j| joint_of_node[j.value()].ok_or_else(|| err("a skin joint is outside the skeleton".into())))
        .collect::<Result<_, _>>()?;
    let inverse_binds = match &skin.inverse_bind_matrices {
        Some(a) => {
            let (values, _) =
                accessor::read_f32(root, buffers, a.value(), &[Type::Mat4], &[ComponentType::F32])
                    .map_err(|m| err(format!("inverse bind matrices: {m}")))?;
            if values.len() != 16 * skin_joints.len() {
                return Err(err(format!(
                    "the skin has {} joints but {} inverse bind matrices",
                    skin_joints.len(),
                    values.len() / 16
                )));
            }
            values.chunks_exact(16).map(|c| Mat4::from_cols_slice(c)).collect()
        }
        // glTF: absent inverse bind matrices are identities.
        None => vec![Mat4::IDENTITY; skin_joints.len()],
    };
    let target =
        TargetSkeleton::new(joints, base, skin_joints, inverse_binds).map_err(|e| err(e.to_string()))?;
    let mismatch = target.bind_mismatch();
    if mismatch > 1e-3 {
        tracing::warn!(
            file = %path.display(),
            mismatch,
            "the nodes' rest pose is not the bind pose of the inverse bind matrices; using the latter"
        );
        return target.with_bind_from_inverse_binds().map_err(|e| err(e.to_string()));
    }
    Ok(target)
}

fn meshes(
    root: &json::Root,
    buffers: &[Vec<u8>],
    skeleton: &TargetSkeleton,
    path: &Path,
) -> Result<Vec<SkinnedMesh>, LoadError> {
    let err = |m: String| gltf_error(path, m);
    let skin_len = skeleton.skin_joints().len();
    let mut out = Vec::new();
    let mut vertices = 0usize;
    for node in &root.nodes {
        let (Some(mesh), Some(skin)) = (node.mesh, node.skin) else { continue };
        if skin.value() != 0 {
            continue;
        }
        let Some(m) = root.meshes.get(mesh.value()) else {
            return Err(err(format!("a node names mesh {}, which does not exist", mesh.value())));
        };
        let mesh_name = m.name.clone().unwrap_or_else(|| format!("mesh{}", mesh.value()));
        for (p, primitive) in m.primitives.iter().enumerate() {
            let label = format!("mesh `{mesh_name}` primitive {p}");
            let mode = match primitive.mode {
                json::validation::Checked::Valid(mode) => mode,
                json::validation::Checked::Invalid => return Err(err(format!("{label}: invalid mode"))),
            };
            if mode != json::mesh::Mode::Triangles {
                tracing::info!(file = %path.display(), "{label}: not triangles; not drawn");
                continue;
            }
            let attribute = |name: json::mesh::Semantic| {
                primitive.attributes.get(&json::validation::Checked::Valid(name)).map(|a| a.value())
            };
            let read = |index: usize, types: &[Type], allowed: &[ComponentType], what: &str| {
                accessor::read_f32(root, buffers, index, types, allowed)
                    .map_err(|m| err(format!("{label} {what}: {m}")))
            };
            let Some(position) = attribute(json::mesh::Semantic::Positions) else {
                return Err(err(format!("{label} has no POSITION")));
            };
            let (Some(joints), Some(weights)) =
                (attribute(json::mesh::Semantic::Joints(0)), attribute(json::mesh::Semantic::Weights(0)))
            else {
                tracing::info!(file = %path.display(), "{label} has no JOINTS_0/WEIGHTS_0; not drawn");
                continue;
            };
            let (positions, _) = read(position, &[Type::Vec3], &[ComponentType::F32], "POSITION")?;
            let count = positions.len() / 3;
            vertices += count;
            if vertices.saturating_mul(16) > MAX_VALUES {
                return Err(err("the meshes have more vertices than the limit".into()));
            }
            let positions: Vec<Vec3> = positions.chunks_exact(3).map(Vec3::from_slice).collect();
            let (j, _) = read(joints, &[Type::Vec4], &[ComponentType::U8, ComponentType::U16], "JOINTS_0")?;
            let (w, _) = read(
                weights,
                &[Type::Vec4],
                &[ComponentType::F32, ComponentType::U8, ComponentType::U16],
                "WEIGHTS_0",
            )?;
            if j.len() != 4 * count || w.len() != 4 * count {
                return Err(err(format!("{label}: JOINTS_0 or WEIGHTS_0 has another count than POSITION")));
            }
            let mut joint_out = Vec::with_capacity(count);
            let mut weight_out = Vec::with_capacity(count);
            for (jc, wc) in j.chunks_exact(4).zip(w.chunks_exact(4)) {
                let mut ids = [0u16; 4];
                let mut ws = [0.0f32; 4];
                for k in 0..4 {
                    let id = jc[k];
                    ws[k] = if wc[k].is_finite() { wc[k].max(0.0) } else { 0.0 };
                    if ws[k] > 0.0 && !(id >= 0.0 && (id as usize) < skin_len) {
                        return Err(err(format!(
                            "{label}: JOINTS_0 names joint {id}, past the skin's {skin_len}"
                        )));
                    }
                    ids[k] = if id >= 0.0 && (id as usize) < skin_len { id as u16 } else { 0 };
                }
                let sum: f32 = ws.iter().sum();
                if sum > 0.0 {
                    ws.iter_mut().for_each(|x| *x /= sum);
                } else {
                    ws = [1.0, 0.0, 0.0, 0.0];
                }
                joint_out.push(ids);
                weight_out.push(ws);
            }
            let indices: Vec<u32> = match primitive.indices {
                Some(i) => {
                    let (v, _) = read(
                        i.value(),
                        &[Type::Scalar],
                        &[ComponentType::U8, ComponentType::U16, ComponentType::U32],
                        "indices",
                    )?;
                    v.into_iter().map(|x| x as u32).collect()
                }
                None => (0..count as u32).collect(),
            };
            if indices.iter().any(|&i| i as usize >= count) || !indices.len().is_multiple_of(3) {
                return Err(err(format!(
                    "{label}: an index is past the vertices or the count is not a multiple of 3"
                )));
            }
            let normals = match attribute(json::mesh::Semantic::Normals) {
                Some(n) => {
                    let (v, _) = read(n, &[Type::Vec3], &[ComponentType::F32], "NORMAL")?;
                    if v.len() != 3 * count {
                        return Err(err(format!("{label}: NORMAL has another count than POSITION")));
                    }
                    v.chunks_exact(3).map(|c| Vec3::from_slice(c).normalize_or_zero()).collect()
                }
                None => face_normals(&positions, &indices),
            };
            let color = primitive
                .material
                .and_then(|m| root.materials.get(m.value()))
                .map_or([0.8, 0.8, 0.8, 1.0], |m| m.pbr_metallic_roughness.base_color_factor.0);
            out.push(SkinnedMesh {
                name: format!("{mesh_name}/{p}"),
                positions,
                normals,
                joints: joint_out,
                weights: weight_out,
                indices,
                color,
            });
        }
    }
    if out.is_empty() {
        return Err(err("no triangle mesh is skinned by the first skin (JOINTS_0 and WEIGHTS_0)".into()));
    }
    Ok(out)
}

/// Per-vertex normals from the triangles (area weighted); the FBX reader's too.
pub(crate) fn face_normals(positions: &[Vec3], indices: &[u32]) -> Vec<Vec3> {
    let mut n = vec![Vec3::ZERO; positions.len()];
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
        let face = (positions[b] - positions[a]).cross(positions[c] - positions[a]);
        for i in [a, b, c] {
            n[i] += face;
        }
    }
    n.into_iter().map(Vec3::normalize_or_zero).collect()
}

/// An animation of a [`TargetSkeleton`]: per frame, every joint's local rotation, and the hips'
/// local translation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TargetAnimation {
    /// Its name in the file.
    pub name: String,
    /// Frames per second.
    pub fps: f32,
    /// Frame-major local rotations (`frames × joints`).
    pub rotations: Vec<Quat>,
    /// Per frame, the local translation of `translated`.
    pub translations: Vec<Vec3>,
    /// The joint whose translation is animated (the hips).
    pub translated: usize,
    /// Which joints get a rotation channel (the others keep their bind rotation).
    pub animated: Vec<bool>,
}

/// Writes the character file `source` (a `.glb`) back with its meshes, materials and skin, its
/// own animations replaced by `animation` on its joints.
///
/// # Errors
/// [`LoadError::Gltf`] when the source is not a GLB file with its buffer in the binary chunk,
/// or the animation does not fit the skeleton; [`LoadError::Io`] when writing fails.
pub fn write_character_glb(
    source: &Path,
    skeleton: &TargetSkeleton,
    animation: &TargetAnimation,
    out: &Path,
) -> Result<(), LoadError> {
    let bytes = crate::io::read_bytes(source)?;
    let glb = character_glb(&bytes, source, skeleton, animation)?;
    std::fs::write(out, glb).map_err(|e| LoadError::Io { path: out.to_owned(), source: e })
}

/// [`write_character_glb`] on bytes, returning the new file.
///
/// # Errors
/// As [`write_character_glb`].
pub fn character_glb(
    bytes: &[u8],
    path: &Path,
    skeleton: &TargetSkeleton,
    animation: &TargetAnimation,
) -> Result<Vec<u8>, LoadError> {
    let err = |m: String| gltf_error(path, m);
    if !accessor::is_glb(bytes) {
        return Err(err("writing a character needs a .glb file (its buffer in the binary chunk)".into()));
    }
    let (json_bytes, blob) = accessor::split_glb(bytes, path)?;
    let mut document: Value =
        serde_json::from_slice(json_bytes).map_err(|e| err(format!("invalid glTF JSON: {e}")))?;
    let buffers = document["buffers"].as_array().map_or(0, Vec::len);
    if buffers != 1 || document["buffers"][0].get("uri").is_some() {
        return Err(err("writing a character needs exactly one buffer, in the binary chunk".into()));
    }
    let mut bin = Bin { data: blob.unwrap_or_default().to_vec(), views: Vec::new(), accessors: Vec::new() };
    let view_base = document["bufferViews"].as_array().map_or(0, Vec::len);
    let accessor_base = document["accessors"].as_array().map_or(0, Vec::len);
    let anim = animation_json(skeleton, animation, &mut bin, accessor_base, |j| skeleton.joints()[j].node)
        .map_err(err)?;
    let Bin { data, views, mut accessors } = bin;
    for a in &mut accessors {
        if let Some(v) = a["bufferView"].as_u64() {
            a["bufferView"] = json!(v as usize + view_base);
        }
    }
    extend(&mut document, "bufferViews", views);
    extend(&mut document, "accessors", accessors);
    document["animations"] = json!([anim]);
    document["buffers"][0]["byteLength"] = json!(data.len().div_ceil(4) * 4);
    assemble_glb(&document, data).map_err(|e| err(e.to_string()))
}

/// The glTF animation of `animation` on `skeleton`: a LINEAR rotation channel per animated
/// joint and the translation of the translated one, keys at `frame / fps`, accessors numbered
/// from `accessor_base`, joint `j` animating node `node_of(j)`.
fn animation_json(
    skeleton: &TargetSkeleton,
    animation: &TargetAnimation,
    bin: &mut Bin,
    accessor_base: usize,
    node_of: impl Fn(usize) -> usize,
) -> Result<Value, String> {
    let n = skeleton.len();
    let frames = animation.rotations.len().checked_div(n).unwrap_or(0);
    if frames == 0
        || animation.rotations.len() != frames * n
        || animation.translations.len() != frames
        || animation.animated.len() != n
        || animation.translated >= n
        || !(animation.fps.is_finite() && animation.fps > 0.0)
    {
        return Err("the animation does not fit the character's skeleton".into());
    }
    let times: Vec<f32> = (0..frames).map(|f| f as f32 / animation.fps).collect();
    let time = bin.floats(&times, "SCALAR", None, true) + accessor_base;
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    for j in 0..n {
        if !animation.animated[j] {
            continue;
        }
        let mut values = Vec::with_capacity(frames * 4);
        let mut prev = Quat::IDENTITY;
        for f in 0..frames {
            let mut q = animation.rotations[f * n + j].normalize();
            // Keep consecutive keys in one hemisphere so LINEAR interpolation takes the short way.
            if f > 0 && q.dot(prev) < 0.0 {
                q = -q;
            }
            prev = q;
            values.extend_from_slice(&q.to_array());
        }
        let output = bin.floats(&values, "VEC4", None, false) + accessor_base;
        samplers.push(json!({ "input": time, "output": output, "interpolation": "LINEAR" }));
        channels.push(
            json!({ "sampler": samplers.len() - 1, "target": { "node": node_of(j), "path": "rotation" } }),
        );
    }
    let values: Vec<f32> = animation.translations.iter().flat_map(|t| t.to_array()).collect();
    let output = bin.floats(&values, "VEC3", None, false) + accessor_base;
    samplers.push(json!({ "input": time, "output": output, "interpolation": "LINEAR" }));
    channels.push(json!({
        "sampler": samplers.len() - 1,
        "target": { "node": node_of(animation.translated), "path": "translation" }
    }));
    Ok(json!({ "name": animation.name, "samplers": samplers, "channels": channels }))
}

/// A new `.glb` of `character` (read from any format, an FBX file among them) playing
/// `animation`: a root node holding [`TargetSkeleton::base`], a node per joint with its bind
/// transform, one skin over the skin joints with their inverse bind matrices, one mesh node per
/// [`SkinnedMesh`] (its base colour as the material) and the animation.
///
/// # Errors
/// [`LoadError::Gltf`] naming `out` when the animation does not fit the skeleton or the file
/// would exceed 4 GiB.
pub fn skinned_glb(
    character: &SkinnedCharacter,
    animation: &TargetAnimation,
    out: &Path,
) -> Result<Vec<u8>, LoadError> {
    use super::write::{ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER, UNSIGNED_INT, UNSIGNED_SHORT};
    let err = |m: String| gltf_error(out, m);
    let skeleton = &character.skeleton;
    let mut bin = Bin::default();
    let anim = animation_json(skeleton, animation, &mut bin, 0, |j| j + 1).map_err(err)?;
    let joints = skeleton.joints();
    let mut nodes = vec![json!({
        "name": "root",
        "matrix": Mat4::from(skeleton.base()).to_cols_array(),
        "children": [1],
    })];
    for (j, joint) in joints.iter().enumerate() {
        let mut node = json!({
            "name": joint.name,
            "translation": joint.translation.to_array(),
            "rotation": joint.rotation.normalize().to_array(),
            "scale": joint.scale.to_array(),
        });
        let children: Vec<usize> =
            (0..joints.len()).filter(|&c| joints[c].parent == Some(j)).map(|c| c + 1).collect();
        if !children.is_empty() {
            node["children"] = json!(children);
        }
        nodes.push(node);
    }
    let ibm: Vec<f32> = skeleton.inverse_binds().iter().flat_map(Mat4::to_cols_array).collect();
    let ibm = bin.floats(&ibm, "MAT4", None, false);
    let mut meshes = Vec::new();
    let mut materials = Vec::new();
    let mut scene = vec![0];
    for mesh in &character.meshes {
        let flat = |v: &[Vec3]| v.iter().flat_map(|p| p.to_array()).collect::<Vec<f32>>();
        let position = bin.floats(&flat(&mesh.positions), "VEC3", Some(ARRAY_BUFFER), true);
        let normal = bin.floats(&flat(&mesh.normals), "VEC3", Some(ARRAY_BUFFER), false);
        let bytes: Vec<u8> = mesh.joints.iter().flatten().flat_map(|j| j.to_le_bytes()).collect();
        let view = bin.view(&bytes, Some(ARRAY_BUFFER));
        let skin_joints = bin.accessor(view, UNSIGNED_SHORT, mesh.joints.len(), "VEC4");
        let weights: Vec<f32> = mesh.weights.iter().flatten().copied().collect();
        let weights = bin.floats(&weights, "VEC4", Some(ARRAY_BUFFER), false);
        let bytes: Vec<u8> = mesh.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let view = bin.view(&bytes, Some(ELEMENT_ARRAY_BUFFER));
        let indices = bin.accessor(view, UNSIGNED_INT, mesh.indices.len(), "SCALAR");
        materials.push(json!({
            "name": mesh.name,
            "pbrMetallicRoughness": { "baseColorFactor": mesh.color, "metallicFactor": 0.0, "roughnessFactor": 0.7 },
        }));
        meshes.push(json!({
            "name": mesh.name,
            "primitives": [{
                "attributes": { "POSITION": position, "NORMAL": normal, "JOINTS_0": skin_joints, "WEIGHTS_0": weights },
                "indices": indices,
                "material": materials.len() - 1,
                "mode": 4,
            }],
        }));
        scene.push(nodes.len());
        nodes.push(json!({ "name": mesh.name, "mesh": meshes.len() - 1, "skin": 0 }));
    }
    let Bin { data, views, accessors } = bin;
    let document = json!({
        "asset": { "version": "2.0", "generator": concat!("bpmg-core ", env!("CARGO_PKG_VERSION")) },
        "scene": 0,
        "scenes": [{ "nodes": scene }],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
        "skins": [{
            "joints": skeleton.skin_joints().iter().map(|&j| j + 1).collect::<Vec<_>>(),
            "skeleton": 1,
            "inverseBindMatrices": ibm,
        }],
        "animations": [anim],
        "buffers": [{ "byteLength": data.len().div_ceil(4) * 4 }],
        "bufferViews": views,
        "accessors": accessors,
    });
    assemble_glb(&document, data).map_err(|e| err(e.to_string()))
}

fn extend(document: &mut Value, key: &str, items: Vec<Value>) {
    match document.get_mut(key).and_then(Value::as_array_mut) {
        Some(list) => list.extend(items),
        None => document[key] = Value::Array(items),
    }
}
