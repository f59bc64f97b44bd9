//! The reports of `bedload analyze` on plain-text inputs (flux series, activity series,
//! trajectories): one function per mode, from its input to a serialisable report (and, with a
//! plots folder, its figures).

use super::figures::*;
use super::inputs::*;
use crate::analysis::fits::{fit_gamma, fit_negative_binomial, GammaFit, NegativeBinomialFit};
use crate::analysis::flux::{box_counting, default_q, default_scales, spectrum, BoxCounting, Partition, Spectrum};
use crate::analysis::stats::{histogram_of, skewness, up_down_ratio, Histogram};
use crate::analysis::trajectories::{Jump, Trajectories};
use serde::Serialize;
use std::path::Path;

/// Options of `analyze flux`.
pub struct FluxOptions {
    /// Box sizes (steps); default powers of 2 up to T/16.
    pub scales: Option<Vec<u64>>,
    /// Smallest moment order q.
    pub q_min: f64,
    /// Largest q.
    pub q_max: f64,
    /// Step in q.
    pub q_step: f64,
    /// Box or event partition (PAPER.md Eq. 11).
    pub partition: Partition,
}

#[derive(Serialize)]
/// `analyze flux`: the staircase's box counting and multifractal spectrum.
pub struct FluxReport {
    /// Steps in the series.
    pub steps: usize,
    /// Crossings in all.
    pub total_flux: f64,
    /// `scales`, `cover_counts`, `d0`, `local_slopes`, `r2`.
    #[serde(flatten)]
    pub boxes: BoxCounting,
    /// `partition`, `q`, `zeta`, `zeta_r2`, `alpha`, `f`, `alpha_cj`, `f_cj`.
    #[serde(flatten)]
    pub spectrum: Spectrum,
    /// q < 0 is dominated by the emptiest boxes: flagged as low confidence.
    pub low_confidence_q: Vec<f64>,
    /// What the reader should know about the result.
    pub warnings: Vec<String>,
}

/// `analyze flux` of a file of crossing counts, one per line.
pub fn flux(path: &Path, options: &FluxOptions, plots: Option<&Path>) -> Result<FluxReport, AnalyzeError> {
    let s = read_column(path, true)?;
    let report = flux_of(&s, options).map_err(|m| error(path, None, m))?;
    if let Some(dir) = plots {
        plot_flux(&report, &s, dir).map_err(|m| error(dir, None, m))?;
    }
    Ok(report)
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
    let crossing_steps = s.iter().filter(|&&x| x > 0.0).count();
    if crossing_steps < 10 {
        warnings.push(format!(
            "crossings in only {crossing_steps} step(s): D0 and the spectrum of so few events describe the events' count, not the transport's intermittency"
        ));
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
    let boxes = box_counting(s, &scales).map_err(|e| e.to_string())?;
    let spectrum = spectrum(s, &scales, &q, options.partition).map_err(|e| e.to_string())?;
    Ok(FluxReport {
        steps: s.len(),
        total_flux: s.iter().sum(),
        boxes,
        low_confidence_q: q.iter().cloned().filter(|&q| q < 0.0).collect(),
        spectrum,
        warnings,
    })
}

#[derive(Serialize)]
/// `analyze activity`: the Gamma and negative-binomial fits of an activity series.
pub struct ActivityReport {
    /// Samples.
    pub samples: usize,
    /// Mean activity.
    pub mean: f64,
    /// The Gamma fit of the positive samples (PAPER.md Eq. 8).
    pub gamma: GammaFit,
    /// The negative-binomial fit, when one exists.
    pub negative_binomial: Option<NegativeBinomialFit>,
    #[serde(skip_serializing_if = "Option::is_none")]
    /// Why there is no negative-binomial fit.
    pub negative_binomial_reason: Option<String>,
    /// The activity's histogram.
    pub histogram: Histogram,
}

/// `analyze activity` of a file of activities, one per line.
pub fn activity(path: &Path, plots: Option<&Path>) -> Result<ActivityReport, AnalyzeError> {
    let a = read_column(path, false)?;
    let report = activity_of(&a).map_err(|m| error(path, None, m))?;
    if let Some(dir) = plots {
        plot_activity(&report, dir).map_err(|m| error(dir, None, m))?;
    }
    Ok(report)
}

/// The activity report of a series.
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
    /// Periodic streamwise length (m).
    pub lx: f64,
    /// Grain diameter (m), the unit of jump lengths.
    pub diameter: f64,
    /// Critical velocity v_cr (m/s).
    pub v_cr: f64,
    /// Control plane x (m); default L/2.
    pub plane: Option<f64>,
    /// Output step (s); default the median gap between times.
    pub dt: Option<f64>,
}

#[derive(Serialize)]
/// Velocity statistics of a set of samples.
pub struct VelocityStats {
    /// Samples.
    pub samples: usize,
    /// Skewness of u, v, w.
    pub skewness: Skewness,
    /// #{w ≥ 0}/#{w < 0}.
    pub w_up_down_ratio: Option<f64>,
    /// pdf of u.
    pub u: Histogram,
    /// pdf of v.
    pub v: Histogram,
    /// pdf of w.
    pub w: Histogram,
}

#[derive(Serialize)]
/// Skewness of each velocity component (None without samples).
pub struct Skewness {
    /// Of u.
    pub u: Option<f64>,
    /// Of v.
    pub v: Option<f64>,
    /// Of w.
    pub w: Option<f64>,
}

#[derive(Serialize)]
/// `analyze trajectories`: jumps, activity, crossings and velocity statistics.
pub struct TrajectoryReport {
    /// Particles.
    pub particles: usize,
    /// Output times.
    pub output_times: usize,
    /// Output step (s).
    pub dt: f64,
    /// v_cr (m/s).
    pub v_cr: f64,
    /// Control plane x (m).
    pub plane: f64,
    /// Complete jumps.
    pub jumps: Vec<Jump>,
    /// Episodes left out (censored), with the reason.
    pub excluded: Vec<Jump>,
    /// Moving grains per output time.
    pub activity: Vec<u64>,
    /// Downstream crossings per output interval.
    pub crossings: Vec<u64>,
    /// #{w ≥ 0}/#{w < 0} over all samples.
    pub w_up_down_ratio: Option<f64>,
    /// Skewness over all samples.
    pub skewness: Skewness,
    /// All particle-time samples, and the moving ones (|v| ≥ v_cr).
    pub velocities: VelocityStats,
    /// Statistics of the moving samples (|v| ≥ v_cr).
    pub moving_velocities: VelocityStats,
}

pub(super) fn velocity_stats(u: &[f64], v: &[f64], w: &[f64]) -> VelocityStats {
    VelocityStats {
        samples: u.len(),
        skewness: Skewness { u: skewness(u), v: skewness(v), w: skewness(w) },
        w_up_down_ratio: up_down_ratio(w),
        u: histogram_of(u, 50),
        v: histogram_of(v, 50),
        w: histogram_of(w, 50),
    }
}

/// `analyze trajectories` of a CSV `particle_id,t,x,y,z,u,v,w`.
pub fn trajectories(path: &Path, options: &TrajectoryOptions, plots: Option<&Path>) -> Result<TrajectoryReport, AnalyzeError> {
    let report = trajectory_report(path, options)?;
    if let Some(dir) = plots {
        plot_trajectories(&report, options, dir).map_err(|m| error(dir, None, m))?;
    }
    Ok(report)
}

pub(super) fn trajectory_report(path: &Path, options: &TrajectoryOptions) -> Result<TrajectoryReport, AnalyzeError> {
    if !(options.lx > 0.0 && options.diameter > 0.0 && options.v_cr >= 0.0) {
        return Err(error(
            path,
            None,
            format!("need --lx > 0, --diameter > 0 and --vcr ≥ 0 (got {}, {}, {})", options.lx, options.diameter, options.v_cr),
        ));
    }
    let file = std::fs::File::open(path).map_err(|e| error(path, None, format!("cannot read: {e}")))?;
    let t = Trajectories::from_reader(std::io::BufReader::with_capacity(1 << 20, file), options.dt, options.lx).map_err(|e| {
        let text = e.to_string();
        // Row errors already say "line N: …"; keep the file in front.
        error(path, None, text)
    })?;
    Ok(trajectory_summary(&t, options))
}

pub(super) fn trajectory_summary(t: &Trajectories, options: &TrajectoryOptions) -> TrajectoryReport {
    let plane = options.plane.unwrap_or(0.5 * options.lx);
    let (jumps, excluded) = t.jumps(options.v_cr, options.diameter);
    let moving: Vec<usize> =
        (0..t.u.len()).filter(|&k| (t.u[k].powi(2) + t.v[k].powi(2) + t.w[k].powi(2)).sqrt() >= options.v_cr).collect();
    let pick = |a: &[f64]| moving.iter().map(|&k| a[k]).collect::<Vec<f64>>();
    let all = velocity_stats(&t.u, &t.v, &t.w);
    TrajectoryReport {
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
    }
}
