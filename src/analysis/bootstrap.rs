//! Block-bootstrap intervals for the statistics of a correlated record (issue 14, part 4).
//!
//! A run's activity, crossings, velocities and jumps are correlated in time (the reduced case
//! 4 bursts on a 13 s cycle), so resampling single samples would give intervals far too narrow.
//! The span is cut into non-overlapping blocks of equal length in time, shared by every series
//! so that the statistics of one resample come from the same stretches of the run (Künsch
//! 1989's block bootstrap, non-overlapping form; Carlstein 1986). A resample draws as many
//! blocks as the span holds, with replacement, and the interval is the 2.5–97.5 % percentile
//! range of the statistic over the resamples.
//!
//! The block length is `BLOCK_TAUS` integrated autocorrelation times of the activity (Sokal's
//! automatic window, c = 5: Sokal 1997, "Monte Carlo methods in statistical mechanics", §3):
//! a block several times the correlation time keeps the variance of a block mean within about
//! τ_exp/block of the true one, which for an AR(1) series of τ = 10 samples is about 20 %. A span
//! too short for `MIN_BLOCKS` such blocks is cut into `MIN_BLOCKS` shorter ones and flagged, since
//! its intervals are then too narrow.

use crate::rng::SplitMix64;
use serde::{Deserialize, Serialize};

/// Blocks are this many integrated autocorrelation times long.
pub const BLOCK_TAUS: f64 = 5.0;
/// A span is cut into at least this many blocks.
pub const MIN_BLOCKS: usize = 8;
/// Resamples drawn.
pub const RESAMPLES: usize = 1000;
/// The resamples' seed: the same record gives the same intervals.
pub const SEED: u64 = 2016;

/// A statistic, and its 95 % block-bootstrap interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// The statistic of the span as it is (its whole blocks).
    pub estimate: f64,
    /// 2.5 % percentile over the resamples.
    pub low: f64,
    /// 97.5 % percentile.
    pub high: f64,
}

/// A number a report wrote: JSON has no NaN or infinity, so serde_json writes them as null,
/// and a report read back (`analyze sweep` given a report) takes null for NaN.
pub fn null_as_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// `null_as_nan` for each of u, v, w.
pub fn nulls_as_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    Ok(<[Option<f64>; 3]>::deserialize(d)?.map(|x| x.unwrap_or(f64::NAN)))
}

/// The integrated autocorrelation time of `x` in samples, τ = 1/2 + Σ_{k=1}^{M} ρ(k), with the
/// window M the smallest that satisfies M ≥ 5 τ(M) (var of the mean = 2τ σ²/n); 1/2 for a
/// series without correlation, (1 + φ)/(2 (1 − φ)) for AR(1). NaN for a constant series.
pub fn integrated_autocorrelation_time(x: &[f64]) -> f64 {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let d: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let c0 = d.iter().map(|v| v * v).sum::<f64>() / n as f64;
    let mut tau = 0.5;
    for m in 1..n {
        let c = d[..n - m].iter().zip(&d[m..]).map(|(a, b)| a * b).sum::<f64>() / n as f64;
        tau += c / c0;
        if m as f64 >= 5.0 * tau {
            break;
        }
    }
    tau
}

/// How a span [start, start + blocks × length) is cut.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BlockPlan {
    /// Start of the first block (s).
    pub start: f64,
    /// Length of each block (s).
    pub length: f64,
    /// Whole blocks in the span; samples after the last one are left out.
    pub blocks: usize,
    /// The integrated autocorrelation time of the activity over the span (s).
    #[serde(deserialize_with = "null_as_nan")]
    pub autocorrelation_time: f64,
    /// The span is too short for `MIN_BLOCKS` blocks of `BLOCK_TAUS` τ: the blocks are
    /// shorter than the rule and the intervals too narrow.
    pub short_blocks: bool,
    /// Resamples drawn.
    pub resamples: usize,
}

impl BlockPlan {
    /// Blocks of `BLOCK_TAUS` τ of `series` (sampled at `time`, ascending) from `start`, or of
    /// `length` seconds when given; none when the span holds fewer than two samples or the
    /// series is constant and no length is given.
    pub fn new(time: &[f64], series: &[f64], start: f64, length: Option<f64>) -> Option<BlockPlan> {
        let first = time.partition_point(|&t| t < start);
        let (time, series) = (&time[first..], &series[first..]);
        if time.len() < 2 {
            return None;
        }
        let span = time[time.len() - 1] - start;
        let dt = span / (time.len() - 1) as f64;
        let tau = integrated_autocorrelation_time(series) * dt;
        let wanted = length.or_else(|| tau.is_finite().then_some(BLOCK_TAUS * tau))?;
        // A sample at the span's end belongs to the last block, not one of its own.
        let whole = |l: f64| ((span + 0.5 * dt) / l).floor() as usize;
        let (length, short_blocks) =
            if length.is_none() && whole(wanted) < MIN_BLOCKS { ((span + 0.5 * dt) / MIN_BLOCKS as f64, true) } else { (wanted, false) };
        let blocks = whole(length);
        (blocks >= 2).then_some(BlockPlan { start, length, blocks, autocorrelation_time: tau, short_blocks, resamples: RESAMPLES })
    }

    /// The block a sample at `t` falls in, if any.
    pub fn block_of(&self, t: f64) -> Option<usize> {
        let k = ((t - self.start) / self.length).floor();
        (k >= 0.0 && (k as usize) < self.blocks).then_some(k as usize)
    }

    /// Per block, the range of indices of the ascending `time` that fall in it.
    pub fn ranges(&self, time: &[f64]) -> Vec<std::ops::Range<usize>> {
        let edge = |k: usize| time.partition_point(|&t| t < self.start + k as f64 * self.length);
        (0..self.blocks).map(|k| edge(k)..edge(k + 1)).collect()
    }

    /// The resamples: each `blocks` block indices drawn with replacement, from the fixed seed.
    pub fn resampled(&self) -> impl Iterator<Item = Vec<usize>> + '_ {
        let mut rng = SplitMix64::new(SEED);
        (0..self.resamples).map(move |_| (0..self.blocks).map(|_| (rng.uniform() * self.blocks as f64) as usize % self.blocks).collect())
    }
}

/// The 95 % percentile interval of `values` around `estimate`; none when `estimate` is not
/// finite or a twentieth or more of the resamples give no value (a fit that fails too often).
pub fn percentile_interval(estimate: f64, mut values: Vec<f64>) -> Option<Interval> {
    let total = values.len();
    values.retain(|v| v.is_finite());
    if !estimate.is_finite() || values.is_empty() || 20 * (total - values.len()) >= total {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let at = |q: f64| {
        // Linear interpolation between order statistics (type 7).
        let h = q * (values.len() - 1) as f64;
        let (lo, frac) = (h.floor() as usize, h - h.floor());
        values[lo] + frac * (values[(lo + 1).min(values.len() - 1)] - values[lo])
    };
    Some(Interval { estimate, low: at(0.025), high: at(0.975) })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// AR(1): x_t = φ x_{t−1} + ε_t, unit-variance noise, after a burn-in.
    fn ar1(phi: f64, n: usize, seed: u64) -> Vec<f64> {
        let mut rng = SplitMix64::new(seed);
        let mut x = 0.0;
        (0..n + 1000)
            .map(|_| {
                x = phi * x + rng.normal();
                x
            })
            .skip(1000)
            .collect()
    }

    #[test]
    fn the_autocorrelation_time_of_ar1_is_the_analytic_one() {
        // τ = (1 + φ)/(2 (1 − φ)): 0.5 for white noise, 9.5 for φ = 0.9.
        for (phi, seed) in [(0.0, 1), (0.5, 2), (0.9, 3)] {
            let tau = integrated_autocorrelation_time(&ar1(phi, 200_000, seed));
            let exact = (1.0 + phi) / (2.0 * (1.0 - phi));
            assert!((tau / exact - 1.0).abs() < 0.03, "φ = {phi}: τ = {tau}, exact {exact}");
        }
    }

    /// The interval of the mean of AR(1) at φ = 0.9 against its analytic spread: the mean of n
    /// samples has variance 2τ/(n (1 − φ²)), so the 95 % interval is ±1.96 of its root. Resampling
    /// single samples would give an interval √(2τ) ≈ 4.4 times too narrow; the blocks must not.
    #[test]
    fn the_interval_of_a_correlated_mean_has_the_analytic_width() {
        let (phi, n) = (0.9, 40_000);
        let tau = (1.0 + phi) / (2.0 * (1.0 - phi));
        let half_width = 1.96 * (2.0 * tau / (n as f64 * (1.0 - phi * phi))).sqrt();
        let mut covered = 0;
        let mut widths = Vec::new();
        for seed in 0..40 {
            let x = ar1(phi, n, 100 + seed);
            let time: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
            let plan = BlockPlan::new(&time, &x, 0.0, None).unwrap();
            assert!(!plan.short_blocks && plan.blocks > 100, "{plan:?}");
            assert!((plan.autocorrelation_time / (tau * 1e-3) - 1.0).abs() < 0.25, "{plan:?}");
            let ranges = plan.ranges(&time);
            let mean_of = |blocks: &[usize]| {
                let (s, c) = blocks.iter().fold((0.0, 0), |(s, c), &b| (s + x[ranges[b].clone()].iter().sum::<f64>(), c + ranges[b].len()));
                s / c as f64
            };
            let all: Vec<usize> = (0..plan.blocks).collect();
            let interval = percentile_interval(mean_of(&all), plan.resampled().map(|b| mean_of(&b)).collect()).unwrap();
            widths.push(0.5 * (interval.high - interval.low));
            covered += usize::from(interval.low <= 0.0 && 0.0 <= interval.high);
        }
        let mean_width = widths.iter().sum::<f64>() / widths.len() as f64;
        // Blocks of 5τ leave the block variance about 20 % low (the width 10 %; measured 0.88);
        // the sampling spread of 40 widths is a few %.
        let ratio = mean_width / half_width;
        assert!((0.75..1.1).contains(&ratio), "half-width {mean_width} against {half_width}");
        assert!(covered >= 33, "the true mean inside {covered} of 40 intervals");
    }

    #[test]
    fn a_short_span_is_cut_into_the_fewest_blocks_and_flagged() {
        let x = ar1(0.99, 2_000, 5);
        let time: Vec<f64> = (0..x.len()).map(|k| k as f64 * 1e-2).collect();
        let plan = BlockPlan::new(&time, &x, 0.0, None).unwrap();
        assert!(plan.short_blocks && plan.blocks == MIN_BLOCKS, "{plan:?}");
        // Every sample falls in a block, the last one included, and the ranges agree with block_of.
        let ranges = plan.ranges(&time);
        assert_eq!(ranges.iter().map(|r| r.len()).sum::<usize>(), time.len());
        for (k, r) in ranges.iter().enumerate() {
            assert!(time[r.clone()].iter().all(|&t| plan.block_of(t) == Some(k)));
        }
        // A given length is kept; a constant series has no τ to set one.
        let given = BlockPlan::new(&time, &x, 5.0, Some(1.0)).unwrap();
        assert_eq!((given.blocks, given.short_blocks, given.start), (14, false, 5.0));
        assert_eq!(BlockPlan::new(&time, &vec![3.0; time.len()], 0.0, None), None);
        // Resamples are the same each time and draw every block index in range.
        let a: Vec<Vec<usize>> = plan.resampled().take(5).collect();
        assert_eq!(a, plan.resampled().take(5).collect::<Vec<_>>());
        assert!(a.iter().flatten().all(|&b| b < plan.blocks));
    }

    #[test]
    fn percentiles_interpolate_and_refuse_failing_fits() {
        let values: Vec<f64> = (0..=1000).map(|k| k as f64).collect();
        let i = percentile_interval(500.0, values.clone()).unwrap();
        assert_eq!((i.low, i.high), (25.0, 975.0));
        let mut failing = values.clone();
        failing[..60].iter_mut().for_each(|v| *v = f64::NAN);
        assert_eq!(percentile_interval(500.0, failing), None);
        assert_eq!(percentile_interval(f64::NAN, values), None);
    }
}
