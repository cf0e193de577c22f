//! The `behaviours.toml` manifest parser on arbitrary text: a manifest or an error naming the
//! line, never a panic or a hang.

#![no_main]

use std::path::Path;

use bpmg_core::error::LoadError;
use bpmg_core::io::Manifest;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match Manifest::parse(text, Path::new("behaviours.toml")) {
        Ok(_) => {}
        Err(LoadError::Manifest { line, .. }) => {
            // The line is 1-based (0 when unknown) and lies in the text.
            assert!(line <= text.matches('\n').count() + 1, "line {line}");
        }
        Err(other) => panic!("unexpected error kind: {other}"),
    }
});
