use bedload::flow::spectral::HorizontalTransform;
use rustfft::num_complex::Complex64;
use std::time::Instant;
fn main() {
    let (nx, ny, nz) = (128, 256, 128);
    let t = HorizontalTransform::new(nx, ny, nz + 1, 0.12, 0.06);
    let modes = t.modes();
    let stride = 7 * nz + 2;
    let mut data = vec![Complex64::new(0.0, 0.0); modes.len() * stride];
    let phys: Vec<f64> = (0..nx * ny * nz).map(|k| ((k * 7919) % 1000) as f64 * 1e-3).collect();
    let mut out = vec![0.0; phys.len()];
    let mut staging = vec![Complex64::new(0.0, 0.0); nz * t.plane_len()];
    let mut full = vec![Complex64::new(0.0, 0.0); nz * t.plane_len()];
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    pool.install(|| {
        for _ in 0..2 {
            let s = Instant::now();
            for _ in 0..5 {
                t.to_spectral(&modes, &phys, 0..nz, &mut data, stride, 0, &mut staging);
            }
            let a = s.elapsed().as_secs_f64() / 5.0;
            let s = Instant::now();
            for _ in 0..5 {
                t.to_physical(&modes, &data, stride, 0, 0..nz, &mut out, &mut staging);
            }
            let b = s.elapsed().as_secs_f64() / 5.0;
            let s = Instant::now();
            for _ in 0..5 {
                t.forward(&phys[..], &mut full[..]);
            }
            let c = s.elapsed().as_secs_f64() / 5.0;
            let s = Instant::now();
            for _ in 0..5 {
                t.inverse(&mut full, &mut out);
            }
            let d = s.elapsed().as_secs_f64() / 5.0;
            println!(
                "to_spectral {:.2} ms, to_physical {:.2} ms, full forward {:.2} ms, full inverse {:.2} ms",
                a * 1e3,
                b * 1e3,
                c * 1e3,
                d * 1e3
            );
        }
    });
}
