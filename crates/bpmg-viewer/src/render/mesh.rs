//! Unit meshes drawn instanced: a sphere (joints) and an open cylinder (bones).

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// A mesh vertex: position and normal in the unit mesh's frame.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct MeshVertex {
    /// Position.
    pub position: [f32; 3],
    /// Unit normal.
    pub normal: [f32; 3],
}

/// Indexed triangles.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// Vertices.
    pub vertices: Vec<MeshVertex>,
    /// Counter-clockwise triangles seen from outside.
    pub indices: Vec<u32>,
}

/// A UV sphere of radius 1 centred on the origin.
#[must_use]
pub fn sphere(rings: u32, segments: u32) -> Mesh {
    let mut mesh = Mesh::default();
    for r in 0..=rings {
        let theta = std::f32::consts::PI * r as f32 / rings as f32;
        for s in 0..=segments {
            let phi = std::f32::consts::TAU * s as f32 / segments as f32;
            let n = Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
            mesh.vertices.push(MeshVertex { position: n.to_array(), normal: n.to_array() });
        }
    }
    let row = segments + 1;
    for r in 0..rings {
        for s in 0..segments {
            let (a, b) = (r * row + s, (r + 1) * row + s);
            mesh.indices.extend_from_slice(&[a, a + 1, b, a + 1, b + 1, b]);
        }
    }
    mesh
}

/// An open cylinder of radius 1 along +Y from y = 0 to y = 1. Bones are capped by the joint
/// spheres at both ends, so together they read as capsules.
#[must_use]
pub fn cylinder(segments: u32) -> Mesh {
    let mut mesh = Mesh::default();
    for s in 0..=segments {
        let phi = std::f32::consts::TAU * s as f32 / segments as f32;
        let n = Vec3::new(phi.cos(), 0.0, phi.sin());
        for y in [0.0, 1.0] {
            mesh.vertices.push(MeshVertex { position: [n.x, y, n.z], normal: n.to_array() });
        }
    }
    for s in 0..segments {
        let (a, b) = (2 * s, 2 * s + 2);
        mesh.indices.extend_from_slice(&[a, a + 1, b, a + 1, b + 1, b]);
    }
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meshes_are_closed_and_unit() {
        let s = sphere(8, 12);
        assert_eq!(s.vertices.len(), 9 * 13);
        assert_eq!(s.indices.len(), 8 * 12 * 6);
        assert!(s.indices.iter().all(|&i| (i as usize) < s.vertices.len()));
        for v in &s.vertices {
            assert!((Vec3::from(v.position).length() - 1.0).abs() < 1e-5);
        }
        let c = cylinder(12);
        assert!(c.indices.iter().all(|&i| (i as usize) < c.vertices.len()));
        assert!(c.vertices.iter().all(|v| v.position[1] == 0.0 || v.position[1] == 1.0));
    }

    #[test]
    fn sphere_triangles_face_outwards() {
        let s = sphere(6, 8);
        for t in s.indices.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| Vec3::from(s.vertices[i as usize].position));
            let n = (b - a).cross(c - a);
            // Degenerate triangles at the poles have no direction.
            if n.length() > 1e-6 {
                assert!(n.dot(a + b + c) > 0.0, "inward triangle {t:?}");
            }
        }
    }
}
