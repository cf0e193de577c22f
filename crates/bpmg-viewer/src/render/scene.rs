//! The owned, per-frame description of what the 3D view draws, and the orbit camera.
//!
//! The UI builds a [`SceneSnapshot`] every frame and moves it into the paint callback, so the
//! GPU side never reads application state.

use glam::{Mat4, Vec3};

/// A bone: a cylinder from `a` to `b` (world metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bone {
    /// Start (the parent joint).
    pub a: Vec3,
    /// End (the child joint or end site).
    pub b: Vec3,
    /// Radius in metres.
    pub radius: f32,
    /// Linear RGB.
    pub colour: [f32; 3],
}

/// A joint: a sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ball {
    /// Centre (world metres).
    pub centre: Vec3,
    /// Radius in metres.
    pub radius: f32,
    /// Linear RGB.
    pub colour: [f32; 3],
}

/// A line segment vertex pair, drawn one pixel wide and unlit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Start.
    pub a: Vec3,
    /// End.
    pub b: Vec3,
    /// Linear RGBA.
    pub colour: [f32; 4],
}

/// View and projection of one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraMatrices {
    /// Projection × view (wgpu clip space, depth 0..1).
    pub view_proj: Mat4,
    /// Eye position in world space.
    pub eye: Vec3,
}

/// Everything the 3D view draws in one frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneSnapshot {
    /// Size of the view in physical pixels; the callback renders its offscreen target at it.
    pub size_px: [u32; 2],
    /// Camera; `None` draws only the background.
    pub camera: Option<CameraMatrices>,
    /// Bones of every character.
    pub bones: Vec<Bone>,
    /// Joints of every character.
    pub balls: Vec<Ball>,
    /// Grid, trails and other lines.
    pub segments: Vec<Segment>,
    /// Skinned characters (drawn lit and depth-tested with the rest).
    pub skinned: Vec<super::skin::SkinnedDraw>,
    /// Bones drawn over everything else (the skeleton overlay on skinned characters): they
    /// occlude one another but nothing else occludes them.
    pub overlay_bones: Vec<Bone>,
    /// Joints drawn over everything else, as [`overlay_bones`](Self::overlay_bones).
    pub overlay_balls: Vec<Ball>,
}

/// An orbit camera around a target point that follows the character.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCamera {
    /// Heading of the eye around the target, radians (0 looks along −Z).
    pub yaw: f32,
    /// Elevation of the eye, radians, kept within (−1.5, 1.5).
    pub pitch: f32,
    /// Distance from eye to target in metres, kept within [0.5, 100].
    pub distance: f32,
    /// The point looked at (world metres).
    pub target: Vec3,
    /// Vertical field of view, radians.
    pub fov_y: f32,
}

impl Default for OrbitCamera {
    fn default() -> Self {
        Self { yaw: 0.6, pitch: 0.3, distance: 3.2, target: Vec3::new(0.0, 0.9, 0.0), fov_y: 0.8 }
    }
}

impl OrbitCamera {
    /// Eye position.
    #[must_use]
    pub fn eye(&self) -> Vec3 {
        let dir =
            Vec3::new(self.pitch.cos() * self.yaw.sin(), self.pitch.sin(), self.pitch.cos() * self.yaw.cos());
        self.target + dir * self.distance
    }

    /// Rotates by a mouse drag (radians) and keeps the pitch off the poles.
    pub fn orbit(&mut self, d_yaw: f32, d_pitch: f32) {
        self.yaw -= d_yaw;
        self.pitch = (self.pitch + d_pitch).clamp(-1.4, 1.4);
    }

    /// Zooms by a factor (< 1 comes closer).
    pub fn zoom(&mut self, factor: f32) {
        if factor.is_finite() && factor > 0.0 {
            self.distance = (self.distance * factor).clamp(0.5, 100.0);
        }
    }

    /// Matrices for a view of `aspect` = width / height.
    #[must_use]
    pub fn matrices(&self, aspect: f32) -> CameraMatrices {
        let eye = self.eye();
        let view = glam::camera::rh::view::look_at_mat4(eye, self.target, Vec3::Y);
        let aspect = if aspect.is_finite() && aspect > 0.0 { aspect } else { 1.0 };
        let proj = glam::camera::rh::proj::directx::perspective(self.fov_y, aspect, 0.05, 200.0);
        CameraMatrices { view_proj: proj * view, eye }
    }
}

/// Grid lines on the ground (y = 0) around `centre`, snapped to whole metres so the grid does
/// not slide with the character: the character's motion is read against it.
pub fn push_grid(out: &mut Vec<Segment>, centre: Vec3, half_extent_m: i32) {
    let (cx, cz) = (centre.x.round() as i32, centre.z.round() as i32);
    let e = half_extent_m as f32;
    for k in -half_extent_m..=half_extent_m {
        let major = (k + cx) % 5 == 0;
        let colour = if major { [0.42, 0.42, 0.46, 1.0] } else { [0.24, 0.24, 0.27, 1.0] };
        let x = (cx + k) as f32;
        out.push(Segment {
            a: Vec3::new(x, 0.0, cz as f32 - e),
            b: Vec3::new(x, 0.0, cz as f32 + e),
            colour,
        });
        let major = (k + cz) % 5 == 0;
        let colour = if major { [0.42, 0.42, 0.46, 1.0] } else { [0.24, 0.24, 0.27, 1.0] };
        let z = (cz + k) as f32;
        out.push(Segment {
            a: Vec3::new(cx as f32 - e, 0.0, z),
            b: Vec3::new(cx as f32 + e, 0.0, z),
            colour,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_projects_target_to_centre() {
        let cam = OrbitCamera::default();
        let m = cam.matrices(16.0 / 9.0);
        let p = m.view_proj.project_point3(cam.target);
        assert!(p.x.abs() < 1e-4 && p.y.abs() < 1e-4, "{p:?}");
        assert!(p.z > 0.0 && p.z < 1.0, "depth in 0..1: {p:?}");
        // A point above the target is higher on screen.
        let up = m.view_proj.project_point3(cam.target + Vec3::Y * 0.5);
        assert!(up.y > 0.0);
        assert!((m.eye - cam.target).length() - cam.distance < 1e-4);
    }

    #[test]
    fn camera_clamps() {
        let mut cam = OrbitCamera::default();
        cam.orbit(0.0, 10.0);
        assert!(cam.pitch <= 1.4);
        cam.zoom(1e-9);
        assert!(cam.distance >= 0.5);
        cam.zoom(f32::NAN);
        assert!(cam.distance >= 0.5);
    }
}
