//! # bpmg-viewer
//!
//! An eframe + egui viewer for body part motion graphs: number keys request behaviours, and the
//! 3D view shows how the character (or an SMG and a BPMG character side by side) reacts. The
//! modules follow the data: [`state`] holds what the user chose, [`sim`] ticks the characters
//! at a fixed step, [`render`] draws them with wgpu inside an egui paint callback, [`ui`] lays
//! out the panels, and [`app`] ties them together. [`character`] draws the user's own skinned
//! character (`--character`), retargeted from the data's skeleton. [`headless`] renders the app
//! to a PNG with no window.

#![warn(missing_docs)]

pub mod app;
pub mod character;
pub mod data;
pub mod demo;
pub mod figure;
pub mod gamepad;
pub mod headless;
pub mod jobs;
pub mod render;
pub mod sim;
pub mod state;
pub mod steer;
pub mod ui;

pub use app::{Config, ViewerApp};
