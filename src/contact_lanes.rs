//! The grain–grain contacts of many pairs evaluated together, field by field, so that the
//! square roots and divisions of independent pairs share SIMD lanes (AVX2 where the CPU has
//! it). Each lane performs the operations of `contact_forces::touching`,
//! `contact::contact_point_velocity` and `contact::hertz_mindlin` (González et al. 2016,
//! Appendix 1, Eqs. 15–23) in their order and without fused multiply-adds, so a pair's force,
//! arm and history have the bits they have there; where the CPU lacks AVX2 the lanes are
//! evaluated by those functions themselves.

use crate::contact::{contact_point_velocity, hertz_mindlin, ContactGeometry, PairCoefficients};
use glam::DVec3;

/// Pairs per SIMD vector of f64 (AVX2).
const LANES: usize = 4;
/// Pairs a buffer holds: the touching pairs of a group of rows.
pub const CAPACITY: usize = 128;

type Field = [f64; CAPACITY];

/// The touching pairs of a group of rows: what each pair's law reads, and what it gives. The
/// walk over the rows writes each listed pair's geometry (`push_if`), and the motion is added for
/// the touching ones alone (`set_motion`): about half of the listed pairs do not touch, and
/// their stores and their partners' velocity loads were a fifth of the pass.
pub struct PairLanes {
    len: usize,
    /// The pair's slot in the half list.
    slot: [u32; CAPACITY],
    /// The row's grain.
    row: [u32; CAPACITY],
    /// x_i − x_j, minimum image (m).
    separation: [Field; 3],
    radius_i: Field,
    radius_j: Field,
    /// v_i − v_j (m/s).
    velocity_difference: [Field; 3],
    angular_i: [Field; 3],
    angular_j: [Field; 3],
    /// ξ, the tangential history: read, then advanced.
    history: [Field; 3],
    /// The force on grain i (N).
    force: [Field; 3],
    /// n × F_t.
    arm: [Field; 3],
    /// δ_n / 2 (m).
    half_overlap: Field,
}

impl PairLanes {
    /// An empty buffer, on the heap (it is some 27 KB).
    pub fn new() -> Box<Self> {
        let zero = [0.0; CAPACITY];
        Box::new(PairLanes {
            len: 0,
            slot: [0; CAPACITY],
            row: [0; CAPACITY],
            separation: [zero; 3],
            radius_i: zero,
            radius_j: zero,
            velocity_difference: [zero; 3],
            angular_i: [zero; 3],
            angular_j: [zero; 3],
            history: [zero; 3],
            force: [zero; 3],
            arm: [zero; 3],
            half_overlap: zero,
        })
    }

    /// Pairs held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no pair is held.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Drop every pair.
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Add a pair of row `row`'s grain if it `touches` (room for it checked by the caller
    /// against `CAPACITY`): its geometry and history, the motion to follow (`set_motion`). It is
    /// written either way, and kept by counting it: whether a listed pair touches is about as
    /// likely as not, so a branch on it would be mispredicted as often.
    #[inline(always)]
    pub fn push_if(&mut self, touches: bool, slot: usize, row: usize, separation: DVec3, radius_j: f64, history: DVec3) {
        let l = self.len;
        self.len += touches as usize;
        self.slot[l] = slot as u32;
        self.row[l] = row as u32;
        for c in 0..3 {
            self.separation[c][l] = separation[c];
            self.history[c][l] = history[c];
        }
        self.radius_j[l] = radius_j;
    }

    /// Pair l's radius R_i and motion: v_i − v_j and both spins.
    #[inline(always)]
    pub fn set_motion(&mut self, l: usize, radius_i: f64, velocity_difference: DVec3, (angular_i, angular_j): (DVec3, DVec3)) {
        for c in 0..3 {
            self.velocity_difference[c][l] = velocity_difference[c];
            self.angular_i[c][l] = angular_i[c];
            self.angular_j[c][l] = angular_j[c];
        }
        self.radius_i[l] = radius_i;
    }

    /// Pair l's slot, force on grain i, arm n × F_t, δ_n / 2 and advanced history.
    #[inline(always)]
    pub fn result(&self, l: usize) -> (usize, DVec3, DVec3, f64, DVec3) {
        let v = |f: &[Field; 3]| DVec3::new(f[0][l], f[1][l], f[2][l]);
        (self.slot[l] as usize, v(&self.force), v(&self.arm), self.half_overlap[l], v(&self.history))
    }

    /// Pair l's slot in the half list.
    #[inline(always)]
    pub fn slot(&self, l: usize) -> usize {
        self.slot[l] as usize
    }

    /// Pair l's row: its first grain.
    #[inline(always)]
    pub fn row(&self, l: usize) -> usize {
        self.row[l] as usize
    }

    /// The radius of pair l's second grain.
    #[inline(always)]
    pub fn radius_j(&self, l: usize) -> f64 {
        self.radius_j[l]
    }

    /// Evaluate every pair held, all of the same kind (`pair`), the histories advancing by `dt`.
    pub fn evaluate(&mut self, pair: &PairCoefficients, dt: f64) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            self.pad();
            // SAFETY: the CPU has AVX2 (checked above).
            unsafe { self.evaluate_avx2(pair, dt) };
            return;
        }
        self.evaluate_each(pair, dt);
    }

    /// The lanes one by one, through the scalar law.
    fn evaluate_each(&mut self, pair: &PairCoefficients, dt: f64) {
        for l in 0..self.len {
            let v = |f: &[Field; 3]| DVec3::new(f[0][l], f[1][l], f[2][l]);
            let separation = v(&self.separation);
            let distance = separation.length_squared().sqrt();
            let normal = separation * (1.0 / distance);
            let overlap = (self.radius_i[l] + self.radius_j[l]) - distance;
            let relative_velocity = contact_point_velocity(
                normal,
                v(&self.velocity_difference),
                DVec3::ZERO,
                self.radius_i[l] - 0.5 * overlap,
                v(&self.angular_i),
                self.radius_j[l] - 0.5 * overlap,
                v(&self.angular_j),
            );
            let mut history = v(&self.history);
            let c = hertz_mindlin(&ContactGeometry { normal, overlap, relative_velocity }, pair, &mut history, dt);
            let (force, arm) = (c.normal_force + c.tangential_force, normal.cross(c.tangential_force));
            for k in 0..3 {
                self.history[k][l] = history[k];
                self.force[k][l] = force[k];
                self.arm[k][l] = arm[k];
            }
            self.half_overlap[l] = 0.5 * overlap;
        }
    }

    /// Fill the lanes after the last pair up to a whole vector with a harmless touching pair.
    fn pad(&mut self) {
        for l in self.len..self.len.div_ceil(LANES) * LANES {
            for c in 0..3 {
                self.separation[c][l] = if c == 0 { 1.0 } else { 0.0 };
                self.velocity_difference[c][l] = 0.0;
                self.angular_i[c][l] = 0.0;
                self.angular_j[c][l] = 0.0;
                self.history[c][l] = 0.0;
            }
            self.radius_i[l] = 1.0;
            self.radius_j[l] = 1.0;
        }
    }

    /// `evaluate_each` four pairs at a time: the same operations, in vectors.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn evaluate_avx2(&mut self, pair: &PairCoefficients, dt: f64) {
        use std::arch::x86_64::*;
        type V = __m256d;
        type V3 = [V; 3];
        let add = |a: V, b: V| _mm256_add_pd(a, b);
        let sub = |a: V, b: V| _mm256_sub_pd(a, b);
        let mul = |a: V, b: V| _mm256_mul_pd(a, b);
        let div = |a: V, b: V| _mm256_div_pd(a, b);
        let splat = |x: f64| _mm256_set1_pd(x);
        let sign = splat(-0.0);
        let neg = |a: V| _mm256_xor_pd(a, sign);
        // glam's dot and cross, term for term.
        let dot = |a: V3, b: V3| add(add(mul(a[0], b[0]), mul(a[1], b[1])), mul(a[2], b[2]));
        let cross = |a: V3, b: V3| {
            [sub(mul(a[1], b[2]), mul(b[1], a[2])), sub(mul(a[2], b[0]), mul(b[2], a[0])), sub(mul(a[0], b[1]), mul(b[0], a[1]))]
        };
        let scaled = |s: V, a: V3| [mul(s, a[0]), mul(s, a[1]), mul(s, a[2])];
        let minus = |a: V3, b: V3| [sub(a[0], b[0]), sub(a[1], b[1]), sub(a[2], b[2])];
        let (half, zero, one) = (splat(0.5), splat(0.0), splat(1.0));
        let effective_radius = splat(pair.effective_radius);
        let (normal_stiffness, tangential_stiffness) = (splat(pair.normal_stiffness), splat(pair.tangential_stiffness));
        let (normal_damping, tangential_damping) = (splat(pair.normal_damping), splat(pair.tangential_damping));
        let (friction, dt) = (splat(pair.friction), splat(dt));
        let mut l = 0;
        while l < self.len {
            // SAFETY: l + LANES ≤ CAPACITY, the padded length being a multiple of LANES.
            let load = |f: &Field| unsafe { _mm256_loadu_pd(f.as_ptr().add(l)) };
            let load3 = |f: &[Field; 3]| [load(&f[0]), load(&f[1]), load(&f[2])];
            // touching
            let separation = load3(&self.separation);
            let distance = _mm256_sqrt_pd(dot(separation, separation));
            let normal = scaled(div(one, distance), separation);
            let overlap = sub(add(load(&self.radius_i), load(&self.radius_j)), distance);
            // contact_point_velocity
            let (lever_i, lever_j) = (sub(load(&self.radius_i), mul(half, overlap)), sub(load(&self.radius_j), mul(half, overlap)));
            let (wi, wj) = (load3(&self.angular_i), load3(&self.angular_j));
            let arms = [
                add(mul(lever_i, wi[0]), mul(lever_j, wj[0])),
                add(mul(lever_i, wi[1]), mul(lever_j, wj[1])),
                add(mul(lever_i, wi[2]), mul(lever_j, wj[2])),
            ];
            let difference = load3(&self.velocity_difference);
            let turn = cross(normal, arms);
            let relative = [add(difference[0], turn[0]), add(difference[1], turn[1]), add(difference[2], turn[2])];
            // hertz_mindlin
            let contact_radius = _mm256_sqrt_pd(mul(effective_radius, overlap));
            let root = _mm256_sqrt_pd(contact_radius);
            let (kn, kt) = (mul(normal_stiffness, contact_radius), mul(tangential_stiffness, contact_radius));
            let (gn, gt) = (mul(normal_damping, root), mul(tangential_damping, root));
            let normal_speed = dot(relative, normal);
            let tangential_velocity = minus(relative, scaled(normal_speed, normal));
            let mut normal_magnitude = sub(mul(kn, overlap), mul(gn, normal_speed));
            if pair.clip_attractive_normal {
                normal_magnitude = _mm256_blendv_pd(normal_magnitude, zero, _mm256_cmp_pd::<_CMP_LT_OQ>(normal_magnitude, zero));
            }
            let history = load3(&self.history);
            let advanced = [
                add(history[0], mul(tangential_velocity[0], dt)),
                add(history[1], mul(tangential_velocity[1], dt)),
                add(history[2], mul(tangential_velocity[2], dt)),
            ];
            let xi = minus(advanced, scaled(dot(advanced, normal), normal));
            let shear = scaled(neg(kt), xi);
            let limit = mul(friction, _mm256_andnot_pd(sign, normal_magnitude));
            let shear_sq = dot(shear, shear);
            let sliding = _mm256_cmp_pd::<_CMP_GT_OQ>(shear_sq, mul(limit, limit));
            // Both outcomes, then each lane's own: cut back to the Coulomb limit, or damped.
            let cut = scaled(div(limit, _mm256_sqrt_pd(shear_sq)), shear);
            let damped = minus(shear, scaled(gt, tangential_velocity));
            let tangential = [0, 1, 2].map(|c| _mm256_blendv_pd(damped[c], cut[c], sliding));
            let arm = cross(normal, tangential);
            // SAFETY: as for the loads.
            let store = |f: &mut Field, v: V| unsafe { _mm256_storeu_pd(f.as_mut_ptr().add(l), v) };
            for c in 0..3 {
                store(&mut self.history[c], _mm256_blendv_pd(xi[c], div(neg(cut[c]), kt), sliding));
                store(&mut self.force[c], add(mul(normal_magnitude, normal[c]), tangential[c]));
                store(&mut self.arm[c], arm[c]);
            }
            store(&mut self.half_overlap, mul(half, overlap));
            l += LANES;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{MaterialProperties, PairConstants};
    use crate::rng::SplitMix64;

    /// The vectors give each pair the bits of the scalar law (which `evaluate_each` calls):
    /// sliding and sticking pairs, fresh and loaded histories, pulling and pushing normals, the
    /// clip on and off, and a count of pairs that is not a multiple of the vector width.
    #[test]
    fn the_lanes_give_the_scalar_laws_bits() {
        let material = MaterialProperties { youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: 0.01, friction: 0.6 };
        let (radius, mass) = (4e-4, 3.1e-7);
        let mut rng = SplitMix64::new(5);
        let mut vector = |scale: f64| DVec3::new(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5) * scale;
        let pairs: Vec<_> = (0..CAPACITY - 3)
            .map(|k| {
                let direction = vector(1.0).normalize();
                let distance = 2.0 * radius * (1.0 - 0.02 * (k as f64 + 0.5) / CAPACITY as f64);
                // Every third history is fresh; the others reach past the Coulomb limit or not.
                let history = if k % 3 == 0 { DVec3::ZERO } else { vector(if k % 3 == 1 { 1e-5 } else { 1e-8 }) };
                (direction * distance, vector(0.2), (vector(400.0), vector(400.0)), history)
            })
            .collect();
        let (mut sliding, mut sticking) = (0, 0);
        for clip in [false, true] {
            let pair = PairCoefficients::spheres(&PairConstants::between(&material, &material, clip), radius, mass, radius, mass);
            let fill = |lanes: &mut PairLanes| {
                lanes.clear();
                for (k, &(d, dv, spins, history)) in pairs.iter().enumerate() {
                    lanes.push_if(true, k, 0, d, radius, history);
                    lanes.set_motion(k, radius, dv, spins);
                }
            };
            let (mut vectors, mut scalar) = (PairLanes::new(), PairLanes::new());
            fill(&mut vectors);
            fill(&mut scalar);
            vectors.evaluate(&pair, 5e-7);
            scalar.evaluate_each(&pair, 5e-7);
            for l in 0..pairs.len() {
                let (a, b) = (vectors.result(l), scalar.result(l));
                let bits = |(s, f, arm, h, xi): (usize, DVec3, DVec3, f64, DVec3)| {
                    (s, f.to_array().map(f64::to_bits), arm.to_array().map(f64::to_bits), h.to_bits(), xi.to_array().map(f64::to_bits))
                };
                assert_eq!(bits(a), bits(b), "pair {l}, clip {clip}");
                assert!(a.1.is_finite() && a.4.is_finite(), "pair {l}: {a:?}");
                // Sliding: |F_t| at the Coulomb limit μ |F_n| (the tangential part is normal to n).
                let n = pairs[l].0.normalize();
                let (normal_part, total) = (a.1.dot(n), a.1.length());
                let tangential = (total * total - normal_part * normal_part).max(0.0).sqrt();
                if (tangential - 0.6 * normal_part.abs()).abs() < 1e-6 * total {
                    sliding += 1;
                } else {
                    sticking += 1;
                }
            }
        }
        assert!(sliding > 10 && sticking > 10, "{sliding} pairs slide, {sticking} stick");
        #[cfg(target_arch = "x86_64")]
        if !std::arch::is_x86_feature_detected!("avx2") {
            eprintln!("no AVX2 here: both sides took the scalar law");
        }
    }
}
