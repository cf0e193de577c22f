//! The brute-force nearest neighbour that [`Database::search`] is tested against: every
//! candidate of the behaviour, in clip and frame order, its full squared distance, the first
//! strictly nearest kept.

use super::{DIMS, Database, Exclude, Match, squared_distance};

/// [`Database::search`] by brute force.
#[must_use]
pub fn search(
    db: &Database,
    query: &[f32; DIMS],
    behaviour: usize,
    exclude: Option<Exclude>,
    best_cost: f32,
) -> Option<Match> {
    let clips = db.behaviour_clips(behaviour)?;
    let mut best: Option<Match> = None;
    let mut cost = best_cost;
    for &c in clips {
        let c = c as usize;
        let rows = &db.clip_rows()[c];
        for frame in 0..rows.candidates {
            if exclude.is_some_and(|e| e.skips(c, frame)) {
                continue;
            }
            let d = squared_distance(query, db.row(c, frame));
            if d < cost {
                cost = d;
                best = Some(Match { clip: c, frame, cost: d });
            }
        }
    }
    best
}
