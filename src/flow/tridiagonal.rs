//! The Thomas algorithm for a_k x_{k−1} + b_k x_k + c_k x_{k+1} = d_k, with real
//! coefficients and right-hand sides of any type that is a vector space over the reals
//! (f64, or the complex Fourier amplitudes of the pressure).

use std::ops::{Mul, Sub};

/// Solve in place: `rhs` becomes x. `scratch` (length n) is reused so a time step allocates
/// nothing. a[0] and c[n−1] are ignored. No pivoting: meant for diagonally dominant systems.
pub fn solve<T>(a: &[f64], b: &[f64], c: &[f64], rhs: &mut [T], scratch: &mut [f64])
where
    T: Copy + Sub<Output = T> + Mul<f64, Output = T>,
{
    let n = rhs.len();
    scratch[0] = c[0] / b[0];
    rhs[0] = rhs[0] * (1.0 / b[0]);
    for k in 1..n {
        let m = 1.0 / (b[k] - a[k] * scratch[k - 1]);
        scratch[k] = if k + 1 < n { c[k] * m } else { 0.0 };
        rhs[k] = (rhs[k] - rhs[k - 1] * a[k]) * m;
    }
    for k in (0..n - 1).rev() {
        rhs[k] = rhs[k] - rhs[k + 1] * scratch[k];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rustfft::num_complex::Complex64;

    #[test]
    fn solves_a_known_system_real_and_complex() {
        let (a, b, c) = ([0.0, -1.0, 2.0, 0.5], [4.0, 5.0, 6.0, 3.0], [1.0, 1.5, -1.0, 0.0]);
        let x = [1.0, -2.0, 0.5, 3.0];
        let mut d: Vec<f64> =
            (0..4).map(|k| b[k] * x[k] + if k > 0 { a[k] * x[k - 1] } else { 0.0 } + if k < 3 { c[k] * x[k + 1] } else { 0.0 }).collect();
        let mut z: Vec<Complex64> = d.iter().enumerate().map(|(k, &v)| Complex64::new(v, -2.0 * v + k as f64 * 0.0)).collect();
        let mut s = [0.0; 4];
        solve(&a, &b, &c, &mut d, &mut s);
        solve(&a, &b, &c, &mut z, &mut s);
        for k in 0..4 {
            assert!((d[k] - x[k]).abs() < 1e-14);
            assert!((z[k] - Complex64::new(x[k], -2.0 * x[k])).norm() < 1e-14);
        }
    }
}
