#![allow(clippy::unwrap_used)]

use super::*;
use crate::generate::rng::SplitMix64;

/// A random database: per clip a random walk through feature space (so rows near in time are
/// near in space, as in motion data, and the boxes have something to prune), plus outliers.
fn random_db(seed: u64, clips: usize, frames: std::ops::Range<u32>, behaviours: u32) -> Database {
    let mut rng = SplitMix64::new(seed);
    let mut layout = Vec::new();
    let mut features = Vec::new();
    for c in 0..clips {
        let n = frames.start
            + ((rng.unit() * (frames.end - frames.start) as f32) as u32).min(frames.end - frames.start - 1);
        layout.push((n, c as u32 % behaviours));
        let mut x = [0.0f32; DIMS];
        for v in &mut x {
            *v = 4.0 * rng.unit() - 2.0;
        }
        for _ in 0..n {
            for v in &mut x {
                *v += 0.2 * (rng.unit() - 0.5);
            }
            if rng.unit() < 0.02 {
                features.extend((0..DIMS).map(|_| 10.0 * rng.unit() - 5.0));
            } else {
                features.extend_from_slice(&x);
            }
        }
    }
    Database::from_normalised(features, &layout, DatabaseConfig::default())
}

fn check_equal(db: &Database, query: &[f32; DIMS], b: usize, exclude: Option<Exclude>, best: f32) {
    let fast = db.search(query, b, exclude, best);
    let slow = reference::search(db, query, b, exclude, best);
    assert_eq!(fast, slow, "behaviour {b}, exclude {exclude:?}, best {best}");
    if let Some(m) = fast {
        assert_eq!(m.cost.to_bits(), db.cost(query, m.clip, m.frame).to_bits());
    }
}

#[test]
fn pruned_search_equals_brute_force_on_random_databases() {
    for seed in 1..=12u64 {
        let db = random_db(seed, 9, 12..300, 3);
        let mut rng = SplitMix64::new(seed * 977);
        let mut found = 0;
        for _ in 0..150 {
            // Queries near a row (the usual case) and anywhere.
            let row = (rng.unit() * db.rows() as f32) as usize % db.rows();
            let mut q = [0.0f32; DIMS];
            let near = rng.unit() < 0.7;
            for (d, v) in q.iter_mut().enumerate() {
                *v = if near {
                    db.features()[row * DIMS + d] + 0.3 * (rng.unit() - 0.5)
                } else {
                    8.0 * rng.unit() - 4.0
                };
            }
            let b = (rng.unit() * 3.0) as usize % 3;
            let clip = (rng.unit() * db.clip_count() as f32) as usize % db.clip_count();
            let exclude =
                Exclude { clip, frame: (rng.unit() * db.clip_frames(clip) as f32) as u32, radius: 20 };
            check_equal(&db, &q, b, None, f32::INFINITY);
            check_equal(&db, &q, b, Some(exclude), f32::INFINITY);
            // A finite cost to beat (staying where the character is): often nothing beats it.
            let stay = db.cost(&q, clip, exclude.frame);
            check_equal(&db, &q, b, Some(exclude), stay);
            found += usize::from(db.search(&q, b, None, f32::INFINITY).is_some());
        }
        assert!(found > 100, "seed {seed}: only {found} searches found a row");
    }
}

#[test]
fn ties_go_to_the_first_row_in_both_searches() {
    // Every row equal: the first candidate of the behaviour wins, in both.
    let layout = [(40u32, 0u32), (40, 1), (40, 0)];
    let db = Database::from_normalised(vec![0.5; 120 * DIMS], &layout, DatabaseConfig::default());
    let q = [0.0f32; DIMS];
    let m = db.search(&q, 0, None, f32::INFINITY).unwrap();
    assert_eq!((m.clip, m.frame), (0, 0));
    assert_eq!(Some(m), reference::search(&db, &q, 0, None, f32::INFINITY));
    let m = db.search(&q, 0, Some(Exclude { clip: 0, frame: 0, radius: 5 }), f32::INFINITY).unwrap();
    assert_eq!((m.clip, m.frame), (0, 5));
    // Candidates stop `end_margin_frames` before each clip's end.
    assert_eq!(db.clip_candidates(0), 30);
    assert!(db.search(&q, 5, None, f32::INFINITY).is_none());
    assert!(db.search(&q, 1, None, 0.0).is_none());
}

#[test]
fn the_configuration_is_checked() {
    let ok = DatabaseConfig::default();
    assert!(ok.validate().is_ok());
    for bad in [
        DatabaseConfig { weight_foot_position: -1.0, ..ok },
        DatabaseConfig { weight_trajectory_direction: f32::NAN, ..ok },
        DatabaseConfig { trajectory_frames: [20, 20, 60], ..ok },
        DatabaseConfig { trajectory_frames: [0, 20, 60], ..ok },
        DatabaseConfig { end_margin_frames: 0, ..ok },
    ] {
        assert!(matches!(bad.validate(), Err(MatchingError::BadConfig { .. })), "{bad:?}");
    }
}

#[test]
fn a_generated_set_gives_normalised_groups_and_its_speeds() {
    use crate::generate::{GenerateConfig, generate_locomotion};
    let motion = generate_locomotion(&GenerateConfig { cycles: 3, ..GenerateConfig::default() }).unwrap();
    let db = Database::build(&motion, &DatabaseConfig::default()).unwrap();
    assert_eq!(db.rows(), motion.total_frames());
    // Each group's mean std over its dimensions is its weight (before: any units).
    let n = db.rows() as f64;
    for g in Group::ALL {
        let r = g.range();
        let mut std_sum = 0.0;
        for d in r.clone() {
            let col = db.features().iter().skip(d).step_by(DIMS).map(|&x| f64::from(x));
            let (s, s2) = col.fold((0.0, 0.0), |(s, s2), x| (s + x, s2 + x * x));
            let mean = s / n;
            assert!(mean.abs() < 1e-3, "{g:?} dim {d} mean {mean}");
            std_sum += (s2 / n - mean * mean).max(0.0).sqrt();
        }
        let std = std_sum / r.len() as f64;
        let w = f64::from(DatabaseConfig::default().weight(g));
        assert!((std - w).abs() < 1e-3 * w.max(1.0), "{g:?}: std {std}, weight {w}");
    }
    // The run is the fastest behaviour, the slow walk the slowest.
    let speed = |b: &str| db.median_speed(db.behaviour_index(b).unwrap());
    assert!(speed("run") > speed("walk") && speed("walk") > speed("slow_walk") && speed("slow_walk") > 0.0);
    // The data moves forward along some unit direction.
    let f = db.forward();
    assert!(((f[0] * f[0] + f[1] * f[1]).sqrt() - 1.0).abs() < 1e-4);
    // A row's trajectory replaced by its own gives the row back.
    let mut q = [0.0; DIMS];
    let row = db.row(1, 30).to_vec();
    let traj = Trajectory::default();
    db.query_into(1, 30, &traj, &mut q);
    assert_eq!(&q[..15], &row[..15]);
}

#[test]
fn bad_data_gives_errors() {
    use crate::generate::{GenerateConfig, generate_locomotion};
    let motion = generate_locomotion(&GenerateConfig { cycles: 1, ..GenerateConfig::default() }).unwrap();
    let longest = motion.clips().iter().map(|c| c.frames()).max().unwrap() as u32;
    let r =
        Database::build(&motion, &DatabaseConfig { end_margin_frames: longest, ..DatabaseConfig::default() });
    assert!(matches!(r, Err(MatchingError::NoCandidates { .. })), "{r:?}");
    let r = Database::build(&motion, &DatabaseConfig { end_margin_frames: 0, ..DatabaseConfig::default() });
    assert!(matches!(r, Err(MatchingError::BadConfig { .. })));
}
