//! The reports of `bedload analyze` on run files: `run` (snapshots), `sweep` (several runs
//! against θ), `flow` (profiles in wall units) and `online` (a coupled run's statistics).

use super::figures::*;
use super::inputs::*;
use super::reports::*;
use super::uncertainty::*;
use crate::analysis::bootstrap::{null_as_nan, nulls_as_nan, percentile_interval, BlockPlan, Interval, BLOCK_TAUS};
use crate::analysis::flux::Partition;
use crate::analysis::stationarity::{stationarity, verdicts, window_needed, FlowSeries, Stationarity, StationarityRule, Verdict};
use crate::analysis::stats::Histogram;
use crate::analysis::trajectories::Trajectories;
use crate::plots::render;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// Everything `analyze run` can say about a run file today: its snapshots as trajectories,
/// the Gamma/NB fits of their activity, and the flux statistics of their plane crossings.
#[derive(Serialize)]
pub struct RunReport {
    /// Where the samples came from ("snapshots", until runs record online statistics).
    pub source: String,
    /// Snapshots read.
    pub snapshots_used: usize,
    /// Snapshots left out (not on the common output step).
    pub snapshots_skipped: usize,
    /// The trajectory statistics of the snapshots.
    pub trajectories: TrajectoryReport,
    /// The activity fits, when there is activity.
    pub activity_fit: Option<ActivityReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    /// Why there are none.
    pub activity_fit_reason: Option<String>,
    /// The flux statistics of the crossings, when there are any.
    pub flux: Option<FluxReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    /// Why there are none.
    pub flux_reason: Option<String>,
}

/// `analyze run` of a run file's snapshots.
pub fn run(path: &Path, v_cr: f64, plane: Option<f64>, plots: Option<&Path>) -> Result<RunReport, AnalyzeError> {
    let fail = |m: String| error(path, None, m);
    let file = hdf5::File::open(path).map_err(|e| fail(format!("cannot open as HDF5: {e}")))?;
    let scene_text: hdf5::types::VarLenUnicode =
        file.attr("scene").and_then(|a| a.read_scalar()).map_err(|e| fail(format!("no scene attribute: {e}")))?;
    let scene =
        crate::scene::Scene::from_str(scene_text.as_str(), path).map_err(|e| fail(format!("the stored scene does not parse: {e}")))?;
    let snapshots = file.group("snapshots").map_err(|e| fail(format!("no /snapshots: {e}")))?;
    let mut names = snapshots.member_names().map_err(|e| fail(e.to_string()))?;
    names.sort();
    let mut frames = Vec::new();
    for name in &names {
        let g = snapshots.group(name).map_err(|e| fail(e.to_string()))?;
        let time: f64 = g.attr("time").and_then(|a| a.read_scalar()).map_err(|e| fail(format!("/snapshots/{name}: {e}")))?;
        let x = g.dataset("position").and_then(|d| d.read_raw::<f64>()).map_err(|e| fail(format!("/snapshots/{name}/position: {e}")))?;
        let v = g.dataset("velocity").and_then(|d| d.read_raw::<f64>()).map_err(|e| fail(format!("/snapshots/{name}/velocity: {e}")))?;
        frames.push((time, x, v));
    }
    if frames.len() < 3 {
        return Err(fail(format!("{} snapshots: at least 3 are needed (set output.snapshot_interval)", frames.len())));
    }
    // The snapshot grid: the median gap; a last snapshot off the grid (the run's end) is skipped.
    let mut gaps: Vec<f64> = frames.windows(2).map(|w| w[1].0 - w[0].0).collect();
    gaps.sort_by(f64::total_cmp);
    let dt = gaps[gaps.len() / 2];
    let total = frames.len();
    frames.retain(|(t, _, _)| ((t / dt) - (t / dt).round()).abs() < 1e-6);
    let n = frames[0].1.len() / 3;
    let n_t = frames.len();
    let (mut x, mut u, mut v, mut w) = (vec![0.0; n * n_t], vec![0.0; n * n_t], vec![0.0; n * n_t], vec![0.0; n * n_t]);
    for (k, (_, pos, vel)) in frames.iter().enumerate() {
        for p in 0..n {
            x[p * n_t + k] = pos[3 * p];
            (u[p * n_t + k], v[p * n_t + k], w[p * n_t + k]) = (vel[3 * p], vel[3 * p + 1], vel[3 * p + 2]);
        }
    }
    let lx = scene.domain.lx;
    let diameter = scene.grains_spec().diameter;
    let t =
        Trajectories::from_grid(dt, (0..n as u64).collect(), frames.iter().map(|f| (f.0 / dt).round() as i64).collect(), &x, u, v, w, lx);
    let options = TrajectoryOptions { lx, diameter, v_cr, plane, dt: Some(dt) };
    let trajectories = trajectory_summary(&t, &options);
    let activity: Vec<f64> = trajectories.activity.iter().map(|&a| a as f64).collect();
    let crossings: Vec<f64> = trajectories.crossings.iter().map(|&c| c as f64).collect();
    let ((activity_fit, activity_fit_reason), (flux, flux_reason)) = (fit_activity(&activity), flux_with_defaults(&crossings, "intervals"));
    if let Some(dir) = plots {
        plot_trajectories(&trajectories, &options, dir).map_err(|m| error(dir, None, m))?;
        if let Some(a) = &activity_fit {
            plot_activity(a, &dir.join("activity")).map_err(|m| error(dir, None, m))?;
        }
        if let Some(f) = &flux {
            plot_flux(f, &crossings, &dir.join("flux")).map_err(|m| error(dir, None, m))?;
        }
    }
    Ok(RunReport {
        source: "snapshots".into(),
        snapshots_used: n_t,
        snapshots_skipped: total - n_t,
        trajectories,
        activity_fit,
        activity_fit_reason,
        flux,
        flux_reason,
    })
}

/// One run of a sweep: its θ and the statistics that trace the threshold of motion.
#[derive(Serialize, Deserialize)]
pub struct SweepRow {
    /// The run file.
    pub file: String,
    /// Shields number θ (PAPER.md Eq. 6).
    pub theta: f64,
    /// Gamma shape k of the activity.
    pub k: Option<f64>,
    /// Gamma scale β.
    pub beta: Option<f64>,
    /// Box-counting dimension D0 of the flux.
    pub d0: Option<f64>,
    /// Skewness of u (all samples).
    pub skewness_u: Option<f64>,
    /// Skewness of w (all samples).
    pub skewness_w: Option<f64>,
    /// #{w ≥ 0}/#{w < 0} (all samples; a grain at rest, w = 0, counts as w ≥ 0).
    pub w_up_down_ratio: Option<f64>,
    /// Negative-binomial r of the activity, when it has a fit.
    pub negative_binomial_r: Option<f64>,
    /// A coupled run's velocity statistics of all samples over its span.
    pub all: Option<OnlinePopulation>,
    /// Those of its moving samples (|v| ≥ v_cr).
    pub moving: Option<OnlinePopulation>,
    /// A coupled run's 95 % block-bootstrap intervals over its span.
    pub uncertainty: Option<SpanUncertainty>,
    /// A coupled run's bed shear stress both ways (u* at the wall and at the bed surface, z_b,
    /// θ of each); `theta` is `theta_bed` unless given or stored.
    pub friction: Option<LadenFriction>,
    /// The file's status: "running" for a copy of a run still going, "complete", or why it stopped.
    pub status: Option<String>,
    /// The last time of a coupled run's record (s).
    pub record_end: Option<f64>,
    /// The run ended because its transport was stationary (`time.until_stationary`).
    pub ended_stationary: bool,
}

#[derive(Serialize, Deserialize)]
/// `analyze sweep`: one row per run, by θ, and where k crosses 1.
pub struct SweepReport {
    /// The runs, by θ.
    pub runs: Vec<SweepRow>,
    /// θ where the Gamma shape k crosses 1 (from "something always moves" to "often nothing
    /// moves"), by linear interpolation between runs; empty if it does not.
    pub theta_k_equals_1: Vec<f64>,
    /// θ where the negative binomial's r crosses 1, likewise. Unlike the Gamma fit, which takes
    /// the nonzero counts only (ANALYSIS.md §5), it counts the steps when nothing moves; r = k
    /// by the Gamma–Poisson link. (Absent from reports written before it.)
    #[serde(default)]
    pub theta_r_equals_1: Vec<f64>,
}

/// θ where a shape of the runs' activity (`shape`: k or r) crosses 1, by linear interpolation
/// between neighbouring runs in θ; runs without that fit are passed over.
fn crossings_of_one(runs: &[SweepRow], shape: fn(&SweepRow) -> Option<f64>) -> Vec<f64> {
    let points: Vec<(f64, f64)> = runs.iter().filter_map(|r| Some((r.theta, shape(r)?))).collect();
    crate::analysis::stats::crossings_of(&points, 1.0)
}

/// The bed shear stress of a coupled run, taken two ways (issue 14, part 2), over the span of
/// its statistics (`statistics_span`: from where it becomes stationary, else its second half):
/// ⟨G⟩ is the mean driving pressure gradient of the flow series, z_b the mean bed surface of
/// the snapshots (`analysis::bed::bed_surface`).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct LadenFriction {
    /// Start of the span (s); it runs to the end of the record.
    pub from: f64,
    /// The stationarity rule holds from `from` (otherwise the span is the second half).
    pub stationary: bool,
    /// u* from the total stress at the wall, u*² = ⟨G⟩ h − h ΔU/T (m/s): the whole column's
    /// load, the part the grains hold inside the bed included.
    pub u_star_wall: f64,
    /// u* from the stress at the bed surface, u*² = ⟨G⟩ (h − z_b) − h ΔU/T (m/s): what the
    /// flow above the bed puts on it. θ is taken from this one.
    pub u_star_bed: f64,
    /// z_b (m).
    pub bed_surface: f64,
    /// θ (Eq. 6) with `u_star_wall`.
    pub theta_wall: f64,
    /// θ (Eq. 6) with `u_star_bed`: the Shields number of the run.
    pub theta_bed: f64,
    /// Its 95 % block-bootstrap interval (the blocks of the span's other statistics; the
    /// estimate is that of their whole blocks).
    pub theta_bed_interval: Option<Interval>,
    /// θ (Eq. 6) of the drive alone, u*² = ⟨G⟩ (h − z_b): what θ at the bed surface becomes
    /// once U stops drifting. Beside `theta_bed` it shows how much of the drive still goes into
    /// speeding the column up (or comes from its slowing down). (Absent from reports written
    /// before it.)
    #[serde(default)]
    pub theta_drive: Option<f64>,
    /// Re_p* = u* d/ν with `u_star_bed`.
    pub particle_reynolds: f64,
    /// ⟨U⟩, the mean bulk velocity over the span (m/s).
    pub bulk_velocity: f64,
    /// Re = ⟨U⟩ h/ν.
    pub reynolds: f64,
    /// Fr = ⟨U⟩/√(g h).
    pub froude: f64,
    /// St (Eq. 7) with ⟨U⟩.
    pub stokes: f64,
}

impl LadenFriction {
    /// (name, value, units) of each number, as `/achieved` stores them.
    pub fn named(&self) -> [(&'static str, f64, &'static str); 13] {
        [
            ("from", self.from, "s"),
            ("stationary", if self.stationary { 1.0 } else { 0.0 }, "1"),
            ("theta_bed", self.theta_bed, "1"),
            ("theta_drive", self.theta_drive.unwrap_or(f64::NAN), "1"),
            ("theta_wall", self.theta_wall, "1"),
            ("u_star_bed", self.u_star_bed, "m/s"),
            ("u_star_wall", self.u_star_wall, "m/s"),
            ("bed_surface", self.bed_surface, "m"),
            ("particle_reynolds", self.particle_reynolds, "1"),
            ("bulk_velocity", self.bulk_velocity, "m/s"),
            ("reynolds", self.reynolds, "1"),
            ("froude", self.froude, "1"),
            ("stokes", self.stokes, "1"),
        ]
    }
}

/// Write a coupled run's achieved numbers (`laden_friction`) into its file as `/achieved`, one
/// scalar dataset each (replacing those of an earlier, shorter run of the same file).
pub fn record_achieved(path: &Path) -> Result<LadenFriction, AnalyzeError> {
    let friction = laden_friction(path, None)?;
    let fail = |e: hdf5::Error| error(path, None, e.to_string());
    let file = hdf5::File::append(path).map_err(fail)?;
    if file.link_exists("achieved") {
        file.unlink("achieved").map_err(fail)?;
    }
    let group = file.create_group("achieved").map_err(fail)?;
    let text = |t: &str| t.parse::<hdf5::types::VarLenUnicode>().expect("ASCII text");
    let about = "from `from` s to the end (where the run becomes stationary, stationary = 1, else its second half): theta, theta of the drive alone (<G> (h - z_b), as if U were steady), u* at the bed surface and from the wall's total stress, z_b, Re_p*, <U>, Re, Fr, St (bedload analyze sweep)";
    group.new_attr::<hdf5::types::VarLenUnicode>().create("about").and_then(|a| a.write_scalar(&text(about))).map_err(fail)?;
    for (name, value, units) in friction.named() {
        let d = group.new_dataset::<f64>().create(name).map_err(fail)?;
        d.write_scalar(&value).map_err(fail)?;
        d.new_attr::<hdf5::types::VarLenUnicode>().create("units").and_then(|a| a.write_scalar(&text(units))).map_err(fail)?;
    }
    Ok(friction)
}

/// The Shields number of a coupled run (PAPER.md Eq. 6, τ₀ = ρ_f u*², "the averaged bed shear
/// stress"): the flow's stress at the bed surface, u*² = ⟨G⟩ (h − z_b) − h ΔU/T, which the fluid
/// column above the bed balances with its driving gradient in the mean, less what speeds the
/// column up over the span (ΔU/T: zero under `BulkVelocity`, the drift of U under a fixed
/// `PressureGradient`); the wall's total stress ⟨G⟩ h − h ΔU/T also counts the load that the
/// grains carry down through the bed to the wall, which is not a stress on the bed. Both are returned; ρ_s, ρ_f, d, ν and g come from the scene in the file.
/// `block`: the bootstrap's block length (s), if not the rule's.
pub fn laden_friction(path: &Path, block: Option<f64>) -> Result<LadenFriction, AnalyzeError> {
    let fail = |e: hdf5::Error| error(path, None, e.to_string());
    let file = hdf5::File::open(path).map_err(fail)?;
    let text = file.attr("scene").and_then(|a| a.read_scalar::<hdf5::types::VarLenUnicode>()).map_err(fail)?.to_string();
    let scene = crate::scene::Scene::from_str(&text, path).map_err(|e| error(path, None, format!("its scene: {e}")))?;
    let (Some(fluid), Some(grains)) = (scene.fluid, scene.grains.as_ref()) else {
        return Err(error(path, None, "its scene has no fluid or no grains: give --theta"));
    };
    let (from, stationary, plan) = statistics_span(path, block)?;
    let [times, gradient, bulk] = series_columns(&file, path, "flow/series", ["time", "pressure_gradient", "bulk_velocity"])?;
    let first = times.partition_point(|&t| t < from);
    let later = &gradient[first..];
    if later.is_empty() {
        return Err(error(path, None, format!("no flow series from t = {from} s to take u* from: give --theta")));
    }
    let mean_gradient = later.iter().sum::<f64>() / later.len() as f64;
    let radius = 0.5 * grains.diameter;
    let area = scene.domain.lx * scene.domain.ly;
    let snapshots = file.group("snapshots").map_err(fail)?;
    // A closing snapshot repeats the last state, so it counts only when it is all there is.
    let (mut surfaces, mut closing) = (Vec::new(), Vec::new());
    for name in snapshots.member_names().map_err(fail)? {
        let g = snapshots.group(&name).map_err(fail)?;
        let time: f64 = g.attr("time").and_then(|a| a.read_scalar()).map_err(fail)?;
        if time < from {
            continue;
        }
        let positions: Vec<f64> = g.dataset("position").and_then(|d| d.read_raw()).map_err(fail)?;
        let heights: Vec<f64> = positions.chunks_exact(3).map(|p| p[2]).collect();
        let into = if g.attr("closing").is_ok() { &mut closing } else { &mut surfaces };
        into.extend(crate::analysis::bed::bed_surface(&heights, radius, area));
    }
    if surfaces.is_empty() {
        surfaces = closing;
    }
    if surfaces.is_empty() {
        return Err(error(path, None, format!("no snapshot from t = {from} s to find the bed surface from: give --theta")));
    }
    let bed_surface = surfaces.iter().sum::<f64>() / surfaces.len() as f64;
    let g = (scene.gravity.0.powi(2) + scene.gravity.1.powi(2) + scene.gravity.2.powi(2)).sqrt();
    // The column's momentum over the span: h dU/dt = G h − τ/ρ_f, so a flow still speeding up
    // under a fixed gradient puts less than ⟨G⟩ h on the wall; held at U, it has ΔU = 0 (not
    // its round-off). The change of U is taken as all above the bed, where the flow is.
    let held = scene.flow.as_ref().is_some_and(|f| matches!(f.forcing, crate::scene::FlowForcing::BulkVelocity(_)));
    let flow = FlowSeries { time: &times, bulk_velocity: &bulk, pressure_gradient: &gradient };
    let acceleration = if held { 0.0 } else { flow.acceleration(from, f64::INFINITY).unwrap_or(0.0) };
    let h = scene.domain.lz;
    let u_star_wall = ((mean_gradient - acceleration) * h).max(0.0).sqrt();
    let u_star_bed = (mean_gradient * (h - bed_surface) - acceleration * h).max(0.0).sqrt();
    let bulk_later = &bulk[first..];
    let bulk_velocity = bulk_later.iter().sum::<f64>() / bulk_later.len().max(1) as f64;
    let nu = fluid.kinematic_viscosity;
    let theta = |u: f64| crate::dimensionless::shields(u, fluid.density, grains.density, g, grains.diameter);
    // θ of resampled blocks: the flow series' G in them (a block may hold none when it is
    // shorter than the series' interval) and each block's change of U over its own time.
    let theta_bed_interval = plan.and_then(|plan| {
        let blocks: Vec<[f64; 4]> = plan
            .ranges(&times)
            .into_iter()
            .map(|r| match (r.start, r.end.checked_sub(1)) {
                (a, Some(b)) if b >= a => [gradient[r].iter().sum::<f64>(), (b + 1 - a) as f64, bulk[b] - bulk[a], times[b] - times[a]],
                _ => [0.0; 4],
            })
            .collect();
        let of = |chosen: &[usize]| {
            let [g, n, du, dt] = chosen.iter().fold([0.0; 4], |s, &k| std::array::from_fn(|c| s[c] + blocks[k][c]));
            let acceleration = if held || dt <= 0.0 { 0.0 } else { du / dt };
            if n == 0.0 {
                return f64::NAN;
            }
            theta((g / n * (h - bed_surface) - acceleration * h).max(0.0).sqrt())
        };
        let whole: Vec<usize> = (0..plan.blocks).collect();
        percentile_interval(of(&whole), plan.resampled().map(|b| of(&b)).collect())
    });
    Ok(LadenFriction {
        theta_bed_interval,
        theta_drive: Some(theta((mean_gradient * (h - bed_surface)).max(0.0).sqrt())),
        from,
        stationary,
        u_star_wall,
        u_star_bed,
        bed_surface,
        theta_wall: theta(u_star_wall),
        theta_bed: theta(u_star_bed),
        particle_reynolds: crate::dimensionless::particle_reynolds(u_star_bed, grains.diameter, nu),
        bulk_velocity,
        reynolds: crate::dimensionless::reynolds(bulk_velocity, h, nu),
        froude: crate::dimensionless::froude(bulk_velocity, g, h),
        stokes: crate::dimensionless::stokes(grains.density, grains.diameter, bulk_velocity, fluid.density, nu, h),
    })
}

/// `analyze sweep` over run files, with θ given or read from each, and over reports an earlier
/// `analyze sweep --json` wrote (a file ending `.json`): their rows join the sweep as they are,
/// so that a sweep can take cases whose run files are gone. `thetas`: one per run file (a
/// report carries its own). `block`: the bootstrap's block length (s), if not the rule's.
pub fn sweep(
    files: &[std::path::PathBuf],
    thetas: Option<&[f64]>,
    v_cr: f64,
    plots: Option<&Path>,
    block: Option<f64>,
) -> Result<SweepReport, AnalyzeError> {
    let is_report = |f: &Path| f.extension().is_some_and(|e| e == "json");
    let run_files: Vec<&std::path::PathBuf> = files.iter().filter(|f| !is_report(f)).collect();
    if let Some(t) = thetas {
        if t.len() != run_files.len() {
            return Err(AnalyzeError {
                path: "--theta".into(),
                line: None,
                message: format!("{} values for {} run files (a report carries its own θ)", t.len(), run_files.len()),
            });
        }
    }
    let mut runs = Vec::new();
    for report in files.iter().filter(|f| is_report(f)) {
        let earlier: SweepReport = serde_json::from_str(&read(report)?)
            .map_err(|e| error(report, None, format!("{e}: expected a report of `analyze sweep --json`")))?;
        if let Some(dir) = plots {
            // Each run's own figures lie beside the report, in a folder named after the run.
            for row in &earlier.runs {
                let stem = run_stem(&row.file);
                let (figures, target) = (report.parent().unwrap_or(Path::new(".")).join(&stem), dir.join(&stem));
                // (A report's own folder as the sweep's: its figures are there already.)
                if figures.is_dir() && std::fs::canonicalize(&figures).ok() != std::fs::canonicalize(&target).ok() {
                    copy_folder(&figures, &target).map_err(|e| error(&figures, None, format!("cannot copy the run's figures: {e}")))?;
                }
            }
        }
        runs.extend(earlier.runs);
    }
    // Before any run file is read: a run given twice would be reported (and drawn) twice.
    let mut stems: Vec<String> =
        runs.iter().map(|r| run_stem(&r.file)).chain(run_files.iter().map(|f| run_stem(&f.display().to_string()))).collect();
    stems.sort();
    if let Some(w) = stems.windows(2).find(|w| w[0] == w[1]) {
        return Err(error(Path::new(&w[0]), None, "this run is in the sweep twice (a run file and a report, or two reports): give one"));
    }
    for (k, file) in run_files.into_iter().enumerate() {
        let opened = hdf5::File::open(file).ok();
        let stored = opened.as_ref().and_then(|f| f.attr("theta").ok()).and_then(|a| a.read_scalar::<f64>().ok());
        let coupled = opened.as_ref().is_some_and(|f| f.link_exists("statistics"));
        let status =
            opened.as_ref().and_then(|f| f.attr("status").ok()?.read_scalar::<hdf5::types::VarLenUnicode>().ok()).map(|s| s.to_string());
        let statistics = opened.as_ref().and_then(|f| f.group("statistics").ok());
        let record_end = statistics.as_ref().and_then(|g| g.dataset("time").ok()?.read_raw::<f64>().ok()?.last().copied());
        let ended_stationary = statistics.as_ref().is_some_and(|g| g.attr("stationary_judged_at").is_ok());
        // A run whose θ is given or stored is reported without its friction if that cannot be
        // found (too short a run); otherwise θ comes from it and its failure is the answer.
        let friction = if coupled { Some(laden_friction(file, block)) } else { None };
        let (theta, friction) = match (thetas.map(|t| t[k]).or(stored), friction) {
            (Some(t), f) => (t, f.and_then(Result::ok)),
            (None, Some(f)) => {
                let f = f?;
                (f.theta_bed, Some(f))
            }
            (None, None) => return Err(error(file, None, "no `theta` attribute in the file: give --theta, one value per file")),
        };
        // (activity fit, flux, skewness of u and w, P(w ≥ 0)/P(w < 0)): a coupled run's from the
        // statistics it recorded as it ran (all samples, as for the others; the activity and flux
        // over the span its θ is taken over), others' from snapshots.
        let (activity, flux, skewness_u, skewness_w, w_up_down_ratio, velocities, uncertainty) = if coupled {
            // Each run's own figures (activity pdf, staircase and f(α), velocity and jump-length
            // pdfs, stationarity) go into a folder named after its file.
            let own = plots.map(|dir| dir.join(file.file_stem().unwrap_or_default()));
            let OnlineReport { activity_fit, flux, all, moving, uncertainty, .. } =
                online(file, own.as_deref(), SeriesFrom::Stationary, block)?;
            let finite = |x: f64| Some(x).filter(|x| x.is_finite());
            let (u, w, ratio) = (finite(all.skewness[0]), finite(all.skewness[2]), finite(all.up_down_ratio));
            (activity_fit, flux, u, w, ratio, Some((all, moving)), uncertainty)
        } else {
            let r = run(file, v_cr, None, None)?;
            let t = r.trajectories;
            (r.activity_fit, r.flux, t.skewness.u, t.skewness.w, t.w_up_down_ratio, None, None)
        };
        runs.push(SweepRow {
            file: file.display().to_string(),
            theta,
            k: activity.as_ref().map(|a| a.gamma.k),
            beta: activity.as_ref().map(|a| a.gamma.beta),
            d0: flux.as_ref().map(|f| f.boxes.d0),
            skewness_u,
            skewness_w,
            w_up_down_ratio,
            friction,
            negative_binomial_r: activity.as_ref().and_then(|a| a.negative_binomial.map(|nb| nb.r)),
            all: velocities.as_ref().map(|v| v.0.clone()),
            moving: velocities.map(|v| v.1),
            uncertainty,
            status,
            record_end,
            ended_stationary,
        });
    }
    runs.sort_by(|a, b| a.theta.total_cmp(&b.theta));
    let report = SweepReport {
        theta_k_equals_1: crossings_of_one(&runs, |r| r.k),
        theta_r_equals_1: crossings_of_one(&runs, |r| r.negative_binomial_r),
        runs,
    };
    if let Some(dir) = plots {
        plot_sweep(&report, dir).map_err(|m| error(dir, None, m))?;
    }
    Ok(report)
}

/// The name a run's own figures go under: its file's stem.
pub(super) fn run_stem(file: &str) -> String {
    Path::new(file).file_stem().unwrap_or_default().to_string_lossy().into_owned()
}

fn copy_folder(from: &Path, to: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(to)?;
    for entry in std::fs::read_dir(from)? {
        let entry = entry?;
        if entry.file_type()?.is_dir() {
            copy_folder(&entry.path(), &to.join(entry.file_name()))?;
        } else {
            std::fs::copy(entry.path(), to.join(entry.file_name()))?;
        }
    }
    Ok(())
}

/// One height of `analyze flow`, in wall units (distance from the nearer wall).
#[derive(Clone, Debug, Serialize)]
pub struct WallRow {
    /// z+ from the nearer wall.
    pub z_plus: f64,
    /// ⟨u⟩+.
    pub u_plus: f64,
    /// Spalding's law at z+.
    pub spalding_u_plus: f64,
    /// rms of u', v' (spanwise) and w' (wall-normal), over u*.
    pub u_rms: f64,
    /// v'_rms/u*.
    pub v_rms: f64,
    /// w'_rms/u*.
    pub w_rms: f64,
    /// −⟨u'w'⟩/u*² (sign taken towards the nearer wall).
    pub shear_stress: f64,
}

#[derive(Clone, Debug, Serialize)]
/// `analyze flow`: the averaged profiles of a flow run in wall units.
pub struct FlowReport {
    /// Profile samples averaged.
    pub samples: f64,
    /// First sample time (s).
    pub from: f64,
    /// Last sample time (s).
    pub to: f64,
    /// u* from the wall stress averaged over the profiles' window (m/s).
    pub friction_velocity: f64,
    /// Re_τ = u* h/ν.
    pub re_tau: f64,
    /// U_b/u*.
    pub bulk_velocity_plus: f64,
    /// One row per cell height.
    pub rows: Vec<WallRow>,
}

/// The averaged profiles of a flow run in wall units against Spalding's law (κ = 0.41,
/// B = 5.0), from `/flow/profiles` and `/flow/series` of a run file.
pub fn flow(path: &Path, plots: Option<&Path>) -> Result<FlowReport, AnalyzeError> {
    use crate::analysis::wall::spalding_u_plus;
    let fail = |e: hdf5::Error| error(path, None, e.to_string());
    let file = hdf5::File::open(path).map_err(fail)?;
    let flow = file.group("flow").map_err(|_| error(path, None, "no /flow group: not a flow run file"))?;
    let attr = |name: &str| flow.attr(name).and_then(|a| a.read_scalar::<f64>()).map_err(fail);
    let (height, nu) = (attr("height")?, attr("viscosity")?);
    let top: hdf5::types::VarLenUnicode = flow.attr("top").and_then(|a| a.read_scalar()).map_err(fail)?;
    let closed = top.as_str() == "no-slip";
    let profiles = flow.group("profiles").map_err(fail)?;
    let read =
        |g: &hdf5::Group, name: &str| -> Result<Vec<f64>, AnalyzeError> { g.dataset(name).and_then(|d| d.read_raw::<f64>()).map_err(fail) };
    let profile_attr = |name: &str| profiles.attr(name).and_then(|a| a.read_scalar::<f64>()).map_err(fail);
    let (samples, from, to) = (profile_attr("samples")?, profile_attr("from")?, profile_attr("to")?);
    if samples < 1.0 {
        return Err(error(path, None, "the run averaged no profiles (statistics_from after its end?)"));
    }
    let [time, shear, bulk] = series_columns(&file, path, "flow/series", ["time", "wall_shear", "bulk_velocity"])?;
    let window: Vec<usize> = (0..time.len()).filter(|&k| time[k] >= from && time[k] <= to).collect();
    if window.is_empty() {
        return Err(error(path, None, format!("no series rows within the profiles' window {from}..{to} s")));
    }
    let mean = |v: &[f64]| window.iter().map(|&k| v[k]).sum::<f64>() / window.len() as f64;
    let u_star = mean(&shear).max(0.0).sqrt();
    let delta = if closed { 0.5 * height } else { height };
    let z = read(&profiles, "z")?;
    let columns: Vec<Vec<f64>> =
        ["u_mean", "u_rms", "v_rms", "w_rms", "uw"].iter().map(|n| read(&profiles, n)).collect::<Result<_, _>>()?;
    let n = z.len();
    let half = if closed { n / 2 } else { n };
    let rows = (0..half)
        .map(|c| {
            // A closed channel's two halves are averaged (u'w' changes sign with the wall).
            let (m, sign) = if closed { (n - 1 - c, -1.0) } else { (c, 1.0) };
            let avg = |k: usize, s: f64| 0.5 * (columns[k][c] + s * columns[k][m]);
            let rms = |k: usize| (0.5 * (columns[k][c].powi(2) + columns[k][m].powi(2))).sqrt() / u_star;
            let z_plus = z[c] * u_star / nu;
            WallRow {
                z_plus,
                u_plus: avg(0, 1.0) / u_star,
                spalding_u_plus: spalding_u_plus(z_plus, 0.41, 5.0),
                u_rms: rms(1),
                v_rms: rms(2),
                w_rms: rms(3),
                shear_stress: -avg(4, sign) / (u_star * u_star),
            }
        })
        .collect();
    let report = FlowReport {
        samples,
        from,
        to,
        friction_velocity: u_star,
        re_tau: u_star * delta / nu,
        bulk_velocity_plus: mean(&bulk) / u_star,
        rows,
    };
    if let Some(dir) = plots {
        plot_flow(&report, dir).map_err(|e| error(dir, None, e))?;
    }
    Ok(report)
}

/// The flow report as text.
pub fn flow_text(r: &FlowReport) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "profiles averaged over {} samples, t = {:.4} … {:.4} s", r.samples, r.from, r.to);
    let _ = writeln!(s, "u* = {:.5e} m/s, Re_τ = {:.1}, U_b+ = {:.3}", r.friction_velocity, r.re_tau, r.bulk_velocity_plus);
    let _ = writeln!(s, "{:>9} {:>8} {:>9} {:>7} {:>7} {:>7} {:>7} {:>8}", "z+", "U+", "Spalding", "diff", "u'+", "v'+", "w'+", "-u'w'+");
    for w in &r.rows {
        let _ = writeln!(
            s,
            "{:9.2} {:8.3} {:9.3} {:+6.1}% {:7.3} {:7.3} {:7.3} {:8.3}",
            w.z_plus,
            w.u_plus,
            w.spalding_u_plus,
            100.0 * (w.u_plus / w.spalding_u_plus - 1.0),
            w.u_rms,
            w.v_rms,
            w.w_rms,
            w.shear_stress
        );
    }
    s
}

/// One population's velocity statistics from a run's online record.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct OnlinePopulation {
    /// Samples.
    pub samples: f64,
    /// Mean and population skewness of u, v, w.
    #[serde(deserialize_with = "nulls_as_nan")]
    pub mean: [f64; 3],
    /// Skewness of u, v, w.
    #[serde(deserialize_with = "nulls_as_nan")]
    pub skewness: [f64; 3],
    /// #{w ≥ 0}/#{w < 0} (infinite when no w < 0; a report read back has NaN for it).
    #[serde(deserialize_with = "null_as_nan")]
    pub up_down_ratio: f64,
}

/// `analyze online`: the transport statistics a coupled run recorded as it ran.
#[derive(Serialize)]
pub struct OnlineReport {
    /// v_cr (m/s).
    pub critical_velocity: f64,
    /// Flow steps sampled.
    pub output_steps: usize,
    /// Mean moving grains.
    pub mean_activity: f64,
    /// The activity fits.
    pub activity_fit: Option<ActivityReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    /// Why there are none.
    pub activity_fit_reason: Option<String>,
    /// Downstream crossings of the control plane.
    pub crossings: u64,
    /// The flux statistics of the crossings.
    pub flux: Option<FluxReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    /// Why there are none.
    pub flux_reason: Option<String>,
    /// All samples.
    pub all: OnlinePopulation,
    /// Moving samples (|v| ≥ v_cr).
    pub moving: OnlinePopulation,
    /// The 95 % block-bootstrap intervals of the span's statistics (none for a span of fewer
    /// than two blocks).
    pub uncertainty: Option<SpanUncertainty>,
    /// Where `all` and `moving` come from: "every flow step" (the record's online statistics,
    /// when the span is the whole record), or the snapshots in the span.
    pub velocity_source: String,
    /// Complete jumps and their mean λ (diameters); censored episodes by reason.
    pub jumps: usize,
    /// Mean complete jump length (d).
    pub mean_jump_length: Option<f64>,
    /// Episodes under way at the start.
    pub censored_left: usize,
    /// Episodes under way at the end.
    pub censored_right: usize,
    /// Episodes of one sample.
    pub single_sample: usize,
    /// Whether, and from when, the activity and the crossings are stationary (issue 14's rule,
    /// `analysis::stationarity`), over the whole record.
    pub stationarity: Stationarity,
    /// The rule's verdict on the record cut every `VERDICT_EVERY` seconds, to its end.
    pub stationarity_history: Vec<Verdict>,
    /// The time (s) from which the series statistics above (activity, its fit, crossings, flux)
    /// are taken; the velocity statistics and the jumps cover the whole record.
    pub series_from: f64,
    /// How long each of the rule's windows must be (s) for the span's activity, at its spread
    /// and correlation, to pass the rule's band by chance 95 % of the time
    /// (`analysis::stationarity::window_needed`); none when nothing moves.
    pub window_needed: Option<f64>,
}

/// The activity fits of a series, or why there are none.
pub(super) fn fit_activity(activity: &[f64]) -> (Option<ActivityReport>, Option<String>) {
    match activity_of(activity) {
        Ok(r) => (Some(r), None),
        Err(why) => (None, Some(why)),
    }
}

/// The flux statistics of a crossing series with the default scales and q grid, or why there
/// are none; `unit` names its entries in the message.
pub(super) fn flux_with_defaults(crossings: &[f64], unit: &str) -> (Option<FluxReport>, Option<String>) {
    if crossings.len() < 32 {
        return (None, Some(format!("{} {unit}: at least 32 are needed for the scales", crossings.len())));
    }
    let options = FluxOptions { scales: None, q_min: -5.0, q_max: 5.0, q_step: 0.25, partition: Partition::Box };
    match flux_of(crossings, &options) {
        Ok(r) => (Some(r), None),
        Err(why) => (None, Some(why)),
    }
}

/// A coupled run's `/statistics` group and its series, one value per flow step: time,
/// activity and the control plane's crossings.
type RecordedSeries = (hdf5::Group, Vec<f64>, Vec<f64>, Vec<f64>);
fn recorded_series(file: &hdf5::File, path: &Path) -> Result<RecordedSeries, AnalyzeError> {
    let fail = |e: hdf5::Error| error(path, None, e.to_string());
    let stats = file.group("statistics").map_err(|_| error(path, None, "no /statistics: not a coupled run file"))?;
    let time: Vec<f64> = stats.dataset("time").and_then(|d| d.read_raw()).map_err(fail)?;
    let counts = |d: hdf5::Result<hdf5::Dataset>| -> Result<Vec<f64>, AnalyzeError> {
        Ok(d.and_then(|d| d.read_raw::<u64>()).map_err(fail)?.into_iter().map(|c| c as f64).collect())
    };
    let activity = counts(stats.dataset("activity"))?;
    let crossings = counts(file.dataset("flow/control_plane/crossings"))?;
    same_rows(
        path,
        [("statistics/time", time.len()), ("statistics/activity", activity.len()), ("flow/control_plane/crossings", crossings.len())],
    )?;
    Ok((stats, time, activity, crossings))
}

/// The flow's series as the stationarity rule reads it (`flow/series`: time, U and G), if the
/// file has one.
fn recorded_flow(file: &hdf5::File, path: &Path) -> Result<Option<[Vec<f64>; 3]>, AnalyzeError> {
    if !file.group("flow").is_ok_and(|g| g.link_exists("series")) {
        return Ok(None);
    }
    series_columns(file, path, "flow/series", ["time", "bulk_velocity", "pressure_gradient"]).map(Some)
}

/// `recorded_flow`'s columns as the rule's `FlowSeries`.
fn flow_series(columns: &Option<[Vec<f64>; 3]>) -> Option<FlowSeries<'_>> {
    columns.as_ref().map(|[time, bulk_velocity, pressure_gradient]| FlowSeries { time, bulk_velocity, pressure_gradient })
}

/// Columns of one series group, row for row: an error, not a panic, where a file holds them
/// with different lengths.
fn series_columns<const N: usize>(file: &hdf5::File, path: &Path, group: &str, names: [&str; N]) -> Result<[Vec<f64>; N], AnalyzeError> {
    let fail = |e: hdf5::Error| error(path, None, e.to_string());
    let g = file.group(group).map_err(fail)?;
    let columns: [Vec<f64>; N] = names
        .iter()
        .map(|n| g.dataset(n).and_then(|d| d.read_raw::<f64>()).map_err(fail))
        .collect::<Result<Vec<_>, _>>()?
        .try_into()
        .expect("N columns");
    let named: Vec<String> = names.iter().map(|n| format!("{group}/{n}")).collect();
    same_rows(path, std::array::from_fn::<_, N, _>(|k| (named[k].as_str(), columns[k].len())))?;
    Ok(columns)
}

/// Series (name, rows) that must hold a row each per record: an error naming the first that
/// differs from the first series.
fn same_rows<const N: usize>(path: &Path, series: [(&str, usize); N]) -> Result<(), AnalyzeError> {
    let (first, rows) = series[0];
    match series.iter().find(|s| s.1 != rows) {
        Some(&(name, other)) => Err(error(
            path,
            None,
            format!("{name} has {other} rows but {first} has {rows}: the series disagree, so the file was cut short or written by a failing run"),
        )),
        None => Ok(()),
    }
}

/// Where a coupled run's statistics begin, whether the stationarity rule holds from there
/// (`SeriesFrom::Stationary`: the end of the transient, else the second half), and the blocks
/// of its bootstrap (of `block` seconds, or the rule's).
pub fn statistics_span(path: &Path, block: Option<f64>) -> Result<(f64, bool, Option<BlockPlan>), AnalyzeError> {
    let file = hdf5::File::open(path).map_err(|e| error(path, None, e.to_string()))?;
    let (_, time, activity, crossings) = recorded_series(&file, path)?;
    let flow = recorded_flow(&file, path)?;
    let found = stationarity(&time, &activity, &crossings, flow_series(&flow).as_ref(), &StationarityRule::default());
    let from = found.statistics_from(&time);
    Ok((from, found.stationary_from.is_some(), BlockPlan::new(&time, &activity, from, block)))
}

fn first_time(time: &[f64]) -> f64 {
    time.first().copied().unwrap_or(0.0)
}

/// A velocity pdf normalised to unit area over its range.
fn normalised(edges: Vec<f64>, counts: Vec<u64>) -> Histogram {
    let total = counts.iter().sum::<u64>().max(1) as f64;
    let density = counts.iter().zip(edges.windows(2)).map(|(&c, e)| c as f64 / (total * (e[1] - e[0]))).collect();
    Histogram { edges, counts, density }
}

/// One population of the online statistics as the run recorded them (every flow step).
fn recorded_population(stats: &hdf5::Group, name: &str, path: &Path) -> Result<(OnlinePopulation, [Histogram; 3]), AnalyzeError> {
    let fail = |e: hdf5::Error| error(path, None, e.to_string());
    let g = stats.group(name).map_err(fail)?;
    let component = |c: &str| -> Result<(f64, f64, f64, Histogram), AnalyzeError> {
        let h = g.group(c).map_err(fail)?;
        let attr = |a: &str| h.attr(a).and_then(|a| a.read_scalar::<f64>()).map_err(fail);
        let edges: Vec<f64> = h.dataset("edges").and_then(|d| d.read_raw()).map_err(fail)?;
        let counts: Vec<u64> = h.dataset("counts").and_then(|d| d.read_raw()).map_err(fail)?;
        Ok((attr("samples")?, attr("mean")?, attr("skewness")?, normalised(edges, counts)))
    };
    let (u, v, w) = (component("u")?, component("v")?, component("w")?);
    let counts: Vec<u64> = g.dataset("w_up_down").and_then(|d| d.read_raw()).map_err(fail)?;
    let population = OnlinePopulation {
        samples: u.0,
        mean: [u.1, v.1, w.1],
        skewness: [u.2, v.2, w.2],
        up_down_ratio: if counts[1] == 0 { f64::INFINITY } else { counts[0] as f64 / counts[1] as f64 },
    };
    Ok((population, [u.3, v.3, w.3]))
}

/// A population counted here, with its pdfs.
fn counted_population(p: &crate::analysis::online::Population) -> (OnlinePopulation, [Histogram; 3]) {
    let population = OnlinePopulation {
        samples: p.moments[0].count as f64,
        mean: p.moments.map(|m| m.mean()),
        skewness: p.moments.map(|m| m.skewness()),
        up_down_ratio: if p.w_down == 0 { f64::INFINITY } else { p.w_up as f64 / p.w_down as f64 },
    };
    (population, p.histograms.clone().map(|h| normalised(h.edges(), h.counts)))
}

/// The velocities of the snapshots from `from` on, the closing one left out (it repeats the
/// last state): all and moving samples (|v| ≥ v_cr, as the run counts them), the snapshots
/// read, and the sums of each block of `plan` for its intervals.
struct SnapshotVelocities {
    all: crate::analysis::online::Population,
    moving: crate::analysis::online::Population,
    used: usize,
    per_block: (Vec<VelocitySums>, Vec<VelocitySums>),
}

fn snapshot_velocities(
    file: &hdf5::File,
    path: &Path,
    from: f64,
    critical_velocity: f64,
    plan: Option<&BlockPlan>,
) -> Result<SnapshotVelocities, AnalyzeError> {
    let fail = |e: hdf5::Error| error(path, None, e.to_string());
    let blocks = plan.map_or(0, |p| p.blocks);
    let mut found = SnapshotVelocities {
        all: Default::default(),
        moving: Default::default(),
        used: 0,
        per_block: (vec![VelocitySums::default(); blocks], vec![VelocitySums::default(); blocks]),
    };
    let Ok(snapshots) = file.group("snapshots") else { return Ok(found) };
    for name in snapshots.member_names().map_err(fail)? {
        let g = snapshots.group(&name).map_err(fail)?;
        let time: f64 = g.attr("time").and_then(|a| a.read_scalar()).map_err(fail)?;
        if time < from || g.attr("closing").is_ok() {
            continue;
        }
        let block = plan.and_then(|p| p.block_of(time));
        let velocity: Vec<f64> = g.dataset("velocity").and_then(|d| d.read_raw()).map_err(fail)?;
        for v in velocity.chunks_exact(3) {
            let v = [v[0], v[1], v[2]];
            let moving = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() >= critical_velocity;
            found.all.add(v);
            if moving {
                found.moving.add(v);
            }
            if let Some(b) = block {
                found.per_block.0[b].add(v);
                if moving {
                    found.per_block.1[b].add(v);
                }
            }
        }
        found.used += 1;
    }
    Ok(found)
}

/// How often (s of record) `analyze online` judges the record cut short.
pub const VERDICT_EVERY: f64 = 1.0;

/// Read `/statistics` and `/flow/control_plane` of a coupled run file.
/// `block`: the bootstrap's block length (s), if not the rule's (`analysis::bootstrap`).
pub fn online(path: &Path, plots: Option<&Path>, from: SeriesFrom, block: Option<f64>) -> Result<OnlineReport, AnalyzeError> {
    let fail = |e: hdf5::Error| error(path, None, e.to_string());
    let file = hdf5::File::open(path).map_err(fail)?;
    let (stats, time, activity, crossings) = recorded_series(&file, path)?;
    let critical_velocity: f64 = stats.attr("critical_velocity").and_then(|a| a.read_scalar()).map_err(fail)?;
    let flow = recorded_flow(&file, path)?;
    let flow = flow_series(&flow);
    let stationarity = stationarity(&time, &activity, &crossings, flow.as_ref(), &StationarityRule::default());
    let history = verdicts(&time, &activity, &crossings, flow.as_ref(), &StationarityRule::default(), VERDICT_EVERY);
    let series_from = match from {
        SeriesFrom::Start => first_time(&time),
        SeriesFrom::Time(t) => t,
        SeriesFrom::Stationary => stationarity.statistics_from(&time),
    };
    // The jumps that start in the span (a jump under way at its start is left out, as one
    // under way at the record's start is censored).
    let jumps = stats.group("jumps").map_err(fail)?;
    let read_jumps = |name: &str| jumps.dataset(name).and_then(|d| d.read_raw::<f64>()).map_err(fail);
    let (lambda, t_start) = (read_jumps("lambda_d")?, read_jumps("t_start")?);
    let censored: Vec<u64> = jumps.dataset("censored").and_then(|d| d.read_raw()).map_err(fail)?;
    let in_span = |k: &usize| t_start[*k] >= series_from;
    let complete_jumps: Vec<(f64, f64)> =
        (0..lambda.len()).filter(in_span).filter(|&k| censored[k] == 0).map(|k| (t_start[k], lambda[k])).collect();
    let count = |c: u64| (0..lambda.len()).filter(in_span).filter(|&k| censored[k] == c).count();
    let plan = BlockPlan::new(&time, &activity, series_from, block);
    // The velocity statistics: the ones recorded at every flow step cover the whole record, so
    // a later span takes them from the snapshots in it, if it has any.
    let snapshots = snapshot_velocities(&file, path, series_from, critical_velocity, plan.as_ref())?;
    let (all, moving, velocity_source) = if first_time(&time) < series_from && snapshots.used > 0 {
        let source = format!("{} snapshots from t = {series_from} s", snapshots.used);
        (counted_population(&snapshots.all), counted_population(&snapshots.moving), source)
    } else {
        let (all, moving) = (recorded_population(&stats, "all", path)?, recorded_population(&stats, "moving", path)?);
        let whole = if first_time(&time) >= series_from { "" } else { ", the whole record: no snapshot in the span" };
        (all, moving, format!("every flow step{whole}"))
    };
    // The series statistics over the chosen span; the plots show the whole run.
    let first = time.partition_point(|&t| t < series_from);
    let (activity_all, crossings_all) = (&activity, &crossings);
    let (activity, crossings) = (&activity[first..], &crossings[first..]);
    let span_time = &time[first..];
    let dt = (span_time.last().unwrap_or(&0.0) - span_time.first().unwrap_or(&0.0)) / (span_time.len().max(2) - 1) as f64;
    let window_needed = window_needed(activity, dt, &StationarityRule::default());
    let ((activity_fit, activity_fit_reason), (flux, flux_reason)) = (fit_activity(activity), flux_with_defaults(crossings, "flow steps"));
    let uncertainty = plan.map(|plan| {
        let per_block = snapshots.used > 0;
        let series = SpanSeries {
            time: &time,
            activity: activity_all,
            crossings: crossings_all,
            velocities: per_block.then_some(snapshots.per_block),
            jumps: &complete_jumps,
        };
        span_uncertainty(&plan, &series)
    });
    if let Some(dir) = plots {
        plot_stationarity(&stationarity, &history, &time, activity_all, crossings_all, &dir.join("stationarity"))
            .map_err(|m| error(dir, None, m))?;
        if let Some(a) = &activity_fit {
            plot_activity(a, &dir.join("activity")).map_err(|m| error(dir, None, m))?;
        }
        if let Some(f) = &flux {
            plot_flux(f, crossings, &dir.join("flux")).map_err(|m| error(dir, None, m))?;
        }
        let lambdas: Vec<f64> = complete_jumps.iter().map(|j| j.1).collect();
        plot_jump_lengths(&lambdas, &dir.join("jump_lengths")).map_err(|m| error(dir, None, m))?;
        let (a, m) = (&all.1, &moving.1);
        let panels = velocity_pdf_panels([&a[0], &a[1], &a[2]], [&m[0], &m[1], &m[2]], critical_velocity);
        std::fs::create_dir_all(dir).map_err(|e| error(dir, None, e.to_string()))?;
        render(&panels, &dir.join("velocity_pdfs")).map_err(|m| error(dir, None, m))?;
    }
    Ok(OnlineReport {
        critical_velocity,
        output_steps: activity.len(),
        mean_activity: activity.iter().sum::<f64>() / activity.len().max(1) as f64,
        activity_fit,
        activity_fit_reason,
        crossings: crossings.iter().sum::<f64>() as u64,
        flux,
        flux_reason,
        all: all.0,
        moving: moving.0,
        velocity_source,
        jumps: complete_jumps.len(),
        mean_jump_length: (!complete_jumps.is_empty())
            .then(|| complete_jumps.iter().map(|j| j.1).sum::<f64>() / complete_jumps.len() as f64),
        censored_left: count(1),
        censored_right: count(2),
        single_sample: count(3),
        stationarity,
        stationarity_history: history,
        series_from,
        uncertainty,
        window_needed,
    })
}

/// Where the series statistics of `online` (activity, its fit, the crossings and their flux
/// statistics) begin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SeriesFrom {
    /// The first recorded flow step.
    Start,
    /// A time (s).
    Time(f64),
    /// Where the stationarity rule says the transient ends (the second half when it never
    /// does): the span `analyze sweep` and `/achieved` take every statistic over.
    Stationary,
}

/// The online report as text.
pub fn online_text(r: &OnlineReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} flow steps from t = {} s, v_cr = {} m/s; mean activity {:.3}; {} crossings of the control plane",
        r.output_steps, r.series_from, r.critical_velocity, r.mean_activity, r.crossings
    );
    match (&r.activity_fit, &r.activity_fit_reason) {
        (Some(a), _) => {
            let _ = writeln!(s, "activity: Gamma k = {:.4} ± {:.4}, β = {:.4}", a.gamma.k, a.gamma.k_stderr, a.gamma.beta);
        }
        (None, Some(why)) => {
            let _ = writeln!(s, "activity: no fit ({why})");
        }
        _ => {}
    }
    match (&r.flux, &r.flux_reason) {
        (Some(f), _) => {
            let _ = writeln!(s, "flux: D0 = {:.4}", f.boxes.d0);
        }
        (None, Some(why)) => {
            let _ = writeln!(s, "flux: none ({why})");
        }
        _ => {}
    }
    let _ = writeln!(s, "velocities (from {}):", r.velocity_source);
    for (name, p) in [("all", &r.all), ("moving", &r.moving)] {
        let _ = writeln!(
            s,
            "{name:>6}: {:.0} samples; mean u, v, w = {:.4e}, {:.4e}, {:.4e} m/s; skewness {:.3}, {:.3}, {:.3}; P(w≥0)/P(w<0) = {:.3}",
            p.samples, p.mean[0], p.mean[1], p.mean[2], p.skewness[0], p.skewness[1], p.skewness[2], p.up_down_ratio
        );
    }
    let _ = writeln!(
        s,
        "jumps: {} complete{}; censored: {} left, {} right, {} single-sample",
        r.jumps,
        r.mean_jump_length.map(|l| format!(", mean λ = {l:.2} d")).unwrap_or_default(),
        r.censored_left,
        r.censored_right,
        r.single_sample
    );
    if let Some(u) = &r.uncertainty {
        s += &uncertainty_text(u);
    }
    s + &stationarity_text(&r.stationarity) + &window_text(r) + &history_text(&r.stationarity_history)
}

/// The window length the span's activity needs to pass the rule's band by chance alone.
fn window_text(r: &OnlineReport) -> String {
    let Some(t) = r.window_needed else { return String::new() };
    let rule = &r.stationarity.rule;
    let t = t.max(rule.min_window);
    format!(
        "  at the spread and correlation of the activity from t = {} s, a window mean falls inside ±{:.0} % by chance 95 % of the time only over {t:.1} s or more: a record of {:.0} s\n",
        r.series_from,
        100.0 * rule.tolerance,
        rule.windows as f64 * t
    )
}

/// How the verdict went as the record grew.
fn history_text(history: &[Verdict]) -> String {
    if history.is_empty() {
        return String::new();
    }
    let holds = history.iter().filter(|v| v.stationary_from.is_some()).count();
    // The last end from which the verdict has held at every end since.
    let steady = history.iter().rev().take_while(|v| v.stationary_from.is_some()).last().map(|v| v.end);
    format!(
        "judged every {VERDICT_EVERY} s of record from {:.1} s to {:.1} s: stationary at {holds} of {} ends{}\n",
        history[0].end,
        history[history.len() - 1].end,
        history.len(),
        steady.map(|t| format!(", and at every end since {t:.1} s")).unwrap_or_default()
    )
}

/// The block-bootstrap intervals, one statistic a line.
fn uncertainty_text(u: &SpanUncertainty) -> String {
    let b = &u.blocks;
    let mut s = format!(
        "95 % block-bootstrap intervals ({} blocks of {:.3} s from t = {} s, {} resamples; activity autocorrelation time {:.3} s{}):\n",
        b.blocks,
        b.length,
        b.start,
        b.resamples,
        b.autocorrelation_time,
        if b.short_blocks {
            format!("; the span is too short for blocks of {BLOCK_TAUS} of them, so the intervals are too narrow")
        } else {
            String::new()
        }
    );
    let line = |s: &mut String, name: &str, i: &Option<Interval>| {
        let _ = match i {
            Some(i) => writeln!(s, "  {name}: {:.4} [{:.4}, {:.4}]", i.estimate, i.low, i.high),
            None => writeln!(s, "  {name}: none"),
        };
    };
    for (name, i) in [
        ("mean activity", &u.mean_activity),
        ("Gamma k", &u.gamma_k),
        ("Gamma β", &u.gamma_beta),
        ("negative-binomial r", &u.negative_binomial_r),
        ("crossings per second", &u.crossing_rate),
        ("D0", &u.d0),
        ("mean jump length (d)", &u.mean_jump_length),
    ] {
        line(&mut s, name, i);
    }
    for (population, v) in [("all", &u.all), ("moving", &u.moving)] {
        if let Some(v) = v {
            for (k, c) in ["u", "v", "w"].iter().enumerate() {
                line(&mut s, &format!("{population} skewness of {c}"), &v.skewness[k]);
            }
            line(&mut s, &format!("{population} P(w≥0)/P(w<0)"), &v.up_down_ratio);
        }
    }
    s
}

/// The stationarity rule's verdict, its span and windows, as text.
fn stationarity_text(found: &Stationarity) -> String {
    let rule = &found.rule;
    let mut s = format!(
        "stationarity ({} windows of ≥ {} s, mean activity within ±{:.0} %, no monotone trend, crossings within 2√E, the column's momentum changing by at most {:.0} % of its drive): ",
        rule.windows,
        rule.min_window,
        100.0 * rule.tolerance,
        100.0 * rule.flow_tolerance
    );
    let Some(span) = &found.span else {
        return s + "the run is too short to test\n";
    };
    match found.stationary_from {
        Some(t0) => {
            let _ = writeln!(
                s,
                "stationary from t = {t0} s, over [{t0}, {:.3}] s (`--from stationary` takes the series statistics from there)",
                span.windows.last().map_or(t0, |w| w.end)
            );
        }
        None => {
            let _ = writeln!(s, "not stationary; the span that comes closest:");
        }
    }
    let _ = writeln!(
        s,
        "  mean activity {:.3}, largest departure {:.0} %{}, largest crossing departure {:.2} √E{}",
        span.mean_activity,
        100.0 * span.largest_departure,
        if span.monotone { ", monotone" } else { "" },
        span.largest_crossing_departure,
        span.momentum_share
            .map(|m| format!(", the column's momentum changing by {:.1} % of its drive (|ΔU/T| / ⟨G⟩)", 100.0 * m))
            .unwrap_or_default()
    );
    for w in &span.windows {
        let _ = writeln!(s, "  [{:8.3}, {:8.3}] s: mean activity {:8.3}, {} crossings", w.start, w.end, w.mean_activity, w.crossings);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::{crossings_of_one, SweepRow};

    fn row(theta: f64, k: Option<f64>, r: Option<f64>) -> SweepRow {
        let row = serde_json::json!({ "file": "runs/a.h5", "theta": theta, "k": k, "negative_binomial_r": r, "ended_stationary": false });
        serde_json::from_value(row).expect("a sweep row")
    }

    /// Each shape is taken from its own fit: here r crosses 1 between θ = 0.06 and 0.08 (at
    /// 0.06 + 0.02 · 0.5/2.5 = 0.064) while k stays above it, and a run with no r is passed over.
    #[test]
    fn each_shape_crosses_1_where_its_own_fit_does() {
        let runs =
            [row(0.04, Some(2.5), Some(0.2)), row(0.05, Some(2.0), None), row(0.06, Some(1.5), Some(0.5)), row(0.08, Some(2.2), Some(3.0))];
        assert!(crossings_of_one(&runs, |r| r.k).is_empty());
        let r = crossings_of_one(&runs, |r| r.negative_binomial_r);
        assert_eq!(r.len(), 1, "{r:?}");
        assert!((r[0] - 0.064).abs() < 1e-12, "{r:?}");
    }
}
