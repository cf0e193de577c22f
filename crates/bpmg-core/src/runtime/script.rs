//! Request scripts for `bpmg synth` and the viewer: `"walk@0,run@1.5,slow_walk@4"`, with
//! requests for some parts as `BEHAVIOUR:PART+PART@SECONDS` (`"walk@0,wave_both_hands:arms@1.5,
//! walk:arms@5"`).

/// One request of a script.
#[derive(Clone, Debug, PartialEq)]
pub struct ScriptEntry {
    /// The behaviour requested.
    pub behaviour: String,
    /// The parts requested (part names or the aliases `arms` and `upper`, resolved by
    /// [`Character::parts_named`](super::Character::parts_named)); empty for the whole body.
    pub parts: Vec<String>,
    /// When, in seconds from the start.
    pub time_s: f32,
}

/// A malformed script. Positions are zero-based byte offsets into the script.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ScriptError {
    /// The script has no entries.
    #[error("the script is empty; write requests like `walk@0,run@1.5`")]
    Empty,
    /// An entry is not `behaviour@seconds` or `behaviour:part+part@seconds`.
    #[error(
        "entry {index} (at position {position}) `{entry}` is not `behaviour@seconds` or `behaviour:part+part@seconds`"
    )]
    Malformed {
        /// Zero-based entry index.
        index: usize,
        /// Byte offset of the entry.
        position: usize,
        /// The entry as written.
        entry: String,
    },
    /// The time is not a non-negative number.
    #[error("entry {index} (at position {position}): `{time}` is not a time in seconds ≥ 0")]
    BadTime {
        /// Zero-based entry index.
        index: usize,
        /// Byte offset of the time.
        position: usize,
        /// The time as written.
        time: String,
    },
    /// Times must not decrease.
    #[error("entry {index} (at position {position}): time {time} s is before the previous entry's")]
    OutOfOrder {
        /// Zero-based entry index.
        index: usize,
        /// Byte offset of the entry.
        position: usize,
        /// The time.
        time: f32,
    },
}

/// Parses `behaviour@seconds` entries separated by commas, each optionally naming the parts it
/// requests: `behaviour:part+part@seconds` (part names, or the aliases `arms` and `upper`).
/// Whitespace around names and times is ignored; a name may contain inner spaces (behaviours
/// are named after file stems, which can). Times must be finite, ≥ 0 and non-decreasing. The
/// `bpmg synth --script` and viewer `--script` syntax.
pub fn parse_script(text: &str) -> Result<Vec<ScriptEntry>, ScriptError> {
    let mut out: Vec<ScriptEntry> = Vec::new();
    let mut position = 0;
    for (index, raw) in text.split(',').enumerate() {
        let lead = raw.len() - raw.trim_start().len();
        let entry = raw.trim();
        let start = position + lead;
        position += raw.len() + 1;
        if entry.is_empty() && text.trim().is_empty() {
            return Err(ScriptError::Empty);
        }
        let malformed = || ScriptError::Malformed { index, position: start, entry: entry.to_owned() };
        let (name, time) = entry.split_once('@').ok_or_else(malformed)?;
        let (name, time_text) = (name.trim(), time.trim());
        let (name, parts) = match name.split_once(':') {
            Some((b, p)) => (b.trim(), p.split('+').map(|x| x.trim().to_owned()).collect::<Vec<_>>()),
            None => (name, Vec::new()),
        };
        if name.is_empty() || parts.iter().any(String::is_empty) {
            return Err(malformed());
        }
        let time_pos = start + entry.find('@').map_or(0, |k| k + 1);
        let time: f32 =
            time_text.parse().ok().filter(|t: &f32| t.is_finite() && *t >= 0.0).ok_or_else(|| {
                ScriptError::BadTime { index, position: time_pos, time: time_text.to_owned() }
            })?;
        if out.last().is_some_and(|e| time < e.time_s) {
            return Err(ScriptError::OutOfOrder { index, position: start, time });
        }
        out.push(ScriptEntry { behaviour: name.to_owned(), parts, time_s: time });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_names_positions() {
        let pairs = |s: Vec<ScriptEntry>| s.into_iter().map(|e| (e.behaviour, e.time_s)).collect::<Vec<_>>();
        let s = parse_script("walk@0, run@1.5 ,slow_walk@4").unwrap_or_default();
        assert_eq!(pairs(s), vec![("walk".into(), 0.0), ("run".into(), 1.5), ("slow_walk".into(), 4.0)]);
        assert_eq!(parse_script(""), Err(ScriptError::Empty));
        assert_eq!(
            parse_script("walk@0,run"),
            Err(ScriptError::Malformed { index: 1, position: 7, entry: "run".into() })
        );
        assert_eq!(
            parse_script("walk@0,run@x"),
            Err(ScriptError::BadTime { index: 1, position: 11, time: "x".into() })
        );
        assert!(matches!(parse_script("walk@-1"), Err(ScriptError::BadTime { .. })));
        assert!(matches!(parse_script("walk@NaN"), Err(ScriptError::BadTime { .. })));
        assert!(matches!(parse_script("walk@2,run@1"), Err(ScriptError::OutOfOrder { index: 1, .. })));
        assert!(matches!(parse_script("walk@0,,run@1"), Err(ScriptError::Malformed { index: 1, .. })));
        assert_eq!(parse_script(" slow walk @ 2 ").map(pairs), Ok(vec![("slow walk".into(), 2.0)]));
        assert!(matches!(parse_script(" @1"), Err(ScriptError::Malformed { index: 0, .. })));
        let e = parse_script("walk@0,run@x").err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("position 11"), "{e}");
    }

    #[test]
    fn parses_requests_for_some_parts() {
        let s = parse_script("walk@0,wave_both_hands:arms@1.5, walk : right_arm + left_arm @5")
            .unwrap_or_default();
        let entry = |b: &str, p: &[&str], t: f32| ScriptEntry {
            behaviour: b.into(),
            parts: p.iter().map(|x| (*x).to_owned()).collect(),
            time_s: t,
        };
        assert_eq!(
            s,
            vec![
                entry("walk", &[], 0.0),
                entry("wave_both_hands", &["arms"], 1.5),
                entry("walk", &["right_arm", "left_arm"], 5.0)
            ]
        );
        // No part after the colon, or an empty one between `+`: the entry is named.
        for (text, index, position) in
            [("walk@0,wave:@1", 1, 7), ("walk@0, wave:arms+@1", 1, 8), (":arms@1", 0, 0)]
        {
            match parse_script(text) {
                Err(ScriptError::Malformed { index: i, position: p, .. }) => {
                    assert_eq!((i, p), (index, position), "{text}")
                }
                other => panic!("{text}: {other:?}"),
            }
        }
        let e = parse_script("walk@0,wave:@1").err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("entry 1") && e.contains("behaviour:part+part@seconds"), "{e}");
    }
}
