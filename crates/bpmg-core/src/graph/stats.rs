//! Build statistics: what pruning kept and cut per part, transitions per behaviour pair, and the
//! connectivity summary of a graph set (a table for the CLI).

use std::fmt::Write as _;

#[cfg(feature = "build")]
use super::{ClipInfo, PartStats, Transition};
use super::{GraphSet, PartGraph};

#[cfg(feature = "build")]
/// Statistics of one part. `transitions` may include edges outside the component; only those
/// with both ends in it count as kept. Candidate counts are directed transitions before pruning.
pub(crate) fn part_stats(
    part: &str,
    clips: &[ClipInfo],
    behaviours: usize,
    in_component: &[bool],
    transitions: &[Transition],
    candidates_part: usize,
    candidates_whole_body: usize,
) -> PartStats {
    let mut offsets = Vec::with_capacity(clips.len() + 1);
    offsets.push(0usize);
    for c in clips {
        offsets.push(offsets[offsets.len() - 1] + c.frames as usize);
    }
    let node = |clip: u32, frame: u32| offsets[clip as usize] + frame as usize;
    let behaviour_of = |clip: u32| clips[clip as usize].behaviour_index as usize;
    let mut by_behaviour = vec![vec![0usize; behaviours]; behaviours];
    let mut kept = 0;
    for t in transitions {
        if in_component[node(t.from_clip, t.from_frame)] && in_component[node(t.to_clip, t.to_frame)] {
            kept += 1;
            let (from, to) = (behaviour_of(t.from_clip), behaviour_of(t.to_clip));
            if from < behaviours && to < behaviours {
                by_behaviour[from][to] += 1;
            }
        }
    }
    let mut frames_in = vec![0usize; behaviours];
    let mut frames_all = vec![0usize; behaviours];
    for (c, info) in clips.iter().enumerate() {
        let b = info.behaviour_index as usize;
        if b < behaviours {
            frames_all[b] += info.frames as usize;
            frames_in[b] += in_component[offsets[c]..offsets[c + 1]].iter().filter(|&&k| k).count();
        }
    }
    PartStats {
        part: part.to_owned(),
        frames_total: in_component.len(),
        frames_kept: in_component.iter().filter(|&&k| k).count(),
        candidates_part,
        candidates_whole_body,
        // Set by the builder, which knows what compaction dropped.
        pruned_per_target: 0,
        pruned_per_node: 0,
        transitions_kept: kept,
        transitions_by_behaviour: by_behaviour,
        behaviour_fraction_kept: frames_in
            .iter()
            .zip(&frames_all)
            .map(|(&i, &a)| if a == 0 { 0.0 } else { i as f32 / a as f32 })
            .collect(),
    }
}

impl GraphSet {
    /// The statistics as a plain-text table: one row per part (frames kept and cut, candidate
    /// transitions own and whole-body, own transitions compaction dropped per target clip and
    /// per node, transitions kept, fraction of each behaviour's frames kept, `-` where the
    /// behaviour does not play in the part), then the transitions per behaviour pair of every
    /// part, then the covered behaviours (at least the coverage floor of their frames in every
    /// part they play in), each behaviour not covered with its lowest part and share, and the
    /// paper's connected behaviours (at least one frame).
    #[must_use]
    pub fn stats_table(&self) -> String {
        let mut s = String::new();
        self.write_header(&mut s);
        self.write_part_rows(&mut s);
        for g in &self.parts {
            self.write_behaviour_pairs(&mut s, g);
        }
        let names =
            |list: &[usize]| list.iter().map(|&b| self.behaviours[b].as_str()).collect::<Vec<_>>().join(", ");
        let covered = self.covered_behaviours();
        let _ = writeln!(
            s,
            "covered behaviours (at least {:.0} % of their frames in every part they play in): {} of {} ({})",
            100.0 * self.config.coverage_floor,
            covered.len(),
            self.behaviours.len(),
            names(&covered)
        );
        for gap in self.coverage_gaps() {
            let _ = writeln!(s, "  - {gap}");
        }
        let connected = self.connected_behaviours();
        let _ = writeln!(
            s,
            "connected behaviours (the paper's: at least one frame): {} of {} ({})",
            connected.len(),
            self.behaviours.len(),
            names(&connected)
        );
        s
    }

    /// The build parameters: threshold, window, rate, data size, union and compaction.
    fn write_header(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "threshold {} · window {} frames · {} fps · {} clips · {} frames · whole-body union {}",
            self.config.threshold,
            self.config.window,
            self.config.fps,
            self.clips.len(),
            self.clips.iter().map(|c| c.frames as usize).sum::<usize>(),
            if self.config.include_whole_body && self.parts.len() > 1 { "on" } else { "off" },
        );
        let limit = |n: usize| if n == 0 { "no limit".to_owned() } else { n.to_string() };
        let _ = writeln!(
            s,
            "compaction: {}",
            if self.config.max_per_target == 0 && self.config.max_per_node == 0 {
                "off".to_owned()
            } else {
                format!(
                    "{} per node and target clip, {} per node",
                    limit(self.config.max_per_target),
                    limit(self.config.max_per_node)
                )
            }
        );
    }

    /// One row per part: frames, candidates, compaction's cuts, edges, and the fraction of
    /// each behaviour's frames kept.
    fn write_part_rows(&self, s: &mut String) {
        let _ = write!(
            s,
            "{:<12} {:>8} {:>8} {:>10} {:>10} {:>10} {:>10} {:>10}",
            "part", "kept", "cut", "cand.own", "cand.wb", "prun.tgt", "prun.node", "edges"
        );
        for b in &self.behaviours {
            let _ = write!(s, " {:>10}", truncate(b, 10));
        }
        s.push('\n');
        for (p, g) in self.parts.iter().enumerate() {
            let st = &g.stats;
            let _ = write!(
                s,
                "{:<12} {:>8} {:>8} {:>10} {:>10} {:>10} {:>10} {:>10}",
                truncate(&st.part, 12),
                st.frames_kept,
                st.frames_total - st.frames_kept,
                st.candidates_part,
                st.candidates_whole_body,
                st.pruned_per_target,
                st.pruned_per_node,
                st.transitions_kept
            );
            for (b, f) in st.behaviour_fraction_kept.iter().enumerate() {
                if self.plays_in(b).contains(p) {
                    let _ = write!(s, " {:>9.1}%", 100.0 * f);
                } else {
                    let _ = write!(s, " {:>10}", "-");
                }
            }
            s.push('\n');
        }
    }

    /// Part `g`'s kept transitions per behaviour pair (from \\ to).
    fn write_behaviour_pairs(&self, s: &mut String, g: &PartGraph) {
        let _ = writeln!(s, "transitions of {} (from \\ to):", g.part);
        let _ = write!(s, "  {:<12}", "");
        for b in &self.behaviours {
            let _ = write!(s, " {:>10}", truncate(b, 10));
        }
        s.push('\n');
        for (from, row) in g.stats.transitions_by_behaviour.iter().enumerate() {
            let name = self.behaviours.get(from).map_or("?", String::as_str);
            let _ = write!(s, "  {:<12}", truncate(name, 12));
            for n in row {
                let _ = write!(s, " {n:>10}");
            }
            s.push('\n');
        }
    }
}

fn truncate(s: &str, n: usize) -> String {
    s.chars().take(n).collect()
}
