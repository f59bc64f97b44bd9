//! Scripted trajectories with known jumps, crossings and activity, including a jump across
//! the periodic boundary, episodes censored at either end, rows in any order, and bad files.

use bedload::analysis::trajectories::{Trajectories, TrajectoryError};

const L: f64 = 0.1;
const D: f64 = 0.001;
const VCR: f64 = 0.0125;

/// (id, x per sample, u per sample); v = w = 0 except where noted in `rows`.
fn rows() -> String {
    let dt = 0.01;
    // 1: rests, jumps 2..5 across x = L (0.085 → 0.115 unwrapped, λ = 30 d), rests.
    // 2: moving at the start (left-censored 0..1), a one-sample episode at 3, moving at the
    //    end (right-censored 5..6); goes upstream across x_p = 0.05 and back down.
    // 3: exactly at v_cr at sample 4 (inclusive), otherwise still.
    let tracks: [(u64, [f64; 7], [f64; 7]); 3] = [
        (1, [0.08, 0.08, 0.085, 0.095, 0.005, 0.015, 0.015], [0.0, 0.0, 0.1, 0.1, 0.1, 0.1, 0.0]),
        (2, [0.052, 0.048, 0.046, 0.046, 0.049, 0.051, 0.06], [0.02, 0.02, 0.0, 0.02, 0.0, 0.02, 0.02]),
        (3, [0.02, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02], [0.0, 0.0, 0.0, 0.0, VCR, 0.0, 0.0]),
    ];
    let mut lines = Vec::new();
    for (id, x, u) in tracks {
        for n in 0..7 {
            // Particle 2 moves upstream (u < 0 in fact) between samples 0 and 2: the signed u
            // decides jumps, so give it a negative u there.
            let u = if id == 2 && (n == 1 || n == 2) { -0.02 } else { u[n] };
            lines.push(format!(
                "{id},{},{},0.01,0.002,{u},0,{}",
                n as f64 * dt + 1e-12 * n as f64,
                x[n],
                if id == 3 && n == 2 { -0.013 } else { 0.0 }
            ));
        }
    }
    // Any order: reverse them.
    lines.reverse();
    format!("particle_id,t,x,y,z,u,v,w\n{}\n", lines.join("\n"))
}

#[test]
fn jumps_crossings_and_activity_of_scripted_paths() {
    let t = Trajectories::from_csv(&rows(), None, L).unwrap();
    assert!((t.dt - 0.01).abs() < 1e-9);
    assert_eq!(t.particle_ids, vec![1, 2, 3]);
    assert_eq!(t.samples(), 7);
    // Unwrapped across the boundary.
    assert!((t.x[4] - 0.105).abs() < 1e-12 && (t.x[6] - 0.115).abs() < 1e-12);

    let (jumps, excluded) = t.jumps(VCR, D);
    assert_eq!(jumps.len(), 1);
    assert_eq!((jumps[0].particle_id, jumps[0].start_index, jumps[0].end_index), (1, 2, 5));
    assert!((jumps[0].lambda_d - 30.0).abs() < 1e-9, "λ = {}", jumps[0].lambda_d);
    let reasons: Vec<(u64, usize, usize, &str)> =
        excluded.iter().map(|j| (j.particle_id, j.start_index, j.end_index, j.reason.unwrap())).collect();
    assert_eq!(
        reasons,
        vec![(2, 0, 0, "left-censored"), (2, 3, 3, "single-sample"), (2, 5, 6, "right-censored"), (3, 4, 4, "single-sample")]
    );

    // |v| ≥ v_cr, inclusive: 1 moves at 2–5; 2 at all but 4 (|u| = 0.02, either sign); 3 at 2
    // (|w| = 0.013) and at 4 (u = v_cr exactly).
    assert_eq!(t.activity(VCR), vec![1, 1, 3, 2, 2, 2, 1]);

    // Plane at 0.05: particle 2 crosses upstream (0.052 → 0.048, discarded), then downstream
    // (0.049 → 0.051). Particle 1 wraps at x = L, which is not the plane.
    assert_eq!(t.crossings(0.05, L), vec![0, 0, 0, 0, 1, 0]);
    // Plane at 0: the wrap of particle 1 is a crossing.
    assert_eq!(t.crossings(0.0, L), vec![0, 0, 0, 1, 0, 0]);
}

#[test]
fn bad_files_are_refused_with_the_line() {
    let header = "particle_id,t,x,y,z,u,v,w\n";
    let e = |text: &str| Trajectories::from_csv(text, None, L).unwrap_err();
    assert_eq!(e(""), TrajectoryError::Empty);
    assert_eq!(e(header), TrajectoryError::Empty);
    assert!(matches!(e("id,t,x,y,z,u,v\n1,0,0,0,0,0,0\n"), TrajectoryError::Header(_)));
    let bad = format!("{header}1,0,0.1,0,0,0,0,0\n1,0.01,oops,0,0,0,0,0\n");
    assert_eq!(e(&bad).to_string(), "line 3: x = `oops` is not a finite number");
    let short = format!("{header}1,0,0.1,0,0,0,0\n");
    assert!(e(&short).to_string().starts_with("line 2: 7 columns"));
    let grids = format!("{header}1,0,0,0,0,0,0,0\n1,0.01,0,0,0,0,0,0\n2,0,0,0,0,0,0,0\n2,0.02,0,0,0,0,0,0\n");
    assert!(matches!(e(&grids), TrajectoryError::TimeGrid { particle: 2, .. }), "{}", e(&grids));
    let twice = format!("{header}1,0,0,0,0,0,0,0\n1,0.01,0,0,0,0,0,0\n1,0.0100000001,0,0,0,0,0,0\n");
    assert!(matches!(e(&twice), TrajectoryError::Duplicate { particle: 1, index: 1, .. }));
}
