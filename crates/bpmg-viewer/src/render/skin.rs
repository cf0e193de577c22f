//! Skinned meshes: the static vertex data a character is drawn from (uploaded once), what one
//! frame draws of it, and the CPU reference of the shader's linear blend skinning.
//!
//! Skinning is linear blend: a vertex bound at `p` with skin joints `j` and weights `w` lands
//! at `model · Σ_k w_k · M[j_k] · p`, where `M` are the frame's skin matrices (joint world ×
//! inverse bind) and `model` places the character in the view. `scene.wgsl`'s `vs_skin` does
//! this on the GPU; [`skin_point`] is the slow reference tests compare against.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use bpmg_core::io::gltf::SkinnedMesh;
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};

/// The most skin joints a character may have: the joint matrices of one character sit in one
/// uniform block of at most 16 KiB (the smallest limit wgpu guarantees, WebGL2's), after the
/// model matrix: 64 + 252 × 64 = 16,192 bytes.
pub const MAX_SKIN_JOINTS: usize = 252;

/// A skinned vertex as the GPU reads it (64 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct SkinVertex {
    /// Bind position (the skin's bind space).
    pub position: [f32; 3],
    /// Bind normal.
    pub normal: [f32; 3],
    /// Up to four skin joints (indices into the skin's joint list).
    pub joints: [u16; 4],
    /// Their weights, summing to 1.
    pub weights: [f32; 4],
    /// The material's base colour, linear RGBA.
    pub colour: [f32; 4],
}

/// Every skinned mesh of one character in one vertex and one index buffer.
#[derive(Debug, PartialEq)]
pub struct SkinMesh {
    /// Tells uploaded meshes apart: unique within the process.
    pub id: u64,
    /// Vertices of all meshes, one after the other.
    pub vertices: Vec<SkinVertex>,
    /// Triangles (counter-clockwise seen from outside), indices into `vertices`.
    pub indices: Vec<u32>,
    /// Number of skin joints the vertices index.
    pub joint_count: usize,
}

impl SkinMesh {
    /// Joins `meshes` (each with its material colour in its vertices) into one mesh for a skin
    /// of `joint_count` joints.
    ///
    /// # Errors
    /// When the skin has more than [`MAX_SKIN_JOINTS`] joints, a vertex names a joint past it,
    /// or the meshes have more vertices than 32-bit indices reach.
    pub fn new(meshes: &[SkinnedMesh], joint_count: usize) -> Result<Self, String> {
        static NEXT_ID: AtomicU64 = AtomicU64::new(1);
        if joint_count > MAX_SKIN_JOINTS {
            return Err(format!(
                "the skin has {joint_count} joints; the viewer draws skins of at most {MAX_SKIN_JOINTS}"
            ));
        }
        let mut vertices = Vec::with_capacity(meshes.iter().map(|m| m.positions.len()).sum());
        let mut indices = Vec::with_capacity(meshes.iter().map(|m| m.indices.len()).sum());
        for mesh in meshes {
            let base = u32::try_from(vertices.len()).map_err(|_| "too many vertices".to_owned())?;
            let n = mesh.positions.len();
            if mesh.normals.len() != n || mesh.joints.len() != n || mesh.weights.len() != n {
                return Err(format!("mesh `{}`: attribute counts differ", mesh.name));
            }
            for k in 0..n {
                let joints = mesh.joints[k];
                if joints.iter().zip(mesh.weights[k]).any(|(&j, w)| w > 0.0 && usize::from(j) >= joint_count)
                {
                    return Err(format!(
                        "mesh `{}`: a vertex names a joint past the skin's {joint_count}",
                        mesh.name
                    ));
                }
                vertices.push(SkinVertex {
                    position: mesh.positions[k].to_array(),
                    normal: mesh.normals[k].to_array(),
                    joints,
                    weights: mesh.weights[k],
                    colour: mesh.color,
                });
            }
            indices.extend(mesh.indices.iter().map(|&i| i + base));
        }
        Ok(Self { id: NEXT_ID.fetch_add(1, Ordering::Relaxed), vertices, indices, joint_count })
    }
}

/// One skinned character in one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct SkinnedDraw {
    /// Its meshes (uploaded the first time they are drawn).
    pub mesh: Arc<SkinMesh>,
    /// From the skin's world (the character file's scene space) into the view's world metres.
    pub model: Mat4,
    /// The skin matrices of this frame, one per skin joint (joint world × inverse bind).
    pub joints: Vec<Mat4>,
}

/// The skinning matrix of a vertex: `Σ_k w_k · M[j_k]` (joints past `matrices` count as zero,
/// as in the shader's bounds-checked read).
#[must_use]
pub fn blend_matrix(matrices: &[Mat4], joints: [u16; 4], weights: [f32; 4]) -> Mat4 {
    let mut m = Mat4::ZERO;
    for (j, w) in joints.into_iter().zip(weights) {
        if w != 0.0
            && let Some(joint) = matrices.get(usize::from(j))
        {
            m += *joint * w;
        }
    }
    m
}

/// Where linear blend skinning puts the bind point `p` (the slow reference of `vs_skin`,
/// without the model matrix).
#[must_use]
pub fn skin_point(matrices: &[Mat4], joints: [u16; 4], weights: [f32; 4], p: Vec3) -> Vec3 {
    (blend_matrix(matrices, joints, weights) * Vec4::from((p, 1.0))).truncate()
}

/// Every vertex of `mesh` skinned by `matrices` and placed by `model` (the CPU reference of
/// what the GPU draws).
#[must_use]
pub fn skin_positions(mesh: &SkinMesh, matrices: &[Mat4], model: Mat4) -> Vec<Vec3> {
    mesh.vertices
        .iter()
        .map(|v| model.transform_point3(skin_point(matrices, v.joints, v.weights, Vec3::from(v.position))))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh(joints: Vec<[u16; 4]>, weights: Vec<[f32; 4]>) -> SkinnedMesh {
        let n = joints.len();
        SkinnedMesh {
            name: "m/0".into(),
            positions: vec![Vec3::X; n],
            normals: vec![Vec3::Y; n],
            joints,
            weights,
            indices: (0..n as u32).collect(),
            color: [0.5, 0.5, 0.5, 1.0],
        }
    }

    #[test]
    fn blends_matrices_by_weight() {
        let m = [Mat4::from_translation(Vec3::Y), Mat4::from_translation(Vec3::Z * 2.0)];
        let p = skin_point(&m, [0, 1, 0, 0], [0.5, 0.5, 0.0, 0.0], Vec3::X);
        assert!((p - Vec3::new(1.0, 0.5, 1.0)).length() < 1e-6, "{p}");
        // One joint at full weight moves the point rigidly.
        let r = [Mat4::from_rotation_y(std::f32::consts::FRAC_PI_2)];
        let q = skin_point(&r, [0; 4], [1.0, 0.0, 0.0, 0.0], Vec3::X);
        assert!((q - Vec3::NEG_Z).length() < 1e-6, "{q}");
    }

    #[test]
    fn joins_meshes_and_refuses_joints_past_the_skin() {
        let a = mesh(vec![[0; 4]; 3], vec![[1.0, 0.0, 0.0, 0.0]; 3]);
        let joined = SkinMesh::new(&[a.clone(), a.clone()], 2).unwrap();
        assert_eq!(joined.vertices.len(), 6);
        assert_eq!(joined.indices, vec![0, 1, 2, 3, 4, 5]);
        assert_eq!(std::mem::size_of::<SkinVertex>(), 64);
        let bad = mesh(vec![[5, 0, 0, 0]], vec![[1.0, 0.0, 0.0, 0.0]]);
        assert!(SkinMesh::new(&[bad], 2).unwrap_err().contains("past the skin"));
        assert!(SkinMesh::new(&[a], MAX_SKIN_JOINTS + 1).unwrap_err().contains("at most"));
        // Each mesh made gets its own id.
        let (x, y) = (SkinMesh::new(&[], 1).unwrap(), SkinMesh::new(&[], 1).unwrap());
        assert_ne!(x.id, y.id);
    }
}
