//! The devil's staircase of the flux: plateaus, the box-counting dimension D0 (PAPER.md
//! Eqs. 9–10) and the multifractal spectrum by box moments (Eqs. 12–14), with the paper's
//! event partition (Eq. 11) as an option, exactly as ANALYSIS.md §7–10 define them.

use super::stats::least_squares;
use serde::Serialize;

/// The box-counting result: N(r) per scale, the fitted D0, local slopes and R².
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BoxCounting {
    /// Box sizes r (steps).
    pub scales: Vec<u64>,
    /// N(r): boxes holding at least one crossing.
    pub cover_counts: Vec<f64>,
    /// Box-counting dimension D0 (slope of log N against log 1/r).
    pub d0: f64,
    /// Slopes between neighbouring scales.
    pub local_slopes: Vec<f64>,
    /// R² of the fit.
    pub r2: f64,
}

/// Which partition the moments use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Partition {
    /// Boxes [i r, (i + 1) r), the default (ANALYSIS.md §9).
    Box,
    /// Stretches between plateaus longer than r (PAPER.md Eq. 11; ANALYSIS.md §10).
    Event,
}

impl std::fmt::Display for Partition {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Partition::Box => "box",
            Partition::Event => "event",
        })
    }
}

/// ζ(q) with its R², and α, f(α) by the Legendre transform and by Chhabra–Jensen.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Spectrum {
    /// How the measure is partitioned.
    pub partition: Partition,
    /// Moment orders q.
    pub q: Vec<f64>,
    /// Mass exponents ζ(q).
    pub zeta: Vec<f64>,
    /// R² of each ζ(q) fit.
    pub zeta_r2: Vec<f64>,
    /// Singularity strengths α(q).
    pub alpha: Vec<f64>,
    /// Spectrum f(α(q)) by the Legendre transform.
    pub f: Vec<f64>,
    /// Chhabra–Jensen; computed for the box partition only (empty for events).
    pub alpha_cj: Vec<f64>,
    /// f(α) by the Chhabra–Jensen direct method.
    pub f_cj: Vec<f64>,
}

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
/// Why the flux statistics could not be computed.
pub enum FluxError {
    #[error("the flux series is empty")]
    /// No samples.
    Empty,
    #[error("no grain crossed the plane: the staircase is flat")]
    /// No crossing at all.
    NoTransport,
    #[error("scale {scale} is not allowed: scales must be ≥ 1 and at most the record length {length}")]
    /// A scale outside 1..=length.
    BadScale {
        /// The scale.
        scale: u64,
        /// The series length.
        length: usize,
    },
    #[error("at least two scales are needed for a fit, {0} given")]
    /// Fewer than two usable scales.
    TooFewScales(usize),
    #[error("scale {scale}: {what}")]
    /// A degenerate fit at a scale.
    Degenerate {
        /// The scale.
        scale: u64,
        /// What is degenerate.
        what: String,
    },
}

/// Lengths (in steps) of the maximal runs of s = 0, including runs touching either end.
pub fn plateaus(s: &[f64]) -> Vec<u64> {
    let mut out = Vec::new();
    let mut run = 0u64;
    for &x in s {
        if x == 0.0 {
            run += 1;
        } else if run > 0 {
            out.push(run);
            run = 0;
        }
    }
    if run > 0 {
        out.push(run);
    }
    out
}

/// Powers of two from 1 up to T/16 (at least two scales when T ≥ 32).
pub fn default_scales(length: usize) -> Vec<u64> {
    let mut scales = vec![1u64];
    while scales.last().expect("non-empty") * 2 <= (length / 16).max(2) as u64 {
        scales.push(scales.last().expect("non-empty") * 2);
    }
    scales
}

fn check_scales(s: &[f64], scales: &[u64]) -> Result<(), FluxError> {
    if s.is_empty() {
        return Err(FluxError::Empty);
    }
    if scales.len() < 2 {
        return Err(FluxError::TooFewScales(scales.len()));
    }
    if let Some(&scale) = scales.iter().find(|&&r| r == 0 || r as usize > s.len()) {
        return Err(FluxError::BadScale { scale, length: s.len() });
    }
    if s.iter().all(|&x| x == 0.0) {
        return Err(FluxError::NoTransport);
    }
    Ok(())
}

/// T(r) = Σ_{ℓ > r} ℓ, N(r) = (T − T(r))/r, D0 = −slope of ln N against ln r (Eqs. 9–10).
pub fn box_counting(s: &[f64], scales: &[u64]) -> Result<BoxCounting, FluxError> {
    check_scales(s, scales)?;
    let lengths = plateaus(s);
    let total = s.len() as f64;
    let cover: Vec<f64> = scales
        .iter()
        .map(|&r| {
            let in_long: u64 = lengths.iter().filter(|&&l| l > r).sum();
            (total - in_long as f64) / r as f64
        })
        .collect();
    let x: Vec<f64> = scales.iter().map(|&r| (r as f64).ln()).collect();
    let y: Vec<f64> = cover.iter().map(|n| n.ln()).collect();
    let (slope, _, r2) = least_squares(&x, &y);
    let local_slopes = (1..x.len()).map(|k| -(y[k] - y[k - 1]) / (x[k] - x[k - 1])).collect();
    Ok(BoxCounting { scales: scales.to_vec(), cover_counts: cover, d0: -slope, local_slopes, r2 })
}

/// ln Σ exp(q ln μ_i), stable for large |q|.
fn log_sum_exp(q: f64, log_mu: &[f64]) -> f64 {
    let top = log_mu.iter().map(|&l| q * l).fold(f64::NEG_INFINITY, f64::max);
    top + log_mu.iter().map(|&l| (q * l - top).exp()).sum::<f64>().ln()
}

/// The measures μ_i > 0 of one scale and that scale's abscissa ln ε (box) or ln r (event).
fn measures(s: &[f64], staircase: &[f64], r: u64, partition: Partition) -> Result<(Vec<f64>, f64), FluxError> {
    let masses: Vec<f64> = match partition {
        Partition::Box => {
            let boxes = s.len() / r as usize;
            (0..boxes).map(|i| staircase[(i + 1) * r as usize] - staircase[i * r as usize]).collect()
        }
        Partition::Event => {
            // Plateaus strictly longer than r cut the record; events are the stretches between.
            let mut events = Vec::new();
            let (mut mass, mut run, mut in_event) = (0.0, 0u64, false);
            for &x in s {
                if x == 0.0 {
                    run += 1;
                    if run > r && in_event {
                        events.push(mass);
                        (mass, in_event) = (0.0, false);
                    }
                } else {
                    run = 0;
                    mass += x;
                    in_event = true;
                }
            }
            if in_event {
                events.push(mass);
            }
            events
        }
    };
    let total: f64 = masses.iter().sum();
    let log_mu: Vec<f64> = masses.iter().filter(|&&m| m > 0.0).map(|&m| (m / total).ln()).collect();
    if log_mu.is_empty() {
        return Err(FluxError::Degenerate { scale: r, what: "no box carries any flux".into() });
    }
    let abscissa = match partition {
        Partition::Box => -((s.len() / r as usize) as f64).ln(),
        Partition::Event => (r as f64).ln(),
    };
    Ok((log_mu, abscissa))
}

/// M(q, r) = Σ μ_i^q over μ_i > 0, ζ(q) = OLS slope of ln M (Eq. 12), then α and f(α) by the
/// Legendre transform of ζ (central differences on the q grid, one-sided at the ends; Eq. 14)
/// and, for boxes, directly by Chhabra–Jensen. `q` must be a uniform grid.
pub fn spectrum(s: &[f64], scales: &[u64], q: &[f64], partition: Partition) -> Result<Spectrum, FluxError> {
    check_scales(s, scales)?;
    let mut staircase = Vec::with_capacity(s.len() + 1);
    staircase.push(0.0);
    for &x in s {
        staircase.push(staircase.last().expect("non-empty") + x);
    }
    let per_scale: Vec<(Vec<f64>, f64)> = scales.iter().map(|&r| measures(s, &staircase, r, partition)).collect::<Result<_, _>>()?;
    let x: Vec<f64> = per_scale.iter().map(|(_, a)| *a).collect();
    let (mut zeta, mut zeta_r2, mut alpha_cj, mut f_cj) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for &qk in q {
        let y: Vec<f64> = per_scale.iter().map(|(log_mu, _)| log_sum_exp(qk, log_mu)).collect();
        let (slope, _, r2) = least_squares(&x, &y);
        zeta.push(slope);
        zeta_r2.push(r2);
        if partition == Partition::Box {
            // w_i = μ_i^q / M: α = slope of Σ w ln μ, f = slope of Σ w ln w, against ln ε.
            let (mut a_y, mut f_y) = (Vec::new(), Vec::new());
            for ((log_mu, _), &log_m) in per_scale.iter().zip(&y) {
                let (mut a, mut f) = (0.0, 0.0);
                for &l in log_mu {
                    let log_w = qk * l - log_m;
                    let w = log_w.exp();
                    a += w * l;
                    f += w * log_w;
                }
                a_y.push(a);
                f_y.push(f);
            }
            alpha_cj.push(least_squares(&x, &a_y).0);
            f_cj.push(least_squares(&x, &f_y).0);
        }
    }
    let n = q.len();
    let alpha: Vec<f64> = (0..n)
        .map(|k| match (k, n) {
            (_, 1) => f64::NAN,
            (0, _) => (zeta[1] - zeta[0]) / (q[1] - q[0]),
            (k, n) if k == n - 1 => (zeta[k] - zeta[k - 1]) / (q[k] - q[k - 1]),
            (k, _) => (zeta[k + 1] - zeta[k - 1]) / (q[k + 1] - q[k - 1]),
        })
        .collect();
    let f = q.iter().zip(&alpha).zip(&zeta).map(|((q, a), z)| q * a - z).collect();
    Ok(Spectrum { partition, q: q.to_vec(), zeta, zeta_r2, alpha, f, alpha_cj, f_cj })
}

/// The default q grid, −5 to 5 in steps of 0.25.
pub fn default_q() -> Vec<f64> {
    (0..=40).map(|k| -5.0 + 0.25 * k as f64).collect()
}
