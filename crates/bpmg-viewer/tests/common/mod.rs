//! What the viewer's test binaries share: an app built and waiting offscreen, and the wait for a
//! build in egui_kittest.

#![allow(dead_code, clippy::unwrap_used)]

use bpmg_viewer::app::{Config, ViewerApp};
use bpmg_viewer::headless::Offscreen;
use egui_kittest::Harness;

/// An offscreen app on `config`'s data, built and ready, on the external clock.
pub fn offscreen_app(config: Config) -> (Offscreen, ViewerApp) {
    let offscreen = Offscreen::new().expect("an adapter (lavapipe: apt-get install mesa-vulkan-drivers)");
    let mut app = ViewerApp::new(config, Some(offscreen.render_state()));
    app.use_external_clock();
    app.wait_for_build();
    assert!(app.world.is_some(), "build failed: {:?}", app.errors);
    (offscreen, app)
}

/// Steps `harness` until its background build is done (the UI stays live meanwhile), and
/// checks that it built.
pub fn wait_for_build(harness: &mut Harness<'static, ViewerApp>) {
    for _ in 0..3000 {
        harness.step();
        if harness.state().job.is_none() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(harness.state().world.is_some(), "build failed: {:?}", harness.state().errors);
}
