//! End sites for leaf joints, taken from the skinned mesh. glTF has nothing like a BVH
//! `End Site`, so the tip of a hand, foot or head bone is the vertex skinned to it that lies
//! farthest from the joint. Without these tips a skeleton whose leaf joints sit on their
//! parents (the Khronos SimpleSkin sample) would have no rest extent at all.

use std::path::Path;

use glam::{Mat4, Vec3};
use gltf::json;
use json::accessor::{ComponentType, Type};
use json::mesh::Semantic;
use json::validation::Checked;

use super::accessor::read_f32;
use crate::skeleton::Joint;

/// Adds one end site to every leaf joint that has vertices of the first skin's meshes bound
/// mostly to it. The mesh is not motion data, so a malformed mesh is skipped with a warning
/// rather than failing the load.
pub(super) fn add_leaf_end_sites(
    root: &json::Root,
    buffers: &[Vec<u8>],
    joint_of_node: &[Option<usize>],
    joints: &mut [Joint],
    path: &Path,
) {
    match leaf_tips(root, buffers, joint_of_node, joints) {
        Ok(tips) => {
            for (joint, tip) in tips {
                joints[joint].end_sites.push(tip);
            }
        }
        Err(message) => {
            tracing::warn!(file = %path.display(), "the skinned mesh gives no bone tips: {message}");
        }
    }
}

fn leaf_tips(
    root: &json::Root,
    buffers: &[Vec<u8>],
    joint_of_node: &[Option<usize>],
    joints: &[Joint],
) -> Result<Vec<(usize, Vec3)>, String> {
    let Some(skin) = root.skins.first() else {
        return Ok(Vec::new());
    };
    let inverse_bind = inverse_bind_matrices(root, buffers, skin)?;
    let skeleton_joint: Vec<Option<usize>> =
        skin.joints.iter().map(|n| joint_of_node.get(n.value()).copied().flatten()).collect();
    let mut is_leaf = vec![true; joints.len()];
    for joint in joints {
        if let Some(p) = joint.parent {
            is_leaf[p] = false;
        }
    }
    let mut tips: Vec<Option<Vec3>> = vec![None; joints.len()];
    for node in &root.nodes {
        if node.skin.map(|s| s.value()) != Some(0) {
            continue;
        }
        let Some(mesh) = node.mesh.and_then(|m| root.meshes.get(m.value())) else {
            continue;
        };
        for primitive in &mesh.primitives {
            let skin_joints = SkinJoints {
                skeleton_joint: &skeleton_joint,
                is_leaf: &is_leaf,
                inverse_bind: &inverse_bind,
            };
            farthest_vertices(root, buffers, primitive, &skin_joints, &mut tips)?;
        }
    }
    Ok(tips
        .into_iter()
        .enumerate()
        .filter_map(|(joint, tip)| tip.filter(|t| t.length() > 0.0).map(|t| (joint, t)))
        .collect())
}

/// The inverse bind matrix of every joint of `skin` (identity when the file has none): it
/// takes a bind-pose vertex into that joint's own frame, which is where an end site lives.
fn inverse_bind_matrices(
    root: &json::Root,
    buffers: &[Vec<u8>],
    skin: &json::Skin,
) -> Result<Vec<Mat4>, String> {
    let count = skin.joints.len();
    Ok(match skin.inverse_bind_matrices {
        Some(accessor) => {
            let (values, _) =
                read_f32(root, buffers, accessor.value(), &[Type::Mat4], &[ComponentType::F32])?;
            if values.len() < 16 * count {
                return Err(format!("{} inverse bind matrices for {count} joints", values.len() / 16));
            }
            values.chunks_exact(16).take(count).map(Mat4::from_cols_slice).collect()
        }
        None => vec![Mat4::IDENTITY; count],
    })
}

/// The skin's joints as [`farthest_vertices`] needs them, by skin joint index.
struct SkinJoints<'a> {
    /// The skeleton joint of each skin joint.
    skeleton_joint: &'a [Option<usize>],
    /// Per skeleton joint: whether it has no children.
    is_leaf: &'a [bool],
    inverse_bind: &'a [Mat4],
}

/// For every vertex of `primitive` whose strongest influence is a leaf joint: the vertex in
/// that joint's frame, kept in `tips[joint]` when it is the farthest from the joint so far.
/// A primitive without positions, joints or weights has nothing to give.
fn farthest_vertices(
    root: &json::Root,
    buffers: &[Vec<u8>],
    primitive: &json::mesh::Primitive,
    skin: &SkinJoints<'_>,
    tips: &mut [Option<Vec3>],
) -> Result<(), String> {
    let attribute = |s: Semantic| primitive.attributes.get(&Checked::Valid(s)).map(|a| a.value());
    let (Some(position), Some(influence), Some(weight)) =
        (attribute(Semantic::Positions), attribute(Semantic::Joints(0)), attribute(Semantic::Weights(0)))
    else {
        return Ok(());
    };
    let (positions, _) = read_f32(root, buffers, position, &[Type::Vec3], &[ComponentType::F32])?;
    let (influences, _) =
        read_f32(root, buffers, influence, &[Type::Vec4], &[ComponentType::U8, ComponentType::U16])?;
    let (weights, _) = read_f32(
        root,
        buffers,
        weight,
        &[Type::Vec4],
        &[ComponentType::F32, ComponentType::U8, ComponentType::U16],
    )?;
    let vertices = positions.len() / 3;
    if influences.len() != 4 * vertices || weights.len() != 4 * vertices {
        return Err("POSITION, JOINTS_0 and WEIGHTS_0 have different lengths".into());
    }
    for v in 0..vertices {
        let w = &weights[4 * v..4 * v + 4];
        let strongest = (0..4).fold(0, |best, c| if w[c] > w[best] { c } else { best });
        let k = influences[4 * v + strongest] as usize;
        let Some(&Some(joint)) = skin.skeleton_joint.get(k) else {
            continue;
        };
        if !skin.is_leaf[joint] {
            continue;
        }
        let local = skin.inverse_bind[k].transform_point3(Vec3::from_slice(&positions[3 * v..3 * v + 3]));
        if local.is_finite() && tips[joint].is_none_or(|t| local.length() > t.length()) {
            tips[joint] = Some(local);
        }
    }
    Ok(())
}
