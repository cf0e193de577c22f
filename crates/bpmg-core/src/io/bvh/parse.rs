//! The BVH reader: hierarchy (iterative, no recursion), motion header, motion lines, and the
//! choice of motion root and translation tracks.

use std::collections::HashSet;
use std::path::Path;

use glam::{DQuat, Quat, Vec3};

use super::BvhErrorKind as K;
use super::euler::{Axis, axis_rotation};
use super::lex::{Fail, Lexer, Token, column, number, shown, unexpected};
use crate::clip::{Clip, TranslationTrack};
use crate::error::LoadError;
use crate::limits::{MAX_CHANNELS_PER_JOINT, MAX_DEPTH, MAX_FRAMES, MAX_JOINTS, MAX_VALUES};
use crate::skeleton::{Joint, Skeleton};

/// One channel of a joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Channel {
    /// Translation along axis 0 (x), 1 (y) or 2 (z).
    Position(usize),
    Rotation(Axis),
}

impl Channel {
    fn parse(text: &str) -> Option<Self> {
        const NAMES: [(&str, Channel); 6] = [
            ("Xposition", Channel::Position(0)),
            ("Yposition", Channel::Position(1)),
            ("Zposition", Channel::Position(2)),
            ("Xrotation", Channel::Rotation(Axis::X)),
            ("Yrotation", Channel::Rotation(Axis::Y)),
            ("Zrotation", Channel::Rotation(Axis::Z)),
        ];
        NAMES.iter().find(|(name, _)| text.eq_ignore_ascii_case(name)).map(|&(_, c)| c)
    }
}

/// A joint as the hierarchy declares it.
#[derive(Debug)]
struct Decl<'a> {
    name: &'a str,
    parent: Option<usize>,
    depth: usize,
    offset: Vec3,
    channels: [Channel; MAX_CHANNELS_PER_JOINT],
    channel_count: usize,
    /// Index of the joint's first value on a motion line.
    first_value: usize,
    /// Index into the per-joint position buffers, for joints with position channels.
    position_slot: Option<usize>,
    end_sites: Vec<Vec3>,
}

impl Decl<'_> {
    fn channels(&self) -> &[Channel] {
        &self.channels[..self.channel_count]
    }
}

/// The parsed hierarchy.
#[derive(Debug)]
struct Hierarchy<'a> {
    joints: Vec<Decl<'a>>,
    /// Values per motion line.
    channels: usize,
    /// Joints with position channels.
    position_slots: usize,
}

/// The `MOTION` header.
#[derive(Clone, Copy, Debug)]
struct Header {
    frames: usize,
    fps: f32,
}

/// Decoded motion: rotations frame-major, positions per slot.
#[derive(Debug)]
struct Motion {
    rotations: Vec<Quat>,
    positions: Vec<Vec<Vec3>>,
}

pub(super) fn parse(bytes: &[u8], path: &Path) -> Result<(Skeleton, Clip), LoadError> {
    let at = |f: Fail| LoadError::Bvh { path: path.to_owned(), line: f.line, column: f.column, kind: f.kind };
    let src = utf8(bytes).map_err(at)?;
    let mut lx = Lexer::new(src);
    let hierarchy = hierarchy(&mut lx).map_err(at)?;
    let header = header(&mut lx, &hierarchy).map_err(at)?;
    let motion = motion(&lx, &hierarchy, header).map_err(at)?;
    build(path, hierarchy, header, motion)
}

/// The text, or a `NotUtf8` error at the first bad byte.
fn utf8(bytes: &[u8]) -> Result<&str, Fail> {
    match std::str::from_utf8(bytes) {
        Ok(s) => Ok(s),
        Err(e) => {
            let good = std::str::from_utf8(&bytes[..e.valid_up_to()]).unwrap_or_default();
            let line_start = good.rfind('\n').map_or(0, |i| i + 1);
            let line = good.bytes().filter(|&b| b == b'\n').count() + 1;
            Err(Fail { line, column: column(good, line_start, good.len()), kind: K::NotUtf8 })
        }
    }
}

fn is_keyword(t: &Token<'_>) -> bool {
    ["{", "}", "JOINT", "End", "ROOT", "OFFSET", "CHANNELS", "MOTION"].iter().any(|k| t.is(k))
}

/// `HIERARCHY ROOT name { … }` with an explicit stack, so that nesting depth costs no call stack.
fn hierarchy<'a>(lx: &mut Lexer<'a>) -> Result<Hierarchy<'a>, Fail> {
    lx.expect("HIERARCHY")?;
    let root = lx.expect("ROOT")?;
    let mut h = Hierarchy { joints: Vec::new(), channels: 0, position_slots: 0 };
    let mut names = HashSet::new();
    let mut stack = vec![joint(lx, &root, None, 0, &mut h, &mut names)?];
    const BODY: &str = "JOINT, End Site or }";
    while let Some(&top) = stack.last() {
        let t = lx.expect_any(BODY)?;
        if t.is("JOINT") {
            if stack.len() >= MAX_DEPTH {
                return Err(t.fail(lx.src(), K::TooDeep { limit: MAX_DEPTH }));
            }
            let j = joint(lx, &t, Some(top), stack.len(), &mut h, &mut names)?;
            stack.push(j);
        } else if t.is("End") {
            lx.expect("Site")?;
            lx.expect("{")?;
            lx.expect("OFFSET")?;
            let offset = vec3(lx)?;
            lx.expect("}")?;
            h.joints[top].end_sites.push(offset);
        } else if t.text == "}" {
            stack.pop();
        } else {
            return Err(unexpected(lx.src(), &t, BODY));
        }
    }
    Ok(h)
}

/// A joint's name, `{`, `OFFSET` and optional `CHANNELS`; returns its index.
fn joint<'a>(
    lx: &mut Lexer<'a>,
    keyword: &Token<'a>,
    parent: Option<usize>,
    depth: usize,
    h: &mut Hierarchy<'a>,
    names: &mut HashSet<&'a str>,
) -> Result<usize, Fail> {
    let src = lx.src();
    if h.joints.len() >= MAX_JOINTS {
        return Err(keyword.fail(src, K::TooManyJoints { limit: MAX_JOINTS }));
    }
    let (name, name_token) = name(lx).ok_or_else(|| keyword.fail(src, K::MissingName))?;
    if !names.insert(name) {
        return Err(name_token.fail(src, K::DuplicateJoint { name: shown(name) }));
    }
    lx.expect("{")?;
    lx.expect("OFFSET")?;
    let offset = vec3(lx)?;
    let mut decl = Decl {
        name,
        parent,
        depth,
        offset,
        channels: [Channel::Position(0); MAX_CHANNELS_PER_JOINT],
        channel_count: 0,
        first_value: h.channels,
        position_slot: None,
        end_sites: Vec::new(),
    };
    // CHANNELS is optional: a joint without it has no motion of its own.
    let save = *lx;
    match lx.next() {
        Some(t) if t.is("CHANNELS") => channels(lx, &mut decl)?,
        _ => *lx = save,
    }
    h.channels += decl.channel_count;
    if decl.channels().iter().any(|c| matches!(c, Channel::Position(_))) {
        decl.position_slot = Some(h.position_slots);
        h.position_slots += 1;
    }
    h.joints.push(decl);
    Ok(h.joints.len() - 1)
}

/// The rest of the line up to a brace: names may hold spaces or colons (`mixamorig:Hips`).
fn name<'a>(lx: &mut Lexer<'a>) -> Option<(&'a str, Token<'a>)> {
    let first = lx.next_on_line()?;
    if first.text == "{" || first.text == "}" {
        return None;
    }
    let mut last = first;
    loop {
        let save = *lx;
        match lx.next_on_line() {
            Some(t) if t.text != "{" && t.text != "}" => last = t,
            _ => {
                *lx = save;
                break;
            }
        }
    }
    Some((lx.src().get(first.start..last.end())?, first))
}

fn vec3(lx: &mut Lexer<'_>) -> Result<Vec3, Fail> {
    let x = lx.number("an x offset")?;
    let y = lx.number("a y offset")?;
    let z = lx.number("a z offset")?;
    Ok(Vec3::new(x as f32, y as f32, z as f32))
}

/// `CHANNELS n name…` after the keyword.
fn channels(lx: &mut Lexer<'_>, decl: &mut Decl<'_>) -> Result<(), Fail> {
    let src = lx.src();
    let count = lx.expect_any("a channel count")?;
    let declared = match count.text.parse::<usize>() {
        Ok(n) if n <= MAX_CHANNELS_PER_JOINT => n,
        _ => return Err(count.fail(src, K::BadChannelCount { text: shown(count.text) })),
    };
    for found in 0..declared {
        let t = lx.expect_any("a channel name")?;
        if is_keyword(&t) {
            return Err(t.fail(src, K::ChannelCountMismatch { declared, found }));
        }
        let channel =
            Channel::parse(t.text).ok_or_else(|| t.fail(src, K::BadChannelName { name: shown(t.text) }))?;
        if decl.channels().contains(&channel) {
            return Err(t.fail(src, K::DuplicateChannel { name: shown(t.text) }));
        }
        decl.channels[found] = channel;
        decl.channel_count = found + 1;
    }
    Ok(())
}

/// `MOTION`, `Frames: n`, `Frame Time: t`, with the limits checked before anything is allocated.
fn header(lx: &mut Lexer<'_>, h: &Hierarchy<'_>) -> Result<Header, Fail> {
    let src = lx.src();
    let t = lx.expect_any("MOTION")?;
    if t.is("ROOT") {
        let name = name(lx).map_or(String::new(), |(n, _)| shown(n));
        return Err(t.fail(src, K::SecondRoot { name }));
    }
    if !t.is("MOTION") {
        return Err(unexpected(src, &t, "MOTION"));
    }
    if h.channels == 0 {
        return Err(t.fail(src, K::NoChannels));
    }
    label(lx, "Frames", "Frames:")?;
    let count = lx.expect_any("a frame count")?;
    let Ok(frames) = count.text.parse::<u64>() else {
        return Err(count.fail(src, K::BadNumber { text: shown(count.text) }));
    };
    if frames == 0 {
        return Err(count.fail(src, K::NoFrames));
    }
    if frames > MAX_FRAMES as u64 {
        return Err(count.fail(src, K::TooManyFrames { frames, limit: MAX_FRAMES }));
    }
    // The clip stores a quaternion per joint and frame, whatever the file's channels.
    let per_frame = h.channels.max(4 * h.joints.len());
    let values = frames.saturating_mul(per_frame as u64);
    if values > MAX_VALUES as u64 {
        return Err(count.fail(src, K::TooManyValues { values, frames, per_frame, limit: MAX_VALUES }));
    }
    let frame = lx.expect_any("Frame Time:")?;
    if !frame.is("Frame") {
        return Err(unexpected(src, &frame, "Frame Time:"));
    }
    label(lx, "Time", "Time:").map_err(|e| if e.line == frame.line { e } else { frame.fail(src, e.kind) })?;
    let time_token = lx.expect_any("a frame time")?;
    let time = number(time_token.text).map_err(|k| time_token.fail(src, k))?;
    let fps = 1.0 / time;
    if !(time > 0.0 && (fps as f32).is_finite() && fps as f32 > 0.0) {
        return Err(time_token.fail(src, K::BadFrameTime { value: time }));
    }
    if let Some(extra) = lx.next_on_line() {
        return Err(unexpected(src, &extra, "the end of the line after the frame time"));
    }
    // Frame times are printed with few digits (CMU: .0083333), so 1/time is a hair off the
    // rate the file means; snap to the whole rate so that 120 → 60 fps resampling is exact.
    let whole = fps.round();
    let fps = if whole >= 1.0 && (fps - whole).abs() <= 1e-4 * fps { whole } else { fps };
    Ok(Header { frames: frames as usize, fps: fps as f32 })
}

/// `word:` or `word :`.
fn label(lx: &mut Lexer<'_>, word: &'static str, with_colon: &'static str) -> Result<(), Fail> {
    let t = lx.expect_any(with_colon)?;
    if t.is(with_colon) {
        Ok(())
    } else if t.is(word) {
        lx.expect(":").map(drop)
    } else {
        Err(unexpected(lx.src(), &t, with_colon))
    }
}

/// The motion lines: one frame per non-blank line, each with exactly `h.channels` values.
fn motion(lx: &Lexer<'_>, h: &Hierarchy<'_>, header: Header) -> Result<Motion, Fail> {
    let src = lx.src();
    let rest = src.get(lx.pos()..).unwrap_or_default();
    let joints = h.joints.len();
    // Reserve for no more frames than the bytes left can hold (two bytes per value at least),
    // so a tiny file that declares millions of frames allocates nothing large.
    let room = rest.len() / (2 * h.channels) + 1;
    let capacity = header.frames.min(room);
    let mut rotations = Vec::with_capacity(capacity * joints);
    let mut positions: Vec<Vec<Vec3>> = (0..h.position_slots).map(|_| Vec::with_capacity(capacity)).collect();
    let mut values = vec![0.0_f64; h.channels];
    let mut frames = 0;
    let mut line = lx.line();
    let mut lines = rest.split('\n');
    // The first piece is what follows the frame time on its line; `header` checked it is blank.
    let mut last = lines.next().unwrap_or_default();
    while let Some(text) = lines.next() {
        line += 1;
        last = text;
        if text.trim_ascii().is_empty() {
            continue;
        }
        if frames == header.frames {
            let more = lines.filter(|l| !l.trim_ascii().is_empty()).count();
            let found = frames + 1 + more;
            return Err(Fail {
                line,
                column: 1,
                kind: K::FrameCountMismatch { declared: header.frames, found },
            });
        }
        let at = |word: &str| Fail {
            line,
            column: column(text, 0, word.as_ptr() as usize - text.as_ptr() as usize),
            kind: K::NotUtf8,
        };
        let mut found = 0;
        let mut words = text.split_ascii_whitespace();
        while let Some(word) = words.next() {
            if found == h.channels {
                let found = found + 1 + words.count();
                return Err(Fail { kind: K::WrongValueCount { expected: h.channels, found }, ..at(word) });
            }
            values[found] = number(word).map_err(|kind| Fail { kind, ..at(word) })?;
            found += 1;
        }
        if found < h.channels {
            let column = column(text, 0, text.trim_ascii_end().len());
            return Err(Fail { line, column, kind: K::WrongValueCount { expected: h.channels, found } });
        }
        decode(h, &values, &mut rotations, &mut positions);
        frames += 1;
    }
    if frames < header.frames {
        let column = column(last, 0, last.len());
        return Err(Fail {
            line,
            column,
            kind: K::FrameCountMismatch { declared: header.frames, found: frames },
        });
    }
    Ok(Motion { rotations, positions })
}

/// One motion line to local rotations (axis rotations multiplied in channel order) and local
/// positions (position channels replace the offset on their axis).
fn decode(h: &Hierarchy<'_>, values: &[f64], rotations: &mut Vec<Quat>, positions: &mut [Vec<Vec3>]) {
    for joint in &h.joints {
        let mut rotation = DQuat::IDENTITY;
        let mut position = joint.offset;
        let first = joint.first_value;
        for (channel, &value) in joint.channels().iter().zip(&values[first..]) {
            match *channel {
                Channel::Position(axis) => position[axis] = value as f32,
                Channel::Rotation(axis) => rotation *= axis_rotation(axis, value),
            }
        }
        rotations.push(rotation.as_quat());
        if let Some(track) = joint.position_slot.and_then(|slot| positions.get_mut(slot)) {
            track.push(position);
        }
    }
}

/// Chooses the motion root and translation tracks, and builds the skeleton and clip.
fn build(
    path: &Path,
    h: Hierarchy<'_>,
    header: Header,
    mut motion: Motion,
) -> Result<(Skeleton, Clip), LoadError> {
    let varies = |slot: Option<usize>| {
        slot.and_then(|s| motion.positions.get(s)).is_some_and(|p| p.iter().any(|v| *v != p[0]))
    };
    let topmost = |pick: &dyn Fn(&Decl<'_>) -> bool| {
        h.joints.iter().enumerate().filter(|(_, d)| pick(d)).min_by_key(|(_, d)| d.depth).map(|(i, _)| i)
    };
    // The topmost moving joint carries the motion (a static `ROOT` above a moving `Hips` is
    // common); without motion, the topmost joint with position channels; else the ROOT.
    let root = topmost(&|d| varies(d.position_slot))
        .or_else(|| topmost(&|d| d.position_slot.is_some()))
        .unwrap_or(0);
    let moving: Vec<bool> = h.joints.iter().map(|d| varies(d.position_slot)).collect();
    let mut joints = Vec::with_capacity(h.joints.len());
    let mut tracks = Vec::new();
    let mut root_translation = Vec::new();
    for (index, d) in h.joints.into_iter().enumerate() {
        let values = d.position_slot.and_then(|s| motion.positions.get_mut(s)).map(std::mem::take);
        let mut offset = d.offset;
        match values {
            Some(values) if index == root => root_translation = values,
            Some(values) if moving[index] => tracks.push(TranslationTrack { joint: index, values }),
            // Constant position channels are the joint's offset.
            Some(values) => offset = values.first().copied().unwrap_or(offset),
            None if index == root => root_translation = vec![d.offset; header.frames],
            None => {}
        }
        joints.push(Joint { end_sites: d.end_sites, ..Joint::new(d.name, d.parent, offset) });
    }
    let count = joints.len();
    let skeleton = Skeleton::new(joints, root)
        .map_err(|source| LoadError::Skeleton { path: path.to_owned(), source })?;
    let stem = path.file_stem().map_or_else(|| "clip".to_owned(), |s| s.to_string_lossy().into_owned());
    let clip = Clip::new(stem.clone(), stem, header.fps, count, root_translation, motion.rotations, tracks)
        .map_err(|source| LoadError::Clip { path: path.to_owned(), source })?;
    Ok((skeleton, clip))
}
