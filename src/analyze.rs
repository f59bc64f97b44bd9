//! `bedload analyze`: the transport statistics of plain-text inputs, printed for people or
//! as stable JSON for scripts (keys documented in the README). A driver, not a kernel.

use crate::analysis::fits::{fit_gamma, fit_negative_binomial, GammaFit, NegativeBinomialFit};
use crate::analysis::flux::{box_counting, default_q, default_scales, spectrum, BoxCounting, Partition, Spectrum};
use crate::analysis::stats::{histogram_of, skewness, up_down_ratio, Histogram};
use crate::analysis::trajectories::{Jump, Trajectories};
use serde::Serialize;
use std::path::Path;

/// What went wrong, with the file and (where there is one) the line.
#[derive(Debug, thiserror::Error)]
#[error("{path}{}: {message}", line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct AnalyzeError {
    pub path: String,
    pub line: Option<usize>,
    pub message: String,
}

fn error(path: &Path, line: Option<usize>, message: impl Into<String>) -> AnalyzeError {
    AnalyzeError { path: path.display().to_string(), line, message: message.into() }
}

fn read(path: &Path) -> Result<String, AnalyzeError> {
    std::fs::read_to_string(path).map_err(|e| error(path, None, format!("cannot read: {e}")))
}

/// One number per line (blank lines skipped); `integers` also requires non-negative integers.
fn read_column(path: &Path, integers: bool) -> Result<Vec<f64>, AnalyzeError> {
    let text = read(path)?;
    let mut values = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let value = if integers {
            line.parse::<u64>().map(|v| v as f64).map_err(|_| {
                error(path, Some(k + 1), format!("`{line}` is not a non-negative integer (one count of crossings per line)"))
            })?
        } else {
            line.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| error(path, Some(k + 1), format!("`{line}` is not a finite number ≥ 0")))?
        };
        values.push(value);
    }
    if values.is_empty() {
        return Err(error(path, None, "no values: the file is empty"));
    }
    Ok(values)
}

/// Options of `analyze flux`.
pub struct FluxOptions {
    pub scales: Option<Vec<u64>>,
    pub q_min: f64,
    pub q_max: f64,
    pub q_step: f64,
    pub partition: Partition,
}

#[derive(Serialize)]
pub struct FluxReport {
    pub steps: usize,
    pub total_flux: f64,
    pub partition: Partition,
    pub d0: f64,
    pub scales: Vec<u64>,
    pub cover_counts: Vec<f64>,
    pub local_slopes: Vec<f64>,
    pub r2: f64,
    pub q: Vec<f64>,
    pub zeta: Vec<f64>,
    pub zeta_r2: Vec<f64>,
    pub alpha: Vec<f64>,
    pub f: Vec<f64>,
    pub alpha_cj: Vec<f64>,
    pub f_cj: Vec<f64>,
    /// q < 0 is dominated by the emptiest boxes: flagged as low confidence.
    pub low_confidence_q: Vec<f64>,
    pub warnings: Vec<String>,
}

pub fn flux(path: &Path, options: &FluxOptions) -> Result<FluxReport, AnalyzeError> {
    let s = read_column(path, true)?;
    flux_of(&s, options).map_err(|m| error(path, None, m))
}

/// The flux statistics of a series s (crossings per step).
pub fn flux_of(s: &[f64], options: &FluxOptions) -> Result<FluxReport, String> {
    let scales = options.scales.clone().unwrap_or_else(|| default_scales(s.len()));
    let mut warnings = Vec::new();
    if let Some(&r_max) = scales.iter().max() {
        if r_max as usize > s.len() / 16 {
            warnings.push(format!("the largest scale {r_max} exceeds T/16 = {}: few boxes at that scale", s.len() / 16));
        }
        if !crate::analysis::flux::plateaus(s).iter().any(|&l| l > r_max) {
            warnings.push(format!("no plateau is longer than the largest scale {r_max}"));
        }
    }
    if !(options.q_step > 0.0 && options.q_max >= options.q_min) {
        return Err(format!(
            "the q grid {}..{} step {} is empty: need q-max ≥ q-min and q-step > 0",
            options.q_min, options.q_max, options.q_step
        ));
    }
    let count = ((options.q_max - options.q_min) / options.q_step + 1e-9).floor() as usize + 1;
    let q: Vec<f64> = if (options.q_min, options.q_max, options.q_step) == (-5.0, 5.0, 0.25) {
        default_q()
    } else {
        (0..count).map(|k| options.q_min + k as f64 * options.q_step).collect()
    };
    let boxes: BoxCounting = box_counting(s, &scales).map_err(|e| e.to_string())?;
    let spec: Spectrum = spectrum(s, &scales, &q, options.partition).map_err(|e| e.to_string())?;
    Ok(FluxReport {
        steps: s.len(),
        total_flux: s.iter().sum(),
        partition: options.partition,
        d0: boxes.d0,
        scales: boxes.scales,
        cover_counts: boxes.cover_counts,
        local_slopes: boxes.local_slopes,
        r2: boxes.r2,
        low_confidence_q: q.iter().cloned().filter(|&q| q < 0.0).collect(),
        q,
        zeta: spec.zeta,
        zeta_r2: spec.zeta_r2,
        alpha: spec.alpha,
        f: spec.f,
        alpha_cj: spec.alpha_cj,
        f_cj: spec.f_cj,
        warnings,
    })
}

#[derive(Serialize)]
pub struct ActivityReport {
    pub samples: usize,
    pub mean: f64,
    pub gamma: GammaFit,
    pub negative_binomial: Option<NegativeBinomialFit>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub negative_binomial_reason: Option<String>,
    pub histogram: Histogram,
}

pub fn activity(path: &Path) -> Result<ActivityReport, AnalyzeError> {
    let a = read_column(path, false)?;
    activity_of(&a).map_err(|m| error(path, None, m))
}

pub fn activity_of(a: &[f64]) -> Result<ActivityReport, String> {
    let gamma = fit_gamma(a).map_err(|e| e.to_string())?;
    let (negative_binomial, negative_binomial_reason) = if a.iter().all(|x| x.fract() == 0.0) {
        let counts: Vec<u64> = a.iter().map(|&x| x as u64).collect();
        match fit_negative_binomial(&counts) {
            Ok(fit) => (Some(fit), None),
            Err(reason) => (None, Some(reason)),
        }
    } else {
        (None, Some("the values are not integer counts".into()))
    };
    Ok(ActivityReport {
        samples: a.len(),
        mean: a.iter().sum::<f64>() / a.len() as f64,
        gamma,
        negative_binomial,
        negative_binomial_reason,
        histogram: histogram_of(a, 40),
    })
}

/// Options of `analyze trajectories`.
pub struct TrajectoryOptions {
    pub lx: f64,
    pub diameter: f64,
    pub v_cr: f64,
    pub plane: Option<f64>,
    pub dt: Option<f64>,
}

#[derive(Serialize)]
pub struct VelocityStats {
    pub samples: usize,
    pub skewness: Skewness,
    pub w_up_down_ratio: Option<f64>,
    pub u: Histogram,
    pub v: Histogram,
    pub w: Histogram,
}

#[derive(Serialize)]
pub struct Skewness {
    pub u: Option<f64>,
    pub v: Option<f64>,
    pub w: Option<f64>,
}

#[derive(Serialize)]
pub struct TrajectoryReport {
    pub particles: usize,
    pub output_times: usize,
    pub dt: f64,
    pub v_cr: f64,
    pub plane: f64,
    pub jumps: Vec<Jump>,
    pub excluded: Vec<Jump>,
    pub activity: Vec<u64>,
    pub crossings: Vec<u64>,
    pub w_up_down_ratio: Option<f64>,
    pub skewness: Skewness,
    /// All particle-time samples, and the moving ones (|v| ≥ v_cr).
    pub velocities: VelocityStats,
    pub moving_velocities: VelocityStats,
}

fn velocity_stats(u: &[f64], v: &[f64], w: &[f64]) -> VelocityStats {
    VelocityStats {
        samples: u.len(),
        skewness: Skewness { u: skewness(u), v: skewness(v), w: skewness(w) },
        w_up_down_ratio: up_down_ratio(w),
        u: histogram_of(u, 50),
        v: histogram_of(v, 50),
        w: histogram_of(w, 50),
    }
}

pub fn trajectories(path: &Path, options: &TrajectoryOptions) -> Result<TrajectoryReport, AnalyzeError> {
    if !(options.lx > 0.0 && options.diameter > 0.0 && options.v_cr >= 0.0) {
        return Err(error(
            path,
            None,
            format!("need --lx > 0, --diameter > 0 and --vcr ≥ 0 (got {}, {}, {})", options.lx, options.diameter, options.v_cr),
        ));
    }
    let t = Trajectories::from_csv(&read(path)?, options.dt, options.lx).map_err(|e| {
        let text = e.to_string();
        // Row errors already say "line N: …"; keep the file in front.
        error(path, None, text)
    })?;
    let plane = options.plane.unwrap_or(0.5 * options.lx);
    let (jumps, excluded) = t.jumps(options.v_cr, options.diameter);
    let moving: Vec<usize> =
        (0..t.u.len()).filter(|&k| (t.u[k].powi(2) + t.v[k].powi(2) + t.w[k].powi(2)).sqrt() >= options.v_cr).collect();
    let pick = |a: &[f64]| moving.iter().map(|&k| a[k]).collect::<Vec<f64>>();
    let all = velocity_stats(&t.u, &t.v, &t.w);
    Ok(TrajectoryReport {
        particles: t.particle_ids.len(),
        output_times: t.samples(),
        dt: t.dt,
        v_cr: options.v_cr,
        plane,
        activity: t.activity(options.v_cr),
        crossings: t.crossings(plane, options.lx),
        jumps,
        excluded,
        w_up_down_ratio: all.w_up_down_ratio,
        skewness: Skewness { u: all.skewness.u, v: all.skewness.v, w: all.skewness.w },
        moving_velocities: velocity_stats(&pick(&t.u), &pick(&t.v), &pick(&t.w)),
        velocities: all,
    })
}
