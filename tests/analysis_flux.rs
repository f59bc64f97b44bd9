//! The staircase statistics against exact answers: a Cantor staircase (D0 = ln 2/ln 3,
//! ζ(q) = (q − 1) D0), a binomial multiplicative cascade (ζ(q) = −log2(p^q + (1 − p)^q)),
//! and a constant flux (D0 = 1, ζ(q) = q − 1).

use bedload::analysis::flux::*;

/// s_n = 1 where n (0 ≤ n < 3^k) has no ternary digit 1: the middle-thirds Cantor set.
fn cantor(k: u32) -> Vec<f64> {
    (0..3u64.pow(k))
        .map(|mut n| {
            while n > 0 {
                if n % 3 == 1 {
                    return 0.0;
                }
                n /= 3;
            }
            1.0
        })
        .collect()
}

/// Mass of box n of 2^k: p per binary 0, (1 − p) per binary 1.
fn cascade(k: u32, p: f64) -> Vec<f64> {
    (0..1u64 << k).map(|n| (0..k).map(|b| if n >> b & 1 == 0 { p } else { 1.0 - p }).product()).collect()
}

#[test]
fn cantor_staircase_has_dimension_ln2_over_ln3() {
    let s = cantor(9);
    let scales: Vec<u64> = (0..6).map(|m| 3u64.pow(m)).collect();
    let d0 = std::f64::consts::LN_2 / 3f64.ln();
    let boxes = box_counting(&s, &scales).unwrap();
    // N(3^m) = 1.5 · 2^{k−m} exactly, so the fit is exact.
    assert!((boxes.d0 - d0).abs() < 1e-12, "D0 = {}", boxes.d0);
    assert!(boxes.local_slopes.iter().all(|l| (l - d0).abs() < 1e-12));
    assert!((boxes.r2 - 1.0).abs() < 1e-12);
    for partition in [Partition::Box, Partition::Event] {
        let spec = spectrum(&s, &scales, &default_q(), partition).unwrap();
        for (q, z) in spec.q.iter().zip(&spec.zeta) {
            assert!((z - (q - 1.0) * d0).abs() < 1e-10, "{partition:?}: ζ({q}) = {z}");
        }
    }
}

#[test]
fn binomial_cascade_spectrum_is_exact() {
    let p = 0.3f64;
    let s = cascade(14, p);
    let scales: Vec<u64> = (0..8).map(|m| 1u64 << m).collect();
    let q = default_q();
    let spec = spectrum(&s, &scales, &q, Partition::Box).unwrap();
    let zeta = |q: f64| -(p.powf(q) + (1.0 - p).powf(q)).log2();
    let alpha =
        |q: f64| -(p.powf(q) * p.ln() + (1.0 - p).powf(q) * (1.0 - p).ln()) / ((p.powf(q) + (1.0 - p).powf(q)) * std::f64::consts::LN_2);
    let mut worst_legendre = 0.0f64;
    for (k, &qk) in q.iter().enumerate() {
        assert!((spec.zeta[k] - zeta(qk)).abs() < 1e-9, "ζ({qk})");
        // Chhabra–Jensen is exact on a cascade.
        assert!((spec.alpha_cj[k] - alpha(qk)).abs() < 1e-9, "α_cj({qk})");
        assert!((spec.f_cj[k] - (qk * alpha(qk) - zeta(qk))).abs() < 1e-9, "f_cj({qk})");
        worst_legendre = worst_legendre.max((spec.alpha[k] - alpha(qk)).abs());
    }
    // Central differences with Δq = 0.25 err by O(Δq² ζ‴) inside (8.8e-4 measured), O(Δq ζ″)
    // at the two ends (2.0e-3 measured, where ζ is nearly straight).
    let interior = (1..q.len() - 1).map(|k| (spec.alpha[k] - alpha(q[k])).abs()).fold(0.0, f64::max);
    assert!(interior < 1.5e-3, "interior Legendre error {interior}");
    assert!(worst_legendre < 4e-3, "end-point Legendre error {worst_legendre}");
    // The peak of f(α) is the support's dimension, 1.
    let peak = spec.f_cj.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    assert!((peak - 1.0).abs() < 1e-9);
}

#[test]
fn constant_flux_is_one_dimensional_and_monofractal() {
    let s = vec![3.0; 4096];
    let scales = default_scales(s.len());
    assert_eq!(scales, vec![1, 2, 4, 8, 16, 32, 64, 128, 256]);
    let boxes = box_counting(&s, &scales).unwrap();
    assert!((boxes.d0 - 1.0).abs() < 1e-12);
    let spec = spectrum(&s, &scales, &default_q(), Partition::Box).unwrap();
    for k in 0..spec.q.len() {
        assert!((spec.zeta[k] - (spec.q[k] - 1.0)).abs() < 1e-10);
        assert!((spec.alpha[k] - 1.0).abs() < 1e-9 && (spec.f[k] - 1.0).abs() < 1e-9);
        assert!((spec.alpha_cj[k] - 1.0).abs() < 1e-9 && (spec.f_cj[k] - 1.0).abs() < 1e-9);
    }
}

#[test]
fn plateaus_include_the_runs_at_the_ends() {
    let s = [0.0, 0.0, 1.0, 0.0, 2.0, 0.0, 0.0, 0.0];
    assert_eq!(plateaus(&s), vec![2, 1, 3]);
    // r = 1: plateaus longer than 1 hold 5 steps, N = (8 − 5)/1; r = 2: only the 3-run, N = 5/2.
    let boxes = box_counting(&s, &[1, 2]).unwrap();
    assert_eq!(boxes.cover_counts, vec![3.0, 2.5]);
}

#[test]
fn bad_series_are_refused() {
    assert_eq!(box_counting(&[], &[1, 2]), Err(FluxError::Empty));
    assert_eq!(box_counting(&[0.0; 40], &[1, 2]), Err(FluxError::NoTransport));
    assert_eq!(box_counting(&[1.0; 40], &[1, 64]), Err(FluxError::BadScale { scale: 64, length: 40 }));
    assert_eq!(box_counting(&[1.0; 40], &[2]), Err(FluxError::TooFewScales(1)));
}
