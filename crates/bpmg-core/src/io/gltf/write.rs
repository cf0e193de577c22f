//! The glTF writer: one node per joint, a skin over them, a mesh of capsules (one per bone)
//! skinned to it, and the clip as one animation, in a single `.glb`.

use std::f32::consts::{FRAC_PI_2, TAU};
use std::io::{self, Write};
use std::path::Path;

use glam::{Mat4, Quat, Vec3};
use serde_json::{Value, json};

use crate::clip::Clip;
use crate::error::LoadError;
use crate::skeleton::Skeleton;

pub(super) const FLOAT: u32 = 5126;
pub(super) const UNSIGNED_SHORT: u32 = 5123;
pub(super) const UNSIGNED_INT: u32 = 5125;
pub(super) const ARRAY_BUFFER: u32 = 34962;
pub(super) const ELEMENT_ARRAY_BUFFER: u32 = 34963;

/// Capsule radius as a fraction of the skeleton's rest height (0.34 units on a 17-unit CMU
/// skeleton), so bones are visible whatever the file's units.
const RADIUS_OF_HEIGHT: f32 = 0.02;
/// Largest capsule radius as a fraction of its bone's length, so short bones stay bone-shaped.
const RADIUS_OF_LENGTH: f32 = 0.3;
/// Segments around a capsule and rings per hemisphere.
const SEGMENTS: usize = 8;
const HEMISPHERE_RINGS: usize = 3;

/// Writes `clip` on `skeleton` as binary glTF: joint nodes with the skeleton's names,
/// hierarchy, rest offsets and rest rotations; a skin over them; a mesh of capsules, each
/// skinned to the parent joint of its bone; and one animation with a rotation channel per
/// joint and translation channels for the motion root and every translation track, LINEAR,
/// keys at `frame / fps`.
///
/// Fails with [`io::ErrorKind::InvalidInput`] when the clip does not belong to the skeleton.
pub fn write_glb(skeleton: &Skeleton, clip: &Clip, out: &mut impl Write) -> io::Result<()> {
    if clip.joint_count() != skeleton.len() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "clip `{}` has {} joints, the skeleton {}",
                clip.name,
                clip.joint_count(),
                skeleton.len()
            ),
        ));
    }
    let mut bin = Bin::default();
    let (nodes, mesh_node) = nodes(skeleton);
    let mesh = mesh(skeleton, &mut bin)?;
    let inverse_bind: Vec<f32> = skeleton
        .rest_model_transforms()
        .iter()
        .flat_map(|m| Mat4::from(m.inverse()).to_cols_array())
        .collect();
    let inverse_bind = bin.floats(&inverse_bind, "MAT4", None, false);
    let animation = animation(skeleton, clip, &mut bin);
    let Bin { data, views, accessors } = bin;
    let document = json!({
        "asset": { "version": "2.0", "generator": concat!("bpmg-core ", env!("CARGO_PKG_VERSION")) },
        "scene": 0,
        "scenes": [{ "nodes": [0, mesh_node] }],
        "nodes": nodes,
        "meshes": [mesh],
        "skins": [{
            "name": "skeleton",
            "joints": (0..skeleton.len()).collect::<Vec<_>>(),
            "skeleton": 0,
            "inverseBindMatrices": inverse_bind,
        }],
        "animations": [animation],
        "buffers": [{ "byteLength": data.len() }],
        "bufferViews": views,
        "accessors": accessors,
    });
    out.write_all(&assemble_glb(&document, data)?)
}

/// A GLB file of `document` (its JSON chunk) and `data` (its binary chunk).
pub(super) fn assemble_glb(document: &Value, data: Vec<u8>) -> io::Result<Vec<u8>> {
    let mut text = serde_json::to_vec(document).map_err(io::Error::other)?;
    // Chunks are 4-byte aligned: JSON is padded with spaces, the binary chunk with zeros.
    text.resize(text.len().div_ceil(4) * 4, b' ');
    let mut data = data;
    data.resize(data.len().div_ceil(4) * 4, 0);
    let total = 12 + 8 + text.len() + 8 + data.len();
    let total = u32::try_from(total).map_err(|_| {
        io::Error::new(io::ErrorKind::InvalidInput, "the clip is too large for one GLB file (4 GiB)")
    })?;
    let mut glb = Vec::with_capacity(total as usize);
    glb.extend_from_slice(b"glTF");
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&total.to_le_bytes());
    glb.extend_from_slice(&(text.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&text);
    glb.extend_from_slice(&(data.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(&data);
    Ok(glb)
}

/// [`write_glb`] to a file.
pub fn write_glb_file(path: &Path, skeleton: &Skeleton, clip: &Clip) -> Result<(), LoadError> {
    let io_error = |source| LoadError::Io { path: path.to_owned(), source };
    let mut bytes = Vec::new();
    write_glb(skeleton, clip, &mut bytes).map_err(io_error)?;
    std::fs::write(path, bytes).map_err(io_error)
}

/// The binary chunk under construction, with its buffer views and accessors.
#[derive(Default)]
pub(super) struct Bin {
    pub(super) data: Vec<u8>,
    pub(super) views: Vec<Value>,
    pub(super) accessors: Vec<Value>,
}

fn components(ty: &str) -> usize {
    match ty {
        "VEC3" => 3,
        "VEC4" => 4,
        "MAT4" => 16,
        _ => 1,
    }
}

impl Bin {
    /// Appends `bytes` as a new buffer view, 4-byte aligned, and returns its index.
    pub(super) fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        self.data.resize(self.data.len().div_ceil(4) * 4, 0);
        let mut view = json!({ "buffer": 0, "byteOffset": self.data.len(), "byteLength": bytes.len() });
        if let Some(target) = target {
            view["target"] = json!(target);
        }
        self.data.extend_from_slice(bytes);
        self.views.push(view);
        self.views.len() - 1
    }

    pub(super) fn accessor(&mut self, view: usize, component: u32, count: usize, ty: &str) -> usize {
        self.accessors
            .push(json!({ "bufferView": view, "componentType": component, "count": count, "type": ty }));
        self.accessors.len() - 1
    }

    /// A float accessor in its own view; `bounds` adds the per-component min and max.
    pub(super) fn floats(&mut self, values: &[f32], ty: &str, target: Option<u32>, bounds: bool) -> usize {
        let n = components(ty);
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes, target);
        let index = self.accessor(view, FLOAT, values.len() / n, ty);
        if bounds {
            let mut min = vec![f32::INFINITY; n];
            let mut max = vec![f32::NEG_INFINITY; n];
            for element in values.chunks_exact(n) {
                for (c, v) in element.iter().enumerate() {
                    min[c] = min[c].min(*v);
                    max[c] = max[c].max(*v);
                }
            }
            self.accessors[index]["min"] = json!(min);
            self.accessors[index]["max"] = json!(max);
        }
        index
    }
}

/// Joint nodes (index = joint index) and the mesh node after them.
fn nodes(skeleton: &Skeleton) -> (Vec<Value>, usize) {
    let mut nodes: Vec<Value> = skeleton
        .joints()
        .iter()
        .map(|j| {
            let r = j.rest_rotation.normalize();
            json!({ "name": j.name, "translation": j.offset.to_array(), "rotation": r.to_array() })
        })
        .collect();
    for (j, node) in nodes.iter_mut().enumerate() {
        let children = skeleton.children(j);
        if !children.is_empty() {
            node["children"] = json!(children);
        }
    }
    // A skinned mesh node sits at the scene root: glTF ignores its transform.
    nodes.push(json!({ "name": "bones", "mesh": 0, "skin": 0 }));
    let mesh_node = nodes.len() - 1;
    (nodes, mesh_node)
}

/// Capsule geometry in the rest pose (model space), each vertex bound to one joint.
#[derive(Default)]
struct Geometry {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    joints: Vec<u16>,
    indices: Vec<u32>,
}

impl Geometry {
    /// A capsule around the segment `a → b` with radius `r`, skinned to `joint`.
    fn capsule(&mut self, a: Vec3, b: Vec3, r: f32, joint: u16) {
        let axis = (b - a).normalize();
        let u = axis.any_orthonormal_vector();
        let v = axis.cross(u);
        let first = self.positions.len() as u32;
        let mut push = |centre: Vec3, normal: Vec3| {
            self.positions.push(centre + r * normal);
            self.normals.push(normal.normalize());
            self.joints.push(joint);
        };
        push(a, -axis);
        // Rings from the bottom pole to the top one: a hemisphere around `a`, then one around
        // `b`; the two equators make the cylinder.
        for ring in 0..2 * HEMISPHERE_RINGS {
            let (centre, latitude) = if ring < HEMISPHERE_RINGS {
                (a, -FRAC_PI_2 + FRAC_PI_2 * (ring + 1) as f32 / HEMISPHERE_RINGS as f32)
            } else {
                (b, FRAC_PI_2 * (ring - HEMISPHERE_RINGS) as f32 / HEMISPHERE_RINGS as f32)
            };
            for s in 0..SEGMENTS {
                let theta = TAU * s as f32 / SEGMENTS as f32;
                let radial = theta.cos() * u + theta.sin() * v;
                push(centre, latitude.cos() * radial + latitude.sin() * axis);
            }
        }
        push(b, axis);
        let rings = 2 * HEMISPHERE_RINGS as u32;
        let segments = SEGMENTS as u32;
        let at = |ring: u32, s: u32| first + 1 + ring * segments + s % segments;
        let top = first + 1 + rings * segments;
        // Counter-clockwise seen from outside, as glTF front faces are.
        for s in 0..segments {
            self.indices.extend([first, at(0, s + 1), at(0, s)]);
            for ring in 0..rings - 1 {
                let (a0, a1, b0, b1) = (at(ring, s), at(ring, s + 1), at(ring + 1, s), at(ring + 1, s + 1));
                self.indices.extend([a0, a1, b1, a0, b1, b0]);
            }
            self.indices.extend([at(rings - 1, s), at(rings - 1, s + 1), top]);
        }
    }
}

/// One capsule per bone (parent to child, and joint to each end site), skinned wholly to the
/// joint whose rotation moves the bone.
fn geometry(skeleton: &Skeleton) -> Geometry {
    let rest = skeleton.rest_model_transforms();
    let height = skeleton.rest_height();
    let mut geometry = Geometry::default();
    let mut bone = |from: Vec3, to: Vec3, joint: usize| {
        let length = (to - from).length();
        // Zero-length bones (coincident joints) have no direction to draw.
        if length > 1e-4 * height {
            let r = (RADIUS_OF_HEIGHT * height).min(RADIUS_OF_LENGTH * length);
            geometry.capsule(from, to, r, joint as u16);
        }
    };
    for (j, joint) in skeleton.joints().iter().enumerate() {
        let here = Vec3::from(rest[j].translation);
        if let Some(p) = joint.parent {
            bone(Vec3::from(rest[p].translation), here, p);
        }
        for end in &joint.end_sites {
            bone(here, rest[j].transform_point3(*end), j);
        }
    }
    geometry
}

fn mesh(skeleton: &Skeleton, bin: &mut Bin) -> io::Result<Value> {
    let g = geometry(skeleton);
    if g.positions.is_empty() {
        // Unreachable for a valid skeleton (a positive rest height needs a bone), kept so that
        // the writer never emits an empty mesh.
        return Err(io::Error::new(io::ErrorKind::InvalidInput, "the skeleton has no bone to draw"));
    }
    let flat = |v: &[Vec3]| v.iter().flat_map(|p| p.to_array()).collect::<Vec<f32>>();
    let position = bin.floats(&flat(&g.positions), "VEC3", Some(ARRAY_BUFFER), true);
    let normal = bin.floats(&flat(&g.normals), "VEC3", Some(ARRAY_BUFFER), false);
    let joints: Vec<u8> = g.joints.iter().flat_map(|&j| [j, 0, 0, 0]).flat_map(u16::to_le_bytes).collect();
    let view = bin.view(&joints, Some(ARRAY_BUFFER));
    let joints = bin.accessor(view, UNSIGNED_SHORT, g.joints.len(), "VEC4");
    let weights: Vec<f32> = g.joints.iter().flat_map(|_| [1.0, 0.0, 0.0, 0.0]).collect();
    let weights = bin.floats(&weights, "VEC4", Some(ARRAY_BUFFER), false);
    let indices = if g.positions.len() <= usize::from(u16::MAX) {
        let bytes: Vec<u8> = g.indices.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect();
        let view = bin.view(&bytes, Some(ELEMENT_ARRAY_BUFFER));
        bin.accessor(view, UNSIGNED_SHORT, g.indices.len(), "SCALAR")
    } else {
        let bytes: Vec<u8> = g.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let view = bin.view(&bytes, Some(ELEMENT_ARRAY_BUFFER));
        bin.accessor(view, UNSIGNED_INT, g.indices.len(), "SCALAR")
    };
    Ok(json!({
        "name": "bones",
        "primitives": [{
            "attributes": { "POSITION": position, "NORMAL": normal, "JOINTS_0": joints, "WEIGHTS_0": weights },
            "indices": indices,
            "mode": 4,
        }],
    }))
}

fn animation(skeleton: &Skeleton, clip: &Clip, bin: &mut Bin) -> Value {
    let times: Vec<f32> = (0..clip.frames()).map(|f| f as f32 / clip.fps()).collect();
    let input = bin.floats(&times, "SCALAR", None, true);
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    let mut channel = |output: usize, node: usize, path: &str| {
        samplers.push(json!({ "input": input, "output": output, "interpolation": "LINEAR" }));
        channels.push(json!({ "sampler": samplers.len() - 1, "target": { "node": node, "path": path } }));
    };
    for joint in 0..skeleton.len() {
        let mut previous = Quat::IDENTITY;
        let mut values = Vec::with_capacity(4 * clip.frames());
        for f in 0..clip.frames() {
            // Consecutive keys on the same hemisphere, so that readers that interpolate
            // without taking the short way still do.
            let mut q = clip.rotations(f)[joint].normalize();
            if q.dot(previous) < 0.0 {
                q = -q;
            }
            previous = q;
            values.extend_from_slice(&q.to_array());
        }
        let output = bin.floats(&values, "VEC4", None, false);
        channel(output, joint, "rotation");
    }
    let flat = |v: &[Vec3]| v.iter().flat_map(|p| p.to_array()).collect::<Vec<f32>>();
    let root = bin.floats(&flat(clip.root_translations()), "VEC3", None, false);
    channel(root, skeleton.root(), "translation");
    for track in clip.translation_tracks() {
        if track.joint != skeleton.root() {
            let output = bin.floats(&flat(&track.values), "VEC3", None, false);
            channel(output, track.joint, "translation");
        }
    }
    json!({ "name": clip.name, "channels": channels, "samplers": samplers })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a failed unwrap is a failed test
mod tests {
    use super::*;
    use crate::skeleton::Joint;

    fn arm() -> Skeleton {
        let mut hand = Joint::new("hand", Some(1), Vec3::new(0.0, 2.0, 0.0));
        hand.end_sites.push(Vec3::new(0.5, 0.0, 0.0));
        let elbow = Joint {
            rest_rotation: Quat::from_rotation_z(0.4),
            ..Joint::new("elbow", Some(0), Vec3::new(0.0, 3.0, 0.0))
        };
        Skeleton::new(vec![Joint::new("root", None, Vec3::new(1.0, 0.0, 0.0)), elbow, hand], 0).unwrap()
    }

    #[test]
    fn capsules_face_outwards_and_are_unit_normal() {
        let g = geometry(&arm());
        assert_eq!(g.positions.len(), 3 * (2 + 2 * HEMISPHERE_RINGS * SEGMENTS));
        assert!(g.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-5));
        for tri in g.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| g.positions[tri[k] as usize]);
            let face = (b - a).cross(c - a);
            let outward: Vec3 = tri.iter().map(|&i| g.normals[i as usize]).sum();
            assert!(face.dot(outward) > 0.0, "triangle {tri:?} faces inwards");
        }
        // Bone root→elbow bound to root, elbow→hand to elbow, hand→end site to hand.
        let per = g.positions.len() / 3;
        assert!(g.joints[..per].iter().all(|&j| j == 0));
        assert!(g.joints[per..2 * per].iter().all(|&j| j == 1));
        assert!(g.joints[2 * per..].iter().all(|&j| j == 2));
    }

    #[test]
    fn rejects_a_clip_of_another_skeleton() {
        let clip = Clip::new("c", "w", 30.0, 1, vec![Vec3::ZERO], vec![Quat::IDENTITY], vec![]).unwrap();
        let e = write_glb(&arm(), &clip, &mut Vec::new()).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
    }
}
