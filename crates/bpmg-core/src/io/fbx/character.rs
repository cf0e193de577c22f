//! Skinned FBX characters (Mixamo's Y Bot): the bones, meshes and skin weights to retarget onto
//! and draw, as the glTF reader's [`SkinnedCharacter`].

use std::path::Path;

use glam::{Affine3A, DAffine3, DMat4, DQuat, DVec3, Vec3};

use super::{Bones, affine, fbx_error, load};
use crate::error::LoadError;
use crate::io::gltf::character::face_normals;
use crate::io::gltf::{SkinnedCharacter, SkinnedMesh};
use crate::limits::MAX_VALUES;
use crate::retarget::{TargetJoint, TargetSkeleton};

/// Reads a skinned `.fbx` file as a character to retarget onto.
///
/// The skeleton is the file's largest tree of bones with their local transforms (pre- and
/// post-rotations folded in, scale kept) and the transform of the nodes above it (the
/// centimetre scale) as [`TargetSkeleton::base`]; world space is the crate's, Y up and metres.
/// Every mesh skinned to those bones becomes a [`SkinnedMesh`] (positions in world bind space,
/// one vertex per face corner, the four heaviest weights), and the skin's bind matrices are
/// the clusters' (when the bones' rest pose disagrees, the bind matrices win, with a warning).
///
/// # Errors
/// [`LoadError::Fbx`] naming the file: not an FBX file, no bones, no mesh skinned to them.
pub fn read_character(path: &Path) -> Result<SkinnedCharacter, LoadError> {
    let bytes = crate::io::read_bytes(path)?;
    parse_character(&bytes, path)
}

/// [`read_character`] on bytes.
///
/// # Errors
/// As [`read_character`].
pub fn parse_character(bytes: &[u8], path: &Path) -> Result<SkinnedCharacter, LoadError> {
    let scene = load(bytes, path, true)?;
    let bones = Bones::find(&scene, path)?;
    let joint_of =
        |node: &ufbx::Node| bones.nodes.iter().position(|n| n.element.typed_id == node.element.typed_id);
    let base = bones.above.last().map_or(DAffine3::IDENTITY, |n| affine(&n.node_to_world));
    let joints: Vec<TargetJoint> = bones
        .nodes
        .iter()
        .enumerate()
        .map(|(j, n)| {
            let t = &n.local_transform;
            let r = DQuat::from_xyzw(t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w);
            TargetJoint {
                name: bones.names[j].clone(),
                parent: bones.parents[j],
                translation: DVec3::new(t.translation.x, t.translation.y, t.translation.z).as_vec3(),
                rotation: if r.length_squared() > 0.0 {
                    r.normalize().as_quat()
                } else {
                    glam::Quat::IDENTITY
                },
                scale: DVec3::new(t.scale.x, t.scale.y, t.scale.z).as_vec3(),
                node: n.element.typed_id as usize,
            }
        })
        .collect();
    // The skin: every bone a cluster binds, with its bind matrix (world -> bone at bind time).
    let mut skin_joints: Vec<usize> = Vec::new();
    let mut bind_to_world: Vec<DAffine3> = Vec::new();
    let mut disagree = None;
    let mut meshes = Vec::new();
    for node in scene.nodes.iter() {
        let Some(mesh) = node.mesh.as_ref() else { continue };
        let Some(skin) = mesh.skin_deformers.first() else { continue };
        // Per cluster, its skin joint.
        let mut cluster_skin = Vec::with_capacity(skin.clusters.len());
        for cluster in skin.clusters.iter() {
            let joint = cluster.bone_node.as_ref().and_then(|b| joint_of(b));
            let slot = joint.map(|j| match skin_joints.iter().position(|&s| s == j) {
                Some(s) => {
                    let b = affine(&cluster.bind_to_world);
                    if !close(&b, &bind_to_world[s]) {
                        disagree.get_or_insert_with(|| bones.names[j].clone());
                    }
                    s
                }
                None => {
                    skin_joints.push(j);
                    bind_to_world.push(affine(&cluster.bind_to_world));
                    skin_joints.len() - 1
                }
            });
            cluster_skin.push(slot);
        }
        if cluster_skin.iter().all(Option::is_none) {
            continue;
        }
        let geometry_to_world = skin
            .clusters
            .first()
            .map_or_else(|| affine(&node.geometry_to_world), |c| affine(&c.geometry_to_world));
        meshes.push(skinned_mesh(node, mesh, skin, &cluster_skin, geometry_to_world, path)?);
    }
    if meshes.is_empty() {
        return Err(fbx_error(
            path,
            "the file has no mesh skinned to its bones: a character to retarget onto needs a skinned mesh",
        ));
    }
    if skin_joints.len() > u16::MAX as usize {
        return Err(fbx_error(path, "the skin binds more bones than a vertex can index"));
    }
    if let Some(name) = disagree {
        tracing::warn!(file = %path.display(), "meshes bind bone `{name}` at different poses; using the first mesh's");
    }
    let inverse_binds = bind_to_world.iter().map(|b| DMat4::from(b.inverse()).as_mat4()).collect();
    let target = TargetSkeleton::new(joints, to_affine3a(&base), skin_joints, inverse_binds)
        .map_err(|e| fbx_error(path, e.to_string()))?;
    let target = if target.bind_mismatch() > 1e-3 {
        tracing::warn!(
            file = %path.display(),
            "the bones' rest pose is not the skin's bind pose (off by {:.3} of the height); binding to the skin's",
            target.bind_mismatch()
        );
        target.with_bind_from_inverse_binds().map_err(|e| fbx_error(path, e.to_string()))?
    } else {
        target
    };
    Ok(SkinnedCharacter { path: path.to_owned(), skeleton: target, meshes })
}

fn close(a: &DAffine3, b: &DAffine3) -> bool {
    a.abs_diff_eq(*b, 1e-4 * (1.0 + b.translation.length()))
}

fn to_affine3a(m: &DAffine3) -> Affine3A {
    Affine3A::from_mat4(DMat4::from(*m).as_mat4())
}

/// One mesh, one vertex per face corner (so each keeps its own normal), triangulated.
fn skinned_mesh(
    node: &ufbx::Node,
    mesh: &ufbx::Mesh,
    skin: &ufbx::SkinDeformer,
    cluster_skin: &[Option<usize>],
    geometry_to_world: DAffine3,
    path: &Path,
) -> Result<SkinnedMesh, LoadError> {
    let corners = mesh.num_indices;
    if corners.saturating_mul(12) > MAX_VALUES {
        return Err(fbx_error(
            path,
            format!("mesh `{}` is larger than the reader's limits", node.element.name),
        ));
    }
    let normal_matrix = geometry_to_world.matrix3.inverse().transpose();
    let position = &mesh.vertex_position;
    let normal = &mesh.vertex_normal;
    let mut positions = Vec::with_capacity(corners);
    let mut normals = Vec::with_capacity(corners);
    let mut joints = Vec::with_capacity(corners);
    let mut weights = Vec::with_capacity(corners);
    for i in 0..corners {
        let p = position.indices.get(i).and_then(|&k| position.values.get(k as usize));
        let Some(p) = p else {
            return Err(fbx_error(path, format!("mesh `{}`: corner {i} has no position", node.element.name)));
        };
        positions.push(geometry_to_world.transform_point3(DVec3::new(p.x, p.y, p.z)).as_vec3());
        let n = normal.indices.get(i).and_then(|&k| normal.values.get(k as usize));
        normals.push(n.map_or(Vec3::ZERO, |n| {
            (normal_matrix * DVec3::new(n.x, n.y, n.z)).normalize_or_zero().as_vec3()
        }));
        let vertex = mesh.vertex_indices.get(i).copied().unwrap_or(u32::MAX) as usize;
        let (j, w) = vertex_weights(skin, vertex, cluster_skin);
        joints.push(j);
        weights.push(w);
    }
    let mut indices = Vec::with_capacity(mesh.num_triangles * 3);
    let mut scratch = Vec::new();
    for face in mesh.faces.iter() {
        let begin = face.index_begin as usize;
        let count = face.num_indices as usize;
        if count < 3 || begin.saturating_add(count) > corners {
            continue;
        }
        ufbx::triangulate_face_vec(&mut scratch, mesh, *face);
        indices.extend(scratch.iter().copied().filter(|&k| (k as usize) < corners));
    }
    indices.truncate(indices.len() / 3 * 3);
    if normals.contains(&Vec3::ZERO) {
        normals = face_normals(&positions, &indices);
    }
    let color = mesh
        .materials
        .first()
        .map(|m| {
            let map = if m.pbr.base_color.has_value { &m.pbr.base_color } else { &m.fbx.diffuse_color };
            let c = map.value_vec4;
            [c.x as f32, c.y as f32, c.z as f32, 1.0]
        })
        .filter(|c| c.iter().all(|v| v.is_finite()))
        .unwrap_or([0.8, 0.8, 0.8, 1.0]);
    Ok(SkinnedMesh {
        name: node.element.name.to_string(),
        positions,
        normals,
        joints,
        weights,
        indices,
        color,
    })
}

/// A vertex's four heaviest skin weights, normalised; a vertex without any hangs on skin joint 0.
fn vertex_weights(
    skin: &ufbx::SkinDeformer,
    vertex: usize,
    cluster_skin: &[Option<usize>],
) -> ([u16; 4], [f32; 4]) {
    let mut best = [(0u16, 0.0f32); 4];
    if let Some(v) = skin.vertices.get(vertex) {
        let begin = v.weight_begin as usize;
        let end = begin.saturating_add(v.num_weights as usize).min(skin.weights.len());
        for w in skin.weights.get(begin..end).unwrap_or(&[]) {
            let Some(Some(slot)) = cluster_skin.get(w.cluster_index as usize) else { continue };
            let weight = w.weight as f32;
            if !(weight.is_finite() && weight > 0.0) {
                continue;
            }
            if let Some(min) = (0..4).min_by(|&a, &b| best[a].1.total_cmp(&best[b].1))
                && weight > best[min].1
            {
                best[min] = (*slot as u16, weight);
            }
        }
    }
    let total: f32 = best.iter().map(|b| b.1).sum();
    if total > 0.0 { (best.map(|b| b.0), best.map(|b| b.1 / total)) } else { ([0; 4], [1.0, 0.0, 0.0, 0.0]) }
}
