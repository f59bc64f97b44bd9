//! The second set of reduced cases (`scenes/paper_reduced_fast_case_*.ron`, issue 12) runs at the
//! DEM step its comment claims: Δt_p = Δt/400 with the predicted damping velocity, a step that
//! keeps the head-on restitution error of every e (0.01, 0.5, 0.9) inside the paper's own band
//! (its worst |error|, e = 0.01 plain at 5e-7 s) and resolves a contact by at least 20 steps;
//! and it differs from the first set in nothing else.

use bedload::contact::{MaterialProperties, PairConstants};
use bedload::impact::head_on_impact;
use bedload::scene::{DemStep, FlowStep, Scene};
use bedload::setup::dem::FEW_STEPS_PER_CONTACT;

fn restitution_error(scene: &Scene, e: f64, dt: f64, predict: bool) -> f64 {
    let material = scene.material_spec();
    let m = MaterialProperties {
        youngs_modulus: material.youngs_modulus,
        poisson_ratio: material.poisson_ratio,
        restitution: e,
        friction: material.friction,
    };
    let c = PairConstants::between(&m, &m, scene.contact.clip_attractive_normal);
    let d = scene.grains_spec().diameter;
    let mass = scene.grains_spec().density * std::f64::consts::PI / 6.0 * d.powi(3);
    (head_on_impact(&c, 0.5 * d, mass, 0.1, dt, predict).restitution - e) / e
}

#[test]
fn the_fast_reduced_cases_keep_the_restitution_error_inside_the_papers_band() {
    for case in ["0A", "0B", "1", "2", "3", "4", "5", "6"] {
        let (fast, _) = Scene::from_file(format!("scenes/paper_reduced_fast_case_{case}.ron").as_ref()).unwrap();
        let (paper, _) = Scene::from_file(format!("scenes/paper_reduced_case_{case}.ron").as_ref()).unwrap();
        let (Some(DemStep::Fixed(dt)), Some(DemStep::Fixed(paper_dt))) = (fast.time.dem_step, paper.time.dem_step) else {
            panic!("fixed steps")
        };
        let FlowStep::Fixed(flow_dt) = fast.flow.as_ref().unwrap().step else { panic!("a fixed flow step") };
        assert_eq!((flow_dt / dt).round(), 400.0, "case {case}");
        assert!((flow_dt / dt - 400.0).abs() < 1e-9, "case {case}: Δt/Δt_p = {}", flow_dt / dt);
        assert!(fast.contact.predict_velocity && !paper.contact.predict_velocity);
        let band = [0.01, 0.5, 0.9].iter().map(|&e| restitution_error(&paper, e, paper_dt, false).abs()).fold(0.0, f64::max);
        assert!(band > 0.065 && band < 0.08, "the paper's worst error, e = 0.01, 6.5–8 % across the densities: {band}");
        let errors: Vec<f64> = [0.01, 0.5, 0.9].iter().map(|&e| restitution_error(&fast, e, dt, true)).collect();
        eprintln!(
            "case {case}: band {:.3}%, predicted at {dt:e} s: {:.3}%, {:.3}%, {:.3}%",
            100.0 * band,
            100.0 * errors[0],
            100.0 * errors[1],
            100.0 * errors[2]
        );
        assert!(errors.iter().all(|e| e.abs() <= band), "case {case}: {errors:?}");
        let contact_time = bedload::systems::simulation::Simulation::new(
            bedload::setup::checks::without_missing_inputs(
                &fast,
                &bedload::setup::checks::missing_inputs(&fast, format!("scenes/paper_reduced_fast_case_{case}.ron").as_ref()),
            ),
            String::new(),
            format!("scenes/paper_reduced_fast_case_{case}.ron").as_ref(),
        )
        .unwrap()
        .derived
        .unwrap()
        .contact_time;
        assert!(contact_time / dt >= FEW_STEPS_PER_CONTACT, "case {case}: {} steps per contact", contact_time / dt);
        // Nothing else differs.
        let mut same = fast.clone();
        same.name = paper.name.clone();
        same.time.dem_step = paper.time.dem_step;
        same.contact.predict_velocity = false;
        same.output.path = paper.output.path.clone();
        assert_eq!(same, paper, "case {case}");
    }
}
