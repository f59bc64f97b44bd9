//! A turbulent closed channel at Re_τ ≈ 180 (bulk Reynolds number 2hU_b/ν = 5600, the case of
//! Moser, Kim & Mansour 1999), started from the laminar profile with seeded perturbations,
//! held at U_b = 1 (h = 1 is the half height), averaged after transition; mean profile and
//! rms in wall units against `shared/reference/mkm1999/chan180.*`, as a table, a CSV and a
//! plot.
//!
//! cargo run --release --example channel_re180 -- NX NY NZ T_END T_STATS OUT_STEM [LX LY]
//! e.g. `-- 64 64 64 600 300 docs/figures/channel_re180` (lengths in h; default 2π × π).

use bedload::flow::grid::Top;
use bedload::flow::solver::{ChannelFlow, ChannelGeometry, Forcing, StepRule};
use bedload::plots::{render, Chart, Curve, Style};
use std::f64::consts::PI;
use std::io::Write;
use std::time::Instant;

/// Columns of a MKM profile file (rows after the header), with y in h.
fn read_mkm(path: &str) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect()
}

/// Linear interpolation of column `c` of `rows` at y+ (column 1).
fn at(rows: &[Vec<f64>], c: usize, y_plus: f64) -> f64 {
    let k = rows.iter().position(|r| r[1] >= y_plus).unwrap_or(rows.len() - 1).max(1);
    let (a, b) = (&rows[k - 1], &rows[k]);
    let t = ((y_plus - a[1]) / (b[1] - a[1])).clamp(0.0, 1.0);
    a[c] + t * (b[c] - a[c])
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 7 {
        eprintln!("usage: channel_re180 NX NY NZ T_END T_STATS OUT_STEM [LX LY]");
        std::process::exit(2);
    }
    let n = |k: usize| args[k].parse::<usize>().expect("a grid size");
    let f = |k: usize, default: f64| args.get(k).map(|v| v.parse::<f64>().expect("a number")).unwrap_or(default);
    let (nx, ny, nz) = (n(1), n(2), n(3));
    let (t_end, t_stats) = (f(4, 600.0), f(5, 300.0));
    let stem = std::path::PathBuf::from(&args[6]);
    let (lx, ly) = (f(7, 2.0 * PI), f(8, PI));
    let nu = 1.0 / 2800.0;
    let geometry = ChannelGeometry { nx, ny, nz, lx, ly, height: 2.0, stretching: 1.8, top: Top::NoSlip };
    let mut flow = ChannelFlow::new(geometry, nu, Forcing::BulkVelocity(1.0));
    flow.set_laminar();
    flow.perturb(0.3, 2024);
    let rule = StepRule::Cfl { target: 1.0, max: 0.05 };
    let mut sums = vec![0.0; 5 * nz];
    let (mut samples, mut shear) = (0usize, 0.0);
    let started = Instant::now();
    let mut next_report = 0.0;
    while flow.time < t_end {
        if let Err(e) = flow.step(rule) {
            eprintln!("stopped: {e}");
            std::process::exit(1);
        }
        if flow.time >= t_stats && flow.step.is_multiple_of(5) {
            flow.accumulate_profiles(&mut sums);
            shear += flow.wall_shear();
            samples += 1;
        }
        if flow.time >= next_report {
            let (_, re_tau) = flow.friction();
            let (_, tke) = flow.kinetic_energy_parts();
            println!(
                "t = {:7.2} h/U  step {:6}  dt {:.4}  CFL {:.2}  Re_tau {:6.1}  fluct. energy {:.4e}  div {:.1e}  wall {:.0} s",
                flow.time,
                flow.step,
                flow.last_dt,
                flow.advection_rate * flow.last_dt,
                re_tau,
                tke,
                flow.max_divergence(),
                started.elapsed().as_secs_f64()
            );
            next_report += 10.0;
        }
    }
    let wall = started.elapsed().as_secs_f64();
    assert!(samples > 0, "no samples: T_STATS must lie before T_END");
    let u_tau = (shear / samples as f64).sqrt();
    let re_tau = u_tau / nu;
    let z = flow.grid().centres.clone();
    let mean = |k: usize, c: usize| sums[k * nz + c] / samples as f64;
    // Fold the two halves onto the distance from the nearer wall; u'w' changes sign.
    let half = nz / 2;
    let mut rows = Vec::new();
    for (c, &zc) in z.iter().enumerate().take(half) {
        let m = nz - 1 - c;
        let y_plus = zc * u_tau / nu;
        let u = 0.5 * (mean(0, c) + mean(0, m)) / u_tau;
        let rms = |k: usize| (0.5 * (mean(k, c) + mean(k, m))).max(0.0).sqrt() / u_tau;
        let uw = 0.5 * (mean(4, c) - mean(4, m)) / (u_tau * u_tau);
        rows.push([y_plus, u, rms(1), rms(2), rms(3), uw]);
    }
    let means = read_mkm("../shared/reference/mkm1999/chan180.means");
    let stress = read_mkm("../shared/reference/mkm1999/chan180.reystress");
    let csv_path = stem.with_extension("csv");
    let mut csv = std::fs::File::create(&csv_path).expect("the CSV");
    writeln!(csv, "y_plus,U_plus,u_rms,v_rms_spanwise,w_rms_normal,uw,U_plus_mkm,u_rms_mkm,v_rms_mkm,w_rms_mkm,uw_mkm").unwrap();
    println!(
        "\n{nx} x {ny} x {nz}, box {lx:.3} x {ly:.3} x 2 h, {} steps, {wall:.0} s wall, {samples} samples over t = {t_stats}..{t_end}",
        flow.step
    );
    println!("Re_tau = {re_tau:.1} (MKM 178.12); U_b+ = {:.2} (MKM 15.63 from Re_b 5600 / (2 Re_tau))", 1.0 / u_tau);
    println!("{:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}", "y+", "U+", "MKM", "u'+", "MKM", "w'+", "MKM", "v'+", "MKM");
    for r in &rows {
        let mkm = [
            at(&means, 2, r[0]),
            at(&stress, 2, r[0]).sqrt(),
            at(&stress, 4, r[0]).sqrt(),
            at(&stress, 3, r[0]).sqrt(),
            at(&stress, 5, r[0]),
        ];
        writeln!(csv, "{},{},{},{},{},{},{},{},{},{},{}", r[0], r[1], r[2], r[3], r[4], r[5], mkm[0], mkm[1], mkm[2], mkm[3], mkm[4])
            .unwrap();
        println!(
            "{:8.2} {:8.3} {:8.3} {:8.3} {:8.3} {:8.3} {:8.3} {:8.3} {:8.3}",
            r[0], r[1], mkm[0], r[2], mkm[1], r[4], mkm[3], r[3], mkm[2]
        );
    }
    let ours = |k: usize| rows.iter().map(|r| (r[0], r[k])).collect::<Vec<_>>();
    let theirs = |rows: &[Vec<f64>], c: usize, sqrt: bool| {
        rows.iter().filter(|r| r[1] > 0.0).map(|r| (r[1], if sqrt { r[c].max(0.0).sqrt() } else { r[c] })).collect::<Vec<_>>()
    };
    let grid = format!("{nx}x{ny}x{nz}");
    let panels = [
        Chart {
            title: format!("Mean velocity, Re_tau {re_tau:.0} ({grid})"),
            x_label: "z+".into(),
            y_label: "U+".into(),
            log_x: true,
            curves: vec![Curve::new("bedload", ours(1), Style::Points), Curve::new("MKM 1999", theirs(&means, 2, false), Style::Line)],
            ..Default::default()
        },
        Chart {
            title: "rms velocity".into(),
            x_label: "z+".into(),
            y_label: "rms / u*".into(),
            curves: vec![
                Curve::new("u' bedload", ours(2), Style::Points),
                Curve::new("u' MKM", theirs(&stress, 2, true), Style::Line),
                Curve::new("w' (normal) bedload", ours(4), Style::Points),
                Curve::new("w' MKM", theirs(&stress, 3, true), Style::Line),
                Curve::new("v' (spanwise) bedload", ours(3), Style::Points),
                Curve::new("v' MKM", theirs(&stress, 4, true), Style::Line),
            ],
            x_range: Some((0.0, re_tau)),
            ..Default::default()
        },
    ];
    render(&panels, &stem).expect("the plot");
    println!("wrote {} and {}.png/.svg", csv_path.display(), stem.display());
}
