//! The `bpmg synth --steer` parser on arbitrary text: entries or an error naming the entry,
//! never a panic. Accepted entries have finite times ≥ 0 that do not decrease, finite headings,
//! and speeds that are finite numbers ≥ 0 or non-empty gait names; played through a
//! `SteerScript`, they give finite goals only (or an error naming an unknown gait).

#![no_main]

use bpmg_core::runtime::{Gaits, SteerEntry, SteerScript, SteerSpeed, parse_steer_script};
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
            let gaits = Gaits::from_speeds([(0, 10.0), (1, 30.0)]);
            let names = ["walk".to_owned(), "run".to_owned()];
            match SteerScript::from_entries(entries, &gaits, &names, 10.0, 0.05) {
                Ok(mut script) => {
                    let mut t = 0.0;
                    while t <= last + 1.0 {
                        if let Some(goal) = script.goal(t, Default::default(), 0.3) {
                            assert!(goal.is_finite(), "{goal:?} at {t}");
                        }
                        t += 0.25;
                    }
                }
                Err(message) => {
                    assert!(message.starts_with("entry ") && message.contains("not a gait"), "{message}")
                }
            }
        }
        Err(message) => assert!(message.starts_with("entry "), "{message}"),
    }
});
