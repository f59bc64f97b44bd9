//! Histograms normalised to unit area, population skewness, up/down ratios (ANALYSIS.md §3).

use serde::Serialize;

/// An equal-width histogram: `edges` has one more entry than `counts`; `density` integrates to 1.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Histogram {
    /// Bin edges (bins + 1).
    pub edges: Vec<f64>,
    /// Counts per bin.
    pub counts: Vec<u64>,
    /// Probability density per bin.
    pub density: Vec<f64>,
}

/// `bins` equal bins over [lo, hi]; a value equal to hi falls in the last bin; values outside
/// are left out (callers pass the data range).
pub fn histogram(values: &[f64], bins: usize, lo: f64, hi: f64) -> Histogram {
    let bins = bins.max(1);
    let (lo, hi) = if hi > lo { (lo, hi) } else { (lo - 0.5, lo + 0.5) };
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0u64; bins];
    for &v in values {
        if v >= lo && v <= hi {
            let k = (((v - lo) / width) as usize).min(bins - 1);
            counts[k] += 1;
        }
    }
    let total: u64 = counts.iter().sum();
    let density = counts.iter().map(|&c| if total > 0 { c as f64 / (total as f64 * width) } else { 0.0 }).collect();
    Histogram { edges: (0..=bins).map(|k| lo + k as f64 * width).collect(), counts, density }
}

/// Histogram over the data's own range.
pub fn histogram_of(values: &[f64], bins: usize) -> Histogram {
    let lo = values.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = values.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() {
        return histogram(&[], bins, 0.0, 1.0);
    }
    histogram(values, bins, lo, hi)
}

/// g1 = m3 / m2^{3/2} with m_k = mean((x − x̄)^k) (scipy.stats.skew, bias=True); None for
/// fewer than two distinct values.
pub fn skewness(values: &[f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let (m2, m3) = values.iter().fold((0.0, 0.0), |(a, b), &x| {
        let d = x - mean;
        (a + d * d, b + d * d * d)
    });
    let (m2, m3) = (m2 / n, m3 / n);
    (m2 > 0.0).then(|| m3 / m2.powf(1.5))
}

/// #{w ≥ 0} / #{w < 0} (w = 0 counts as ≥ 0); None when no w is negative.
pub fn up_down_ratio(w: &[f64]) -> Option<f64> {
    let down = w.iter().filter(|&&x| x < 0.0).count();
    (down > 0).then(|| (w.len() - down) as f64 / down as f64)
}

/// Ordinary least squares y = a + b x: (slope b, intercept a, R²).
pub fn least_squares(x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let syy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    let slope = sxy / sxx;
    let r2 = if syy > 0.0 { sxy * sxy / (sxx * syy) } else { 1.0 };
    (slope, my - slope * mx, r2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_has_unit_area_and_keeps_the_maximum() {
        let h = histogram_of(&[0.0, 1.0, 1.0, 2.0, 4.0], 4);
        assert_eq!(h.edges, vec![0.0, 1.0, 2.0, 3.0, 4.0]);
        assert_eq!(h.counts, vec![1, 2, 1, 1]);
        let area: f64 = h.density.iter().sum::<f64>() * 1.0;
        assert!((area - 1.0).abs() < 1e-15);
    }

    #[test]
    fn skewness_of_known_samples() {
        // {0, 0, 3}: mean 1, m2 = 2, m3 = 2 → g1 = 2 / 2^{1.5} = 1/√2.
        assert!((skewness(&[0.0, 0.0, 3.0]).unwrap() - 0.5f64.sqrt()).abs() < 1e-15);
        assert_eq!(skewness(&[1.0, -1.0]), Some(0.0));
        assert_eq!(skewness(&[2.0, 2.0]), None);
    }

    #[test]
    fn up_down_counts_zero_as_up() {
        assert_eq!(up_down_ratio(&[0.0, 1.0, -1.0, -2.0]), Some(1.0));
        assert_eq!(up_down_ratio(&[0.0, 1.0]), None);
    }
}

/// Where y(x) crosses `level`, by linear interpolation between consecutive points sorted by x:
/// every crossing, in increasing x.
pub fn crossings_of(points: &[(f64, f64)], level: f64) -> Vec<f64> {
    let mut sorted: Vec<(f64, f64)> = points.iter().cloned().filter(|(x, y)| x.is_finite() && y.is_finite()).collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    sorted
        .windows(2)
        .filter_map(|w| {
            let ((x0, y0), (x1, y1)) = (w[0], w[1]);
            let (a, b) = (y0 - level, y1 - level);
            if a == 0.0 {
                Some(x0)
            } else if a * b < 0.0 {
                Some(x0 + (x1 - x0) * a / (a - b))
            } else {
                None
            }
        })
        .collect()
}

#[cfg(test)]
mod crossing_tests {
    use super::crossings_of;

    #[test]
    fn linear_interpolation_of_a_level_crossing() {
        // k falls through 1 between θ = 0.06 (k = 1.5) and 0.08 (k = 0.5): at θ = 0.07.
        let c = crossings_of(&[(0.08, 0.5), (0.03, 2.0), (0.06, 1.5), (0.12, 0.2)], 1.0);
        assert_eq!(c.len(), 1);
        assert!((c[0] - 0.07).abs() < 1e-15);
        assert!(crossings_of(&[(0.0, 2.0), (1.0, 3.0)], 1.0).is_empty());
    }
}
