//! Summary statistics over seeds, and of a training curve's last tenth.

/// Mean and (population) standard deviation; `(NaN, NaN)` for an empty slice.
pub fn mean_std(xs: &[f64]) -> (f64, f64) {
    if xs.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// Median (the upper one for an even count), minimum and maximum; `(NaN, NaN, NaN)`
/// for an empty slice.
pub fn median_min_max(xs: &[f64]) -> (f64, f64, f64) {
    if xs.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[0], v[v.len() - 1])
}

/// Median, min and max of a per-epoch curve over the last tenth of training (at
/// least its last point): under Adam the 100x count of one epoch is noisy.
pub fn last_tenth(curve: &[f64]) -> (f64, f64, f64) {
    if curve.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    median_min_max(tenth(curve))
}

/// How far from its median the late effective dimension may be and still count as
/// settled ("a few dimensions").
pub const STEADY_BAND: f64 = 3.0;

fn tenth(curve: &[f64]) -> &[f64] {
    &curve[curve.len() - (curve.len() / 10).max(1)..]
}

/// The fraction of the last tenth of a curve within `band` of that tenth's median: for
/// the effective dimension with `band` 3, how often the count is where it settles, a
/// burst of revived rows for a few epochs aside.
pub fn late_share_near_median(curve: &[f64], band: f64) -> f64 {
    if curve.is_empty() {
        return f64::NAN;
    }
    let tail = tenth(curve);
    let (median, _, _) = median_min_max(tail);
    let near = tail.iter().filter(|&&c| (c - median).abs() <= band).count();
    near as f64 / tail.len() as f64
}

/// The sum of the rises of a curve over its last tenth (`sum max(0, c_t - c_{t-1})`):
/// for the effective dimension, how many dimensions came back, which separates a
/// count that jitters from one that only falls while rows keep dying.
pub fn late_rises(curve: &[f64]) -> f64 {
    let tail = tenth(curve);
    tail.windows(2).map(|w| (w[1] - w[0]).max(0.0)).sum()
}

/// How the effective dimension moved over the last tenth of training: the dimensions
/// that came back (its rises) and the share of epochs within a few of its median.
pub fn late_effective_dims_motion(c: &crate::train::checkpoint::Checkpoint) -> (f64, f64) {
    let curve = c.curves.iter().find(|(n, _)| n == "effective_dims");
    curve.map_or((f64::NAN, f64::NAN), |(_, v)| {
        (late_rises(v), late_share_near_median(v, STEADY_BAND))
    })
}

/// Median, min and max of the effective-dimension curve over the last tenth of training:
/// under Adam the dead rows jitter around zero, so one epoch's 100x count is noisy.
pub fn late_effective_dims(c: &crate::train::checkpoint::Checkpoint) -> (f64, f64, f64) {
    let Some((_, v)) = c.curves.iter().find(|(n, _)| n == "effective_dims") else {
        return (f64::NAN, f64::NAN, f64::NAN);
    };
    last_tenth(v)
}
