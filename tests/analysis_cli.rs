//! `bedload analyze`: the documented JSON keys, and bad input refused with the line number.

use std::process::Command;

fn bedload(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_bedload")).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn keys(json: &str) -> Vec<String> {
    let v: serde_json::Value = serde_json::from_str(json).unwrap();
    let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
    k.sort();
    k
}

#[test]
fn flux_json_of_a_cantor_staircase() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("flux.txt");
    let s: Vec<String> = (0..3u64.pow(8))
        .map(|mut n| {
            while n > 0 {
                if n % 3 == 1 {
                    return "0".to_string();
                }
                n /= 3;
            }
            "1".to_string()
        })
        .collect();
    std::fs::write(&path, s.join("\n")).unwrap();
    let (code, out, err) = bedload(&["analyze", "flux", path.to_str().unwrap(), "--scales", "1,3,9,27,81,243", "--json"]);
    assert_eq!(code, 0, "{err}");
    for key in ["d0", "scales", "cover_counts", "local_slopes", "r2", "q", "zeta", "zeta_r2", "alpha", "f", "alpha_cj", "f_cj"] {
        assert!(keys(&out).contains(&key.to_string()), "missing {key}");
    }
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!((v["d0"].as_f64().unwrap() - 2f64.ln() / 3f64.ln()).abs() < 1e-12);
    assert_eq!(v["q"].as_array().unwrap().len(), 41);
    let (code, out, _) = bedload(&["analyze", "flux", path.to_str().unwrap(), "--partition", "event", "--scales", "1,3,9,27", "--json"]);
    assert_eq!(code, 0);
    assert_eq!(serde_json::from_str::<serde_json::Value>(&out).unwrap()["partition"], "event");
}

#[test]
fn activity_json_keys() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("activity.txt");
    std::fs::write(&path, "0\n3\n1\n7\n0\n12\n2\n4\n").unwrap();
    let (code, out, err) = bedload(&["analyze", "activity", path.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in ["k", "beta", "k_stderr", "beta_stderr", "n_fitted", "zero_fraction"] {
        assert!(v["gamma"].get(key).is_some(), "gamma.{key}");
    }
    assert_eq!(v["gamma"]["n_fitted"], 6);
    assert!(v["negative_binomial"]["r"].as_f64().unwrap() > 0.0);
}

#[test]
fn trajectories_json_keys() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.csv");
    let mut text = String::from("particle_id,t,x,y,z,u,v,w\n");
    for n in 0..6 {
        let u = if (2..4).contains(&n) { 0.05 } else { 0.0 };
        text += &format!(
            "7,{},{},0,0.001,{u},0,0\n",
            n as f64 * 0.1,
            0.01 + if n >= 3 { 0.004 } else { 0.0 } + if n >= 4 { 0.002 } else { 0.0 }
        );
    }
    std::fs::write(&path, text).unwrap();
    let (code, out, err) = bedload(&["analyze", "trajectories", path.to_str().unwrap(), "--lx", "0.1", "--diameter", "0.001", "--json"]);
    assert_eq!(code, 0, "{err}");
    for key in ["jumps", "excluded", "activity", "crossings", "w_up_down_ratio", "skewness", "velocities", "moving_velocities"] {
        assert!(keys(&out).contains(&key.to_string()), "missing {key}");
    }
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["jumps"][0]["lambda_d"].as_f64().unwrap().round(), 4.0);
    assert_eq!(v["jumps"][0]["start_index"], 2);
}

#[test]
fn bad_inputs_name_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let file = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let (a, b, c, d, e, f, g) = (
        file("a.txt", "1\n2\nx\n"),
        file("b.txt", "1\n-2\n"),
        file("c.txt", "\n"),
        file("d.txt", "1\n0\n1\n"),
        file("e.txt", "1.5\nnan\n"),
        file("f.csv", "particle_id,t,x,y,z,u,v\n"),
        file("g.csv", "particle_id,t,x,y,z,u,v,w\n1,0,0,0,0,0,0\n"),
    );
    let cases = [
        (vec!["analyze", "flux", &a], ":3: `x` is not a non-negative integer"),
        (vec!["analyze", "flux", &b], ":2: `-2` is not a non-negative integer"),
        (vec!["analyze", "flux", &c], "the file is empty"),
        (vec!["analyze", "flux", &d, "--scales", "1,8"], "scale 8 is not allowed"),
        (vec!["analyze", "activity", &e], ":2: `nan` is not a finite number"),
        (vec!["analyze", "trajectories", &f, "--lx", "0.1", "--diameter", "0.001"], "the header must be"),
        (vec!["analyze", "trajectories", &g, "--lx", "0.1", "--diameter", "0.001"], "line 2: 7 columns"),
    ];
    for (args, expected) in cases {
        let (code, _, err) = bedload(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(expected) && !err.contains("panicked"), "{args:?}: {err}");
    }
}

/// `--plots DIR` writes each figure as PNG and SVG, and a report.md whose images exist.
#[test]
fn plots_and_report_are_written() {
    let dir = tempfile::tempdir().unwrap();
    let flux = dir.path().join("flux.txt");
    std::fs::write(&flux, (0..4096).map(|n| if (n / 64) % 3 == 0 { "0" } else { "2" }).collect::<Vec<_>>().join("\n")).unwrap();
    let activity = dir.path().join("activity.txt");
    std::fs::write(&activity, (0..500).map(|n| ((n * 7919) % 23).to_string()).collect::<Vec<_>>().join("\n")).unwrap();
    let traj = dir.path().join("t.csv");
    let mut text = String::from("particle_id,t,x,y,z,u,v,w\n");
    for p in 0..3 {
        for n in 0..50 {
            let u = if (n / 5 + p) % 3 == 0 { 0.05 } else { 0.001 };
            text += &format!(
                "{p},{},{},0,0.001,{u},0.001,{}\n",
                n as f64 * 0.01,
                (0.01 * p as f64 + 0.0005 * n as f64) % 0.1,
                if n % 2 == 0 { 0.002 } else { -0.001 }
            );
        }
    }
    std::fs::write(&traj, text).unwrap();
    let runs: [(Vec<&str>, &str, &[&str]); 3] = [
        (vec!["analyze", "flux", flux.to_str().unwrap()], "f", &["staircase", "box_counting", "zeta", "spectrum"]),
        (vec!["analyze", "activity", activity.to_str().unwrap()], "a", &["activity_pdf"]),
        (
            vec!["analyze", "trajectories", traj.to_str().unwrap(), "--lx", "0.1", "--diameter", "0.001"],
            "t",
            &["velocity_pdfs", "jump_lengths"],
        ),
    ];
    for (mut args, name, figures) in runs {
        let out = dir.path().join(name);
        args.extend(["--plots", out.to_str().unwrap()]);
        let (code, text, err) = bedload(&args);
        assert_eq!(code, 0, "{args:?}: {err}");
        let report = std::fs::read_to_string(out.join("report.md")).unwrap();
        if name == "a" {
            // 22 of the 500 counts are 0 (n a multiple of 23): the Gamma fit leaves them out, and says so.
            assert!(report.contains("nothing moves in 4.4 % of all steps"), "{report}");
        }
        // Numbers for people, not Rust's debug text (issue 11).
        for shown in [&report, &text] {
            assert!(!shown.contains("Some(") && !shown.contains("None") && !shown.contains("[]"), "{args:?}: debug text in:\n{shown}");
        }
        for figure in figures.iter() {
            let png = std::fs::read(out.join(format!("{figure}.png"))).unwrap();
            assert_eq!(&png[..4], b"\x89PNG", "{figure}.png");
            let svg = std::fs::read_to_string(out.join(format!("{figure}.svg"))).unwrap();
            assert!(svg.starts_with("<svg") && svg.contains("</svg>") && svg.contains("<text"), "{figure}.svg");
            assert!(report.contains(&format!("({figure}.png)")), "report.md does not show {figure}");
            if *figure == "activity_pdf" {
                assert!(svg.contains("negative binomial") && svg.contains("Gamma"), "both fits drawn");
            }
        }
    }
}

/// `analyze run` on a run whose grain accelerates at a = 1 m/s² from rest at x = 1 mm: it
/// crosses the plane x = 5 mm once, at t = √(2 · 4 mm / a) = 89.4 ms; it is active from
/// t = v_cr/a = 12.5 ms on, in one episode that reaches the end of the record (censored).
#[test]
fn analyze_run_reads_the_snapshots() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("accelerate.ron");
    std::fs::write(
        &scene,
        r#"Scene(
    name: "accelerate",
    domain: Domain(lx: 0.01, ly: 0.01, lz: 0.01),
    material: Material(youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: 0.5, friction: 0.6),
    grains: Grains(diameter: 8e-4, density: 1161, placement: List([GrainInit(position: (0.001, 0.005, 0.005))])),
    forces: [BodyAcceleration((1, 0, 0))],
    time: TimeStepping(dem_step: Fixed(1e-6), duration: 0.1),
    output: Output(snapshot_interval: 0.001),
)"#,
    )
    .unwrap();
    let out = dir.path().join("accelerate.h5");
    let (code, _, err) = bedload(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (code, json, err) = bedload(&["analyze", "run", out.to_str().unwrap(), "--plane", "0.005", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["source"], "snapshots");
    assert_eq!(v["snapshots_used"], 101);
    let crossings: Vec<u64> = v["trajectories"]["crossings"].as_array().unwrap().iter().map(|c| c.as_u64().unwrap()).collect();
    assert_eq!(crossings.iter().sum::<u64>(), 1);
    assert_eq!(crossings.iter().position(|&c| c == 1), Some(89), "the crossing falls in (89, 90] ms");
    let activity: Vec<u64> = v["trajectories"]["activity"].as_array().unwrap().iter().map(|c| c.as_u64().unwrap()).collect();
    assert_eq!(activity.iter().position(|&a| a == 1), Some(13), "active from the first snapshot after 12.5 ms");
    assert_eq!(v["trajectories"]["excluded"][0]["reason"], "right-censored");
}

/// `analyze sweep` over two runs of bouncing grains given θ on the command line: rows sorted by
/// θ, each with its Gamma k, and the k = 1 crossing where the interpolation puts it.
#[test]
fn sweep_over_runs() {
    let dir = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    for (name, e) in [("lively", 0.8), ("dull", 0.3)] {
        let grains: String =
            (0..8).map(|k| format!("GrainInit(position: ({}, 0.005, {})),", 0.001 + 0.001 * k as f64, 0.001 + 0.0007 * k as f64)).collect();
        let scene = dir.path().join(format!("{name}.ron"));
        std::fs::write(
            &scene,
            format!(
                r#"Scene(
    name: "{name}",
    domain: Domain(lx: 0.01, ly: 0.01, lz: 0.01),
    material: Material(youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: {e}, friction: 0.6),
    grains: Grains(diameter: 8e-4, density: 1161, placement: List([{grains}])),
    time: TimeStepping(dem_step: Auto(0.02), duration: 0.2, impact_velocity: 0.5),
    output: Output(snapshot_interval: 0.002),
)"#
            ),
        )
        .unwrap();
        let out = dir.path().join(format!("{name}.h5"));
        let (code, _, err) = bedload(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        files.push(out.to_str().unwrap().to_string());
    }
    let plots = dir.path().join("sweep");
    let (code, json, err) =
        bedload(&["analyze", "sweep", &files[0], &files[1], "--theta", "0.09,0.04", "--json", "--plots", plots.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs[0]["theta"], 0.04);
    assert!(runs[0]["file"].as_str().unwrap().ends_with("dull.h5"));
    let k: Vec<f64> = runs.iter().map(|r| r["k"].as_f64().expect("a Gamma fit per run")).collect();
    let crossing = v["theta_k_equals_1"].as_array().unwrap();
    // Both runs keep a grain moving at every snapshot, so k > 1 in both and there is no k = 1
    // crossing to report (the runs are deterministic, so this is what they give); the
    // interpolation of a crossing is tested on known points in `analysis::stats`.
    assert!(k.iter().all(|&k| k > 1.0), "k = {k:?}");
    assert!(crossing.is_empty(), "{crossing:?}");
    // r crosses 1 where the two runs' r straddle it, at the θ interpolated between them; a run
    // whose counts spread no more than Poisson's has no r (ANALYSIS.md §5) and gives no crossing.
    let r: Vec<Option<f64>> = runs.iter().map(|r| r["negative_binomial_r"].as_f64()).collect();
    let r_crossing: Vec<f64> = v["theta_r_equals_1"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let expected: Vec<f64> = match (r[0], r[1]) {
        (Some(r0), Some(r1)) if (r0 - 1.0) * (r1 - 1.0) < 0.0 => vec![0.04 + 0.05 * (r0 - 1.0) / (r0 - r1)],
        _ => vec![],
    };
    assert_eq!(r_crossing.len(), expected.len(), "r = {r:?}: {r_crossing:?}");
    assert!(r_crossing.iter().zip(&expected).all(|(a, b)| (a - b).abs() < 1e-12), "r = {r:?}: {r_crossing:?} against {expected:?}");
    for figure in ["sweep_gamma.png", "sweep_velocities.svg", "sweep_flux.png", "report.md"] {
        assert!(plots.join(figure).exists(), "{figure}");
    }
    let (code, text, err) = bedload(&["analyze", "sweep", &files[0], &files[1], "--theta", "0.09,0.04"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        text.contains("k crosses 1 at theta = ")
            && text.contains("r crosses 1 at theta = ")
            && !text.contains("Some(")
            && !text.contains('['),
        "{text}"
    );
    let (code, _, err) = bedload(&["analyze", "sweep", &files[0], &files[1], "--theta", "0.09"]);
    assert_eq!(code, 2);
    assert!(err.contains("1 values for 2 run files"), "{err}");
}

/// A D0 from a single crossing comes with a warning (issue 11).
#[test]
fn a_flux_of_one_crossing_is_flagged() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("one.txt");
    std::fs::write(&path, (0..1024).map(|n| if n == 500 { "1" } else { "0" }).collect::<Vec<_>>().join("\n")).unwrap();
    let (code, out, err) = bedload(&["analyze", "flux", path.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let warnings: Vec<&str> = v["warnings"].as_array().unwrap().iter().map(|w| w.as_str().unwrap()).collect();
    assert!(warnings.iter().any(|w| w.contains("crossings in only 1 step")), "{warnings:?}");
    let (_, text, _) = bedload(&["analyze", "flux", path.to_str().unwrap()]);
    assert!(text.contains("warning: crossings in only 1 step"), "{text}");
}

/// The small inputs shipped in `examples/inputs/` (README: "Every mode on a small input") give
/// their known answers: the Cantor staircase's D0 = ln 2/ln 3, the binomial cascade's
/// ζ(2) = −log2(0.3² + 0.7²), the negative binomial's r = 0.7 and p = 0.05, and hops in the
/// trajectories.
#[test]
fn the_shipped_inputs_give_their_known_answers() {
    let json = |args: &[&str]| -> serde_json::Value {
        let (code, out, err) = bedload(args);
        assert_eq!(code, 0, "{args:?}: {err}");
        serde_json::from_str(&out).unwrap()
    };
    let cantor = json(&["analyze", "flux", "examples/inputs/cantor_flux.txt", "--scales", "1,3,9,27,81,243", "--json"]);
    assert!((cantor["d0"].as_f64().unwrap() - 2f64.ln() / 3f64.ln()).abs() < 1e-3, "{}", cantor["d0"]);
    let cascade = json(&["analyze", "flux", "examples/inputs/cascade_flux.txt", "--json"]);
    let q: Vec<f64> = cascade["q"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let two = q.iter().position(|&q| q == 2.0).unwrap();
    let zeta2 = cascade["zeta"][two].as_f64().unwrap();
    assert!((zeta2 + (0.09f64 + 0.49).log2()).abs() < 0.02, "ζ(2) = {zeta2}");
    let activity = json(&["analyze", "activity", "examples/inputs/activity.txt", "--json"]);
    let nb = &activity["negative_binomial"];
    assert!((nb["r"].as_f64().unwrap() - 0.7).abs() < 0.05 && (nb["p"].as_f64().unwrap() - 0.05).abs() < 0.005, "{nb}");
    let trajectories =
        json(&["analyze", "trajectories", "examples/inputs/trajectories.csv", "--lx", "0.1", "--diameter", "0.0008", "--json"]);
    assert!(trajectories["jumps"].as_array().unwrap().len() > 20, "{}", trajectories["jumps"]);
}
