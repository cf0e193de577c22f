//! Compaction: which of a node's transitions a graph keeps.
//!
//! Dense data has far more transitions than a search can use: a part whose pose barely changes
//! (the trunk) matches almost everywhere, and on a database of hundreds of takes every node
//! jumps into a large share of them. Most of these are near copies. The rule, per source node
//! of one part graph:
//!
//! 1. **Forced transitions stay.** The whole-body transitions every part graph takes (those the
//!    whole-body graph keeps after its own compaction) are kept whatever their distance, count
//!    against no limit, and dominate the part's own transitions near them — so BPMG can still
//!    do everything SMG does.
//! 2. **Per target clip** ([`BuildConfig::max_per_target`] `= k > 0`): of the node's own
//!    transitions into one clip, in order of distance, a transition is kept while fewer than `k`
//!    are kept and no kept transition into that clip (forced or own) lands within
//!    [`radius`](Compaction::radius) frames of it at a smaller or equal distance: such a near
//!    copy would blend into the same stretch of the target.
//! 3. **Per node** ([`BuildConfig::max_per_node`] `= m > 0`): of what rule 2 kept, the `m`
//!    closest stay, and the closest into each behaviour beyond them. On a large database a
//!    node still jumps into hundreds of clips after rule 2; the planner's tables, the file and
//!    the load time grow with every one, while the search needs only a few ways out of each
//!    node (parts chain transitions and wait on their clip). The closest matches mostly lie in
//!    the node's own behaviour, so without the exception a node would lose its ways into the
//!    others, and behaviours would connect only at higher thresholds.
//!
//! "Order of distance" is the total order of (distance, target node), so the result does not
//! depend on the order transitions were found in. Both limits at 0 keep every transition.
//!
//! Rules 2 and 3 look only at one node's transitions, and rule 2 only at those into one
//! clip, so a builder may compact a node's transitions into the clips it has finished early and
//! again when the rest arrive: keeping the first `m` of a subset loses nothing the whole set
//! would keep. The builder does exactly that to bound its memory; [`compact_reference`] applies
//! the rule once to a whole edge list, for tests.

use super::{BuildConfig, CandidateSource, ClipInfo, Transition};

/// The limits of one compaction (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Compaction {
    /// Own transitions kept per source node and target clip (0: no limit and no dominance).
    pub max_per_target: usize,
    /// Own transitions kept per source node after the per-target rule (0: no limit).
    pub max_per_node: usize,
    /// Landings this many frames apart or closer, in one clip, are near copies (the blend
    /// window: they blend into the same frames).
    pub radius: u32,
}

impl Compaction {
    /// The limits of `config` (the radius is its window).
    #[must_use]
    pub fn of(config: &BuildConfig) -> Self {
        Self {
            max_per_target: config.max_per_target,
            max_per_node: config.max_per_node,
            radius: u32::try_from(config.window).unwrap_or(u32::MAX),
        }
    }

    /// Whether it keeps every transition.
    #[must_use]
    pub fn is_off(&self) -> bool {
        self.max_per_target == 0 && self.max_per_node == 0
    }
}

/// Own transitions a compaction dropped, by rule.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Dropped {
    /// By the per-target rule (the limit or a near copy).
    pub per_target: usize,
    /// By the per-node limit.
    pub per_node: usize,
}

impl Dropped {
    /// Counts `other` in too.
    #[inline]
    pub(crate) fn add(&mut self, other: Dropped) {
        self.per_target += other.per_target;
        self.per_node += other.per_node;
    }
}

/// A directed transition while a graph is built: node indices, the part's window distance.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct Edge {
    pub(crate) from: u32,
    pub(crate) to: u32,
    pub(crate) distance: f32,
}

impl Edge {
    /// The order of "closest first": distance, then target node.
    #[inline]
    fn rank(&self, other: &Self) -> std::cmp::Ordering {
        self.distance.total_cmp(&other.distance).then(self.to.cmp(&other.to))
    }
}

/// What [`compact_edges`] returns: the kept own edges, and (when asked for) the forced edges
/// that no own edge already is.
#[derive(Debug, Default)]
pub(crate) struct Compacted {
    /// Own edges kept, sorted by (from, to).
    pub(crate) own: Vec<Edge>,
    /// Forced edges not among the own ones, sorted by (from, to).
    pub(crate) forced: Vec<Edge>,
}

/// Applies the rule to `own` (any order; several source nodes) with the forced edges of the
/// same nodes (`forced`, sorted by (from, to); it may hold nodes without own edges).
/// `clip_of[node]` is a node's clip, `behaviour_of[clip]` a clip's behaviour index. With
/// `add_forced`, the forced edges that are not own
/// ones come back in [`Compacted::forced`]. Own edges equal to a forced one are kept, and
/// count against no limit.
pub(crate) fn compact_edges(
    mut own: Vec<Edge>,
    forced: &[Edge],
    clip_of: &[u32],
    behaviour_of: &[u32],
    rule: &Compaction,
    add_forced: bool,
    dropped: &mut Dropped,
) -> Compacted {
    // By node, then target clip, then closest first: each (node, clip) group is contiguous and
    // in the order rule 2 takes it.
    own.sort_unstable_by(|x, y| {
        x.from.cmp(&y.from).then(clip_of[x.to as usize].cmp(&clip_of[y.to as usize])).then(x.rank(y))
    });
    let mut out = Compacted { own: Vec::with_capacity(own.len()), forced: Vec::new() };
    // Per (node, clip) group: the landings kept so far (forced first) with their distances.
    let mut kept_here: Vec<(u32, f32)> = Vec::new();
    let mut survivors: Vec<Edge> = Vec::new();
    let mut seen: Vec<u32> = Vec::new();
    let (mut s, mut fs) = (0usize, 0usize);
    while s < own.len() || fs < forced.len() {
        // The next source node of either list.
        let node = match (own.get(s), forced.get(fs)) {
            (Some(o), Some(f)) => o.from.min(f.from),
            (Some(o), None) => o.from,
            (None, Some(f)) => f.from,
            (None, None) => break,
        };
        let e = s + own[s..].iter().take_while(|x| x.from == node).count();
        let fe = fs + forced[fs..].iter().take_while(|x| x.from == node).count();
        let (mine, pinned) = (&own[s..e], &forced[fs..fe]);
        per_target(mine, pinned, clip_of, rule, &mut out.own, &mut survivors, &mut kept_here, dropped);
        if rule.max_per_node > 0 && survivors.len() > rule.max_per_node {
            per_node(
                &mut survivors,
                clip_of,
                behaviour_of,
                rule.max_per_node,
                &mut out.own,
                &mut seen,
                dropped,
            );
        } else {
            out.own.extend_from_slice(&survivors);
        }
        if add_forced {
            out.forced.extend(pinned.iter().filter(|f| !mine.iter().any(|x| x.to == f.to)));
        }
        (s, fs) = (e, fe);
    }
    out.own.sort_unstable_by_key(|x| (x.from, x.to));
    out
}

/// Rule 2 for one source node: its own edges `mine` (grouped by target clip, closest first)
/// that are forced (in `pinned`) go straight to `kept`; of the others, per target clip, at most
/// `rule.max_per_target` that land no closer than `rule.radius` to a closer kept (or forced)
/// one become the `survivors` the per-node limit looks at. `kept_here` is scratch.
#[inline]
#[allow(clippy::too_many_arguments)]
fn per_target(
    mine: &[Edge],
    pinned: &[Edge],
    clip_of: &[u32],
    rule: &Compaction,
    kept: &mut Vec<Edge>,
    survivors: &mut Vec<Edge>,
    kept_here: &mut Vec<(u32, f32)>,
    dropped: &mut Dropped,
) {
    let is_pinned = |to: u32| pinned.binary_search_by_key(&to, |f| f.to).is_ok();
    survivors.clear();
    let mut g = 0;
    while g < mine.len() {
        let clip = clip_of[mine[g].to as usize];
        let ge = g + mine[g..].iter().take_while(|x| clip_of[x.to as usize] == clip).count();
        kept_here.clear();
        kept_here
            .extend(pinned.iter().filter(|f| clip_of[f.to as usize] == clip).map(|f| (f.to, f.distance)));
        let mut count = 0;
        for x in &mine[g..ge] {
            if is_pinned(x.to) {
                kept.push(*x);
                continue;
            }
            if rule.max_per_target > 0 {
                let near =
                    kept_here.iter().any(|&(to, d)| to.abs_diff(x.to) <= rule.radius && d <= x.distance);
                if count >= rule.max_per_target || near {
                    dropped.per_target += 1;
                    continue;
                }
                kept_here.push((x.to, x.distance));
                count += 1;
            }
            survivors.push(*x);
        }
        g = ge;
    }
}

/// The per-node limit: of one node's `survivors` (more than `max_per_node`), the closest
/// `max_per_node` and the closest into every behaviour go to `kept`. `seen` is scratch.
#[inline]
fn per_node(
    survivors: &mut [Edge],
    clip_of: &[u32],
    behaviour_of: &[u32],
    max_per_node: usize,
    kept: &mut Vec<Edge>,
    seen: &mut Vec<u32>,
    dropped: &mut Dropped,
) {
    survivors.sort_unstable_by(Edge::rank);
    // The first `m`, and the first (closest) into every behaviour.
    seen.clear();
    for (k, x) in survivors.iter().enumerate() {
        let b = behaviour_of[clip_of[x.to as usize] as usize];
        let first = !seen.contains(&b);
        if first {
            seen.push(b);
        }
        if k < max_per_node || first {
            kept.push(*x);
        } else {
            dropped.per_node += 1;
        }
    }
}

/// The rule applied once to a whole edge list, written for clarity rather than speed: per
/// source node, its own transitions in order of distance, each checked against every kept
/// one. `own` and `forced` are one graph's transitions over `clips` (the forced ones with this
/// part's distance); the result is the kept own transitions and the
/// forced ones that are not own ones (labelled [`CandidateSource::WholeBody`]), sorted by
/// source and target. The fast builder is tested against it.
///
/// # Panics
/// If a transition lies outside the clips.
#[must_use]
pub fn compact_reference(
    own: &[Transition],
    forced: &[Transition],
    clips: &[ClipInfo],
    rule: &Compaction,
) -> (Vec<Transition>, Dropped) {
    let mut offsets = vec![0u32];
    for c in clips {
        offsets.push(offsets[offsets.len() - 1] + c.frames);
    }
    let node = |clip: u32, frame: u32| {
        assert!(frame < clips[clip as usize].frames, "transition outside its clip");
        offsets[clip as usize] + frame
    };
    let from = |t: &Transition| node(t.from_clip, t.from_frame);
    let to = |t: &Transition| node(t.to_clip, t.to_frame);
    let closest_first =
        |x: &&Transition, y: &&Transition| x.distance.total_cmp(&y.distance).then(to(x).cmp(&to(y)));
    let mut sources: Vec<u32> = own.iter().chain(forced).map(from).collect();
    sources.sort_unstable();
    sources.dedup();
    let mut dropped = Dropped::default();
    let mut out = Vec::new();
    for n in sources {
        let forced_here: Vec<&Transition> = forced.iter().filter(|t| from(t) == n).collect();
        let is_forced = |t: &Transition| forced_here.iter().any(|f| to(f) == to(t));
        let mut mine: Vec<&Transition> = own.iter().filter(|t| from(t) == n).collect();
        mine.sort_by(closest_first);
        let mut kept: Vec<&Transition> = Vec::new();
        for t in mine {
            if is_forced(t) {
                out.push(*t);
                continue;
            }
            if rule.max_per_target > 0 {
                let same_clip = kept.iter().filter(|k| k.to_clip == t.to_clip).count();
                let near = forced_here.iter().chain(&kept).any(|k| {
                    k.to_clip == t.to_clip
                        && k.to_frame.abs_diff(t.to_frame) <= rule.radius
                        && k.distance <= t.distance
                });
                if same_clip >= rule.max_per_target || near {
                    dropped.per_target += 1;
                    continue;
                }
            }
            kept.push(t);
        }
        for (k, t) in kept.iter().enumerate() {
            let behaviour = clips[t.to_clip as usize].behaviour_index;
            let closest_into_behaviour =
                kept[..k].iter().all(|e| clips[e.to_clip as usize].behaviour_index != behaviour);
            if rule.max_per_node == 0 || k < rule.max_per_node || closest_into_behaviour {
                out.push(**t);
            } else {
                dropped.per_node += 1;
            }
        }
        for f in forced_here {
            if !own.iter().any(|t| from(t) == n && to(t) == to(f)) {
                out.push(Transition { source: CandidateSource::WholeBody, ..*f });
            }
        }
    }
    out.sort_by_key(|t| (from(t), to(t)));
    (out, dropped)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic pseudo-random sequence.
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self, n: u32) -> u32 {
            self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            ((self.0 >> 33) % u64::from(n)) as u32
        }
    }

    fn transition(from: (u32, u32), to: (u32, u32), distance: f32, source: CandidateSource) -> Transition {
        Transition {
            from_clip: from.0,
            from_frame: from.1,
            to_clip: to.0,
            to_frame: to.1,
            distance,
            blend_frames: 4,
            source,
        }
    }

    fn ends(t: &Transition) -> ((u32, u32), (u32, u32)) {
        ((t.from_clip, t.from_frame), (t.to_clip, t.to_frame))
    }

    /// Clips of `(frames, behaviour)`.
    fn clips(list: &[(u32, u32)]) -> Vec<ClipInfo> {
        list.iter()
            .enumerate()
            .map(|(c, &(frames, b))| ClipInfo {
                name: format!("c{c}"),
                behaviour: format!("b{b}"),
                behaviour_index: b,
                frames,
            })
            .collect()
    }

    /// The fast rule (compacting in two rounds, as the builder does) against the reference on
    /// random edge lists: the same kept edges, the same drop counts, for limits on and off.
    #[test]
    fn fast_rule_matches_the_reference_on_random_edges() {
        let clip_frames = [40u32, 25, 60, 33];
        // Clips 0 and 2 are one behaviour, 1 and 3 two others.
        let infos = clips(&[(40, 0), (25, 1), (60, 0), (33, 2)]);
        let behaviour_of: Vec<u32> = infos.iter().map(|c| c.behaviour_index).collect();
        let mut offsets = vec![0u32];
        for &f in &clip_frames {
            offsets.push(offsets[offsets.len() - 1] + f);
        }
        let clip_of: Vec<u32> = (0..clip_frames.len() as u32)
            .flat_map(|c| std::iter::repeat_n(c, clip_frames[c as usize] as usize))
            .collect();
        let node = |c: u32, f: u32| offsets[c as usize] + f;
        let mut rng = Lcg(7);
        let mut checked_drops = Dropped::default();
        for round in 0..60 {
            let mut own = Vec::new();
            let mut seen = std::collections::HashSet::new();
            let pick = |rng: &mut Lcg| {
                let a = rng.next(4);
                let b = rng.next(4);
                ((a, rng.next(clip_frames[a as usize])), (b, rng.next(clip_frames[b as usize])))
            };
            for _ in 0..(50 + 10 * round) {
                let (f, t) = pick(&mut rng);
                // Coarse distances so that ties occur.
                let d = rng.next(12) as f32 * 0.01;
                if seen.insert((f, t)) {
                    own.push(transition(f, t, d, CandidateSource::Part));
                }
            }
            let mut forced = Vec::new();
            for k in 0..own.len() / 5 {
                // Some forced edges are own ones (pinned), some new.
                let (f, t) = if k % 2 == 0 { ends(&own[k * 3 % own.len()]) } else { pick(&mut rng) };
                if forced.iter().all(|x| ends(x) != (f, t)) {
                    let d = own
                        .iter()
                        .find(|o| ends(o) == (f, t))
                        .map_or(rng.next(12) as f32 * 0.01, |o| o.distance);
                    forced.push(transition(f, t, d, CandidateSource::WholeBody));
                }
            }
            for rule in [
                Compaction { max_per_target: 1, max_per_node: 0, radius: 4 },
                Compaction { max_per_target: 2, max_per_node: 3, radius: 4 },
                Compaction { max_per_target: 0, max_per_node: 2, radius: 4 },
                Compaction { max_per_target: 3, max_per_node: 0, radius: 0 },
                Compaction { max_per_target: 0, max_per_node: 0, radius: 4 },
            ] {
                let (want, want_dropped) = compact_reference(&own, &forced, &infos, &rule);
                let edge = |t: &Transition| Edge {
                    from: node(t.from_clip, t.from_frame),
                    to: node(t.to_clip, t.to_frame),
                    distance: t.distance,
                };
                let mut forced_edges: Vec<Edge> = forced.iter().map(edge).collect();
                forced_edges.sort_unstable_by_key(|e| (e.from, e.to));
                // Two rounds: first the edges into clips 0 and 1 (complete groups), then the rest
                // with what the first round kept.
                let mut dropped = Dropped::default();
                let (early, late): (Vec<Edge>, Vec<Edge>) =
                    own.iter().map(edge).partition(|e| clip_of[e.to as usize] < 2);
                let first =
                    compact_edges(early, &forced_edges, &clip_of, &behaviour_of, &rule, false, &mut dropped);
                let mut rest = first.own;
                rest.extend(late);
                let got =
                    compact_edges(rest, &forced_edges, &clip_of, &behaviour_of, &rule, true, &mut dropped);
                let mut got_nodes: Vec<(u32, u32, f32)> =
                    got.own.iter().chain(&got.forced).map(|e| (e.from, e.to, e.distance)).collect();
                got_nodes.sort_by_key(|e| (e.0, e.1));
                let want_nodes: Vec<(u32, u32, f32)> = want
                    .iter()
                    .map(|t| {
                        let e = edge(t);
                        (e.from, e.to, e.distance)
                    })
                    .collect();
                assert_eq!(got_nodes, want_nodes, "round {round}, {rule:?}");
                assert_eq!(dropped, want_dropped, "round {round}, {rule:?}");
                // The forced ones that are not own come back labelled as whole-body.
                let wb = want.iter().filter(|t| t.source == CandidateSource::WholeBody).count();
                assert_eq!(wb, got.forced.len());
                checked_drops.per_target += dropped.per_target;
                checked_drops.per_node += dropped.per_node;
            }
        }
        assert!(checked_drops.per_target > 0 && checked_drops.per_node > 0, "both rules were exercised");
    }

    /// The rule on a hand-made node: limits, near copies, forced edges.
    #[test]
    fn rule_on_one_node() {
        let clip_frames = clips(&[(100, 0), (100, 0)]);
        let t = |to: (u32, u32), d: f32| transition((0, 0), to, d, CandidateSource::Part);
        let own = [
            t((1, 10), 0.10),
            t((1, 14), 0.05), // the best into clip 1
            t((1, 30), 0.20),
            t((1, 60), 0.30),
            t((0, 50), 0.25),
            t((0, 80), 0.01), // within 4 of the forced (0, 83) at a larger distance: a near copy
        ];
        let forced = [transition((0, 0), (0, 83), 0.005, CandidateSource::WholeBody)];
        let rule = Compaction { max_per_target: 2, max_per_node: 0, radius: 4 };
        let (kept, dropped) = compact_reference(&own, &forced, &clip_frames, &rule);
        let landings: Vec<(u32, u32)> = kept.iter().map(|t| (t.to_clip, t.to_frame)).collect();
        // (1, 10) is within 4 of the better (1, 14); (1, 60) is the third into clip 1.
        assert_eq!(landings, vec![(0, 50), (0, 83), (1, 14), (1, 30)]);
        assert_eq!(dropped, Dropped { per_target: 3, per_node: 0 });
        let capped = Compaction { max_per_node: 2, ..rule };
        let (kept, dropped) = compact_reference(&own, &forced, &clip_frames, &capped);
        let landings: Vec<(u32, u32)> = kept.iter().map(|t| (t.to_clip, t.to_frame)).collect();
        // The two closest of the survivors, and the forced edge, which counts against nothing.
        assert_eq!(landings, vec![(0, 83), (1, 14), (1, 30)]);
        assert_eq!(dropped, Dropped { per_target: 3, per_node: 1 });
        let off = Compaction { max_per_target: 0, max_per_node: 0, radius: 4 };
        assert_eq!(compact_reference(&own, &forced, &clip_frames, &off).0.len(), own.len() + 1);
        // With clip 1 another behaviour, the closest transition into it stays past the limit.
        let two = clips(&[(100, 0), (100, 1)]);
        let capped = Compaction { max_per_target: 0, max_per_node: 1, radius: 4 };
        let (kept, dropped) = compact_reference(&own, &forced, &two, &capped);
        let landings: Vec<(u32, u32)> = kept.iter().map(|t| (t.to_clip, t.to_frame)).collect();
        assert_eq!(landings, vec![(0, 80), (0, 83), (1, 14)]);
        assert_eq!(dropped, Dropped { per_target: 0, per_node: 4 });
    }
}
