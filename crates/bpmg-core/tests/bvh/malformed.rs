//! Malformed input: each broken file fails with a specific error kind at a specific line, and
//! no input panics, overflows the stack or allocates beyond the limits.

use std::path::Path;

use bpmg_core::LoadError;
use bpmg_core::io::bvh::{self, BvhErrorKind as K};

use super::{parse_str, static_root_file};

/// A small valid file; the broken cases below are edits of it. Line numbers in comments.
const BASE: &str = "HIERARCHY
ROOT Hips
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
\tJOINT Spine
\t{
\t\tOFFSET 0 5 0
\t\tCHANNELS 3 Zrotation Yrotation Xrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 5 0
\t\t}
\t}
}
MOTION
Frames: 2
Frame Time: 0.0333333
0 10 0 0 0 0 0 0 0
1 10 0 0 5 0 0 0 10
";

/// `BASE` with line `line` (1-based) replaced by `with`.
fn replace_line(line: usize, with: &str) -> String {
    let mut lines: Vec<&str> = BASE.lines().collect();
    lines[line - 1] = with;
    lines.join("\n") + "\n"
}

/// `BASE` cut after `lines` whole lines.
fn first_lines(lines: usize) -> String {
    BASE.lines().take(lines).map(|l| format!("{l}\n")).collect()
}

/// Whether `bytes` fails with exactly `kind` at `line` (and `column` when given): `Err` says how
/// it differs.
fn verdict(name: &str, bytes: &[u8], kind: K, line: usize, column: Option<usize>) -> Result<(), String> {
    let path = Path::new("broken.bvh");
    match bvh::parse(bytes, path) {
        Err(LoadError::Bvh { path: p, line: l, column: c, kind: k }) => {
            let mut wrong = Vec::new();
            if p != path {
                wrong.push(format!("path {} (expected {})", p.display(), path.display()));
            }
            if k != kind {
                wrong.push(format!("kind {k:?} (expected {kind:?})"));
            }
            if l != line {
                wrong.push(format!("line {l} (expected {line})"));
            }
            if column.is_some_and(|column| c != column) {
                wrong.push(format!("column {c} (expected {column:?})"));
            }
            let message = LoadError::Bvh { path: p, line: l, column: c, kind: k }.to_string();
            if !message.starts_with(&format!("broken.bvh:{l}:{c}: ")) {
                wrong.push(format!("message `{message}`"));
            }
            if wrong.is_empty() { Ok(()) } else { Err(format!("{name}: {}", wrong.join(", "))) }
        }
        Err(other) => Err(format!("{name}: expected a BVH error, got {other}")),
        Ok(_) => Err(format!("{name}: parsed")),
    }
}

/// Asserts that `bytes` fails with exactly `kind` at `line` (and `column` when given).
fn check(name: &str, bytes: &[u8], kind: K, line: usize, column: Option<usize>) {
    if let Err(e) = verdict(name, bytes, kind, line, column) {
        panic!("{e}");
    }
}

fn unexpected(expected: &'static str, found: &str) -> K {
    K::UnexpectedToken { expected, found: found.to_owned() }
}

#[test]
fn base_file_is_valid() {
    let (s, c) = parse_str(BASE).unwrap();
    assert_eq!((s.len(), c.frames(), c.fps()), (2, 2, 30.0));
}

/// Name, file, expected kind, line, column.
type Case = (&'static str, Vec<u8>, K, usize, Option<usize>);

#[test]
fn malformed_files_fail_with_kind_and_line() {
    let body = "JOINT, End Site or }";
    let cases: Vec<Case> = vec![
        ("empty file", vec![], K::UnexpectedEof { expected: "HIERARCHY" }, 1, Some(1)),
        (
            "misspelt HIERARCHY",
            replace_line(1, "HIERACHY").into(),
            unexpected("HIERARCHY", "HIERACHY"),
            1,
            Some(1),
        ),
        ("JOINT before ROOT", replace_line(2, "JOINT Hips").into(), unexpected("ROOT", "JOINT"), 2, Some(1)),
        (
            "truncated in the hierarchy",
            first_lines(9).into(),
            K::UnexpectedEof { expected: body },
            10,
            Some(1),
        ),
        (
            "truncated in a CHANNELS line",
            BASE[..BASE.find("Yposition").unwrap() + 9].into(),
            K::UnexpectedEof { expected: "a channel name" },
            5,
            Some(32),
        ),
        (
            "truncated before MOTION",
            first_lines(15).into(),
            K::UnexpectedEof { expected: "MOTION" },
            16,
            Some(1),
        ),
        (
            "truncated in the motion header",
            first_lines(17).into(),
            K::UnexpectedEof { expected: "Frame Time:" },
            18,
            Some(1),
        ),
        (
            "truncated motion lines",
            first_lines(19).into(),
            K::FrameCountMismatch { declared: 2, found: 1 },
            20,
            Some(1),
        ),
        (
            "truncated in the middle of a motion line",
            BASE[..BASE.len() - 6].into(),
            K::WrongValueCount { expected: 9, found: 7 },
            20,
            Some(15),
        ),
        (
            "not UTF-8",
            BASE.replacen("Spine", "Sp\u{1}ne", 1).replace('\u{1}', "").into(),
            K::NotUtf8,
            0,
            None,
        ),
        (
            "OFFSET word",
            replace_line(8, "\t\tOFFSET 0 five 0").into(),
            K::BadNumber { text: "five".into() },
            8,
            Some(12),
        ),
        (
            "OFFSET NaN",
            replace_line(4, "\tOFFSET NaN 0 0").into(),
            K::NonFinite { text: "NaN".into() },
            4,
            Some(9),
        ),
        (
            "OFFSET 1e40",
            replace_line(8, "\t\tOFFSET 0 1e40 0").into(),
            K::OutOfRange { value: 1e40 },
            8,
            Some(12),
        ),
        (
            "motion 1e40",
            replace_line(20, "1 10 0 0 5 1e40 0 0 10").into(),
            K::OutOfRange { value: 1e40 },
            20,
            Some(12),
        ),
        (
            "motion nan",
            replace_line(19, "0 10 0 nan 0 0 0 0 0").into(),
            K::NonFinite { text: "nan".into() },
            19,
            Some(8),
        ),
        (
            "motion inf",
            replace_line(19, "0 10 0 0 0 0 0 0 -inf").into(),
            K::NonFinite { text: "-inf".into() },
            19,
            Some(18),
        ),
        (
            "motion word",
            replace_line(20, "1 10 0 0 5 0 0 0 1O").into(),
            K::BadNumber { text: "1O".into() },
            20,
            Some(18),
        ),
        (
            "a motion line short of values",
            replace_line(20, "1 10 0 0 5 0 0 0").into(),
            K::WrongValueCount { expected: 9, found: 8 },
            20,
            Some(17),
        ),
        (
            "a motion line with extra values",
            replace_line(19, "0 10 0 0 0 0 0 0 0 7 8").into(),
            K::WrongValueCount { expected: 9, found: 11 },
            19,
            Some(20),
        ),
        (
            "more frames than declared",
            replace_line(17, "Frames: 1").into(),
            K::FrameCountMismatch { declared: 1, found: 2 },
            20,
            Some(1),
        ),
        (
            "fewer frames than declared",
            replace_line(17, "Frames: 5").into(),
            K::FrameCountMismatch { declared: 5, found: 2 },
            21,
            Some(1),
        ),
        ("Frames: 0", replace_line(17, "Frames: 0").into(), K::NoFrames, 17, Some(9)),
        (
            "Frames: absurd",
            replace_line(17, "Frames: 99999999999").into(),
            K::TooManyFrames { frames: 99_999_999_999, limit: bpmg_core::limits::MAX_FRAMES },
            17,
            Some(9),
        ),
        (
            "Frames: negative",
            replace_line(17, "Frames: -2").into(),
            K::BadNumber { text: "-2".into() },
            17,
            Some(9),
        ),
        (
            "Frames misspelt",
            replace_line(17, "Frame: 2").into(),
            unexpected("Frames:", "Frame:"),
            17,
            Some(1),
        ),
        (
            "Frame Time: 0",
            replace_line(18, "Frame Time: 0").into(),
            K::BadFrameTime { value: 0.0 },
            18,
            Some(13),
        ),
        (
            "Frame Time: negative",
            replace_line(18, "Frame Time: -0.01").into(),
            K::BadFrameTime { value: -0.01 },
            18,
            Some(13),
        ),
        (
            "junk after the frame time",
            replace_line(18, "Frame Time: 0.01 fps").into(),
            unexpected("the end of the line after the frame time", "fps"),
            18,
            Some(18),
        ),
        (
            "CHANNELS 7",
            replace_line(5, "\tCHANNELS 7 Xposition").into(),
            K::BadChannelCount { text: "7".into() },
            5,
            Some(11),
        ),
        (
            "CHANNELS x",
            replace_line(9, "\t\tCHANNELS three").into(),
            K::BadChannelCount { text: "three".into() },
            9,
            Some(12),
        ),
        (
            "bad channel name",
            replace_line(9, "\t\tCHANNELS 3 Zrotation Yrotation Wrotation").into(),
            K::BadChannelName { name: "Wrotation".into() },
            9,
            Some(34),
        ),
        (
            "duplicate channel",
            replace_line(9, "\t\tCHANNELS 3 Zrotation Zrotation Xrotation").into(),
            K::DuplicateChannel { name: "Zrotation".into() },
            9,
            Some(24),
        ),
        (
            "CHANNELS count larger than the list",
            replace_line(9, "\t\tCHANNELS 4 Zrotation Yrotation Xrotation").into(),
            K::ChannelCountMismatch { declared: 4, found: 3 },
            10,
            Some(3),
        ),
        (
            "duplicate joint",
            replace_line(6, "\tJOINT Hips").into(),
            K::DuplicateJoint { name: "Hips".into() },
            6,
            Some(8),
        ),
        ("joint without a name", replace_line(6, "\tJOINT").into(), K::MissingName, 6, Some(2)),
        ("missing brace", replace_line(7, "\t(").into(), unexpected("{", "("), 7, Some(2)),
        (
            "missing OFFSET",
            replace_line(8, "\t\tOFSET 0 5 0").into(),
            unexpected("OFFSET", "OFSET"),
            8,
            Some(3),
        ),
        (
            "stray word in a joint",
            replace_line(10, "\t\tEnd Sight").into(),
            unexpected("Site", "Sight"),
            10,
            Some(7),
        ),
        (
            "unknown keyword in a joint",
            replace_line(10, "\t\tBONE x").into(),
            unexpected(body, "BONE"),
            10,
            Some(3),
        ),
        ("extra closing brace", replace_line(16, "}").into(), unexpected("MOTION", "}"), 16, Some(1)),
        (
            "second ROOT",
            replace_line(16, "ROOT Other").into(),
            K::SecondRoot { name: "Other".into() },
            16,
            Some(1),
        ),
    ];
    // Every case runs, and every failure is reported, not only the first.
    let mut names = std::collections::HashSet::new();
    let mut failures = Vec::new();
    for (name, bytes, kind, line, column) in cases {
        if !names.insert(name) {
            failures.push(format!("{name}: the case name is used twice"));
        }
        let result = if name == "not UTF-8" {
            // A Latin-1 byte in a joint name: real invalid UTF-8, not a replacement character.
            let mut bytes = BASE.as_bytes().to_vec();
            let at = BASE.find("Spine").unwrap() + 2;
            bytes[at] = 0xff;
            verdict(name, &bytes, kind, 6, Some(10))
        } else {
            verdict(name, &bytes, kind, line, column)
        };
        failures.extend(result.err());
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        names.len(),
        failures.join("\n")
    );
    assert!(names.len() >= 20);
}

#[test]
fn a_million_nested_joints_is_a_depth_error() {
    let mut text = String::from("HIERARCHY\nROOT j0\n{\nOFFSET 0 1 0\n");
    for i in 1..1_000_000 {
        text.push_str(&format!("JOINT j{i}\n{{\nOFFSET 0 1 0\n"));
    }
    // Joint i's keyword is on line 2 + 3i; the root and 255 joints fill the allowed depth.
    let limit = bpmg_core::limits::MAX_DEPTH;
    check("deep joints", text.as_bytes(), K::TooDeep { limit }, 2 + 3 * limit, Some(1));
}

#[test]
fn a_million_nested_braces_is_an_error_not_a_stack_overflow() {
    let text = format!("HIERARCHY\nROOT a\n{}", "{\n".repeat(1_000_000));
    check("braces", text.as_bytes(), unexpected("OFFSET", "{"), 4, Some(1));
    let text = format!("HIERARCHY\nROOT a\n{{\nOFFSET 0 1 0\n{}", "}".repeat(1_000_000));
    check("closing braces", text.as_bytes(), unexpected("MOTION", "}"), 5, Some(2));
}

#[test]
fn too_many_joints_is_a_limit_error() {
    let limit = bpmg_core::limits::MAX_JOINTS;
    let mut text = String::from("HIERARCHY\nROOT j0\n{\nOFFSET 0 1 0\n");
    for i in 1..=limit {
        text.push_str(&format!("JOINT j{i}\n{{\nOFFSET 0 1 0\n}}\n"));
    }
    // Joint i (a sibling of the others) starts on line 1 + 4i.
    check("wide", text.as_bytes(), K::TooManyJoints { limit }, 1 + 4 * limit, Some(1));
}

#[test]
fn huge_frame_counts_fail_before_allocating() {
    // 51 joints hold 4 × 51 = 204 rotation values a frame (more than their 156 channels);
    // 2 000 000 frames pass MAX_FRAMES but not MAX_VALUES.
    let mut text = String::from(
        "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n",
    );
    for i in 1..=50 {
        text.push_str(&format!(
            "JOINT j{i}\n{{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n}}\n"
        ));
    }
    text.push_str("}\nMOTION\nFrames: 2000000\nFrame Time: 0.01\n");
    let line = text.lines().count() - 1;
    let kind = K::TooManyValues {
        values: 408_000_000,
        frames: 2_000_000,
        per_frame: 204,
        limit: bpmg_core::limits::MAX_VALUES,
    };
    check("too many values", text.as_bytes(), kind, line, Some(9));
    // Within every limit but far more than the file holds: reports the lines found, quickly.
    let tiny = replace_line(17, "Frames: 1999999");
    check(
        "declared 1999999",
        tiny.as_bytes(),
        K::FrameCountMismatch { declared: 1_999_999, found: 2 },
        21,
        Some(1),
    );
}

#[test]
fn hierarchy_without_channels_is_an_error() {
    let text = "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 1\nFrame Time: 1\n\n";
    check("no channels", text.as_bytes(), K::NoChannels, 10, Some(1));
}

#[test]
fn invalid_skeleton_and_clip_are_reported_with_the_path() {
    // Every joint at one point: a valid BVH grammar, an invalid skeleton.
    let text = "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n}\nMOTION\nFrames: 1\nFrame Time: 1\n0 0 0\n";
    match parse_str(text) {
        Err(LoadError::Skeleton { path, source: bpmg_core::SkeletonError::DegenerateRest }) => {
            assert_eq!(path, Path::new("test.bvh"));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn every_truncation_and_byte_flip_returns_without_panicking() {
    let file = static_root_file();
    let last_line = file.trim_end().rfind('\n').unwrap();
    for cut in 0..file.len() {
        let result = bvh::parse(&file.as_bytes()[..cut], Path::new("cut.bvh"));
        // Before the last motion line the file is always incomplete.
        if cut <= last_line {
            assert!(result.is_err(), "cut at {cut} parsed");
        }
    }
    let bytes = BASE.as_bytes();
    let replacements = [b'{', b'}', b'\n', b' ', b'0', b'-', b'e', b'.', 0xff, 0xc3, b'X'];
    for at in 0..bytes.len() {
        for &r in &replacements {
            let mut b = bytes.to_vec();
            b[at] = r;
            let _ = bvh::parse(&b, Path::new("flip.bvh"));
        }
    }
}

mod random {
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

        #[test]
        fn random_edits_never_panic(edits in proptest::collection::vec((0usize..400, any::<u8>()), 1..8)) {
            let mut b = super::BASE.as_bytes().to_vec();
            for (at, byte) in edits {
                let at = at % b.len();
                b[at] = byte;
            }
            let _ = bpmg_core::io::bvh::parse(&b, std::path::Path::new("random.bvh"));
        }

        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
            let _ = bpmg_core::io::bvh::parse(&bytes, std::path::Path::new("random.bvh"));
        }
    }
}

#[test]
fn regression_files_fail_as_expected() {
    let dir = bpmg_testing::workspace_root().join("tests/regressions/bvh");
    let expected: Vec<(&str, K, usize, usize)> = vec![
        ("truncated_hierarchy.bvh", K::UnexpectedEof { expected: "JOINT, End Site or }" }, 10, 1),
        ("nan_offset.bvh", K::NonFinite { text: "NaN".into() }, 8, 12),
        ("huge_value.bvh", K::OutOfRange { value: 1e40 }, 20, 12),
        ("wrong_value_count.bvh", K::WrongValueCount { expected: 9, found: 8 }, 20, 17),
        ("frame_count_mismatch.bvh", K::FrameCountMismatch { declared: 3, found: 2 }, 21, 1),
        ("not_utf8.bvh", K::NotUtf8, 6, 10),
    ];
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".bvh"))
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = expected.iter().map(|(n, ..)| (*n).to_owned()).collect();
    listed.sort();
    assert_eq!(on_disk, listed, "every regression file has an expected error");
    for (name, kind, line, column) in expected {
        let path = dir.join(name);
        match bvh::read_file(&path) {
            Err(LoadError::Bvh { path: p, line: l, column: c, kind: k }) => {
                assert_eq!((p, k, l, c), (path, kind, line, column), "{name}");
            }
            other => panic!("{name}: {other:?}"),
        }
    }
    let missing = dir.join("no_such_file.bvh");
    assert!(matches!(bvh::read_file(&missing), Err(LoadError::Io { path, .. }) if path == missing));
}
