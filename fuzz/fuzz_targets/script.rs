//! The `bpmg synth --script` parser on arbitrary text: requests or an error, never a panic.
//! Accepted requests have non-empty names without surrounding whitespace and finite,
//! non-negative, non-decreasing times; error positions lie inside the text.

#![no_main]

use bpmg_core::runtime::{ScriptError, parse_script};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match parse_script(text) {
        Ok(requests) => {
            let mut last = 0.0_f32;
            for entry in &requests {
                let (name, time) = (&entry.behaviour, entry.time_s);
                assert!(
                    !name.is_empty() && name.trim() == name && !name.contains([',', '@']),
                    "name {name:?}"
                );
                for part in &entry.parts {
                    assert!(!part.is_empty() && part.trim() == part, "part {part:?}");
                }
                assert!(time.is_finite() && time >= last, "time {time} after {last}");
                last = time;
            }
        }
        Err(
            ScriptError::Malformed { position, .. }
            | ScriptError::BadTime { position, .. }
            | ScriptError::OutOfOrder { position, .. },
        ) => assert!(position <= text.len(), "position {position} in {} bytes", text.len()),
        Err(ScriptError::Empty) => {}
        Err(e) => panic!("an error this target does not know: {e}"),
    }
});
