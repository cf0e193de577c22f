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
    let count = skin.joints.len();
    // The inverse bind matrix of a joint takes a bind-pose vertex into that joint's own frame,
    // which is where an end site lives.
    let inverse_bind: Vec<Mat4> = match skin.inverse_bind_matrices {
        Some(accessor) => {
            let (values, _) =
                read_f32(root, buffers, accessor.value(), &[Type::Mat4], &[ComponentType::F32])?;
            if values.len() < 16 * count {
                return Err(format!("{} inverse bind matrices for {count} joints", values.len() / 16));
            }
            values.chunks_exact(16).take(count).map(Mat4::from_cols_slice).collect()
        }
        None => vec![Mat4::IDENTITY; count],
    };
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
            let attribute = |s: Semantic| primitive.attributes.get(&Checked::Valid(s)).map(|a| a.value());
            let (Some(position), Some(influence), Some(weight)) = (
                attribute(Semantic::Positions),
                attribute(Semantic::Joints(0)),
                attribute(Semantic::Weights(0)),
            ) else {
                continue;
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
                let Some(&Some(joint)) = skeleton_joint.get(k) else {
                    continue;
                };
                if !is_leaf[joint] {
                    continue;
                }
                let local = inverse_bind[k].transform_point3(Vec3::from_slice(&positions[3 * v..3 * v + 3]));
                if local.is_finite() && tips[joint].is_none_or(|t| local.length() > t.length()) {
                    tips[joint] = Some(local);
                }
            }
        }
    }
    Ok(tips
        .into_iter()
        .enumerate()
        .filter_map(|(joint, tip)| tip.filter(|t| t.length() > 0.0).map(|t| (joint, t)))
        .collect())
}
