//! Order statistics shared by the offline steps and the measurements.

/// The `q`-quantile (0..=1) of `values` by the nearest-rank method; sorts `values`. `None` when
/// empty.
#[must_use]
pub fn percentile(values: &mut [f32], q: f32) -> Option<f32> {
    if values.is_empty() {
        return None;
    }
    values.sort_unstable_by(f32::total_cmp);
    let rank = ((q.clamp(0.0, 1.0) * values.len() as f32).ceil() as usize).clamp(1, values.len());
    Some(values[rank - 1])
}
