//! The low-storage third-order Runge–Kutta scheme with Crank–Nicolson viscous terms of
//! Spalart, Moser & Rogers (1991, J. Comput. Phys. 96:297), as used by Richter & Sullivan's
//! code that PAPER.md names. Substep k advances
//! (I − α_k Δt L) u^k = (I + α_k Δt L) u^{k−1} + Δt (γ_k N^{k−1} + ζ_k N^{k−2}),
//! with α_k = (γ_k + ζ_k)/2: third order for the explicit part N, second for the implicit L.

/// γ_k, weight of the newest explicit term.
pub const GAMMA: [f64; 3] = [8.0 / 15.0, 5.0 / 12.0, 3.0 / 4.0];
/// ζ_k, weight of the previous substep's explicit term.
pub const ZETA: [f64; 3] = [0.0, -17.0 / 60.0, -5.0 / 12.0];
/// α_k = (γ_k + ζ_k)/2, the Crank–Nicolson weight of each substep.
pub const ALPHA: [f64; 3] = [4.0 / 15.0, 1.0 / 15.0, 1.0 / 6.0];

#[cfg(test)]
mod tests {
    use super::*;

    /// The substeps span the step (Σ γ + ζ = 1), and α is half of each substep's span.
    #[test]
    fn coefficients_are_consistent() {
        let span: f64 = GAMMA.iter().zip(&ZETA).map(|(g, z)| g + z).sum();
        assert!((span - 1.0).abs() < 1e-15);
        for k in 0..3 {
            assert!((ALPHA[k] - 0.5 * (GAMMA[k] + ZETA[k])).abs() < 1e-15);
        }
    }

    /// Third order for an explicit ODE u' = λu: the error at t = 1 falls by 8 when Δt halves.
    #[test]
    fn explicit_part_is_third_order() {
        let error = |steps: usize| {
            let dt = 1.0 / steps as f64;
            let (mut u, lambda) = (1.0f64, -1.3);
            for _ in 0..steps {
                let mut previous = 0.0;
                for k in 0..3 {
                    let n = lambda * u;
                    u += dt * (GAMMA[k] * n + ZETA[k] * previous);
                    previous = n;
                }
            }
            (u - lambda.exp()).abs()
        };
        let ratio = error(40) / error(80);
        assert!((ratio - 8.0).abs() < 0.3, "ratio {ratio}");
    }
}
