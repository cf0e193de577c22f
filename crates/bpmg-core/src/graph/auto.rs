//! Choosing a threshold from the data ([`GraphBuilder::lowest_connecting`](super::GraphBuilder::lowest_connecting)):
//! the lowest one at which a segmentation's graphs connect every behaviour. Thresholds are fractions of rest height, and where behaviours connect depends
//! on the data (the CMU clips and the generated set differ), so tools that need "a threshold
//! that works" ask for this instead of a fixed number.

use super::BuildConfig;
use super::build::BuildError;
use crate::motion::MotionSet;
use crate::parts::Segmentation;

/// Where to look for the connecting threshold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThresholdRange {
    /// Smallest threshold tried (> 0).
    pub min: f32,
    /// Largest threshold tried.
    pub max: f32,
    /// Resolution: the answer is a multiple of this (> 0).
    pub step: f32,
}

impl Default for ThresholdRange {
    fn default() -> Self {
        Self { min: 0.01, max: 1.0, step: 0.005 }
    }
}

impl ThresholdRange {
    /// The default range with its top raised to the data's [`distance_bound`] where that lies
    /// above 1.0, so that data whose behaviours connect only at large thresholds still finds
    /// them, while the search never looks past the point where no threshold adds a candidate.
    #[must_use]
    pub fn for_data(set: &MotionSet, segmentation: &Segmentation, config: &BuildConfig) -> Self {
        let range = Self::default();
        let bound = distance_bound(set, segmentation, config);
        let top = (bound / range.step).ceil() * range.step;
        Self { max: range.max.max(top), ..range }
    }
}

/// An upper bound of every window distance of `set` under `segmentation` (a fraction of rest
/// height, as thresholds are): a threshold above it cannot add a candidate, so it is the data's
/// own cap for any threshold search.
///
/// The window distance is the root mean square over the window of feature differences, so it
/// is at most the largest feature difference, which is at most twice the largest distance of a
/// frame's features from their mean (the triangle inequality), taken over every part and over
/// the whole body (whose candidates a build adds to every part graph). The clips must be at
/// `config.fps`, as for a build. 0 for a set without feature values.
#[must_use]
pub fn distance_bound(set: &MotionSet, segmentation: &Segmentation, config: &BuildConfig) -> f32 {
    let mut bound = 0.0_f64;
    let mut features = crate::features::compute(set, segmentation, config.feature_weights());
    if !segmentation.is_whole_body() {
        features.extend(crate::features::compute(
            set,
            &Segmentation::whole_body(set.skeleton()),
            config.feature_weights(),
        ));
    }
    for part in features {
        let dim = part.dim();
        let rows = part.total_frames();
        if dim == 0 || rows == 0 {
            continue;
        }
        let mut mean = vec![0.0_f64; dim];
        for row in part.values().chunks_exact(dim) {
            for (m, v) in mean.iter_mut().zip(row) {
                *m += f64::from(*v);
            }
        }
        mean.iter_mut().for_each(|m| *m /= rows as f64);
        let radius = part
            .values()
            .chunks_exact(dim)
            .map(|row| row.iter().zip(&mean).map(|(v, m)| (f64::from(*v) - m).powi(2)).sum::<f64>().sqrt())
            .fold(0.0, f64::max);
        bound = bound.max(2.0 * radius);
    }
    bound as f32
}

/// The result of `at` at the lowest multiple of `range.step` in `[range.min, range.max]` for
/// which `connected` holds ([`GraphBuilder::lowest_connecting`](super::GraphBuilder::lowest_connecting));
/// [`BuildError::NotConnected`] when it does not hold at `range.max`.
///
/// Bisection: `connected` must not turn false at a larger threshold. Connectivity grows with
/// the threshold (more candidates, a component that only grows), so about
/// log2((max − min) / step) calls of `at` find it.
pub(crate) fn lowest_connecting<T>(
    range: ThresholdRange,
    at: impl Fn(f32) -> Result<T, BuildError>,
    connected: impl Fn(&T) -> bool,
) -> Result<T, BuildError> {
    if !(range.step.is_finite() && range.step > 0.0) {
        return Err(BuildError::Threshold(range.step));
    }
    let at = |k: u32| at(k as f32 * range.step);
    let lo = ((range.min / range.step).ceil() as u32).max(1);
    let hi = (range.max / range.step).floor() as u32;
    if hi < lo {
        return Err(BuildError::Threshold(range.max));
    }
    let top = at(hi)?;
    if !connected(&top) {
        return Err(BuildError::NotConnected { max: range.max });
    }
    // Invariant: `hi` connects everything; everything below `lo` is unknown or does not.
    let (mut lo, mut hi, mut best) = (lo, hi, top);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        let built = at(mid)?;
        if connected(&built) {
            hi = mid;
            best = built;
        } else {
            lo = mid + 1;
        }
    }
    Ok(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{GenerateConfig, generate_locomotion};
    use crate::graph::GraphBuilder;

    /// The default search looks for coverage; the paper's connectivity is met no later, and
    /// one step below the covering threshold some behaviour falls under the floor.
    #[test]
    fn the_default_search_finds_the_lowest_covering_step() {
        use crate::graph::Connectivity;
        let set = generate_locomotion(&GenerateConfig { cycles: 3, ..GenerateConfig::default() }).unwrap();
        let paper = Segmentation::paper(set.skeleton()).unwrap();
        let range = ThresholdRange { min: 0.02, max: 0.6, step: 0.01 };
        for floor in [0.5, 0.9] {
            let config = BuildConfig { coverage_floor: floor, ..BuildConfig::default() };
            let builder = GraphBuilder::new(&set, &paper).config(config.clone()).lowest_connecting(range);
            let covered = builder.build().expect("covers by 0.6");
            let any = builder.clone().connectivity(Connectivity::AnyFrame).build().expect("connects by 0.6");
            let t = covered.config().threshold;
            assert!(any.config().threshold <= t, "floor {floor}");
            assert!(covered.meets(Connectivity::Covered) && covered.coverage_gaps().is_empty());
            for b in 0..covered.behaviours().len() {
                let (share, _) = covered.coverage(b).unwrap();
                assert!(share >= floor, "floor {floor}: behaviour {b} at {share}");
                for (p, g) in covered.parts().iter().enumerate() {
                    assert_eq!(covered.part_coverage(p, b), g.stats.behaviour_fraction_kept[b], "part {p}");
                }
            }
            if t - range.step >= range.min - 1e-6 {
                let below = GraphBuilder::new(&set, &paper)
                    .config(BuildConfig { threshold: t - range.step, ..config })
                    .build()
                    .unwrap();
                assert!(
                    !below.meets(Connectivity::Covered),
                    "floor {floor}: {} covers already",
                    t - range.step
                );
                let gaps = below.coverage_gaps();
                assert!(
                    !gaps.is_empty() && gaps.iter().all(|g| g.share < floor && g.floor == floor),
                    "{gaps:?}"
                );
            }
        }
        // A floor of 0 is the paper's connectivity.
        let zero = BuildConfig { coverage_floor: 0.0, ..BuildConfig::default() };
        let g = GraphBuilder::new(&set, &paper).config(zero).lowest_connecting(range).build().unwrap();
        assert_eq!(g.covered_behaviours(), g.connected_behaviours());
        // A floor outside 0..=1 is refused.
        let bad = BuildConfig { coverage_floor: 1.5, ..BuildConfig::default() };
        assert!(matches!(
            GraphBuilder::new(&set, &paper).config(bad).build(),
            Err(BuildError::CoverageFloor(_))
        ));
    }

    #[test]
    fn finds_the_lowest_connecting_step_for_both_methods() {
        let set = generate_locomotion(&GenerateConfig { cycles: 3, ..GenerateConfig::default() }).unwrap();
        let config = BuildConfig::default();
        let range = ThresholdRange { min: 0.02, max: 0.6, step: 0.01 };
        for segmentation in
            [Segmentation::paper(set.skeleton()).unwrap(), Segmentation::whole_body(set.skeleton())]
        {
            let graphs = GraphBuilder::new(&set, &segmentation)
                .config(config.clone())
                .lowest_connecting(range)
                .build()
                .expect("connects by 0.6");
            let t = graphs.config().threshold;
            assert_eq!(graphs.connected_behaviours().len(), 4, "at {t}");
            // One step lower does not connect everything (or is below the range).
            if t - range.step >= range.min - 1e-6 {
                let below = BuildConfig { threshold: t - range.step, ..config.clone() };
                let g = GraphBuilder::new(&set, &segmentation).config(below.clone()).build().unwrap();
                assert!(g.connected_behaviours().len() < 4, "{} connects already", below.threshold);
            }
            let k = t / range.step;
            assert!((k - k.round()).abs() < 1e-3, "a multiple of the step: {t}");
        }
        // With SMG: the lowest threshold at which both connect; with the whole-body union that
        // is SMG's own (the part graphs hold every SMG transition), found on SMG alone.
        let paper = Segmentation::paper(set.skeleton()).unwrap();
        for include_whole_body in [true, false] {
            let config = BuildConfig { include_whole_body, ..config.clone() };
            let (bpmg, smg) = GraphBuilder::new(&set, &paper)
                .config(config.clone())
                .lowest_connecting(range)
                .build_with_smg()
                .expect("connects by 0.6");
            let t = smg.config().threshold;
            assert_eq!(bpmg.config().threshold, t);
            assert_eq!((bpmg.connected_behaviours().len(), smg.connected_behaviours().len()), (4, 4));
            let alone =
                GraphBuilder::whole_body(&set).config(config.clone()).lowest_connecting(range).build();
            let bpmg_alone = GraphBuilder::new(&set, &paper).config(config).lowest_connecting(range).build();
            let (alone, bpmg_alone) = (alone.unwrap(), bpmg_alone.unwrap());
            assert_eq!(t, alone.config().threshold.max(bpmg_alone.config().threshold));
            if include_whole_body {
                assert_eq!(smg, alone);
            }
        }
        let none = GraphBuilder::whole_body(&set)
            .lowest_connecting(ThresholdRange { min: 0.001, max: 0.002, step: 0.001 })
            .build();
        assert!(matches!(none, Err(BuildError::NotConnected { .. })), "a tiny threshold connects nothing");
        let bad = ThresholdRange { step: 0.0, ..range };
        // The bound: no window distance of the data is above it (checked against the direct
        // f64 distance on a sample of frame pairs), and the data range reaches it.
        let whole = Segmentation::whole_body(set.skeleton());
        let bound = distance_bound(&set, &whole, &config);
        let features = crate::features::compute(&set, &whole, config.feature_weights());
        let f = &features[0];
        let w = config.window;
        let mut largest = 0.0_f64;
        for a in 0..f.clip_count() {
            for b in 0..f.clip_count() {
                for i in (0..=f.clip_frames(a) - w).step_by(7) {
                    for j in (0..=f.clip_frames(b) - w).step_by(5) {
                        largest = largest.max(f.window_distance(a, i, b, j, w));
                    }
                }
            }
        }
        assert!(largest > 0.0 && largest <= f64::from(bound), "largest {largest}, bound {bound}");
        assert!(f64::from(bound) < 4.0 * largest, "a useful bound: {bound} vs {largest}");
        let r = ThresholdRange::for_data(&set, &whole, &config);
        assert!(r.max >= 1.0 && r.max >= bound && r.max < bound.max(1.0) + r.step + 1e-6, "{r:?}");
        assert!(matches!(
            GraphBuilder::whole_body(&set).lowest_connecting(bad).build(),
            Err(BuildError::Threshold(_))
        ));
    }
}
