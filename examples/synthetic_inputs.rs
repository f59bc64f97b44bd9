//! Writes the inputs with known answers for `bedload analyze` that are shipped in
//! `examples/inputs/` (the default folder; give another to write elsewhere):
//!
//! * `cantor_flux.txt`: a Cantor staircase of 3^9 steps, D0 = ln 2/ln 3 = 0.6309;
//! * `cascade_flux.txt`: a binomial cascade (p = 0.3) of 2^14 steps in integer counts
//!   (10⁶ × the mass, rounded), multifractal: ζ(q) = −log2(0.3^q + 0.7^q) where the
//!   rounding does not matter (q ≥ 0);
//! * `activity.txt`: 20,000 counts from a negative binomial with r = 0.7, p = 0.05 (a
//!   Gamma–Poisson mixture with k = 0.7, β = 19);
//! * `trajectories.csv`: 12 grains over 4 s at 100 Hz in a 0.1 m periodic channel, resting
//!   and hopping in turn.
//!
//! Run: `cargo run --release --example synthetic_inputs` (under a second; the same bits each
//! time). `examples/analyze_all.sh` runs every `analyze` mode on them.

use bedload::rng::SplitMix64;
use std::fmt::Write as _;
use std::path::PathBuf;

fn main() -> std::io::Result<()> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "examples/inputs".into()));
    std::fs::create_dir_all(&dir)?;
    let cantor: Vec<String> = (0..3u64.pow(9))
        .map(|mut n| {
            while n > 0 {
                if n % 3 == 1 {
                    return "0".into();
                }
                n /= 3;
            }
            "1".into()
        })
        .collect();
    std::fs::write(dir.join("cantor_flux.txt"), cantor.join("\n") + "\n")?;

    let cascade: Vec<String> = (0..1u64 << 14)
        .map(|n| {
            let mass: f64 = (0..14).map(|b| if n >> b & 1 == 0 { 0.3 } else { 0.7 }).product();
            ((mass * 1e6).round() as u64).to_string()
        })
        .collect();
    std::fs::write(dir.join("cascade_flux.txt"), cascade.join("\n") + "\n")?;

    let mut rng = SplitMix64::new(2016);
    let activity: Vec<String> = (0..20_000)
        .map(|_| {
            let lambda = rng.gamma(0.7, 0.95 / 0.05);
            rng.poisson(lambda).to_string()
        })
        .collect();
    std::fs::write(dir.join("activity.txt"), activity.join("\n") + "\n")?;

    let (lx, dt) = (0.1, 0.01);
    let mut csv = String::from("particle_id,t,x,y,z,u,v,w\n");
    for p in 0..12u64 {
        let (mut x, mut hopping, mut u) = (rng.uniform() * lx, false, 0.0);
        for n in 0..400 {
            // Switch between rest and a hop now and then; hops run at ~5 cm/s.
            if rng.uniform() < if hopping { 0.08 } else { 0.03 } {
                hopping = !hopping;
            }
            let target = if hopping { 0.05 + 0.015 * rng.normal() } else { 0.0 };
            u = 0.5 * u + 0.5 * target + 0.001 * rng.normal();
            let v = 0.003 * rng.normal();
            let w = if hopping { 0.004 * rng.normal() + 0.001 } else { 0.001 * rng.normal() };
            let _ = writeln!(csv, "{p},{:.4},{:.7},{:.6},{:.6},{u:.6},{v:.6},{w:.6}", n as f64 * dt, x, 0.03, 0.0008);
            x = (x + u * dt).rem_euclid(lx);
        }
    }
    std::fs::write(dir.join("trajectories.csv"), csv)?;
    println!("wrote {}/cantor_flux.txt, cascade_flux.txt, activity.txt, trajectories.csv", dir.display());
    Ok(())
}
