//! Inputs that once crashed, hung or over-allocated a reader, or that hit one of its limits,
//! kept in `tests/regressions/<target>/` (minimised by hand or by the fuzzers of `fuzz/`).
//! Every file must be rejected with a clean, typed error whose message names the problem, in
//! bounded time. Each folder's README says what each file is.
//!
//! The BVH files have their own test (`tests/bvh/malformed.rs`).

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use bpmg_core::GraphSet;
use bpmg_core::io::Manifest;
use bpmg_core::runtime::parse_script;

/// A reader that takes more than this on a file of a few kilobytes is hung, whatever the
/// build profile: the files here are tiny and every reader is linear in its input.
const HANG: Duration = Duration::from_secs(20);

fn dir(target: &str) -> PathBuf {
    bpmg_testing::workspace_root().join("tests/regressions").join(target)
}

/// Runs every file of `tests/regressions/<target>/` (except README.md) through `read`, which
/// returns the error message or `None` if it accepted the file. Every file on disk must be in
/// `expected`, with a substring its error message must contain.
fn check(target: &str, expected: &[(&str, &str)], read: fn(&[u8], &Path) -> Option<String>) {
    let dir = dir(target);
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "README.md")
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = expected.iter().map(|(n, _)| (*n).to_owned()).collect();
    listed.sort();
    assert_eq!(on_disk, listed, "every file in {} has an expected error", dir.display());
    for &(name, needle) in expected {
        let path = dir.join(name);
        let bytes = std::fs::read(&path).unwrap();
        // The reader runs on its own thread so that a hang fails the test instead of stalling it.
        let (tx, rx) = mpsc::channel();
        let p = path.clone();
        std::thread::spawn(move || {
            let _ = tx.send(read(&bytes, &p));
        });
        let message = match rx.recv_timeout(HANG) {
            Ok(Some(m)) => m,
            Ok(None) => panic!("{name}: accepted, but it is a broken file"),
            Err(mpsc::RecvTimeoutError::Timeout) => panic!("{name}: no answer within {HANG:?}"),
            Err(mpsc::RecvTimeoutError::Disconnected) => panic!("{name}: the reader panicked"),
        };
        assert!(message.contains(needle), "{name}: error `{message}` does not mention `{needle}`");
    }
}

#[test]
fn gltf_regressions_fail_cleanly() {
    check(
        "gltf",
        &[
            ("huge_accessor_count.gltf", "4000000000 elements, more than the limit"),
            ("too_long_animation.gltf", "more frames than the limit"),
            ("long_sparse_animation.gltf", "keys per channel: sampling it at 60 fps needs 960001 frames"),
        ],
        |bytes, path| {
            let e = bpmg_core::io::gltf::parse(bytes, path, None).err()?.to_string();
            assert!(e.contains(&path.display().to_string()), "the error names the file: {e}");
            Some(e)
        },
    );
}

#[test]
fn graph_file_regressions_fail_cleanly() {
    check(
        "graph_file",
        &[
            // Version-1 files: refused for their version (see the folder's README).
            ("empty_clip_offsets.bpmg", "format version 1; this build reads version 3"),
            ("garbage_payload.bpmg", "payload does not decode"),
            ("huge_payload_length.bpmg", "truncated"),
            ("other_version.bpmg", "format version 7"),
            ("truncated_header.bpmg", "truncated"),
            ("version_1_smg.bpmg", "format version 1; this build reads version 3"),
        ],
        |bytes, _| GraphSet::load(bytes).err().map(|e| e.to_string()),
    );
}

#[test]
fn manifest_regressions_fail_cleanly() {
    check(
        "manifest",
        &[
            ("deep_inline_tables.toml", "max recursion depth"),
            ("deep_nesting.toml", "max recursion depth"),
            ("unknown_field.toml", "speed"),
        ],
        |bytes, path| {
            let text = std::str::from_utf8(bytes).unwrap();
            let e = Manifest::parse(text, path).err()?.to_string();
            assert!(e.contains(&path.display().to_string()), "the error names the file: {e}");
            Some(e)
        },
    );
}

#[test]
fn script_regressions_fail_cleanly() {
    check("script", &[("bad_time.txt", "`1e39` is not a time")], |bytes, _| {
        parse_script(std::str::from_utf8(bytes).unwrap()).err().map(|e| e.to_string())
    });
}
