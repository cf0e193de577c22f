//! The results of `bpmg eval` and their text, JSON ([`super::schema`]) and CSV forms. The
//! measuring is [`super::measure`]'s.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use bpmg_core::MotionSet;
use bpmg_core::matching::DatabaseConfig;
use bpmg_core::metrics::{
    BehaviourMatrix, ConnectivityPoints, EvalConfig, Method, Smoothness, SmoothnessConfig, ThresholdResult,
    common_summaries, lowest_fully_connected, lowest_fully_covered,
};
use bpmg_core::metrics::{MatchingEvalConfig, MatchingEvaluation};
use bpmg_core::runtime::{BlendMode, CharacterConfig, MatchingConfig};

use super::schema;

const LOWEST: &str = "each method's lowest threshold connecting every behaviour";
const SAME: &str = "the lowest threshold at which every method connects every behaviour";

/// One search or build variant measured at fixed thresholds.
pub struct Variant {
    /// Its name in the tables.
    pub name: String,
    /// Its parameters.
    pub config: EvalConfig,
    /// Its rows, per threshold.
    pub rows: Vec<ThresholdResult>,
}

/// One smoothness run: a method at its threshold with one blend mode.
pub type SmoothnessRun = (Method, BlendMode, f32, Smoothness);

/// Motion matching's evaluation and what it cost.
pub struct MatchingRun {
    /// The database's parameters.
    pub database: DatabaseConfig,
    /// The character's.
    pub character: MatchingConfig,
    /// The evaluation's.
    pub config: MatchingEvalConfig,
    /// Rows of the database.
    pub rows: usize,
    /// Bytes the database holds.
    pub memory_bytes: usize,
    /// Seconds the database took to build (printed, not in the JSON: it varies run to run).
    pub build_s: f64,
    /// The evaluation.
    pub eval: MatchingEvaluation,
}

/// Everything `bpmg eval` measured.
pub struct Report {
    data: PathBuf,
    clips: Vec<(String, String, usize)>,
    fps: f32,
    config: EvalConfig,
    points: Option<ConnectivityPoints>,
    /// Table 1's rows, per threshold.
    pub sweep: Vec<ThresholdResult>,
    smoothness: Vec<SmoothnessRun>,
    smoothness_config: SmoothnessConfig,
    /// The character configuration the smoothness runs used (its blend mode varies).
    character: CharacterConfig,
    variants: Vec<Variant>,
    matching: Option<MatchingRun>,
    /// The layering table and its BPMG threshold (`--layering`).
    layering: Option<(f32, Vec<bpmg_core::metrics::LayeringRow>)>,
}

fn f(x: Option<f64>) -> String {
    x.map_or_else(|| "—".to_owned(), |v| format!("{v:.2}"))
}

impl Report {
    /// Wraps a finished sweep.
    pub fn new(
        data: &Path,
        set: &MotionSet,
        config: &EvalConfig,
        points: Option<ConnectivityPoints>,
        sweep: Vec<ThresholdResult>,
    ) -> Self {
        Self {
            data: data.to_owned(),
            clips: set.clips().iter().map(|c| (c.name.clone(), c.behaviour.clone(), c.frames())).collect(),
            fps: config.build.fps,
            config: config.clone(),
            points,
            sweep,
            smoothness: Vec::new(),
            smoothness_config: SmoothnessConfig::default(),
            character: CharacterConfig::default(),
            variants: Vec::new(),
            matching: None,
            layering: None,
        }
    }

    /// Adds the layering table measured at BPMG's `threshold`.
    pub fn set_layering(&mut self, threshold: f32, rows: Vec<bpmg_core::metrics::LayeringRow>) {
        self.layering = Some((threshold, rows));
    }

    /// The layering table: per base and layer behaviour, the layered request's response and
    /// transition time (frames, over every request frame of the base) and the motion's quality
    /// from the request on, layered and without the layer (skate must not change).
    fn layering_text(&self, s: &mut String) {
        let Some((threshold, rows)) = &self.layering else { return };
        let _ = writeln!(
            s,
            "\nLayering (BPMG at {threshold:.3}, its covering threshold; response and time over every request frame of the base, frames; quality over 6 s from a request at 1 s: layered | base alone)\n{:<18} {:<18} {:<20} {:>8} {:>9} {:>7} {:>15} {:>17} {:>17} {:>13}",
            "base", "layer", "parts", "served", "response", "time", "acc p99", "jerk p99", "skate", "pops"
        );
        for r in rows {
            let opt = |x: Option<f64>| x.map_or("—".to_owned(), |v| format!("{v:.1}"));
            let skate =
                |q: &bpmg_core::metrics::Quality| q.skate.map_or("—".to_owned(), |v| format!("{v:.4}"));
            let _ = writeln!(
                s,
                "{:<18} {:<18} {:<20} {:>8} {:>9} {:>7} {:>15} {:>17} {:>17} {:>13}",
                r.base,
                r.layer,
                r.parts.join("+"),
                format!("{}/{}", r.served, r.requests),
                opt(r.mean_response),
                opt(r.mean_time),
                format!("{:.1} | {:.1}", r.layered.acc_p99, r.base_only.acc_p99),
                format!("{:.0} | {:.0}", r.layered.jerk_p99, r.base_only.jerk_p99),
                format!("{} | {}", skate(&r.layered), skate(&r.base_only)),
                format!(
                    "{}{} | {}",
                    r.layered.pops,
                    if r.played { "" } else { " (not played)" },
                    r.base_only.pops
                ),
            );
        }
    }

    /// Adds motion matching's evaluation.
    pub fn set_matching(&mut self, run: MatchingRun) {
        self.matching = Some(run);
    }

    /// The Table 2 threshold of each method: the lowest of the sweep connecting every behaviour.
    pub fn table2_thresholds(&self) -> Vec<(Method, f32)> {
        self.config
            .methods
            .iter()
            .filter_map(|&m| lowest_fully_connected(&self.sweep, m).map(|(t, _)| (m, t)))
            .collect()
    }

    /// The covering threshold of each method: the lowest of the sweep covering every behaviour
    /// (the tools' default threshold; the layering table is measured there).
    pub fn covering_thresholds(&self) -> Vec<(Method, f32)> {
        self.config
            .methods
            .iter()
            .filter_map(|&m| lowest_fully_covered(&self.sweep, m).map(|(t, _)| (m, t)))
            .collect()
    }

    /// Adds the smoothness and quality measured with `config`, on characters set up as
    /// `character` (see [`super::measure::smoothness`]).
    pub fn set_smoothness(
        &mut self,
        config: SmoothnessConfig,
        character: CharacterConfig,
        runs: Vec<SmoothnessRun>,
    ) {
        self.smoothness_config = config;
        self.character = character;
        self.smoothness = runs;
    }

    /// Adds the variants measured (see [`super::measure::variants`]).
    pub fn set_variants(&mut self, variants: Vec<Variant>) {
        self.variants = variants;
    }

    /// The behaviours, in the graph sets' order.
    fn behaviour_names(&self) -> Vec<String> {
        self.sweep
            .iter()
            .flat_map(|r| &r.methods)
            .map(|m| m.requests.behaviours.clone())
            .next()
            .unwrap_or_default()
    }

    fn part_names(&self) -> Vec<String> {
        self.sweep
            .iter()
            .flat_map(|r| &r.methods)
            .find(|m| m.method != Method::Smg)
            .map(|m| m.requests.parts.clone())
            .unwrap_or_default()
    }

    /// The tables as text.
    pub fn text(&self) -> String {
        let mut s = String::new();
        self.header_text(&mut s);
        self.table1_text(&mut s);
        self.common_text(&mut s);
        self.table2_text(&mut s);
        let source = self
            .smoothness
            .first()
            .map(|(_, _, _, first)| &first.source_quality)
            .or(self.matching.as_ref().map(|m| &m.eval.source_quality));
        if let Some(src) = source {
            self.quality_text(&mut s, src);
        }
        self.variants_text(&mut s);
        self.layering_text(&mut s);
        s
    }

    /// The data, the parameters and where connectivity begins.
    fn header_text(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "data: {} ({} clips at {} fps) · W {} · Wt {} · rates [{}, {}] · horizon {}",
            self.data.display(),
            self.clips.len(),
            self.fps,
            self.config.build.window,
            self.config.search.time_window,
            self.config.search.min_rate,
            self.config.search.max_rate,
            self.config.search.horizon
        );
        if let Some(p) = &self.points {
            let _ = write!(s, "connectivity: first transitions at {:?}", p.first_transitions);
            for (m, t) in &p.all_connected {
                let _ = write!(s, " · {} connects all at {:?}", m.key(), t);
            }
            s.push('\n');
            let _ = write!(
                s,
                "coverage (at least {:.0} % of each behaviour's frames in every part it plays in):",
                100.0 * self.config.build.coverage_floor
            );
            for (k, (m, t)) in p.all_covered.iter().enumerate() {
                let _ = write!(s, "{} {} covers all at {:?}", if k == 0 { "" } else { " ·" }, m.key(), t);
            }
            s.push('\n');
        }
    }

    /// Table 1: per threshold and method, TBF, response (overall and per part), connectivity.
    fn table1_text(&self, s: &mut String) {
        let parts = self.part_names();
        let _ = writeln!(
            s,
            "\nTable 1: TBF and response (frames at {} fps); per-part responses; connected behaviours (the paper's: one frame), covered behaviours (at least {:.0} % of their frames in every part they play in), and each behaviour's coverage (the lowest part's share of its frames, %)",
            self.fps,
            100.0 * self.config.build.coverage_floor
        );
        let behaviours = self.behaviour_names();
        let _ = write!(s, "{:>9} {:<11} {:>7} {:>8}", "threshold", "method", "TBF", "response");
        for p in &parts {
            let _ = write!(s, " {:>10}", p);
        }
        let _ = write!(
            s,
            " {:>9} {:>7} {:>7} {:>11} {:>8}",
            "connected", "covered", "served", "unreachable", "outside"
        );
        for b in &behaviours {
            let _ = write!(s, " {:>8}", b.chars().take(8).collect::<String>());
        }
        s.push('\n');
        for row in &self.sweep {
            for m in &row.methods {
                let sm = &m.summary;
                let _ = write!(
                    s,
                    "{:>9.3} {:<11} {:>7} {:>8}",
                    row.threshold,
                    m.method.key(),
                    f(sm.tbf),
                    f(sm.response)
                );
                for p in &parts {
                    // SMG moves every joint at once: each part's response is the whole body's.
                    let v = sm.response_by_part.iter().find(|(k, _)| k == p).map_or(sm.response, |(_, v)| *v);
                    let _ = write!(s, " {:>10}", f(v));
                }
                let _ = write!(
                    s,
                    " {:>7}/{} {:>5}/{} {:>7} {:>11} {:>8}",
                    sm.connected,
                    m.requests.behaviours.len(),
                    sm.covered,
                    m.requests.behaviours.len(),
                    sm.served,
                    sm.unreachable,
                    sm.outside_frames
                );
                for (_, share) in &sm.coverage {
                    let _ = write!(s, " {:>8.1}", 100.0 * share);
                }
                s.push('\n');
            }
        }
        if let Some(mm) = &self.matching {
            // No threshold and no connectivity: motion matching has no graph.
            let sm = mm.eval.requests.summary();
            let _ = write!(s, "{:>9} {:<11} {:>7} {:>8}", "—", "mm", f(sm.tbf), f(sm.response));
            for _ in &parts {
                let _ = write!(s, " {:>10}", f(sm.response));
            }
            let _ =
                writeln!(s, " {:>9} {:>7} {:>11} {:>8}", "n/a", sm.served, sm.unreachable, sm.outside_frames);
            let _ = writeln!(
                s,
                "mm: {} rows, {:.1} KiB, built in {:.1} ms; largest response {} frames; {:.2} jumps per request during T",
                mm.rows,
                mm.memory_bytes as f64 / 1024.0,
                mm.build_s * 1e3,
                mm.eval.max_response.map_or_else(|| "—".to_owned(), |r| r.to_string()),
                mm.eval.mean_jumps.unwrap_or(0.0)
            );
        }
    }

    /// TBF and response of method pairs on the requests both serve.
    fn common_text(&self, s: &mut String) {
        let _ = writeln!(s, "\nCommon requests (both methods serve them): TBF / response");
        for row in &self.sweep {
            for (a, b) in self.common_pairs() {
                if let (Some(ra), Some(rb)) = (row.get(a), row.get(b)) {
                    let (sa, sb) = common_summaries(&ra.requests, &rb.requests);
                    let _ = writeln!(
                        s,
                        "{:>9.3} {:>6} requests  {:<10} {:>6} / {:<6}  {:<10} {:>6} / {:<6}",
                        row.threshold,
                        sa.served,
                        a.key(),
                        f(sa.tbf),
                        f(sa.response),
                        b.key(),
                        f(sb.tbf),
                        f(sb.response)
                    );
                }
            }
        }
    }

    /// Table 2's matrices (see [`table2_entries`](Self::table2_entries)).
    fn table2_text(&self, s: &mut String) {
        for &m in &self.config.methods {
            if lowest_fully_connected(&self.sweep, m).is_none() {
                let _ = writeln!(
                    s,
                    "\nTable 2 ({}): no threshold of the sweep connects every behaviour",
                    m.key()
                );
            }
        }
        for (label, m, t, mat) in self.table2_entries() {
            let _ = writeln!(
                s,
                "\nTable 2 ({}, threshold {t:.3}, {label}): LM / response, frames (row: from, column: to)",
                m.key()
            );
            let _ = write!(s, "{:<16}", "");
            for b in &mat.behaviours {
                let _ = write!(s, " {:>16}", b);
            }
            s.push('\n');
            for (k, row) in mat.behaviours.iter().enumerate() {
                let _ = write!(s, "{:<16}", row);
                for l in 0..mat.behaviours.len() {
                    let cell = format!("{} / {}", f(mat.lm[k][l]), f(mat.response[k][l]));
                    let _ = write!(s, " {cell:>16}");
                }
                let unr: usize = mat.unreachable[k].iter().sum();
                if unr > 0 {
                    let _ = write!(s, "  ({unr} unreachable)");
                }
                s.push('\n');
            }
        }
        if let Some(mm) = &self.matching {
            Self::matrix_text(
                s,
                "\nTable 2 (mm, no threshold): LM / response, frames (row: from, column: to)",
                &mm.eval.requests.matrix(),
            );
        }
    }

    /// One behaviour matrix under `title`.
    fn matrix_text(s: &mut String, title: &str, mat: &BehaviourMatrix) {
        let _ = writeln!(s, "{title}");
        let _ = write!(s, "{:<16}", "");
        for b in &mat.behaviours {
            let _ = write!(s, " {:>16}", b);
        }
        s.push('\n');
        for (k, row) in mat.behaviours.iter().enumerate() {
            let _ = write!(s, "{:<16}", row);
            for l in 0..mat.behaviours.len() {
                let cell = format!("{} / {}", f(mat.lm[k][l]), f(mat.response[k][l]));
                let _ = write!(s, " {cell:>16}");
            }
            let unr: usize = mat.unreachable[k].iter().sum();
            if unr > 0 {
                let _ = write!(s, "  ({unr} unreachable)");
            }
            s.push('\n');
        }
    }

    /// The search and build variants at fixed thresholds.
    fn variants_text(&self, s: &mut String) {
        if self.variants.is_empty() {
            return;
        }
        let _ = writeln!(s, "\nSearch variants: TBF / response (connected) at fixed thresholds");
        for v in &self.variants {
            for row in &v.rows {
                let _ = write!(s, "{:<13} {:>7.3}", v.name, row.threshold);
                for m in &row.methods {
                    let sm = &m.summary;
                    let _ = write!(
                        s,
                        "  {:<10} {:>6} / {:<5} ({})",
                        m.method.key(),
                        f(sm.tbf),
                        f(sm.response),
                        sm.connected
                    );
                }
                s.push('\n');
            }
        }
    }

    /// Table 2's matrices: each method at its own lowest fully connecting threshold (the
    /// paper's choice), then every method at the lowest threshold where all of them connect
    /// everything (like with like).
    fn table2_entries(&self) -> Vec<(&'static str, Method, f32, BehaviourMatrix)> {
        let mut out = Vec::new();
        let mut common: Option<f32> = None;
        for &m in &self.config.methods {
            match lowest_fully_connected(&self.sweep, m) {
                Some((t, r)) => {
                    out.push((LOWEST, m, t, r.requests.matrix()));
                    common = Some(common.map_or(t, |c: f32| c.max(t)));
                }
                None => return out,
            }
        }
        if let Some(t) = common
            && let Some(row) = self.sweep.iter().find(|r| r.threshold == t)
            && self.config.methods.len() > 1
        {
            for m in &row.methods {
                out.push((SAME, m.method, t, m.requests.matrix()));
            }
        }
        out
    }

    /// The pairs compared on common requests: SMG against each BPMG variant evaluated.
    fn common_pairs(&self) -> Vec<(Method, Method)> {
        let has = |m| self.config.methods.contains(&m);
        [Method::Bpmg, Method::BpmgPaper]
            .into_iter()
            .filter(|&b| has(Method::Smg) && has(b))
            .map(|b| (Method::Smg, b))
            .collect()
    }

    /// The JSON document (its schema is [`schema::Document`]).
    pub fn json(&self) -> schema::Document<'_> {
        use schema::{Table1Row, threshold as thr};
        let table1 = self
            .sweep
            .iter()
            .flat_map(|row| {
                row.methods.iter().map(move |m| Table1Row::new(m.method.key(), row.threshold, &m.summary))
            })
            .collect();
        let mut common = Vec::new();
        for row in &self.sweep {
            for (a, b) in self.common_pairs() {
                if let (Some(ra), Some(rb)) = (row.get(a), row.get(b)) {
                    let (sa, sb) = common_summaries(&ra.requests, &rb.requests);
                    common.push(schema::CommonRow {
                        threshold: thr(row.threshold),
                        methods: [a.key(), b.key()],
                        requests: sa.served,
                        summaries: [(a.key(), (&sa).into()), (b.key(), (&sb).into())].into(),
                    });
                }
            }
        }
        let mut table2 = std::collections::BTreeMap::new();
        let mut same = schema::SameThreshold::default();
        for (label, m, t, matrix) in self.table2_entries() {
            let entry = schema::Table2Entry { threshold: thr(t), matrix };
            if label == LOWEST {
                table2.insert(m.key(), entry);
            } else {
                same.threshold = Some(thr(t));
                same.methods.insert(m.key(), entry);
            }
        }
        let mut smoothness = schema::SmoothnessSection {
            config: &self.smoothness_config,
            units: schema::SmoothnessUnits::default(),
            methods: std::collections::BTreeMap::new(),
        };
        let mut quality = schema::QualitySection {
            units: schema::QualityUnits::default(),
            character: schema::CharacterEntry {
                halflife_s: self.character.halflife_s,
                rate_ramp_frames: self.character.rate_ramp_frames,
                min_dwell: self.character.search.min_dwell,
                loop_time_window: self.character.loop_time_window,
            },
            source: self.smoothness.first().map(|(_, _, _, first)| first.source_quality.clips.as_slice()),
            methods: std::collections::BTreeMap::new(),
        };
        for (m, blend, t, sm) in &self.smoothness {
            if *blend == BlendMode::default() {
                smoothness.methods.insert(
                    m.key(),
                    schema::SmoothnessEntry {
                        threshold: thr(*t),
                        transitions: sm.samples.len(),
                        unreachable: sm.unreachable,
                        max_acceleration: &sm.max_acceleration,
                        skating: &sm.skating,
                        feet: &sm.feet.joints,
                    },
                );
            }
            quality.methods.entry(m.key()).or_default().insert(
                blend.key(),
                schema::QualityEntry {
                    threshold: thr(*t),
                    transitions: sm.samples.len(),
                    quality: &sm.quality,
                },
            );
        }
        let variants = self
            .variants
            .iter()
            .flat_map(|v| {
                v.rows.iter().flat_map(move |row| {
                    row.methods.iter().map(move |m| schema::VariantRow {
                        summary: (&m.summary).into(),
                        variant: &v.name,
                        method: m.method.key(),
                        threshold: thr(row.threshold),
                        connected: m.summary.connected,
                        window: v.config.build.window,
                        search: &v.config.search,
                    })
                })
            })
            .collect();
        schema::Document {
            data: self.data.display().to_string(),
            fps: self.fps,
            clips: self
                .clips
                .iter()
                .map(|(name, behaviour, frames)| schema::ClipEntry { name, behaviour, frames: *frames })
                .collect(),
            config: schema::ConfigEntry { build: &self.config.build, search: &self.config.search },
            connectivity: self.points.as_ref().map(|p| schema::Connectivity {
                first_transitions: p.first_transitions.map(thr),
                all_connected: p
                    .all_connected
                    .iter()
                    .map(|(m, t)| (m.key().to_owned(), t.map(thr)))
                    .collect(),
                all_covered: p.all_covered.iter().map(|(m, t)| (m.key().to_owned(), t.map(thr))).collect(),
            }),
            table1,
            common,
            table2,
            table2_same_threshold: same,
            smoothness,
            quality,
            variants,
            motion_matching: self.matching.as_ref().map(|mm| {
                let sm = mm.eval.requests.summary();
                schema::MatchingSection {
                    database: &mm.database,
                    character: &mm.character,
                    evaluation: &mm.config,
                    rows: mm.rows,
                    memory_bytes: mm.memory_bytes,
                    table1: (&sm).into(),
                    outside_frames: sm.outside_frames,
                    max_response: mm.eval.max_response,
                    mean_jumps: mm.eval.mean_jumps,
                    table2: mm.eval.requests.matrix(),
                    quality: &mm.eval.quality,
                }
            }),
            layering: self
                .layering
                .as_ref()
                .map(|(t, rows)| schema::LayeringSection { threshold: f64::from(*t), rows }),
        }
    }

    /// The motion-quality table: per method and blend mode, every Table 1 request played on
    /// the character, all joints and frames of the transition windows pooled, beside the
    /// source clips.
    fn quality_text(&self, s: &mut String, src: &bpmg_core::metrics::SourceQuality) {
        let _ = writeln!(
            s,
            "\nMotion quality (Table 2 thresholds; every request's window, all joints and frames; half-life {} s, dwell {}, rate ramp {} frames)\n{:<30} {:>11} {:>9} {:>10} {:>13} {:>9} {:>6}",
            self.character.halflife_s,
            self.character.search.min_dwell,
            self.character.rate_ramp_frames,
            "",
            "transitions",
            "acc p99",
            "acc p99.9",
            "jerk p99",
            "skate",
            "pops"
        );
        let range = |f: &dyn Fn(&bpmg_core::metrics::Quality) -> f32, prec: usize| {
            format!("{:.p$}–{:.p$}", src.smallest(f), src.largest(f), p = prec)
        };
        let _ = writeln!(
            s,
            "{:<30} {:>11} {:>9} {:>10} {:>13} {:>9.3} {:>6}",
            format!("source clips ({})", src.clips.len()),
            "",
            range(&|q| q.acc_p99, 0),
            range(&|q| q.acc_p999, 0),
            range(&|q| q.jerk_p99, 0),
            src.mean_skate().unwrap_or(0.0),
            0
        );
        for (m, blend, t, sm) in &self.smoothness {
            let q = &sm.quality;
            let _ = writeln!(
                s,
                "{:<30} {:>11} {:>9.1} {:>10.1} {:>13.0} {:>9.3} {:>6}",
                format!("{} @{:.3} {}", m.key(), t, blend.key()),
                sm.samples.len(),
                q.acc_p99,
                q.acc_p999,
                q.jerk_p99,
                q.skate.unwrap_or(0.0),
                q.pops
            );
        }
        if let Some(mm) = &self.matching {
            let q = &mm.eval.quality;
            let _ = writeln!(
                s,
                "{:<30} {:>11} {:>9.1} {:>10.1} {:>13.0} {:>9.3} {:>6}",
                "mm inertialize",
                mm.eval.requests.summary().served,
                q.acc_p99,
                q.acc_p999,
                q.jerk_p99,
                q.skate.unwrap_or(0.0),
                q.pops
            );
        }
        let _ = writeln!(
            s,
            "units: rest heights/s², /s³, /s; pops: joint-frames moving more than 1.5× the joint's fastest source step"
        );
    }

    /// Table 1 as CSV (one row per threshold and method; per-part responses as columns).
    pub fn csv(&self) -> String {
        let parts = self.part_names();
        let mut s = String::from("threshold,method,tbf,response");
        for p in &parts {
            let _ = write!(s, ",response_{p}");
        }
        s.push_str(",connected,requests,served,unreachable,outside_frames,covered");
        let behaviours = self.behaviour_names();
        for b in &behaviours {
            let _ = write!(s, ",coverage_{b}");
        }
        s.push('\n');
        let c = |x: Option<f64>| x.map_or_else(String::new, |v| format!("{v:.4}"));
        for row in &self.sweep {
            for m in &row.methods {
                let sm = &m.summary;
                let _ = write!(s, "{},{},{},{}", row.threshold, m.method.key(), c(sm.tbf), c(sm.response));
                for p in &parts {
                    let v = sm.response_by_part.iter().find(|(k, _)| k == p).map_or(sm.response, |(_, v)| *v);
                    let _ = write!(s, ",{}", c(v));
                }
                let _ = write!(
                    s,
                    ",{},{},{},{},{},{}",
                    sm.connected, sm.requests, sm.served, sm.unreachable, sm.outside_frames, sm.covered
                );
                for (_, share) in &sm.coverage {
                    let _ = write!(s, ",{share:.4}");
                }
                s.push('\n');
            }
        }
        if let Some(mm) = &self.matching {
            // No threshold; connectivity is no notion of motion matching.
            let sm = mm.eval.requests.summary();
            let _ = write!(s, ",mm,{},{}", c(sm.tbf), c(sm.response));
            for _ in &parts {
                let _ = write!(s, ",{}", c(sm.response));
            }
            let _ =
                write!(s, ",n/a,{},{},{},{},n/a", sm.requests, sm.served, sm.unreachable, sm.outside_frames);
            for _ in &behaviours {
                s.push(',');
            }
            s.push('\n');
        }
        s
    }
}
