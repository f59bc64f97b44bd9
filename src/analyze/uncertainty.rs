//! The block-bootstrap intervals of a coupled run's statistics over its span
//! (`analysis::bootstrap`): every series resampled by the same blocks of time.

use crate::analysis::bootstrap::{percentile_interval, BlockPlan, Interval};
use crate::analysis::fits::{fit_gamma, fit_negative_binomial};
use crate::analysis::flux::{box_counting, default_scales};
use crate::analysis::online::Moments;
use serde::{Deserialize, Serialize};

/// Sums of the velocity samples of one block: moments of u, v, w and the counts of w ≥ 0, w < 0.
#[derive(Clone, Copy, Debug, Default)]
pub struct VelocitySums {
    /// Moments of u, v, w.
    pub moments: [Moments; 3],
    /// Samples with w ≥ 0.
    pub up: u64,
    /// Samples with w < 0.
    pub down: u64,
}

impl VelocitySums {
    /// Count one sample.
    pub fn add(&mut self, v: [f64; 3]) {
        for (m, x) in self.moments.iter_mut().zip(v) {
            m.add(x);
        }
        if v[2] >= 0.0 {
            self.up += 1;
        } else {
            self.down += 1;
        }
    }

    fn merge(&mut self, other: &VelocitySums) {
        for (m, o) in self.moments.iter_mut().zip(&other.moments) {
            m.merge(o);
        }
        self.up += other.up;
        self.down += other.down;
    }
}

/// Intervals of the velocity statistics of one population.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct VelocityIntervals {
    /// Mean of u, v, w.
    pub mean: [Option<Interval>; 3],
    /// Skewness of u, v, w.
    pub skewness: [Option<Interval>; 3],
    /// #{w ≥ 0}/#{w < 0}.
    pub up_down_ratio: Option<Interval>,
}

/// What a span's statistics are resampled from, each sorted by time.
pub struct SpanSeries<'a> {
    /// Sample times of the activity and crossings (one per flow step).
    pub time: &'a [f64],
    /// Moving grains per flow step.
    pub activity: &'a [f64],
    /// Crossings of the control plane per flow step.
    pub crossings: &'a [f64],
    /// Velocity sums of all and of moving samples per block (from the snapshots in it).
    pub velocities: Option<(Vec<VelocitySums>, Vec<VelocitySums>)>,
    /// (start time, λ/d) of the complete jumps.
    pub jumps: &'a [(f64, f64)],
}

/// The 95 % block-bootstrap intervals of a span's statistics.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SpanUncertainty {
    /// How the span was cut.
    pub blocks: BlockPlan,
    /// Mean activity.
    pub mean_activity: Option<Interval>,
    /// Gamma shape k of the activity.
    pub gamma_k: Option<Interval>,
    /// Gamma scale β.
    pub gamma_beta: Option<Interval>,
    /// Negative-binomial r of the activity.
    pub negative_binomial_r: Option<Interval>,
    /// Crossings of the control plane per second.
    pub crossing_rate: Option<Interval>,
    /// Box-counting dimension D0 of the crossing series (resamples concatenate their blocks).
    pub d0: Option<Interval>,
    /// All samples' velocity statistics (from snapshots).
    pub all: Option<VelocityIntervals>,
    /// Moving samples' velocity statistics (from snapshots).
    pub moving: Option<VelocityIntervals>,
    /// Mean length of the complete jumps (d), by the block their start falls in.
    pub mean_jump_length: Option<Interval>,
}

/// Resample every statistic of `series` by the blocks of `plan`.
pub fn span_uncertainty(plan: &BlockPlan, series: &SpanSeries) -> SpanUncertainty {
    let ranges = plan.ranges(series.time);
    let whole: Vec<usize> = (0..plan.blocks).collect();
    let resamples: Vec<Vec<usize>> = plan.resampled().collect();
    // N statistics computed together on the whole span and on each resample.
    fn intervals<const N: usize>(whole: &[usize], resamples: &[Vec<usize>], stat: &dyn Fn(&[usize]) -> [f64; N]) -> [Option<Interval>; N] {
        let (estimate, drawn): ([f64; N], Vec<[f64; N]>) = (stat(whole), resamples.iter().map(|b| stat(b)).collect());
        std::array::from_fn(|k| percentile_interval(estimate[k], drawn.iter().map(|d| d[k]).collect()))
    }
    let one = |stat: &dyn Fn(&[usize]) -> f64| {
        let [i] = intervals(&whole, &resamples, &|b| [stat(b)]);
        i
    };
    let gather =
        |values: &[f64], blocks: &[usize]| -> Vec<f64> { blocks.iter().flat_map(|&b| values[ranges[b].clone()].iter().copied()).collect() };
    let [gamma_k, gamma_beta] =
        intervals(&whole, &resamples, &|b| fit_gamma(&gather(series.activity, b)).map_or([f64::NAN; 2], |g| [g.k, g.beta]));
    let d0 = |blocks: &[usize]| {
        let s = gather(series.crossings, blocks);
        if s.len() < 32 {
            return f64::NAN;
        }
        box_counting(&s, &default_scales(s.len())).map_or(f64::NAN, |b| b.d0)
    };
    let velocity = |per_block: &[VelocitySums]| {
        let [mu, mv, mw, su, sv, sw, ratio] = intervals(&whole, &resamples, &|blocks| {
            let mut s = VelocitySums::default();
            blocks.iter().for_each(|&b| s.merge(&per_block[b]));
            let m = s.moments;
            [m[0].mean(), m[1].mean(), m[2].mean(), m[0].skewness(), m[1].skewness(), m[2].skewness(), s.up as f64 / s.down as f64]
        });
        VelocityIntervals { mean: [mu, mv, mw], skewness: [su, sv, sw], up_down_ratio: ratio }
    };
    let mut jumps_per_block = vec![(0.0, 0usize); plan.blocks];
    for &(t, lambda) in series.jumps {
        if let Some(b) = plan.block_of(t) {
            jumps_per_block[b].0 += lambda;
            jumps_per_block[b].1 += 1;
        }
    }
    SpanUncertainty {
        blocks: *plan,
        mean_activity: one(&|b| {
            let a = gather(series.activity, b);
            a.iter().sum::<f64>() / a.len() as f64
        }),
        gamma_k,
        gamma_beta,
        negative_binomial_r: one(&|b| {
            let counts: Vec<u64> = gather(series.activity, b).iter().map(|&a| a as u64).collect();
            fit_negative_binomial(&counts).map_or(f64::NAN, |f| f.r)
        }),
        // Each block spans `length` seconds, whatever the flow steps in it.
        crossing_rate: one(&|b| gather(series.crossings, b).iter().sum::<f64>() / (b.len() as f64 * plan.length)),
        d0: one(&d0),
        all: series.velocities.as_ref().map(|(all, _)| velocity(all)),
        moving: series.velocities.as_ref().map(|(_, moving)| velocity(moving)),
        mean_jump_length: one(&|b| {
            let (sum, count) = b.iter().fold((0.0, 0), |(s, c), &k| (s + jumps_per_block[k].0, c + jumps_per_block[k].1));
            sum / count as f64
        }),
    }
}
