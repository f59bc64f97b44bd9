//! The Hertz–Mindlin law against Hertz theory and the input restitution (PAPER.md
//! Appendix 1), at the kernel level and through the engine.

mod common;
use bedload::contact::{hertz_contact_time, hertz_peak_force, hertz_peak_overlap, MaterialProperties, PairConstants};
use bedload::impact::head_on_impact;
use common::*;

fn constants(e: f64) -> PairConstants {
    let m = MaterialProperties { youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: e, friction: 0.6 };
    PairConstants::between(&m, &m, false)
}

/// Measured restitution converges to the input e as Δt_p shrinks. Errors fall at first order
/// (the damping sees the half-step velocity, as in LIGGGHTS); the Richardson limit of two
/// fine steps is within 0.1 % of the input e for e = 0.01, 0.5 and 0.9.
#[test]
fn restitution_converges_to_the_input_value() {
    let (r, m) = (RADIUS, mass());
    for e in [0.01, 0.5, 0.9] {
        let c = constants(e);
        for (label, rs, ms) in [("wall", r, m), ("grain", 0.5 * r, 0.5 * m)] {
            let measured = |dt: f64| head_on_impact(&c, rs, ms, 0.1, dt, false).restitution;
            let (fine, finer) = (measured(1e-7), measured(5e-8));
            let limit = 2.0 * finer - fine;
            assert!((limit - e).abs() < 1e-3 * e, "{label} e = {e}: Richardson limit {limit}");
            if e == 0.01 {
                // First order: halving Δt_p halves the error.
                let (coarse, half) = (measured(1e-6) - limit, measured(5e-7) - limit);
                let ratio = coarse / half;
                assert!((1.8..2.2).contains(&ratio), "{label}: error ratio {ratio}");
            }
        }
    }
}

/// At the default step (Auto(0.02) of the 1 m/s contact time, 7.9e-7 s here) the errors
/// are those of the README table: e = 0.5 and 0.9 within 0.2 %, the hard e = 0.01 within
/// 12 % (11.4 % measured), and within 1 % with the velocity predictor.
#[test]
fn restitution_at_the_default_step() {
    let (r, m) = (RADIUS, mass());
    let dt = 0.02 * hertz_contact_time(0.5 * m, 0.5 * r, constants(0.5).effective_youngs, 1.0);
    for (e, predict, tolerance) in [(0.5, false, 2e-3), (0.9, false, 2e-3), (0.01, false, 0.12), (0.01, true, 0.01)] {
        let measured = head_on_impact(&constants(e), r, m, 0.1, dt, predict).restitution;
        assert!(((measured - e) / e).abs() < tolerance, "e = {e} (predict {predict}): measured {measured} at dt {dt:e}");
    }
}

/// e = 1: contact duration and peak force against the Hertz solution, energy recovered.
#[test]
fn elastic_hertz_impact() {
    let c = constants(1.0);
    let (r, m) = (0.5 * RADIUS, 0.5 * mass());
    for speed in [0.05, 0.3, 1.0] {
        let tc = hertz_contact_time(m, r, c.effective_youngs, speed);
        let result = head_on_impact(&c, r, m, speed, tc / 2000.0, false);
        assert!((result.duration / tc - 1.0).abs() < 2e-3, "duration {} vs {tc}", result.duration);
        let f = hertz_peak_force(m, r, c.effective_youngs, speed);
        assert!((result.peak_force / f - 1.0).abs() < 1e-4, "peak force {} vs {f}", result.peak_force);
        let d = hertz_peak_overlap(m, r, c.effective_youngs, speed);
        assert!((result.peak_overlap / d - 1.0).abs() < 1e-4);
        assert!((result.restitution - 1.0).abs() < 1e-5, "restitution {}", result.restitution);
    }
}

/// Two grains meeting head-on through the whole engine: the rebound speed ratio is the
/// kernel's, and momentum is conserved to round-off.
#[test]
fn grain_grain_impact_through_the_engine() {
    for e in [0.01, 0.5, 0.9] {
        let placement = "List([GrainInit(position: (0.0045, 0.005, 0.005), velocity: (0.05, 0, 0)), GrainInit(position: (0.0055, 0.005, 0.005), velocity: (-0.05, 0, 0))])";
        let text = scene(
            "pair",
            (0.01, 0.01, 0.01),
            e,
            placement,
            "gravity: (0, 0, 0), time: TimeStepping(dem_step: Fixed(5e-7), duration: 0.01)",
        );
        let mut sim = build(&text);
        sim.run_until(0.01).unwrap();
        let g = sim.grains();
        let measured = (g.velocities[1].x - g.velocities[0].x) / 0.1;
        let kernel = head_on_impact(&constants(e), 0.5 * RADIUS, 0.5 * mass(), 0.1, 5e-7, false).restitution;
        assert!((measured - kernel).abs() < 1e-3 * kernel, "e = {e}: engine {measured}, kernel {kernel}");
        assert!((g.velocities[0].x + g.velocities[1].x).abs() < 1e-15);
    }
}
