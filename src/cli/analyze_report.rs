//! `bedload analyze`: each mode's report, as text or JSON, on standard output.

use super::arguments::Analyze;
use std::fmt::Write as _;
use std::process::ExitCode;

pub fn analyze(what: Analyze) -> ExitCode {
    use bedload::analyze as a;
    let printed = match what {
        Analyze::Flux { file, scales, q_min, q_max, q_step, partition, json, plots } => {
            let partition = match partition.as_str() {
                "box" => bedload::analysis::flux::Partition::Box,
                "event" => bedload::analysis::flux::Partition::Event,
                other => {
                    eprintln!("error: --partition {other}: allowed values are box and event");
                    return ExitCode::from(2);
                }
            };
            a::flux(&file, &a::FluxOptions { scales, q_min, q_max, q_step, partition }, plots.as_deref()).map(|r| {
                if json {
                    to_json(&r)
                } else {
                    let (b, sp) = (&r.boxes, &r.spectrum);
                    let mut out = format!("{} steps, {} crossings; D0 = {:.4} (R² = {:.4}) over scales {}\n", r.steps, r.total_flux, b.d0, b.r2, a::shown_list(&b.scales));
                    let _ = writeln!(out, "{:>7} {:>10} {:>8} {:>8} {:>8}", "q", "zeta", "R2", "alpha", "f");
                    for k in 0..sp.q.len() {
                        let _ = writeln!(out, "{:>7.2} {:>10.5} {:>8.4} {:>8.4} {:>8.4}", sp.q[k], sp.zeta[k], sp.zeta_r2[k], sp.alpha[k], sp.f[k]);
                    }
                    for w in &r.warnings {
                        let _ = writeln!(out, "warning: {w}");
                    }
                    out
                }
            })
        }
        Analyze::Activity { file, json, plots } => a::activity(&file, plots.as_deref()).map(|r| {
            if json {
                to_json(&r)
            } else {
                let g = &r.gamma;
                let nb = match (&r.negative_binomial, &r.negative_binomial_reason) {
                    (Some(nb), _) => format!("negative binomial r = {:.4}, p = {:.4}", nb.r, nb.p),
                    (None, Some(why)) => format!("negative binomial: none ({why})"),
                    _ => String::new(),
                };
                format!(
                    "{} samples, mean {:.4}\nGamma k = {:.4} ± {:.4}, β = {:.4} ± {:.4} ({} fitted, zero fraction {:.4})\n{nb}\n",
                    r.samples, r.mean, g.k, g.k_stderr, g.beta, g.beta_stderr, g.n_fitted, g.zero_fraction
                )
            }
        }),
        Analyze::Online { file, json, plots, from, block } => a::online(&file, plots.as_deref(), from, block).map(|r| if json { to_json(&r) } else { a::online_text(&r) }),
        Analyze::Flow { file, json, plots } => a::flow(&file, plots.as_deref()).map(|r| if json { to_json(&r) } else { a::flow_text(&r) }),
        Analyze::Run { file, vcr, plane, json, plots } => a::run(&file, vcr, plane, plots.as_deref()).map(|r| {
            if json {
                to_json(&r)
            } else {
                let t = &r.trajectories;
                let mut out = format!("{} snapshots ({} skipped) of {} grains, Δt = {:.4e} s\n{} jumps, {} excluded; {} crossings of x = {}\n", r.snapshots_used, r.snapshots_skipped, t.particles, t.dt, t.jumps.len(), t.excluded.len(), t.crossings.iter().sum::<u64>(), t.plane);
                match (&r.activity_fit, &r.activity_fit_reason) {
                    (Some(a), _) => out += &format!("activity: Gamma k = {:.4} ± {:.4}, β = {:.4}\n", a.gamma.k, a.gamma.k_stderr, a.gamma.beta),
                    (None, Some(why)) => out += &format!("activity: no fit ({why})\n"),
                    _ => {}
                }
                match (&r.flux, &r.flux_reason) {
                    (Some(f), _) => out += &format!("flux: D0 = {:.4}\n", f.boxes.d0),
                    (None, Some(why)) => out += &format!("flux: none ({why})\n"),
                    _ => {}
                }
                out
            }
        }),
        Analyze::Sweep { files, theta, vcr, json, plots, block } => a::sweep(&files, theta.as_deref(), vcr, plots.as_deref(), block).map(|r| {
            if json {
                to_json(&r)
            } else {
                let mut out = format!("{:>8} {:>8} {:>10} {:>7} {:>8}  file\n", "theta", "k", "beta", "D0", "skew_u");
                let cell = |v: Option<f64>| v.map(|x| format!("{x:.4}")).unwrap_or_else(|| "-".into());
                for row in &r.runs {
                    let _ = writeln!(out, "{:>8.4} {:>8} {:>10} {:>7} {:>8}  {}", row.theta, cell(row.k), cell(row.beta), cell(row.d0), cell(row.skewness_u), row.file);
                    if let Some(f) = row.friction {
                        let _ = writeln!(
                            out,
                            "         from t = {} s ({}): u* = {:.4e} m/s at the bed surface z_b = {:.4e} m (θ = {:.4}{}, Re_p* = {:.2}); {:.4e} m/s from the wall's total stress (θ = {:.4}){}",
                            f.from,
                            if f.stationary { "stationary" } else { "second half, not stationary" },
                            f.u_star_bed,
                            f.bed_surface,
                            f.theta_bed,
                            f.theta_bed_interval.map(|i| format!(", 95 % [{:.4}, {:.4}]", i.low, i.high)).unwrap_or_default(),
                            f.particle_reynolds,
                            f.u_star_wall,
                            f.theta_wall,
                            f.theta_drive.map(|t| format!("; θ = {t:.4} from the drive alone, as if U were steady")).unwrap_or_default()
                        );
                    }
                    if let (Some(end), Some(status)) = (row.record_end, &row.status) {
                        let ended = if row.ended_stationary { ", ended by its stationarity rule" } else { "" };
                        let _ = writeln!(out, "         record to t = {end:.2} s, {status}{ended}");
                    }
                }
                let _ = writeln!(out, "k crosses 1 at theta = {}", a::shown_thetas(&r.theta_k_equals_1));
                let _ = writeln!(out, "negative-binomial r crosses 1 at theta = {}", a::shown_thetas(&r.theta_r_equals_1));
                out
            }
        }),
        Analyze::Trajectories { file, lx, diameter, vcr, plane, dt, json, plots } => a::trajectories(&file, &a::TrajectoryOptions { lx, diameter, v_cr: vcr, plane, dt }, plots.as_deref()).map(|r| {
            if json {
                to_json(&r)
            } else {
                let mean_jump = if r.jumps.is_empty() { f64::NAN } else { r.jumps.iter().map(|j| j.lambda_d).sum::<f64>() / r.jumps.len() as f64 };
                format!(
                    "{} particles × {} output times (Δt = {:.4e} s)\n{} jumps (mean λ = {:.3} d), {} excluded episodes\ncrossings of x = {}: {} in {} intervals\nskewness u {}, v {}, w {}; P(w≥0)/P(w<0) = {}\n",
                    r.particles,
                    r.output_times,
                    r.dt,
                    r.jumps.len(),
                    mean_jump,
                    r.excluded.len(),
                    r.plane,
                    r.crossings.iter().sum::<u64>(),
                    r.crossings.len(),
                    a::shown(r.skewness.u),
                    a::shown(r.skewness.v),
                    a::shown(r.skewness.w),
                    a::shown(r.w_up_down_ratio)
                )
            }
        }),
    };
    match printed {
        Ok(text) => {
            let _ = std::io::Write::write_all(&mut std::io::stdout(), text.as_bytes());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn to_json(value: &impl serde::Serialize) -> String {
    serde_json::to_string_pretty(value).map(|s| s + "\n").unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}\n"))
}
