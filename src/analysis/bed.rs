//! Where the mobile bed's surface is (issue 14, part 2: the height at which the bed's shear
//! stress is taken). The solid fraction of the grains, averaged over a window one diameter
//! tall centred at z, is φ_d(z); the surface z_b is the highest z where φ_d falls to half its
//! largest value. A one-diameter window averages out the layering of the packing, so for a
//! bed of full layers the half point is the top of the top layer.

/// The bed surface z_b (m) of grains of radius `radius` with centres at heights `heights`, in
/// a box of horizontal area `area` (m²); None without grains.
pub fn bed_surface(heights: &[f64], radius: f64, area: f64) -> Option<f64> {
    const SLABS_PER_RADIUS: usize = 100;
    let top = heights.iter().cloned().fold(f64::NEG_INFINITY, f64::max) + radius;
    if heights.is_empty() || !top.is_finite() {
        return None;
    }
    let slab = radius / SLABS_PER_RADIUS as f64;
    // Slabs from z = 0 to a whole window above the top, so every window is inside the range.
    let n = (top / slab).ceil() as usize + 2 * SLABS_PER_RADIUS + 1;
    let cap = |h: f64| {
        let h = h.clamp(0.0, 2.0 * radius);
        std::f64::consts::PI * h * h * (3.0 * radius - h) / 3.0
    };
    // volume[k]: solid between k·slab and (k + 1)·slab, each sphere's caps taken exactly.
    let mut volume = vec![0.0; n];
    for &z in heights {
        let bottom = z - radius;
        let first = (bottom.max(0.0) / slab).floor() as usize;
        for (k, v) in volume.iter_mut().enumerate().take((first + 2 * SLABS_PER_RADIUS + 1).min(n)).skip(first) {
            *v += cap((k + 1) as f64 * slab - bottom) - cap(k as f64 * slab - bottom);
        }
    }
    let mut below = vec![0.0; n + 1];
    for k in 0..n {
        below[k + 1] = below[k] + volume[k];
    }
    // φ_d at the slab boundary k·slab, over the window [k − 100, k + 100] slabs (cut at z = 0).
    let window = |k: usize| (below[(k + SLABS_PER_RADIUS).min(n)] - below[k.saturating_sub(SLABS_PER_RADIUS)]) / (area * 2.0 * radius);
    let largest = (0..=n).map(window).fold(0.0, f64::max);
    let half = 0.5 * largest;
    let k = (0..=n).rev().find(|&k| window(k) >= half)?;
    // Between k and k + 1 the window falls through the half: interpolate.
    let (a, b) = (window(k), window((k + 1).min(n)));
    let t = if a > b { (a - half) / (a - b) } else { 0.0 };
    Some((k as f64 + t.clamp(0.0, 1.0)) * slab)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// L full layers of a simple cubic lattice (spacing d): the surface is the top of the top
    /// layer, L d, for any L, and it does not depend on where in a layer the grains sit
    /// horizontally (only heights count).
    #[test]
    fn a_lattice_bed_has_its_surface_at_the_top_of_its_top_layer() {
        let r = 4e-4;
        for layers in [1, 3, 6] {
            let heights: Vec<f64> = (0..layers).flat_map(|j| std::iter::repeat_n(r + 2.0 * r * j as f64, 100)).collect();
            let z = bed_surface(&heights, r, 100.0 * 4.0 * r * r).unwrap();
            assert!((z - 2.0 * r * layers as f64).abs() < 1e-3 * r, "{layers} layers: z_b = {z}, expected {}", 2.0 * r * layers as f64);
        }
        // A sparse top layer (a tenth of the grains) lowers the surface to the full layers' top
        // plus less than a radius; grains saltating far above do not count.
        let mut heights: Vec<f64> = (0..4).flat_map(|j| std::iter::repeat_n(r + 2.0 * r * j as f64, 100)).collect();
        heights.extend(std::iter::repeat_n(r + 8.0 * r, 10));
        heights.push(40.0 * r);
        let z = bed_surface(&heights, r, 100.0 * 4.0 * r * r).unwrap();
        assert!(z > 8.0 * r && z < 9.0 * r, "z_b = {z}");
        assert_eq!(bed_surface(&[], r, 1.0), None);
    }
}
