//! The 3D view: an owned per-frame [`scene::SceneSnapshot`] and the wgpu pipeline that draws it
//! inside egui ([`gpu`]); skinned characters are [`skin`] meshes. Shaders live beside this file
//! as WGSL.

pub mod gpu;
mod gpu_skin;
pub mod mesh;
pub mod scene;
pub mod skin;
