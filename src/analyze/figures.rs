//! The figures of `bedload analyze` (PNG and SVG through `plots`) and the report.md beside them.

use super::reports::*;
use super::run_reports::*;
use super::uncertainty::{SpanUncertainty, VelocityIntervals};
use super::{shown, shown_list, shown_thetas};
use crate::analysis::bootstrap::Interval;
use crate::analysis::special::ln_gamma;
use crate::analysis::stats::Histogram;
use crate::plots::{render, Chart, Curve, Style};
use std::fmt::Write as _;
use std::path::Path;

pub(super) fn prepare(dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create the plots folder: {e}"))
}

pub(super) fn write_report(dir: &Path, text: &str) -> Result<(), String> {
    std::fs::write(dir.join("report.md"), text).map_err(|e| format!("cannot write report.md: {e}"))
}

/// Bin centres and densities of a histogram, as step points (left edges plus the last edge).
pub(super) fn steps(h: &Histogram) -> Vec<(f64, f64)> {
    let mut p: Vec<(f64, f64)> = h.edges.iter().zip(&h.density).map(|(&e, &d)| (e, d)).collect();
    if let (Some(&last), Some(&d)) = (h.edges.last(), h.density.last()) {
        p.push((last, d));
    }
    p
}

pub(super) fn centres(h: &Histogram) -> Vec<(f64, f64)> {
    h.edges.windows(2).zip(&h.density).map(|(e, &d)| (0.5 * (e[0] + e[1]), d)).collect()
}

/// The staircase with a zoom, N(r) with its fit, ζ(q), f(α); and report.md.
pub fn plot_flux(report: &FluxReport, s: &[f64], dir: &Path) -> Result<(), String> {
    prepare(dir)?;
    let (b, r) = (&report.boxes, &report.spectrum);
    let mut staircase = Vec::with_capacity(s.len() + 1);
    let mut total = 0.0;
    staircase.push((0.0, 0.0));
    for (n, &x) in s.iter().enumerate() {
        total += x;
        staircase.push(((n + 1) as f64, total));
    }
    let zoom = (s.len() / 20).max(16).min(s.len());
    let stair = |title: &str, pts: Vec<(f64, f64)>| Chart {
        title: title.into(),
        x_label: "step n".into(),
        y_label: "S(n), grains".into(),
        curves: vec![Curve::new("", pts, Style::Line)],
        ..Default::default()
    };
    render(
        &[stair("Devil's staircase S(n)", staircase.clone()), stair(&format!("first {zoom} steps"), staircase[..=zoom].to_vec())],
        &dir.join("staircase"),
    )?;
    let x: Vec<f64> = b.scales.iter().map(|&v| (v as f64).ln()).collect();
    let y: Vec<f64> = b.cover_counts.iter().map(|v| v.ln()).collect();
    let (slope, intercept, _) = crate::analysis::stats::least_squares(&x, &y);
    let fit: Vec<(f64, f64)> = b.scales.iter().map(|&v| (v as f64, (intercept + slope * (v as f64).ln()).exp())).collect();
    render(
        &[Chart {
            title: "Box counting of the no-transport plateaus".into(),
            x_label: "scale r (steps)".into(),
            y_label: "N(r)".into(),
            log_x: true,
            log_y: true,
            curves: vec![
                Curve::new("N(r)", b.scales.iter().zip(&b.cover_counts).map(|(&a, &n)| (a as f64, n)).collect(), Style::Points),
                Curve::new(format!("fit, D0 = {:.3}", b.d0), fit, Style::Line),
            ],
            ..Default::default()
        }],
        &dir.join("box_counting"),
    )?;
    render(
        &[Chart {
            title: format!("Moment exponents ({} partition)", r.partition),
            x_label: "q".into(),
            y_label: "ζ(q)".into(),
            curves: vec![
                Curve::new("ζ(q)", r.q.iter().cloned().zip(r.zeta.iter().cloned()).collect(), Style::Line),
                Curve::new("q − 1 (monofractal, D0 = 1)", r.q.iter().map(|&q| (q, q - 1.0)).collect(), Style::Line),
            ],
            ..Default::default()
        }],
        &dir.join("zeta"),
    )?;
    let mut spectra = vec![Curve::new("Legendre", r.alpha.iter().cloned().zip(r.f.iter().cloned()).collect(), Style::Line)];
    if !r.alpha_cj.is_empty() {
        spectra.push(Curve::new("Chhabra-Jensen", r.alpha_cj.iter().cloned().zip(r.f_cj.iter().cloned()).collect(), Style::Points));
    }
    render(
        &[Chart {
            title: "Multifractal spectrum".into(),
            x_label: "Hölder exponent α".into(),
            y_label: "f(α)".into(),
            curves: spectra,
            ..Default::default()
        }],
        &dir.join("spectrum"),
    )?;
    let mut md = format!("# Flux analysis\n\n{} steps, {} crossings; partition: {}.\n\n", report.steps, report.total_flux, r.partition);
    let _ = writeln!(
        md,
        "![staircase](staircase.png)\n\n![box counting](box_counting.png)\n\n**D0 = {:.4}** (R² = {:.4}) over scales {}.\n",
        b.d0,
        b.r2,
        shown_list(&b.scales)
    );
    let _ = writeln!(md, "| r | N(r) | local slope |\n|---|---|---|");
    for (k, (&sc, &n)) in b.scales.iter().zip(&b.cover_counts).enumerate() {
        let _ = writeln!(md, "| {sc} | {n:.2} | {} |", if k > 0 { format!("{:.4}", b.local_slopes[k - 1]) } else { "".into() });
    }
    let _ = writeln!(
        md,
        "\n![zeta](zeta.png) ![spectrum](spectrum.png)\n\n| q | ζ(q) | R² | α | f(α) | α (CJ) | f (CJ) |\n|---|---|---|---|---|---|---|"
    );
    for k in 0..r.q.len() {
        let cj = |v: &Vec<f64>| v.get(k).map(|x| format!("{x:.4}")).unwrap_or_default();
        let _ = writeln!(
            md,
            "| {:.2}{} | {:.4} | {:.4} | {:.4} | {:.4} | {} | {} |",
            r.q[k],
            if r.q[k] < 0.0 { " (low confidence)" } else { "" },
            r.zeta[k],
            r.zeta_r2[k],
            r.alpha[k],
            r.f[k],
            cj(&r.alpha_cj),
            cj(&r.f_cj)
        );
    }
    for w in &report.warnings {
        let _ = writeln!(md, "\nWarning: {w}");
    }
    write_report(dir, &md)
}

/// The activity pdf with the Gamma fit over it; and report.md.
pub fn plot_activity(r: &ActivityReport, dir: &Path) -> Result<(), String> {
    prepare(dir)?;
    let g = &r.gamma;
    let lo = r.histogram.edges.first().cloned().unwrap_or(0.0).max(1e-9);
    let hi = r.histogram.edges.last().cloned().unwrap_or(1.0);
    // The Gamma density describes the positive samples: scale it by their fraction.
    let pdf: Vec<(f64, f64)> = (0..200)
        .map(|k| lo + (hi - lo) * k as f64 / 199.0)
        .filter(|&x| x > 0.0)
        .map(|x| (x, (1.0 - g.zero_fraction) * ((g.k - 1.0) * x.ln() - x / g.beta - g.k * g.beta.ln() - ln_gamma(g.k)).exp()))
        .collect();
    let mut curves = vec![
        Curve::new("data", steps(&r.histogram), Style::Steps),
        Curve::new(format!("Gamma k = {:.3}, β = {:.3}", g.k, g.beta), pdf, Style::Line),
    ];
    if let Some(nb) = &r.negative_binomial {
        // P(A) = Γ(A + r)/(Γ(r) A!) p^r (1 − p)^A at whole A (at most 400 of them).
        let stride = ((hi / 400.0).ceil() as usize).max(1);
        let pmf = (0..=hi.ceil() as usize)
            .step_by(stride)
            .map(|a| a as f64)
            .map(|a| (a, (ln_gamma(a + nb.r) - ln_gamma(nb.r) - ln_gamma(a + 1.0) + nb.r * nb.p.ln() + a * (1.0 - nb.p).ln()).exp()))
            .collect();
        curves.push(Curve::new(format!("negative binomial r = {:.3}, p = {:.3}", nb.r, nb.p), pmf, Style::Points));
    }
    // A log axis shows the tail, where the fits differ.
    let chart = Chart {
        title: "Activity".into(),
        x_label: "active grains A".into(),
        y_label: "pdf".into(),
        log_y: true,
        curves,
        ..Default::default()
    };
    render(&[chart], &dir.join("activity_pdf"))?;
    let nb = match (&r.negative_binomial, &r.negative_binomial_reason) {
        (Some(nb), _) => format!("Negative binomial: r = {:.4}, p = {:.4}.", nb.r, nb.p),
        (None, Some(why)) => format!("Negative binomial: none ({why})."),
        _ => String::new(),
    };
    // The fit leaves the zeros out, so with zeros k speaks of the steps when something moves.
    let zeros = if g.zero_fraction > 0.0 {
        format!(
            " (of the steps when something moves; nothing moves in {:.1} % of all steps, which the negative binomial's r counts)",
            100.0 * g.zero_fraction
        )
    } else {
        String::new()
    };
    write_report(
        dir,
        &format!(
            "# Activity\n\n![activity pdf](activity_pdf.png)\n\n{} samples, mean {:.4}.\n\nGamma (MLE of the positive samples): **k = {:.4} ± {:.4}**, β = {:.4} ± {:.4}; {} fitted, zero fraction {:.4}. k < 1: often nothing moves; k > 1: something always moves{zeros}.\n\n{nb}\n",
            r.samples, r.mean, g.k, g.k_stderr, g.beta, g.beta_stderr, g.n_fitted, g.zero_fraction
        ),
    )
}

/// The pdfs of u_p, v_p and w_p on semi-log axes, of all samples and of the moving ones (each
/// normalised to unit area), with ±v_cr marked.
pub(super) fn velocity_pdf_panels(all: [&Histogram; 3], moving: [&Histogram; 3], v_cr: f64) -> Vec<Chart> {
    let titles = ["streamwise", "spanwise", "vertical"];
    (0..3)
        .map(|k| {
            let component = ["u_p", "v_p", "w_p"][k];
            Chart {
                title: format!("{} velocity {component}", titles[k]),
                x_label: format!("{component} (m/s)"),
                y_label: format!("pdf of {component} (s/m)"),
                log_y: true,
                curves: vec![
                    Curve::new("all samples", centres(all[k]), Style::Line),
                    Curve::new(format!("moving samples (|v| ≥ v_cr = {v_cr} m/s)"), centres(moving[k]), Style::Line),
                ],
                markers: vec![(-v_cr, "−v_cr".to_string()), (v_cr, "+v_cr".to_string())],
                ..Default::default()
            }
        })
        .collect()
}

/// Velocity pdfs on semi-log axes with ±v_cr, jump-length pdfs (linear and semi-log); report.md.
pub fn plot_trajectories(r: &TrajectoryReport, options: &TrajectoryOptions, dir: &Path) -> Result<(), String> {
    prepare(dir)?;
    let v = &r.velocities;
    let m = &r.moving_velocities;
    render(&velocity_pdf_panels([&v.u, &v.v, &v.w], [&m.u, &m.v, &m.w], options.v_cr), &dir.join("velocity_pdfs"))?;
    let lambdas: Vec<f64> = r.jumps.iter().map(|j| j.lambda_d).collect();
    plot_jump_lengths(&lambdas, &dir.join("jump_lengths"))?;
    let mean = if lambdas.is_empty() { f64::NAN } else { lambdas.iter().sum::<f64>() / lambdas.len() as f64 };
    write_report(
        dir,
        &format!(
            "# Trajectories\n\n{} particles × {} output times (Δt = {:.4e} s), v_cr = {} m/s.\n\n![velocity pdfs](velocity_pdfs.png)\n\nSkewness (all samples): u {}, v {}, w {}; P(w ≥ 0)/P(w < 0) = {}. Moving samples: {} (skewness u {}).\n\n![jump lengths](jump_lengths.png)\n\n{} jumps, mean λ = {:.3} d; {} episodes excluded (censored or single-sample). Crossings of x = {} m: {} in {} intervals.\n",
            r.particles, r.output_times, r.dt, r.v_cr, shown(r.skewness.u), shown(r.skewness.v), shown(r.skewness.w), shown(r.w_up_down_ratio), r.moving_velocities.samples, shown(r.moving_velocities.skewness.u),
            r.jumps.len(), mean, r.excluded.len(), r.plane, r.crossings.iter().sum::<u64>(), r.crossings.len()
        ),
    )
}

/// A pdf of jump lengths, on linear and semi-log axes.
pub(super) fn plot_jump_lengths(lambdas: &[f64], stem: &Path) -> Result<(), String> {
    let h = crate::analysis::stats::histogram_of(lambdas, 30);
    let jump = |log_y: bool| Chart {
        title: if log_y { "jump lengths (semi-log)" } else { "jump lengths" }.into(),
        x_label: "λ/d".into(),
        y_label: "pdf".into(),
        log_y,
        curves: vec![Curve::new("", centres(&h), if log_y { Style::Points } else { Style::Steps })],
        ..Default::default()
    };
    render(&[jump(false), jump(true)], stem)
}

/// The sweep against θ, each point with its 95 % block-bootstrap bar where the run has one:
/// the activity's fits, the velocity statistics of all and of moving samples, the flux; and
/// report.md with the table.
pub(super) fn plot_sweep(r: &SweepReport, dir: &Path) -> Result<(), String> {
    prepare(dir)?;
    type Pick<'a> = &'a dyn Fn(&SweepRow) -> Option<f64>;
    type PickInterval<'a> = &'a dyn Fn(&SpanUncertainty) -> Option<Interval>;
    // One quantity: its points and, after them, their bars.
    let quantity = |label: &str, value: Pick, interval: PickInterval| -> [Curve; 2] {
        let points = r.runs.iter().filter_map(|row| Some((row.theta, value(row)?))).collect();
        let bars = r
            .runs
            .iter()
            .filter_map(|row| Some((row.theta, interval(row.uncertainty.as_ref()?)?)))
            .flat_map(|(theta, i)| [(theta, i.low), (theta, i.high)])
            .collect();
        [Curve::new(label, points, Style::Points), Curve::new("", bars, Style::Bars)]
    };
    let panel = |title: &str, y: &str, curves: Vec<Curve>| Chart {
        title: title.into(),
        x_label: "Shields number θ".into(),
        y_label: y.into(),
        curves,
        ..Default::default()
    };
    let one = |label: &str| Curve::new(label, r.runs.iter().map(|row| (row.theta, 1.0)).collect(), Style::Line);
    let mut k = panel("Gamma shape k of the activity", "k", quantity("k", &|row| row.k, &|u| u.gamma_k).into());
    // On log axes, so that the shapes near 1 at small θ are not squashed by those far above.
    k.curves.push(one("k = 1"));
    k.log_y = true;
    let mut nb = panel("negative-binomial r", "r", quantity("r", &|row| row.negative_binomial_r, &|u| u.negative_binomial_r).into());
    nb.curves.push(one("r = 1"));
    nb.log_y = true;
    render(
        &[k, panel("Gamma scale β", "β (grains)", quantity("β", &|row| row.beta, &|u| u.gamma_beta).into()), nb],
        &dir.join("sweep_gamma"),
    )?;
    // All samples and moving ones side by side in each panel.
    let both = |pick: &dyn Fn(&OnlinePopulation) -> f64, interval: &dyn Fn(&VelocityIntervals) -> Option<Interval>| -> Vec<Curve> {
        let finite = |x: f64| Some(x).filter(|x| x.is_finite());
        let [a, abar] = quantity("all", &|row| finite(pick(row.all.as_ref()?)), &|u| interval(u.all.as_ref()?));
        let [m, mbar] = quantity("moving", &|row| finite(pick(row.moving.as_ref()?)), &|u| interval(u.moving.as_ref()?));
        vec![a, abar, m, mbar]
    };
    let components = ["u", "v", "w"];
    let mut velocity_panels: Vec<Chart> =
        (0..3).map(|c| panel(&format!("skewness of {}", components[c]), "g1", both(&|p| p.skewness[c], &|v| v.skewness[c]))).collect();
    velocity_panels.push(panel("P(w ≥ 0) / P(w < 0)", "ratio", both(&|p| p.up_down_ratio, &|v| v.up_down_ratio)));
    render(&velocity_panels, &dir.join("sweep_velocities"))?;
    render(
        &[
            panel("box-counting dimension of the flux", "D0", quantity("D0", &shown_d0, &|u| u.d0).into()),
            panel(
                "mean activity",
                "moving grains",
                quantity("", &|row| row.uncertainty.as_ref()?.mean_activity.map(|i| i.estimate), &|u| u.mean_activity).into(),
            ),
            panel(
                "crossing rate",
                "grains/s",
                quantity("", &|row| row.uncertainty.as_ref()?.crossing_rate.map(|i| i.estimate), &|u| u.crossing_rate).into(),
            ),
        ],
        &dir.join("sweep_flux"),
    )?;
    write_report(dir, &sweep_markdown(r))
}

/// A run's D0 as the sweep shows it. A coupled run's D0 is shown only with its interval: where 5 %
/// or more of the block resamples hold too few crossings for a box count (`percentile_interval`),
/// the span's crossings are too few to measure a dimension (2 crossings give D0 = 1.0).
fn shown_d0(row: &SweepRow) -> Option<f64> {
    row.d0.filter(|_| row.uncertainty.as_ref().is_none_or(|u| u.d0.is_some()))
}

/// A statistic and its interval for a table: "1.2345 [1.1, 1.4]".
fn with_interval(value: Option<f64>, interval: Option<Interval>) -> String {
    match (value, interval) {
        (Some(v), Some(i)) => format!("{v:.4} [{:.4}, {:.4}]", i.low, i.high),
        (Some(v), None) => format!("{v:.4}"),
        (None, _) => "–".into(),
    }
}

/// report.md of a sweep: the figures, the table, each coupled run's own figures.
fn sweep_markdown(r: &SweepReport) -> String {
    let mut md = String::from(
        "# Sweep\n\nEach value with its 95 % block-bootstrap interval where the run is a coupled run's record \
         (blocks of five integrated autocorrelation times of the activity; `analysis::bootstrap`). Velocity \
         statistics are over the samples of the span's snapshots; a grain at rest has w = 0 and counts as w ≥ 0. \
         A coupled run's D0 without an interval is left out (–): its span has too few crossings for a box count.\n\n\
         ![k, beta and r](sweep_gamma.png)\n\n![skewness and P(w>=0)/P(w<0)](sweep_velocities.png)\n\n![D0, activity, crossings](sweep_flux.png)\n\n\
         | θ (at the bed surface) | θ of the drive alone | span from (s) | record to (s) | stationary | k | β | D0 | skew u (all) | skew u (moving) | P(w≥0)/P(w<0) (moving) | run | file |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for row in &r.runs {
        let u = row.uncertainty.as_ref();
        let (from, stationary) =
            row.friction.map_or(("–".to_string(), "–"), |f| (format!("{:.2}", f.from), if f.stationary { "yes" } else { "no" }));
        let moving = |pick: &dyn Fn(&OnlinePopulation) -> f64, interval: &dyn Fn(&VelocityIntervals) -> Option<Interval>| {
            with_interval(row.moving.as_ref().map(pick), u.and_then(|u| interval(u.moving.as_ref()?)))
        };
        let end = row.record_end.map_or("–".to_string(), |t| format!("{t:.2}"));
        let run = match (&row.status, row.ended_stationary) {
            (Some(s), true) => format!("{s}, ended by the rule"),
            (Some(s), false) => s.clone(),
            (None, _) => "–".into(),
        };
        let _ = writeln!(
            md,
            "| {} | {} | {from} | {end} | {stationary} | {} | {} | {} | {} | {} | {} | {run} | {} |",
            with_interval(
                Some(row.theta),
                row.friction.and_then(|f| f.theta_bed_interval).filter(|_| row.friction.is_some_and(|f| f.theta_bed == row.theta))
            ),
            with_interval(row.friction.and_then(|f| f.theta_drive), None),
            with_interval(row.k, u.and_then(|u| u.gamma_k)),
            with_interval(row.beta, u.and_then(|u| u.gamma_beta)),
            with_interval(shown_d0(row), u.and_then(|u| u.d0)),
            with_interval(row.skewness_u, u.and_then(|u| u.all.as_ref()?.skewness[0])),
            moving(&|p| p.skewness[0], &|v| v.skewness[0]),
            moving(&|p| p.up_down_ratio, &|v| v.up_down_ratio),
            row.file
        );
    }
    let _ = writeln!(
        md,
        "\nk crosses 1 at θ = {}; the negative binomial's r (which counts the steps when nothing moves) at θ = {}.",
        shown_thetas(&r.theta_k_equals_1),
        shown_thetas(&r.theta_r_equals_1)
    );
    for row in r.runs.iter().filter(|row| row.uncertainty.is_some()) {
        let stem = super::run_reports::run_stem(&row.file);
        let _ = writeln!(
            md,
            "\n## θ = {:.4}: {stem}\n\n![activity pdf]({stem}/activity/activity_pdf.png)\n\n![staircase S(t)]({stem}/flux/staircase.png)\n\n![f(α)]({stem}/flux/spectrum.png)\n\n![jump lengths]({stem}/jump_lengths.png)\n\n![velocity pdfs]({stem}/velocity_pdfs.png)\n\n![stationarity]({stem}/stationarity.png)",
            row.theta
        );
    }
    md
}

pub(super) fn plot_flow(r: &FlowReport, dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    let series = |f: fn(&WallRow) -> f64| r.rows.iter().filter(|w| w.z_plus > 0.0).map(|w| (w.z_plus, f(w))).collect::<Vec<_>>();
    let panels = [
        Chart {
            title: format!("Mean velocity, Re_τ = {:.0}", r.re_tau),
            x_label: "z⁺ = z u*/ν".into(),
            y_label: "U⁺ = ⟨u⟩/u*".into(),
            log_x: true,
            curves: vec![
                Curve::new("bedload", series(|w| w.u_plus), Style::Points),
                Curve::new("Spalding (0.41, 5.0)", series(|w| w.spalding_u_plus), Style::Line),
            ],
            ..Default::default()
        },
        Chart {
            title: "rms velocity and shear stress".into(),
            x_label: "z⁺ = z u*/ν".into(),
            y_label: "u'/u*, v'/u*, w'/u*, −⟨u'w'⟩/u*²".into(),
            curves: vec![
                Curve::new("u'/u* (streamwise rms)", series(|w| w.u_rms), Style::Line),
                Curve::new("v'/u* (spanwise rms)", series(|w| w.v_rms), Style::Line),
                Curve::new("w'/u* (normal rms)", series(|w| w.w_rms), Style::Line),
                Curve::new("−⟨u'w'⟩/u*²", series(|w| w.shear_stress), Style::Line),
            ],
            ..Default::default()
        },
    ];
    render(&panels, &dir.join("flow_profiles"))
}

/// The activity over time (means of 0.1 s blocks) with the stationarity span's window means,
/// and the cumulative crossings S(t): where a person sees whether a run has settled.
pub fn plot_stationarity(
    found: &crate::analysis::stationarity::Stationarity,
    history: &[crate::analysis::stationarity::Verdict],
    time: &[f64],
    activity: &[f64],
    crossings: &[f64],
    stem: &Path,
) -> Result<(), String> {
    const BLOCK: f64 = 0.1;
    let mut blocks: Vec<(f64, f64)> = Vec::new();
    let (mut sum, mut count, mut block_start) = (0.0, 0usize, time.first().copied().unwrap_or(0.0));
    for (&t, &a) in time.iter().zip(activity) {
        if t >= block_start + BLOCK && count > 0 {
            blocks.push((block_start + 0.5 * BLOCK, sum / count as f64));
            (sum, count, block_start) = (0.0, 0, block_start + BLOCK * ((t - block_start) / BLOCK).floor());
        }
        sum += a;
        count += 1;
    }
    if count > 0 {
        blocks.push((block_start + 0.5 * BLOCK, sum / count as f64));
    }
    let mut curves = vec![Curve::new(format!("mean of {BLOCK} s blocks"), blocks, Style::Line)];
    let mut markers = Vec::new();
    if let Some(span) = &found.span {
        let means = span.windows.iter().flat_map(|w| [(w.start, w.mean_activity), (w.end, w.mean_activity)]).collect();
        let label = if found.stationary_from.is_some() { "windows (stationary)" } else { "windows (closest; not stationary)" };
        curves.push(Curve::new(label, means, Style::Line));
        if let Some(t0) = found.stationary_from {
            markers.push((t0, "transient ends".to_string()));
        }
    }
    let mut total = 0.0;
    let staircase = time.iter().zip(crossings).map(|(&t, &c)| {
        total += c;
        (t, total)
    });
    let panels = [
        Chart {
            title: "Activity".into(),
            x_label: "t (s)".into(),
            y_label: "moving grains".into(),
            curves,
            markers: markers.clone(),
            ..Default::default()
        },
        Chart {
            title: "Crossings of the control plane".into(),
            x_label: "t (s)".into(),
            y_label: "S(t), grains".into(),
            curves: vec![Curve::new("", staircase.collect(), Style::Line)],
            markers,
            ..Default::default()
        },
        verdict_chart(found, history),
    ];
    prepare(stem.parent().unwrap_or(Path::new(".")))?;
    render(&panels, stem)
}

/// The rule's verdict on the record cut at each end: the largest window departure of the
/// passing (or closest) span, marked where the rule holds, against the tolerance.
fn verdict_chart(found: &crate::analysis::stationarity::Stationarity, history: &[crate::analysis::stationarity::Verdict]) -> Chart {
    let points = |holds: bool| {
        // (An end whose closest span moves nothing has an infinite departure: not drawn.)
        history
            .iter()
            .filter(|v| v.stationary_from.is_some() == holds && v.largest_departure.is_finite())
            .map(|v| (v.end, 100.0 * v.largest_departure))
            .collect()
    };
    let tolerance = 100.0 * found.rule.tolerance;
    let ends = (history.first().map_or(0.0, |v| v.end), history.last().map_or(1.0, |v| v.end));
    Chart {
        title: "The rule's verdict as the record grows".into(),
        x_label: "end of the record judged (s)".into(),
        y_label: "largest window departure (%)".into(),
        curves: vec![
            Curve::new("stationary", points(true), Style::Points),
            Curve::new("not stationary", points(false), Style::Points),
            Curve::new(format!("±{tolerance:.0} %"), vec![(ends.0, tolerance), (ends.1, tolerance)], Style::Line),
        ],
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row of a sweep: coupled (with a block plan) or not, its D0 with or without an interval.
    fn row(d0: f64, coupled: bool, interval: bool) -> SweepRow {
        let uncertainty = serde_json::json!({
            "blocks": { "start": 60.0, "length": 7.0, "blocks": 8, "autocorrelation_time": 1.4, "short_blocks": false, "resamples": 1000 },
            "d0": if interval { serde_json::json!({ "estimate": d0, "low": d0 - 0.1, "high": d0 + 0.1 }) } else { serde_json::Value::Null },
        });
        let row = serde_json::json!({
            "file": "runs/a.h5", "theta": 0.03, "d0": d0, "ended_stationary": false,
            "uncertainty": if coupled { uncertainty } else { serde_json::Value::Null },
        });
        serde_json::from_value(row).expect("a sweep row")
    }

    /// A coupled run's D0 whose bootstrap failed (too few crossings) is neither drawn nor
    /// tabled; one with an interval is, and so is the D0 of a run without a bootstrap.
    #[test]
    fn a_d0_without_its_interval_is_left_out() {
        assert_eq!(shown_d0(&row(1.0, true, false)), None);
        assert_eq!(shown_d0(&row(0.67, true, true)), Some(0.67));
        assert_eq!(shown_d0(&row(0.8, false, false)), Some(0.8));
        let report =
            SweepReport { runs: vec![row(1.0, true, false), row(0.67, true, true)], theta_k_equals_1: vec![], theta_r_equals_1: vec![] };
        let markdown = sweep_markdown(&report);
        let table: Vec<&str> = markdown.lines().filter(|l| l.ends_with("| runs/a.h5 |")).collect();
        let d0_column = |line: &str| line.split(" | ").nth(7).map(str::to_string);
        assert_eq!(d0_column(table[0]).as_deref(), Some("–"), "{}", table[0]);
        assert_eq!(d0_column(table[1]).as_deref(), Some("0.6700 [0.5700, 0.7700]"), "{}", table[1]);
    }
}
