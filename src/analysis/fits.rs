//! Maximum-likelihood fits of the activity: Gamma (PAPER.md Eq. 8) and negative binomial,
//! exactly as ANALYSIS.md §5 prescribes.

use super::special::{digamma, trigamma};

/// Gamma fit f(x | k, β) = x^{k−1} e^{−x/β} / (β^k Γ(k)), location fixed at 0.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct GammaFit {
    /// Shape k.
    pub k: f64,
    /// Scale β (in the unit of the data).
    pub beta: f64,
    /// Standard error of k (Fisher information).
    pub k_stderr: f64,
    /// Standard error of β.
    pub beta_stderr: f64,
    /// Samples fitted (the positive ones).
    pub n_fitted: usize,
    /// Fraction of the samples that were zero and left out of the fit.
    pub zero_fraction: f64,
}

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
/// Why a fit could not be made.
pub enum FitError {
    #[error("no samples to fit")]
    /// No samples.
    Empty,
    #[error("sample {index} is {value}: the Gamma distribution needs values ≥ 0")]
    /// A negative sample.
    Negative {
        /// Its place.
        index: usize,
        /// Its value.
        value: f64,
    },
    #[error("every sample is zero: nothing to fit")]
    /// Every sample is zero.
    AllZero,
    #[error("all {0} positive samples are equal: the Gamma MLE has no finite shape")]
    /// Every positive sample has the same value.
    AllEqual(usize),
}

/// The Gamma MLE. Zeros are left out and counted (never shifted): a Gamma law has no mass at 0.
pub fn fit_gamma(samples: &[f64]) -> Result<GammaFit, FitError> {
    if samples.is_empty() {
        return Err(FitError::Empty);
    }
    if let Some((index, &value)) = samples.iter().enumerate().find(|(_, &x)| x.is_nan() || x < 0.0) {
        return Err(FitError::Negative { index, value });
    }
    let positive: Vec<f64> = samples.iter().cloned().filter(|&x| x > 0.0).collect();
    if positive.is_empty() {
        return Err(FitError::AllZero);
    }
    let n = positive.len() as f64;
    let mean = positive.iter().sum::<f64>() / n;
    let mean_log = positive.iter().map(|x| x.ln()).sum::<f64>() / n;
    let s = mean.ln() - mean_log;
    if s.is_nan() || s <= 1e-14 {
        return Err(FitError::AllEqual(positive.len()));
    }
    // ln k − ψ(k) decreases monotonically from +∞ to 0: bracket the root around the
    // closed-form start, bisect, then polish with Newton.
    let g = |k: f64| k.ln() - digamma(k) - s;
    let k0 = (3.0 - s + ((s - 3.0).powi(2) + 24.0 * s).sqrt()) / (12.0 * s);
    let (mut lo, mut hi) = (0.5 * k0, 2.0 * k0);
    while g(lo) < 0.0 {
        lo *= 0.5;
    }
    while g(hi) > 0.0 {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) > 0.0 {
            lo = mid
        } else {
            hi = mid
        }
        if hi - lo <= 1e-13 * hi {
            break;
        }
    }
    let mut k = 0.5 * (lo + hi);
    for _ in 0..3 {
        let step = g(k) / (1.0 / k - trigamma(k));
        if (k - step) > 0.0 {
            k -= step;
        }
    }
    let beta = mean / k;
    let information = n * (k * trigamma(k) - 1.0);
    Ok(GammaFit {
        k,
        beta,
        k_stderr: (k / information).sqrt(),
        beta_stderr: (beta * beta * trigamma(k) / information).sqrt(),
        n_fitted: positive.len(),
        zero_fraction: (samples.len() - positive.len()) as f64 / samples.len() as f64,
    })
}

/// Negative binomial P(x) = Γ(x + r)/(Γ(r) x!) p^r (1 − p)^x on x = 0, 1, 2, …
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct NegativeBinomialFit {
    /// Shape r.
    pub r: f64,
    /// Probability p.
    pub p: f64,
}

/// The NB MLE, or why it has none: with the population variance not above the mean the
/// likelihood grows without bound as r → ∞ (the Poisson limit).
pub fn fit_negative_binomial(counts: &[u64]) -> Result<NegativeBinomialFit, String> {
    if counts.is_empty() {
        return Err("no samples to fit".into());
    }
    let n = counts.len() as f64;
    let mean = counts.iter().sum::<u64>() as f64 / n;
    let variance = counts.iter().map(|&x| (x as f64 - mean).powi(2)).sum::<f64>() / n;
    if variance <= mean {
        return Err(format!("the population variance {variance:.6} does not exceed the mean {mean:.6}: no finite MLE (the Poisson limit)"));
    }
    // G_j = #{x_i > j}, for j = 0 .. max − 1.
    let max = *counts.iter().max().expect("non-empty") as usize;
    let mut exceed = vec![0u64; max + 1];
    for &x in counts {
        exceed[x as usize] += 1;
    }
    let mut above = 0u64;
    let mut g_j = vec![0.0; max];
    for j in (0..max).rev() {
        above += exceed[j + 1];
        g_j[j] = above as f64;
    }
    // The profile score, Σ_j G_j/(r + j) + n ln(r/(r + x̄)): positive as r → 0, negative (→ 0⁻)
    // as r → ∞ when the variance exceeds the mean.
    let score = |r: f64| g_j.iter().enumerate().map(|(j, &g)| g / (r + j as f64)).sum::<f64>() + n * (r / (r + mean)).ln();
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    while score(lo.exp()) <= 0.0 {
        lo -= 1.0;
    }
    while score(hi.exp()) > 0.0 {
        hi += 1.0;
        if hi > 60.0 {
            return Err("the score does not change sign below r = e^60".into());
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if score(mid.exp()) > 0.0 {
            lo = mid
        } else {
            hi = mid
        }
        if hi - lo < 1e-14 {
            break;
        }
    }
    let r = (0.5 * (lo + hi)).exp();
    Ok(NegativeBinomialFit { r, p: r / (r + mean) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_fit_refuses_what_it_cannot_fit() {
        assert_eq!(fit_gamma(&[]), Err(FitError::Empty));
        assert_eq!(fit_gamma(&[1.0, -2.0]), Err(FitError::Negative { index: 1, value: -2.0 }));
        assert_eq!(fit_gamma(&[0.0, 0.0]), Err(FitError::AllZero));
        assert_eq!(fit_gamma(&[3.0, 3.0, 0.0]), Err(FitError::AllEqual(2)));
    }

    /// The MLE solves its score equations: ψ(k) + ln β = mean ln x and k β = x̄.
    #[test]
    fn gamma_fit_satisfies_the_score_equations() {
        let x = [0.3, 1.7, 2.2, 0.05, 4.1, 0.9, 0.0, 1.1];
        let fit = fit_gamma(&x).unwrap();
        let positive: Vec<f64> = x.iter().cloned().filter(|&v| v > 0.0).collect();
        let n = positive.len() as f64;
        let mean_log = positive.iter().map(|v| v.ln()).sum::<f64>() / n;
        assert!((digamma(fit.k) + fit.beta.ln() - mean_log).abs() < 1e-12);
        assert!((fit.k * fit.beta - positive.iter().sum::<f64>() / n).abs() < 1e-12);
        assert_eq!(fit.n_fitted, 7);
        assert!((fit.zero_fraction - 1.0 / 8.0).abs() < 1e-15);
    }

    #[test]
    fn negative_binomial_reports_the_poisson_limit() {
        assert!(fit_negative_binomial(&[2, 2, 2, 3, 1]).unwrap_err().contains("Poisson limit"));
    }
}
