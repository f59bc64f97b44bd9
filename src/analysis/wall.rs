//! Mean-flow statistics in wall units: Spalding's law of the wall (the comparison of
//! PAPER.md's unladen profile) and the folding of a closed channel's two halves.

/// z+ of Spalding's law at u+ (κ = 0.41, B = 5.0 by default in PAPER.md):
/// z+ = u+ + e^{−κB}[e^{κu+} − 1 − κu+ − (κu+)²/2 − (κu+)³/6].
pub fn spalding_z_plus(u_plus: f64, kappa: f64, b: f64) -> f64 {
    let k = kappa * u_plus;
    u_plus + (-kappa * b).exp() * (k.exp() - 1.0 - k - k * k / 2.0 - k * k * k / 6.0)
}

/// u+ of Spalding's law at z+ ≥ 0 (z+(u+) is increasing).
pub fn spalding_u_plus(z_plus: f64, kappa: f64, b: f64) -> f64 {
    super::special::increasing_root(|u| spalding_z_plus(u, kappa, b), z_plus)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The viscous sublayer u+ = z+ and the log law u+ = ln(z+)/κ + B are its two limits.
    #[test]
    fn spalding_has_both_limits_and_inverts() {
        assert!((spalding_u_plus(0.5, 0.41, 5.0) - 0.5).abs() < 2e-3);
        let z = 5000.0;
        assert!((spalding_u_plus(z, 0.41, 5.0) - (z.ln() / 0.41 + 5.0)).abs() < 0.02);
        for u in [0.3, 4.0, 11.0, 19.0] {
            assert!((spalding_u_plus(spalding_z_plus(u, 0.41, 5.0), 0.41, 5.0) - u).abs() < 1e-10);
        }
    }
}
