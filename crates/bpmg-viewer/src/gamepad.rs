//! A gamepad's left stick through [`gilrs`], the Rust ecosystem's gamepad library: read once a
//! frame by the windowed viewer and handed to [`crate::app::ViewerApp::set_stick`]. No pad (or
//! no gamepad support on the platform) leaves the keys, said once in the log.

use crate::steer::Stick;

/// The first connected gamepad's left stick, polled each frame.
#[derive(Debug)]
pub struct Gamepad {
    gilrs: gilrs::Gilrs,
    /// Whether "no pad" was already said (it is said once, and again after a pad leaves).
    said_none: bool,
}

impl Gamepad {
    /// Opens the platform's gamepad input; `None` (logged) where there is none.
    #[must_use]
    pub fn open() -> Option<Self> {
        match gilrs::Gilrs::new() {
            Ok(gilrs) => Some(Self { gilrs, said_none: false }),
            Err(e) => {
                tracing::info!("no gamepad input ({e}): keys only");
                None
            }
        }
    }

    /// The left stick of the first connected pad (`x` right, `y` forward), `None` without one.
    pub fn stick(&mut self) -> Option<Stick> {
        while let Some(event) = self.gilrs.next_event() {
            match event.event {
                gilrs::EventType::Connected => {
                    let name = self.gilrs.gamepad(event.id).name().to_owned();
                    tracing::info!("gamepad connected: {name} (left stick steers)");
                    self.said_none = false;
                }
                gilrs::EventType::Disconnected => tracing::info!("gamepad disconnected"),
                _ => {}
            }
        }
        let Some((_, pad)) = self.gilrs.gamepads().find(|(_, g)| g.is_connected()) else {
            if !self.said_none {
                tracing::info!("no gamepad connected: keys only (WASD / arrows)");
                self.said_none = true;
            }
            return None;
        };
        Some(Stick { x: pad.value(gilrs::Axis::LeftStickX), y: pad.value(gilrs::Axis::LeftStickY) })
    }
}
