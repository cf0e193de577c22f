//! Acclaim ASF/AMC, the format of the CMU motion capture database: an `.asf` skeleton and one
//! `.amc` motion per trial.
//!
//! **ASF** ([`Asf::parse`]): `:units` (`length`, `angle deg|rad`; `mass` and others are read
//! and ignored), `:root` (`order` of the AMC root values, `axis` order of `orientation`,
//! `position`, `orientation`), `:bonedata` (per bone between `begin` and `end`: `name`,
//! `direction` (a unit vector in the world frame), `length`, `axis ax ay az ORDER`, `dof` (a
//! subset of `rx ry rz tx ty tz l`, in AMC order), `limits` (one `(min max)` per dof)) and
//! `:hierarchy` (`parent child child …` lines between `begin` and `end`).
//!
//! **AMC** ([`Asf::parse_amc`]): a header of `:FULLY-SPECIFIED`, `:DEGREES` or `:RADIANS` lines,
//! then per frame its number on a line of its own and one line per bone with a dof, its values in
//! the `dof` order (the root: the values of its `order`).
//!
//! **Onto the crate's model**: joint 0 is the root (the motion root), then every bone in
//! hierarchy order (parents first, children in the order the hierarchy lists them). The rest
//! pose has every joint frame aligned with the world (identity rest rotations). A bone starts at
//! its parent's end: its offset is the parent's `direction × length` (the root's children start
//! at the root), and a bone without children carries its own end as an end site. Its local
//! rotation is `C · M · C⁻¹`, `C` from `axis` and `M` from the AMC values; in both the axis
//! listed first turns first (`XYZ` and `rx ry rz` mean `Rz · Ry · Rx` on column vectors).
//! Translation dofs move a bone by `C · (tx, ty, tz)` from its offset, and `l` lengthens it (its
//! children move along its direction). Lengths stay in the file's unit (`:units length`, kept
//! in [`Asf::length_unit`]); Y is up.
//!
//! Errors name the file, the 1-based line and column, the bone and what was expected
//! ([`AcclaimErrorKind`]); the readers never panic, take the text line by line, and check the
//! limits of [`crate::limits`] before they allocate for them.

use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3, Quat, Vec3};

use crate::clip::{Clip, TranslationTrack};
use crate::error::LoadError;
use crate::io::shown;
use crate::limits::{MAX_ABS_VALUE, MAX_DEPTH, MAX_FRAMES, MAX_JOINTS, MAX_VALUES};
use crate::skeleton::{Joint, Skeleton};

#[cfg(test)]
mod tests;

/// CMU's capture rate: an AMC file does not state its frame rate.
pub const DEFAULT_AMC_FPS: f32 = 120.0;

pub use crate::error::AcclaimErrorKind;

/// A coordinate axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    fn unit(self) -> DVec3 {
        match self {
            Axis::X => DVec3::X,
            Axis::Y => DVec3::Y,
            Axis::Z => DVec3::Z,
        }
    }
}

/// A degree of freedom of a bone (or a channel of the root's `order`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Dof {
    Rotation(Axis),
    Translation(Axis),
    Length,
}

impl Dof {
    fn parse(text: &str) -> Option<Self> {
        Some(match text.to_ascii_lowercase().as_str() {
            "rx" => Dof::Rotation(Axis::X),
            "ry" => Dof::Rotation(Axis::Y),
            "rz" => Dof::Rotation(Axis::Z),
            "tx" => Dof::Translation(Axis::X),
            "ty" => Dof::Translation(Axis::Y),
            "tz" => Dof::Translation(Axis::Z),
            "l" => Dof::Length,
            _ => return None,
        })
    }

    fn name(self) -> &'static str {
        match self {
            Dof::Rotation(Axis::X) => "rx",
            Dof::Rotation(Axis::Y) => "ry",
            Dof::Rotation(Axis::Z) => "rz",
            Dof::Translation(Axis::X) => "tx",
            Dof::Translation(Axis::Y) => "ty",
            Dof::Translation(Axis::Z) => "tz",
            Dof::Length => "l",
        }
    }
}

/// One bone (or the root, joint 0) as the crate's joints hold it.
#[derive(Clone, Debug, PartialEq)]
struct Bone {
    name: String,
    /// Its degrees of freedom, in the AMC value order.
    dofs: Vec<Dof>,
    /// `C`: the bone's axis frame.
    axis: DQuat,
    /// `direction × length` in the world frame at rest (zero for the root).
    vector: DVec3,
    /// Its `direction` (unit).
    direction: DVec3,
}

/// An AMC motion as it is decoded, frame after frame.
#[derive(Debug)]
struct Decoded {
    root_translation: Vec<Vec3>,
    /// Frame-major, one per joint.
    rotations: Vec<Quat>,
    tracks: Vec<TranslationTrack>,
    /// Per joint, its index in `tracks`.
    track_of: Vec<Option<usize>>,
}

/// A parsed ASF skeleton: the crate's [`Skeleton`] and what the AMC reader needs.
#[derive(Clone, Debug, PartialEq)]
pub struct Asf {
    skeleton: Skeleton,
    /// Per joint (0 = root).
    bones: Vec<Bone>,
    /// The file, for AMC errors.
    path: PathBuf,
    length_unit: f64,
    radians: bool,
}

/// A failure before the path is attached.
#[derive(Debug)]
struct Fail {
    line: usize,
    column: usize,
    kind: AcclaimErrorKind,
}

fn fail(line: usize, column: usize, kind: AcclaimErrorKind) -> Fail {
    Fail { line, column, kind }
}

/// `word` on `line` where the format expects `expected`.
fn unexpected(word: Word<'_>, line: usize, expected: &'static str) -> Fail {
    fail(line, word.column, AcclaimErrorKind::UnexpectedToken { expected, found: shown(word.text) })
}

impl Fail {
    /// The error with the file attached.
    fn at(self, path: &Path) -> LoadError {
        LoadError::Acclaim { path: path.to_owned(), line: self.line, column: self.column, kind: self.kind }
    }
}

/// A word of a line, with its 1-based column.
#[derive(Clone, Copy, Debug)]
struct Word<'a> {
    text: &'a str,
    column: usize,
}

/// The words of a line, splitting at whitespace, with their columns (in characters).
fn words(line: &str) -> impl Iterator<Item = Word<'_>> {
    let mut chars = line.char_indices().enumerate().peekable();
    std::iter::from_fn(move || {
        while chars.peek().is_some_and(|(_, (_, c))| c.is_whitespace()) {
            chars.next();
        }
        let &(column, (start, _)) = chars.peek()?;
        let mut end = line.len();
        while let Some(&(_, (i, c))) = chars.peek() {
            if c.is_whitespace() {
                end = i;
                break;
            }
            chars.next();
        }
        Some(Word { text: &line[start..end], column: column + 1 })
    })
}

/// A number within [`MAX_ABS_VALUE`] (`inf` and `-inf` only where `infinite` allows them,
/// as the bounds of `limits`).
fn number(word: Word<'_>, line: usize, infinite: bool) -> Result<f64, Fail> {
    let text = word.text;
    let value: f64 = text
        .parse()
        .map_err(|_| fail(line, word.column, AcclaimErrorKind::BadNumber { text: shown(text) }))?;
    if value.is_nan() || (value.is_infinite() && !infinite) {
        return Err(fail(line, word.column, AcclaimErrorKind::NonFinite { text: shown(text) }));
    }
    if value.is_finite() && value.abs() > MAX_ABS_VALUE {
        return Err(fail(line, word.column, AcclaimErrorKind::OutOfRange { value }));
    }
    Ok(value)
}

/// Lines with their 1-based numbers; `#` starts a comment (to the end of the line).
fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    text.lines().enumerate().map(|(i, l)| (i + 1, l.split('#').next().unwrap_or("")))
}

fn utf8<'a>(bytes: &'a [u8], path: &Path) -> Result<&'a str, LoadError> {
    std::str::from_utf8(bytes).map_err(|e| {
        let line = bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count() + 1;
        fail(line, 1, AcclaimErrorKind::NotUtf8).at(path)
    })
}

/// An axis order word (`XYZ`, `zyx`, …).
fn axis_order(word: Word<'_>, line: usize) -> Result<[Axis; 3], Fail> {
    let bad = || fail(line, word.column, AcclaimErrorKind::BadAxisOrder { text: shown(word.text) });
    let axes: Vec<Axis> = word
        .text
        .chars()
        .map(|c| match c.to_ascii_uppercase() {
            'X' => Ok(Axis::X),
            'Y' => Ok(Axis::Y),
            'Z' => Ok(Axis::Z),
            _ => Err(bad()),
        })
        .collect::<Result<_, _>>()?;
    match axes[..] {
        [a, b, c] if a != b && b != c && a != c => Ok([a, b, c]),
        _ => Err(bad()),
    }
}

/// `R_last · … · R_first` for angles in the order of `axes`: the first axis turns first.
fn euler(axes: &[Axis], angles: &[f64], radians: bool) -> DQuat {
    axes.iter().zip(angles).fold(DQuat::IDENTITY, |q, (&axis, &a)| {
        let a = if radians { a } else { a.to_radians() };
        DQuat::from_axis_angle(axis.unit(), a) * q
    })
}

/// The fields of a bone block being read.
#[derive(Debug, Default)]
struct BoneBlock {
    name: Option<String>,
    id: Option<String>,
    direction: Option<DVec3>,
    length: Option<f64>,
    axis: Option<DQuat>,
    dofs: Vec<Dof>,
    limits: usize,
    begin_line: usize,
}

/// Which part of the ASF the reader is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Section {
    Header,
    Units,
    Documentation,
    Root,
    BoneData,
    Hierarchy,
    Other,
}

impl Asf {
    /// Parses an ASF file already in memory; `path` names it in errors.
    pub fn parse(bytes: &[u8], path: &Path) -> Result<Self, LoadError> {
        let text = utf8(bytes, path)?;
        parse_asf(text, path).map_err(|f| f.at(path))
    }

    /// Reads and parses an ASF file.
    pub fn read_file(path: &Path) -> Result<Self, LoadError> {
        Self::parse(&crate::io::read_bytes(path)?, path)
    }

    /// The skeleton: joint 0 the root, then the bones in hierarchy order.
    #[must_use]
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// The file's length unit (`:units length`): CMU's `0.45` means one unit is 1/0.45 inch
    /// (5.64 cm). Lengths are kept in the file's units.
    #[must_use]
    pub fn length_unit(&self) -> f64 {
        self.length_unit
    }

    /// The file it was read from.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The length unit in words, for `bpmg info`.
    #[must_use]
    pub fn describe_units(&self) -> String {
        let inches = 1.0 / self.length_unit;
        format!(
            "lengths in ASF units (`length {}`: 1 unit = {:.3} in = {:.2} cm), angles in {}",
            self.length_unit,
            inches,
            inches * 2.54,
            if self.radians { "radians" } else { "degrees" }
        )
    }

    /// Parses an AMC motion on this skeleton. `path` names the file in errors and gives the
    /// clip's name and behaviour (the file stem); `fps` is its frame rate (AMC files do not say:
    /// [`DEFAULT_AMC_FPS`] for CMU's).
    pub fn parse_amc(&self, bytes: &[u8], path: &Path, fps: f32) -> Result<Clip, LoadError> {
        let text = utf8(bytes, path)?;
        let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("clip").to_owned();
        let (root_translation, rotations, tracks) = self.parse_amc_text(text).map_err(|f| f.at(path))?;
        Clip::new(stem.clone(), stem, fps, self.skeleton.len(), root_translation, rotations, tracks)
            .map_err(|source| LoadError::Clip { path: path.to_owned(), source })
    }

    /// Reads and parses an AMC file on this skeleton.
    pub fn read_amc(&self, path: &Path, fps: f32) -> Result<Clip, LoadError> {
        self.parse_amc(&crate::io::read_bytes(path)?, path, fps)
    }

    /// The AMC body: root translations, rotations (frame-major) and translation tracks.
    #[allow(clippy::type_complexity)]
    fn parse_amc_text(&self, text: &str) -> Result<(Vec<Vec3>, Vec<Quat>, Vec<TranslationTrack>), Fail> {
        let n = self.bones.len();
        let mut radians = false;
        let mut out = self.decoded();
        // The current frame: its number, values per bone (None until its line is read).
        let mut frame: Option<u64> = None;
        let mut frame_line = 0usize;
        let mut values: Vec<Option<[f64; 7]>> = vec![None; n];
        let mut last_line = 0usize;
        for (line, content) in lines(text) {
            last_line = line;
            let mut ws = words(content);
            let Some(first) = ws.next() else { continue };
            if first.text.starts_with(':') {
                if frame.is_some() {
                    return Err(unexpected(first, line, "a frame number or a bone line"));
                }
                match first.text.to_ascii_uppercase().as_str() {
                    ":RADIANS" => radians = true,
                    ":DEGREES" => radians = false,
                    _ => {} // `:FULLY-SPECIFIED` and other header keywords
                }
                continue;
            }
            if first.text.bytes().all(|b| b.is_ascii_digit()) {
                let found: u64 = first.text.parse().map_err(|_| {
                    fail(line, first.column, AcclaimErrorKind::BadNumber { text: shown(first.text) })
                })?;
                if let Some(extra) = ws.next() {
                    return Err(unexpected(extra, line, "the end of the frame number's line"));
                }
                if let Some(prev) = frame {
                    self.finish_frame(prev, line, &mut values, radians, &mut out)?;
                    if found != prev + 1 {
                        return Err(fail(
                            line,
                            first.column,
                            AcclaimErrorKind::FrameOutOfSequence { found, expected: prev + 1 },
                        ));
                    }
                }
                let count = out.root_translation.len() as u64 + 1;
                if found > MAX_FRAMES as u64 || count > MAX_FRAMES as u64 {
                    return Err(fail(
                        line,
                        first.column,
                        AcclaimErrorKind::TooManyFrames { frame: found, limit: MAX_FRAMES },
                    ));
                }
                let stored = count.saturating_mul(4 * n as u64);
                if stored > MAX_VALUES as u64 {
                    return Err(fail(
                        line,
                        first.column,
                        AcclaimErrorKind::TooManyValues {
                            values: stored,
                            frames: count,
                            joints: n,
                            limit: MAX_VALUES,
                        },
                    ));
                }
                frame = Some(found);
                frame_line = line;
                continue;
            }
            let Some(current) = frame else {
                return Err(fail(line, first.column, AcclaimErrorKind::BeforeFirstFrame));
            };
            let Some(j) = self.bones.iter().position(|b| b.name == first.text) else {
                return Err(fail(
                    line,
                    first.column,
                    AcclaimErrorKind::UnknownBone {
                        name: shown(first.text),
                        known: format!("in {}", self.path.display()),
                    },
                ));
            };
            let bone = &self.bones[j];
            if bone.dofs.is_empty() {
                return Err(fail(
                    line,
                    first.column,
                    AcclaimErrorKind::BoneWithoutDofs { bone: bone.name.clone() },
                ));
            }
            if values[j].is_some() {
                return Err(fail(
                    line,
                    first.column,
                    AcclaimErrorKind::DuplicateBoneLine { bone: bone.name.clone(), frame: current },
                ));
            }
            let mut v = [0.0f64; 7];
            let mut found = 0usize;
            for w in ws {
                if found < bone.dofs.len() {
                    v[found] = number(w, line, false)?;
                }
                found += 1;
            }
            if found != bone.dofs.len() {
                return Err(fail(
                    line,
                    first.column,
                    AcclaimErrorKind::WrongValueCount {
                        bone: bone.name.clone(),
                        expected: bone.dofs.len(),
                        dofs: bone.dofs.iter().map(|d| d.name()).collect::<Vec<_>>().join(" "),
                        found,
                    },
                ));
            }
            values[j] = Some(v);
        }
        match frame {
            Some(last) => {
                self.finish_frame(last, last_line.max(frame_line), &mut values, radians, &mut out)?
            }
            None => return Err(fail(last_line.max(1), 1, AcclaimErrorKind::NoFrames)),
        }
        Ok((out.root_translation, out.rotations, out.tracks))
    }

    /// Empty buffers for a motion on this skeleton, with a translation track for every joint
    /// whose translation moves: translation dofs on the joint itself, or `l` on its parent.
    fn decoded(&self) -> Decoded {
        let joints = self.skeleton.joints();
        let moves = |j: usize| {
            j != 0
                && (self.bones[j].dofs.iter().any(|d| matches!(d, Dof::Translation(_)))
                    || joints[j].parent.is_some_and(|p| p != 0 && self.bones[p].dofs.contains(&Dof::Length)))
        };
        let tracks: Vec<TranslationTrack> = (0..self.bones.len())
            .filter(|&j| moves(j))
            .map(|joint| TranslationTrack { joint, values: Vec::new() })
            .collect();
        let mut track_of = vec![None; self.bones.len()];
        for (k, t) in tracks.iter().enumerate() {
            track_of[t.joint] = Some(k);
        }
        Decoded { root_translation: Vec::new(), rotations: Vec::new(), tracks, track_of }
    }

    /// Ends frame `frame` (whose last line is `line`): every bone with a dof must have had its
    /// line; appends the pose and clears `values` for the next frame.
    fn finish_frame(
        &self,
        frame: u64,
        line: usize,
        values: &mut [Option<[f64; 7]>],
        radians: bool,
        out: &mut Decoded,
    ) -> Result<(), Fail> {
        if let Some(j) = (0..values.len()).find(|&j| !self.bones[j].dofs.is_empty() && values[j].is_none()) {
            return Err(fail(
                line,
                1,
                AcclaimErrorKind::MissingBoneLine { bone: self.bones[j].name.clone(), frame },
            ));
        }
        self.pose(values, radians, out);
        values.iter_mut().for_each(|v| *v = None);
        Ok(())
    }

    /// Appends the pose of one frame's values.
    fn pose(&self, values: &[Option<[f64; 7]>], radians: bool, out: &mut Decoded) {
        let joints = self.skeleton.joints();
        let mut lengthen = vec![0.0f64; self.bones.len()];
        for (j, bone) in self.bones.iter().enumerate() {
            let v = values[j].unwrap_or([0.0; 7]);
            let mut axes = [Axis::X; 3];
            let mut angles = [0.0f64; 3];
            let mut k = 0;
            let mut t = DVec3::ZERO;
            for (&dof, &value) in bone.dofs.iter().zip(&v) {
                match dof {
                    Dof::Rotation(a) if k < 3 => {
                        axes[k] = a;
                        angles[k] = value;
                        k += 1;
                    }
                    Dof::Translation(a) => t += a.unit() * value,
                    Dof::Length => lengthen[j] = value,
                    Dof::Rotation(_) => {}
                }
            }
            let m = euler(&axes[..k], &angles[..k], radians);
            out.rotations.push((bone.axis * m * bone.axis.inverse()).normalize().as_quat());
            if j == 0 {
                let offset = joints[0].offset.as_dvec3();
                // The root's translation values are its place in the world; without them it
                // stays at its `position`.
                let has_t = bone.dofs.iter().any(|d| matches!(d, Dof::Translation(_)));
                out.root_translation.push(if has_t { t.as_vec3() } else { offset.as_vec3() });
            } else if let Some(k) = out.track_of[j] {
                let parent = joints[j].parent.unwrap_or(0);
                let mut offset = joints[j].offset.as_dvec3();
                if parent != 0 {
                    offset += self.bones[parent].direction * lengthen[parent];
                }
                out.tracks[k].values.push((offset + bone.axis * t).as_vec3());
            }
        }
    }
}

/// The ASF grammar, section by section.
fn parse_asf(text: &str, path: &Path) -> Result<Asf, Fail> {
    let mut section = Section::Header;
    let mut length_unit = 1.0f64;
    let mut radians = false;
    let mut root_order: Vec<Dof> = Vec::new();
    let mut root_axis = [Axis::X, Axis::Y, Axis::Z];
    let mut root_position = DVec3::ZERO;
    let mut root_orientation = [0.0f64; 3];
    let mut blocks: Vec<BoneBlock> = Vec::new();
    let mut block: Option<BoneBlock> = None;
    let mut in_limits = false;
    // Hierarchy: (parent, child, line, column) pairs.
    let mut links: Vec<(String, String, usize, usize)> = Vec::new();
    let mut hierarchy_open = false;
    let mut saw = (false, false);
    let mut last_line = 0;
    for (line, content) in lines(text) {
        last_line = line;
        let mut ws = words(content).peekable();
        let Some(first) = ws.next() else { continue };
        if first.text.starts_with(':') {
            if block.is_some() {
                return Err(unexpected(first, line, "`end` of the bone block"));
            }
            section = match first.text.to_ascii_lowercase().as_str() {
                ":version" | ":name" => Section::Header,
                ":units" => Section::Units,
                ":documentation" => Section::Documentation,
                ":root" => Section::Root,
                ":bonedata" => {
                    saw.0 = true;
                    Section::BoneData
                }
                ":hierarchy" => {
                    saw.1 = true;
                    Section::Hierarchy
                }
                _ => Section::Other,
            };
            continue;
        }
        let key = first.text.to_ascii_lowercase();
        let end = content.chars().count() + 1;
        let need = |ws: &mut std::iter::Peekable<_>, expected| next_word(ws, line, end, expected);
        match section {
            Section::Header | Section::Documentation | Section::Other => {}
            Section::Units => match key.as_str() {
                "length" => {
                    let w = need(&mut ws, "the length unit")?;
                    length_unit = number(w, line, false)?;
                    if length_unit <= 0.0 {
                        return Err(fail(
                            line,
                            w.column,
                            AcclaimErrorKind::BadLengthUnit { value: length_unit },
                        ));
                    }
                }
                "angle" => {
                    let w = need(&mut ws, "deg or rad")?;
                    radians = match w.text.to_ascii_lowercase().as_str() {
                        "deg" | "degree" | "degrees" => false,
                        "rad" | "radian" | "radians" => true,
                        _ => {
                            return Err(fail(
                                line,
                                w.column,
                                AcclaimErrorKind::BadAngleUnit { text: shown(w.text) },
                            ));
                        }
                    };
                }
                _ => {} // mass and the like
            },
            Section::Root => match key.as_str() {
                "order" => {
                    root_order.clear();
                    for w in ws {
                        let dof = Dof::parse(w.text).filter(|d| *d != Dof::Length).ok_or_else(|| {
                            fail(
                                line,
                                w.column,
                                AcclaimErrorKind::BadDof { bone: "root".into(), text: shown(w.text) },
                            )
                        })?;
                        if root_order.contains(&dof) {
                            return Err(fail(
                                line,
                                w.column,
                                AcclaimErrorKind::DuplicateDof {
                                    bone: "root".into(),
                                    dof: dof.name().into(),
                                },
                            ));
                        }
                        root_order.push(dof);
                    }
                }
                "axis" => root_axis = axis_order(need(&mut ws, "an axis order")?, line)?,
                "position" => {
                    let mut p = [0.0; 3];
                    for v in &mut p {
                        *v = number(need(&mut ws, "three numbers")?, line, false)?;
                    }
                    root_position = DVec3::from_array(p);
                }
                "orientation" => {
                    for v in &mut root_orientation {
                        *v = number(need(&mut ws, "three numbers")?, line, false)?;
                    }
                }
                _ => {
                    return Err(unexpected(first, line, "order, axis, position or orientation"));
                }
            },
            Section::BoneData => {
                if key == "begin" {
                    if block.is_some() {
                        return Err(fail(
                            line,
                            first.column,
                            AcclaimErrorKind::UnexpectedToken {
                                expected: "`end` of the bone block",
                                found: "begin".into(),
                            },
                        ));
                    }
                    if blocks.len() + 1 >= MAX_JOINTS {
                        return Err(fail(
                            line,
                            first.column,
                            AcclaimErrorKind::TooManyJoints { limit: MAX_JOINTS },
                        ));
                    }
                    block = Some(BoneBlock { begin_line: line, ..BoneBlock::default() });
                    in_limits = false;
                    continue;
                }
                let Some(b) = block.as_mut() else {
                    return Err(unexpected(first, line, "`begin` of a bone block"));
                };
                let bone_name = || b.name.clone().or_else(|| b.id.clone()).unwrap_or_else(|| "?".into());
                if in_limits && first.text.starts_with('(') {
                    b.limits += limits_on_line(std::iter::once(first).chain(ws), line)?;
                    continue;
                }
                in_limits = false;
                match key.as_str() {
                    "id" => b.id = Some(need(&mut ws, "the bone id")?.text.to_owned()),
                    "name" => {
                        let w = need(&mut ws, "the bone name")?;
                        b.name = Some(w.text.to_owned());
                    }
                    "direction" => {
                        let mut d = [0.0; 3];
                        for v in &mut d {
                            *v = number(need(&mut ws, "three numbers")?, line, false)?;
                        }
                        b.direction = Some(DVec3::from_array(d));
                    }
                    "length" => b.length = Some(number(need(&mut ws, "the bone length")?, line, false)?),
                    "axis" => {
                        let mut a = [0.0; 3];
                        for v in &mut a {
                            *v = number(need(&mut ws, "three angles and an axis order")?, line, false)?;
                        }
                        let order = axis_order(need(&mut ws, "an axis order")?, line)?;
                        b.axis = Some(euler(&order, &a, radians));
                    }
                    "dof" => {
                        b.dofs.clear();
                        for w in ws {
                            let dof = Dof::parse(w.text).ok_or_else(|| {
                                fail(
                                    line,
                                    w.column,
                                    AcclaimErrorKind::BadDof { bone: bone_name(), text: shown(w.text) },
                                )
                            })?;
                            if b.dofs.contains(&dof) {
                                return Err(fail(
                                    line,
                                    w.column,
                                    AcclaimErrorKind::DuplicateDof {
                                        bone: bone_name(),
                                        dof: dof.name().into(),
                                    },
                                ));
                            }
                            b.dofs.push(dof);
                        }
                    }
                    "limits" => {
                        in_limits = true;
                        b.limits += limits_on_line(ws, line)?;
                    }
                    "end" => {
                        let Some(b) = block.take() else { continue };
                        blocks.push(b);
                    }
                    _ => {} // bodymass, cofmass and other per-bone data
                }
            }
            Section::Hierarchy => match key.as_str() {
                "begin" => hierarchy_open = true,
                "end" => hierarchy_open = false,
                _ if hierarchy_open => {
                    for child in ws {
                        links.push((first.text.to_owned(), child.text.to_owned(), line, child.column));
                    }
                }
                _ => {
                    return Err(unexpected(first, line, "`begin` of the hierarchy"));
                }
            },
        }
    }
    if let Some(b) = block {
        return Err(fail(
            last_line.max(b.begin_line),
            1,
            AcclaimErrorKind::UnexpectedEof { expected: "`end` of the bone block" },
        ));
    }
    if !saw.0 {
        return Err(fail(last_line.max(1), 1, AcclaimErrorKind::MissingSection { section: ":bonedata" }));
    }
    if !saw.1 {
        return Err(fail(last_line.max(1), 1, AcclaimErrorKind::MissingSection { section: ":hierarchy" }));
    }
    if hierarchy_open {
        return Err(fail(
            last_line.max(1),
            1,
            AcclaimErrorKind::UnexpectedEof { expected: "`end` of the hierarchy" },
        ));
    }
    // The bones, checked.
    let mut bones: Vec<Bone> = Vec::with_capacity(blocks.len() + 1);
    let root_c = euler(&root_axis, &root_orientation, radians);
    bones.push(Bone {
        name: "root".into(),
        dofs: root_order,
        axis: root_c,
        vector: DVec3::ZERO,
        direction: DVec3::ZERO,
    });
    for b in &blocks {
        let line = b.begin_line;
        let name = b.name.clone().ok_or_else(|| {
            fail(
                line,
                1,
                AcclaimErrorKind::MissingField {
                    bone: b.id.clone().unwrap_or_else(|| "?".into()),
                    field: "name",
                },
            )
        })?;
        if bones.iter().any(|o| o.name == name) {
            return Err(fail(line, 1, AcclaimErrorKind::DuplicateBone { name }));
        }
        let missing = |field| fail(line, 1, AcclaimErrorKind::MissingField { bone: name.clone(), field });
        let direction = b.direction.ok_or_else(|| missing("direction"))?;
        let length = b.length.ok_or_else(|| missing("length"))?;
        let axis = b.axis.ok_or_else(|| missing("axis"))?;
        if b.limits != 0 && b.limits != b.dofs.len() {
            return Err(fail(
                line,
                1,
                AcclaimErrorKind::BadLimits { bone: name, found: b.limits, dofs: b.dofs.len() },
            ));
        }
        let unit = direction.try_normalize().unwrap_or(DVec3::ZERO);
        bones.push(Bone { name, dofs: b.dofs.clone(), axis, vector: unit * length, direction: unit });
    }
    // The hierarchy: one parent per bone, every bone reached from the root.
    let index = |name: &str| bones.iter().position(|b| b.name == name);
    let mut parent: Vec<Option<usize>> = vec![None; bones.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); bones.len()];
    for (p, c, line, column) in &links {
        let unknown = |name: &str| {
            fail(*line, *column, AcclaimErrorKind::UnknownBone { name: shown(name), known: String::new() })
        };
        let pi = index(p).ok_or_else(|| unknown(p))?;
        let ci = index(c).ok_or_else(|| unknown(c))?;
        if ci == 0 {
            return Err(fail(
                *line,
                *column,
                AcclaimErrorKind::SecondParent {
                    bone: "root".into(),
                    first: "(none: it is the top)".into(),
                    second: p.clone(),
                },
            ));
        }
        if let Some(first) = parent[ci] {
            return Err(fail(
                *line,
                *column,
                AcclaimErrorKind::SecondParent {
                    bone: c.clone(),
                    first: bones[first].name.clone(),
                    second: p.clone(),
                },
            ));
        }
        if pi == ci {
            return Err(fail(
                *line,
                *column,
                AcclaimErrorKind::SecondParent { bone: c.clone(), first: p.clone(), second: p.clone() },
            ));
        }
        parent[ci] = Some(pi);
        children[pi].push(ci);
    }
    // Depth-first from the root, children in the order listed: parents come first.
    let mut order: Vec<usize> = Vec::with_capacity(bones.len());
    let mut depth = vec![0usize; bones.len()];
    let mut stack = vec![0usize];
    while let Some(b) = stack.pop() {
        order.push(b);
        for &c in children[b].iter().rev() {
            depth[c] = depth[b] + 1;
            if depth[c] > MAX_DEPTH {
                return Err(fail(last_line.max(1), 1, AcclaimErrorKind::TooDeep { limit: MAX_DEPTH }));
            }
            stack.push(c);
        }
    }
    if order.len() != bones.len() {
        let lost = (0..bones.len()).find(|b| !order.contains(b)).unwrap_or(0);
        let line = blocks.get(lost.wrapping_sub(1)).map_or(last_line, |b| b.begin_line);
        return Err(fail(line, 1, AcclaimErrorKind::NoParent { bone: bones[lost].name.clone() }));
    }
    let mut new_index = vec![0usize; bones.len()];
    for (k, &b) in order.iter().enumerate() {
        new_index[b] = k;
    }
    let mut joints = Vec::with_capacity(bones.len());
    for &b in &order {
        let p = parent[b];
        let offset = match p {
            None => root_position,
            Some(0) => DVec3::ZERO,
            Some(p) => bones[p].vector,
        };
        let mut joint = Joint::new(bones[b].name.clone(), p.map(|p| new_index[p]), offset.as_vec3());
        if b != 0 && children[b].is_empty() {
            joint.end_sites.push(bones[b].vector.as_vec3());
        }
        joints.push(joint);
    }
    let bones: Vec<Bone> = order.iter().map(|&b| bones[b].clone()).collect();
    let skeleton = Skeleton::new(joints, 0).map_err(|e| {
        fail(
            last_line.max(1),
            1,
            AcclaimErrorKind::UnexpectedToken {
                expected: "a skeleton with a rest pose",
                found: e.to_string(),
            },
        )
    })?;
    Ok(Asf { skeleton, bones, path: path.to_owned(), length_unit, radians })
}

/// The next word of a line, or the error that it ends before `expected`.
fn next_word<'a>(
    ws: &mut impl Iterator<Item = Word<'a>>,
    line: usize,
    end: usize,
    expected: &'static str,
) -> Result<Word<'a>, Fail> {
    ws.next().ok_or_else(|| fail(line, end, AcclaimErrorKind::UnexpectedEof { expected }))
}

/// Counts the `(min max)` ranges of a `limits` line (bounds may be `inf` or `-inf`).
fn limits_on_line<'a>(ws: impl Iterator<Item = Word<'a>>, line: usize) -> Result<usize, Fail> {
    let mut count = 0;
    let mut open = false;
    for w in ws {
        let mut text = w.text;
        if let Some(rest) = text.strip_prefix('(') {
            open = true;
            text = rest;
        }
        let closes = text.ends_with(')');
        let text = text.trim_end_matches(')');
        if !text.is_empty() {
            number(Word { text, column: w.column }, line, true)?;
        }
        if closes && open {
            count += 1;
            open = false;
        }
    }
    Ok(count)
}
