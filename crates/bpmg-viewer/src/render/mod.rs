//! The 3D view: an owned per-frame [`scene::SceneSnapshot`] and the wgpu pipeline that draws it
//! inside egui ([`gpu`]). Shaders live beside this file as WGSL.

pub mod gpu;
pub mod mesh;
pub mod scene;
