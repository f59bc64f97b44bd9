//! Writes a large trajectory CSV for timing `bedload analyze trajectories`: PARTICLES grains ×
//! SAMPLES output times (default 10,000 × 10,000 = 10⁸ samples, about 5.5 GB).
//!
//! Run: `cargo run --release --example large_trajectories -- big.csv [PARTICLES] [SAMPLES]`, then
//! `/usr/bin/time -v bedload analyze trajectories big.csv --lx 0.1 --diameter 0.0008 > /dev/null`.

use bedload::rng::SplitMix64;
use std::io::Write;

fn main() -> std::io::Result<()> {
    let mut args = std::env::args().skip(1);
    let path = args.next().unwrap_or_else(|| "big.csv".into());
    let particles: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(10_000);
    let samples: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(10_000);
    let mut out = std::io::BufWriter::with_capacity(1 << 22, std::fs::File::create(&path)?);
    writeln!(out, "particle_id,t,x,y,z,u,v,w")?;
    let mut rng = SplitMix64::new(1);
    for p in 0..particles {
        let mut x = rng.uniform() * 0.1;
        for n in 0..samples {
            let u = 0.01 + 0.02 * rng.normal();
            writeln!(out, "{p},{:.2},{x:.6},0.01,0.001,{u:.5},{:.5},{:.5}", n as f64 * 0.01, 0.005 * rng.normal(), 0.003 * rng.normal())?;
            x = (x + u * 0.01).rem_euclid(0.1);
        }
    }
    out.flush()?;
    println!("wrote {path}: {} samples", particles * samples);
    Ok(())
}
