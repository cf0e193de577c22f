//! The viewer's `--demo` data and its own tests' data, for a first look when no data folder is
//! at hand: the core's procedural locomotion ([`bpmg_core::generate`], the generator behind
//! `bpmg generate` and `assets/locomotion`), with short clips. Real data comes from
//! `assets/locomotion` or `--data`.

use bpmg_core::MotionSet;
use bpmg_core::generate::{GenerateConfig, generate_locomotion};

/// Gait cycles per demo clip: enough for loops and transitions, quick to build.
const CYCLES: usize = 3;

/// The demo motion set: the generator's four behaviours (`walk`, `run`, `long_step_walk`,
/// `slow_walk`), [`CYCLES`] gait cycles each, at 60 fps.
///
/// # Panics
/// Never: the configuration is a valid constant.
#[must_use]
pub fn motion_set() -> MotionSet {
    let config = GenerateConfig { cycles: CYCLES, ..GenerateConfig::default() };
    #[allow(clippy::expect_used)] // A constant, valid configuration.
    generate_locomotion(&config).expect("the demo configuration is valid")
}

#[cfg(test)]
mod tests {
    #[test]
    fn demo_is_valid() {
        let set = super::motion_set();
        assert_eq!(set.behaviours(), bpmg_core::generate::BEHAVIOURS);
        assert!(set.clips().iter().all(|c| c.frames() > 60));
    }
}
