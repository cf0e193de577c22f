//! The exhaustive reference search, for tests: the same model as the fast [`super::Planner`],
//! computed the slow, obvious way. Paths come from an exact-length dynamic programme over
//! every walk (no first-discovery shortcut); plans from a brute-force product over every
//! combination of the parts' options and every synchronisation frame, pruned only by the
//! window and by an empty intersection of feasible times.

use std::collections::BTreeMap;

use crate::graph::{GraphSet, PartGraph};

use super::{
    Join, LandingSet, PlanCost, PlanRequest, SearchConfig, SearchError, check_part_inputs, unreachable,
};

/// One way of a part into a target clip, or staying (`stay_from = Some(f)`).
#[derive(Clone, Copy, Debug)]
struct RefOpt {
    wait: u32,
    end_frame: u32,
    length: u32,
    dist: f32,
    stay_from: Option<u32>,
}

/// The best plan's cost by exhaustive search over every combination of the moving parts'
/// options (with a [`Join`], only plans that keep it count). Same inputs and
/// errors as [`super::plan`].
pub fn plan_reference(
    graphs: &GraphSet,
    request: &PlanRequest<'_>,
    config: &SearchConfig,
) -> Result<PlanCost, SearchError> {
    check_part_inputs(graphs, request, config)?;
    let PlanRequest { cursors, parts, join, target: target_behaviour, landing } = *request;
    let is_target = |c: usize| graphs.clips()[c].behaviour_index as usize == target_behaviour;
    // The planned parts' indices and graphs; the others take no part.
    let planned: Vec<usize> = parts.iter().collect();
    let graphs_of: Vec<&PartGraph> = planned.iter().map(|&p| graphs.part(p)).collect();
    // Per planned part: target clip → options.
    let per_part: Vec<BTreeMap<usize, Vec<RefOpt>>> = planned
        .iter()
        .map(|&p| (graphs.part(p), cursors[p]))
        .map(|(g, cur)| {
            let mut by_clip: BTreeMap<usize, Vec<RefOpt>> = BTreeMap::new();
            for ((c, j, w), (l, dist)) in options(g, cur, &is_target, config) {
                by_clip.entry(c).or_default().push(RefOpt {
                    wait: w,
                    end_frame: j,
                    length: l,
                    dist,
                    stay_from: None,
                });
            }
            if config.allow_stay && is_target(cur.0) {
                by_clip.entry(cur.0).or_default().push(RefOpt {
                    wait: 0,
                    end_frame: 0,
                    length: 0,
                    dist: 0.0,
                    stay_from: Some(cur.1),
                });
            }
            by_clip
        })
        .collect();
    let mut best: Option<PlanCost> = None;
    for c in (0..graphs.clips().len()).filter(|&c| is_target(c)) {
        let lists: Vec<&[RefOpt]> = match per_part.iter().map(|m| m.get(&c).map(Vec::as_slice)).collect() {
            Some(l) => l,
            None => continue,
        };
        let mut chosen = Vec::with_capacity(lists.len());
        let ctx = Ctx { graphs, graphs_of: &graphs_of, c, config, join, landing };
        combine(&ctx, &lists, &mut chosen, &mut best);
    }
    best.ok_or_else(|| unreachable(graphs, target_behaviour, config))
}

/// `(clip, j, w) → (l, dist)`: per departure wait `w`, the fewest edges (then the smallest
/// summed distance) of any walk that starts with a transition at the departure and ends with a
/// transition into target clip `clip` at frame `j`, where every transition but the last is
/// followed by `dwell − 1` successor edges (at least) before the next.
fn options(
    g: &PartGraph,
    (clip, frame): (usize, u32),
    is_target: &dyn Fn(usize) -> bool,
    config: &SearchConfig,
) -> BTreeMap<(usize, u32, u32), (u32, f32)> {
    let dwell = config.dwell();
    let mut out: BTreeMap<(usize, u32, u32), (u32, f32)> = BTreeMap::new();
    let mut record = |key: (usize, u32, u32), l: u32, d: f32| {
        let e = out.entry(key).or_insert((l, d));
        if l < e.0 || (l == e.0 && d < e.1) {
            *e = (l, d);
        }
    };
    let n = g.node_count();
    let mut w = 0u32;
    loop {
        let i = frame + w;
        let l_max = config.max_length_after(w);
        if l_max == 0 {
            break;
        }
        // layers[k][node] = smallest summed distance of a walk of exactly k edges (k ≥ 1) that
        // may take a transition at `node`. A transition the walk goes on from puts it `dwell`
        // edges further, `dwell − 1` frames into the clip it enters.
        let mut layers: Vec<Option<Vec<f32>>> = vec![None; l_max as usize + dwell as usize + 1];
        let put = |layers: &mut Vec<Option<Vec<f32>>>, k: u32, x: usize, d: f32| {
            let layer = layers[k as usize].get_or_insert_with(|| vec![f32::INFINITY; n]);
            layer[x] = layer[x].min(d);
        };
        let landing =
            |c: usize, f: u32| run_ok(g, c, f, f + dwell - 1).then(|| g.node(c, f) + dwell as usize - 1);
        for t in g.transitions_from(clip, i) {
            if is_target(t.to_clip as usize) {
                record((t.to_clip as usize, t.to_frame, w), 1, t.distance);
            }
            if let Some(x) = landing(t.to_clip as usize, t.to_frame) {
                put(&mut layers, dwell, x, t.distance);
            }
        }
        for k in 1..l_max {
            // No walk left: every later layer is empty too.
            if layers[k as usize..].iter().all(Option::is_none) {
                break;
            }
            let Some(layer) = layers[k as usize].take() else { continue };
            for (x, &d) in layer.iter().enumerate() {
                if !d.is_finite() {
                    continue;
                }
                let (c, f) = g.node_clip_frame(x);
                if g.has_successor(c, f) {
                    put(&mut layers, k + 1, x + 1, d);
                }
                for t in g.transitions_from(c, f) {
                    if is_target(t.to_clip as usize) {
                        record((t.to_clip as usize, t.to_frame, w), k + 1, d + t.distance);
                    }
                    if let Some(y) = landing(t.to_clip as usize, t.to_frame) {
                        put(&mut layers, k + dwell, y, d + t.distance);
                    }
                }
            }
        }
        if !g.has_successor(clip, i) {
            break;
        }
        w += 1;
    }
    out
}

/// Whether every frame `from..=to` of clip `c` plays inside the part's component.
fn run_ok(g: &PartGraph, c: usize, from: u32, to: u32) -> bool {
    g.contains(c, from) && (from..to).all(|f| g.has_successor(c, f))
}

/// What every leaf of the product shares.
struct Ctx<'a> {
    graphs: &'a GraphSet,
    /// The planned parts' graphs, in part order.
    graphs_of: &'a [&'a PartGraph],
    /// The target clip.
    c: usize,
    config: &'a SearchConfig,
    join: Option<Join>,
    /// Sync frames allowed, when set.
    landing: Option<&'a LandingSet>,
}

fn combine(ctx: &Ctx<'_>, lists: &[&[RefOpt]], chosen: &mut Vec<RefOpt>, best: &mut Option<PlanCost>) {
    let config = ctx.config;
    let wt = config.time_window;
    let p = chosen.len();
    if p == lists.len() {
        leaf(ctx, chosen, best);
        return;
    }
    for o in lists[p] {
        chosen.push(*o);
        let movers = || chosen.iter().filter(|x| x.stay_from.is_none());
        let waits = chosen.iter().map(|x| x.wait);
        let w_ok = waits.clone().max().unwrap_or(0) - waits.min().unwrap_or(0) <= wt;
        let j_ok = movers().map(|x| x.end_frame).max().unwrap_or(0)
            - movers().map(|x| x.end_frame).min().unwrap_or(0)
            <= wt;
        // Feasible T − s of the movers (the same for every s).
        let lo =
            movers().map(|x| i64::from(x.wait + config.min_scaled(x.length)) - i64::from(x.end_frame)).max();
        let hi =
            movers().map(|x| i64::from(x.wait + config.max_scaled(x.length)) - i64::from(x.end_frame)).min();
        let tau_ok = match (lo, hi) {
            (Some(lo), Some(hi)) => lo <= hi,
            _ => true,
        };
        if w_ok && j_ok && tau_ok {
            combine(ctx, lists, chosen, best);
        }
        chosen.pop();
    }
}

fn leaf(ctx: &Ctx<'_>, chosen: &[RefOpt], best: &mut Option<PlanCost>) {
    let Ctx { graphs, graphs_of, c, config, join, landing } = *ctx;
    let frames = graphs.clips()[c].frames;
    let s_min = chosen.iter().map(|x| x.stay_from.unwrap_or(x.end_frame)).max().unwrap_or(0);
    for s in s_min..frames {
        if landing.is_some_and(|l| !l.contains(graphs.parts()[0].node(c, s))) {
            continue;
        }
        let mut lo = 0u32;
        let mut hi = config.horizon;
        let mut ok = true;
        let (mut jmin, mut jmax) = (s, s);
        for (p, x) in chosen.iter().enumerate() {
            let g = graphs_of[p];
            let (tlo, thi) = match x.stay_from {
                Some(f) => {
                    ok &= run_ok(g, c, f, s);
                    (config.min_scaled(s - f), config.max_scaled(s - f))
                }
                None => {
                    ok &= run_ok(g, c, x.end_frame, s);
                    jmin = jmin.min(x.end_frame);
                    jmax = jmax.max(x.end_frame);
                    (
                        x.wait + config.min_scaled(x.length) + s - x.end_frame,
                        x.wait + config.max_scaled(x.length) + s - x.end_frame,
                    )
                }
            };
            lo = lo.max(tlo);
            hi = hi.min(thi);
        }
        // Staying parts end at s, so the end-frame window includes s.
        let stays = chosen.iter().any(|x| x.stay_from.is_some());
        let j_span = if stays { s - jmin } else { jmax - jmin };
        // Joining, T is s − frame, if that is feasible.
        let time = match join {
            Some(j) if j.holds(c as u32, s, s.saturating_sub(j.frame)) => {
                let t = s - j.frame;
                (lo <= t && t <= hi).then_some(t)
            }
            Some(_) => None,
            None => Some(lo),
        };
        if let Some(time) = time.filter(|_| ok && lo <= hi && j_span <= config.time_window) {
            let cost = PlanCost {
                time,
                response: chosen.iter().map(|x| x.wait).min().unwrap_or(0),
                total_wait: chosen.iter().map(|x| x.wait).sum(),
                distance: chosen.iter().map(|x| x.dist).sum(),
                target_clip: c as u32,
                sync_frame: s,
            };
            if best.is_none_or(|b| cost.better_than(&b)) {
                *best = Some(cost);
            }
        }
    }
}
