//! The `bpmg synth --steer` parser on arbitrary text: entries or an error naming the entry,
//! never a panic. Accepted entries have finite times ≥ 0 that do not decrease, finite headings,
//! and speeds that are finite numbers ≥ 0 or non-empty gait names.

#![no_main]

use bpmg_core::runtime::{SteerEntry, SteerSpeed, parse_steer_script};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match parse_steer_script(text) {
        Ok(entries) => {
            let mut last = 0.0_f32;
            for e in &entries {
                let at = e.at_s();
                assert!(at.is_finite() && at >= last, "time {at} after {last}");
                last = at;
                match e {
                    SteerEntry::Heading { degrees, .. } => assert!(degrees.is_finite(), "{degrees}"),
                    SteerEntry::Speed { speed: SteerSpeed::Value(v), .. } => {
                        assert!(v.is_finite() && *v >= 0.0, "speed {v}")
                    }
                    SteerEntry::Speed { speed: SteerSpeed::Gait(name), .. } => {
                        assert!(!name.is_empty() && name.trim() == name, "gait {name:?}")
                    }
                }
            }
        }
        Err(message) => assert!(message.starts_with("entry "), "{message}"),
    }
});
