//! The range checks of a scene, run when it is parsed: every number, with the field, its
//! line and what is allowed.

use super::*;

impl Scene {
    /// Range checks of every number, before anything is built.
    pub(super) fn validate(&self, text: &str, path: &Path) -> Result<(), SceneError> {
        let fail = |field: &str, value: String, allowed: &str| SceneError::invalid(path, text, field, value, allowed);
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(fail(field, format!("{v:e}"), "must be a finite number > 0"))
            }
        };
        positive("domain.lx", self.domain.lx)?;
        positive("domain.ly", self.domain.ly)?;
        positive("domain.lz", self.domain.lz)?;
        if let Some(grains) = &self.grains {
            // Before the fluid's checks, which compare the two densities.
            positive("grains.diameter", grains.diameter)?;
            positive("grains.density", grains.density)?;
        }
        if let Some(f) = &self.fluid {
            positive("fluid.density", f.density)?;
            positive("fluid.kinematic_viscosity", f.kinematic_viscosity)?;
            if let Some(grains) = &self.grains {
                if f.density >= grains.density {
                    return Err(fail(
                        "fluid.density",
                        format!("{}", f.density),
                        &format!("must be below the grain density {} for grains to settle", grains.density),
                    ));
                }
            }
        }
        let g = self.gravity;
        if !(g.0.is_finite() && g.1.is_finite() && g.2.is_finite()) {
            return Err(fail("gravity", format!("{g:?}"), "must be finite"));
        }
        match (&self.grains, &self.flow) {
            (None, None) => return Err(fail("grains", "absent".into(), "a scene needs grains, a flow, or both")),
            (Some(_), _) if self.material.is_none() => {
                return Err(fail(
                    "material",
                    "absent".into(),
                    "grains need a material (youngs_modulus, poisson_ratio, restitution, friction)",
                ))
            }
            (Some(_), _) if self.time.dem_step.is_none() => {
                return Err(fail(
                    "time.dem_step",
                    "absent".into(),
                    "grains need a DEM step: Fixed(seconds) or Auto(fraction of the contact time)",
                ))
            }
            _ => {}
        }
        if let Some(m) = &self.material {
            positive("material.youngs_modulus", m.youngs_modulus)?;
            if !(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5) {
                return Err(fail("material.poisson_ratio", format!("{}", m.poisson_ratio), "must lie in (−1, 0.5)"));
            }
            if !(m.restitution > 0.0 && m.restitution <= 1.0) {
                return Err(fail("material.restitution", format!("{}", m.restitution), "must lie in (0, 1]"));
            }
            if !(m.friction >= 0.0 && m.friction.is_finite()) {
                return Err(fail("material.friction", format!("{}", m.friction), "must be ≥ 0"));
            }
        }
        if let Some(grains) = &self.grains {
            let d = grains.diameter;
            if let Placement::List(list) = &grains.placement {
                for (k, g) in list.iter().enumerate() {
                    for (what, v) in [("position", g.position), ("velocity", g.velocity), ("angular_velocity", g.angular_velocity)] {
                        if !(v.0.is_finite() && v.1.is_finite() && v.2.is_finite()) {
                            return Err(fail(
                                "grains.placement",
                                format!("grain {k}: {what} ({}, {}, {})", v.0, v.1, v.2),
                                "every component must be a finite number",
                            ));
                        }
                    }
                }
            }
            if let Placement::Random { count, z_min, z_max } = grains.placement {
                if count == 0 {
                    return Err(fail("grains.placement.count", "0".into(), "must be ≥ 1 (leave `grains` out for a flow-only scene)"));
                }
                if !(z_min >= 0.5 * d && z_min <= z_max && z_max <= self.domain.lz - 0.5 * d) {
                    return Err(fail(
                        "grains.placement.z_min",
                        format!("{z_min:e}..{z_max:e}"),
                        &format!("need d/2 = {:e} ≤ z_min ≤ z_max ≤ z_L − d/2 = {:e}", 0.5 * d, self.domain.lz - 0.5 * d),
                    ));
                }
            }
        }
        if let Some(flow) = &self.flow {
            self.validate_flow(flow, &fail)?;
        }
        if let Some(bed) = &self.bed {
            positive("bed.radius", bed.radius)?;
            if let BedLayout::Grid { nx, ny } = bed.layout {
                if nx == 0 || ny == 0 {
                    return Err(fail("bed.layout", format!("Grid(nx: {nx}, ny: {ny})"), "nx and ny must be ≥ 1"));
                }
            }
        }
        match self.time.dem_step {
            Some(DemStep::Fixed(dt)) => positive("time.dem_step", dt)?,
            Some(DemStep::Auto(f)) if !(f > 0.0 && f <= MAX_AUTO_FRACTION) => {
                return Err(fail("time.dem_step", format!("Auto({f})"), "Auto(fraction) needs 0 < fraction ≤ 0.2 of the contact time"));
            }
            _ => {}
        }
        positive("time.duration", self.time.duration)?;
        positive("time.impact_velocity", self.time.impact_velocity)?;
        if let Some(u) = &self.time.until_stationary {
            if self.flow.is_none() || self.grains.is_none() {
                return Err(fail("time.until_stationary", format!("{u:?}"), "needs grains in a flow: the rule judges the transport"));
            }
            let rule = crate::analysis::stationarity::StationarityRule::default();
            let shortest = rule.windows as f64 * rule.min_window;
            if !(u.span >= shortest) {
                return Err(fail(
                    "time.until_stationary.span",
                    u.span.to_string(),
                    &format!("must be at least {shortest} s, the rule's {} windows of {} s", rule.windows, rule.min_window),
                ));
            }
            positive("time.until_stationary.every", u.every)?;
        }
        let c = &self.contact;
        positive("contact.skin_fraction", c.skin_fraction)?;
        if !(c.max_overlap_fraction > 0.0 && c.max_overlap_fraction < 1.0) {
            return Err(fail("contact.max_overlap_fraction", format!("{}", c.max_overlap_fraction), "must lie in (0, 1)"));
        }
        if !(c.initial_overlap_fraction >= 0.0 && c.initial_overlap_fraction < 0.5) {
            return Err(fail("contact.initial_overlap_fraction", format!("{}", c.initial_overlap_fraction), "must lie in [0, 0.5)"));
        }
        if let Some(q) = &c.quiescence {
            positive("contact.quiescence.speed", q.speed)?;
            positive("contact.quiescence.still_time", q.still_time)?;
            positive("contact.quiescence.force_band", q.force_band)?;
        }
        if let Some(dt) = self.output.checkpoint_interval {
            positive("output.checkpoint_interval", dt)?;
        }
        if let Some(dt) = self.output.snapshot_interval {
            positive("output.snapshot_interval", dt)?;
        }
        if let Some(dt) = self.output.series_interval {
            positive("output.series_interval", dt)?;
        }
        let mut seen = Vec::new();
        for f in &self.forces {
            let kind = std::mem::discriminant(f);
            if seen.contains(&kind) {
                return Err(fail("forces", format!("{f:?} twice"), "each force may be listed once"));
            }
            seen.push(kind);
            if let ForceSpec::BodyAcceleration(a) = f {
                if !(a.0.is_finite() && a.1.is_finite() && a.2.is_finite()) {
                    return Err(fail("forces", format!("{f:?}"), "the acceleration must be finite"));
                }
            }
        }
        Ok(())
    }

    fn validate_flow(&self, flow: &FlowSpec, fail: &dyn Fn(&str, String, &str) -> SceneError) -> Result<(), SceneError> {
        if self.fluid.is_none() {
            return Err(fail("fluid", "absent".into(), "a flow needs a fluid (density, kinematic_viscosity)"));
        }
        let FlowGrid { nx, ny, nz } = flow.grid;
        if nx < 4 || ny < 4 || nx % 2 == 1 || ny % 2 == 1 {
            return Err(fail("flow.grid", format!("nx: {nx}, ny: {ny}"), "nx and ny must be even and ≥ 4 (the 2/3 rule keeps n/3 modes)"));
        }
        if nz < 4 {
            return Err(fail("flow.grid.nz", nz.to_string(), "must be ≥ 4 cells"));
        }
        if !(flow.stretching.is_finite() && (0.0..=4.0).contains(&flow.stretching)) {
            return Err(fail("flow.stretching", flow.stretching.to_string(), "must lie in [0, 4] (0: uniform; 1.5–2.5 is typical)"));
        }
        match flow.forcing {
            FlowForcing::BulkVelocity(u) if !(u.is_finite() && u > 0.0) => {
                return Err(fail("flow.forcing", format!("BulkVelocity({u})"), "the bulk velocity must be > 0"))
            }
            FlowForcing::PressureGradient(g) if !g.is_finite() => {
                return Err(fail("flow.forcing", format!("PressureGradient({g})"), "must be finite"))
            }
            _ => {}
        }
        match flow.step {
            FlowStep::Fixed(dt) if !(dt.is_finite() && dt > 0.0) => return Err(fail("flow.step", format!("Fixed({dt})"), "must be > 0")),
            FlowStep::Cfl { cfl, max } if !(cfl > 0.0 && cfl <= crate::flow::solver::CFL_LIMIT && max > 0.0) => {
                return Err(fail(
                    "flow.step",
                    format!("Cfl(cfl: {cfl}, max: {max})"),
                    "need 0 < cfl ≤ √3 (the RK3 limit; 1.0 is safe) and max > 0",
                ))
            }
            _ => {}
        }
        if let FlowInitial::Laminar { perturbation } = flow.initial {
            if !(perturbation.is_finite() && perturbation >= 0.0) {
                return Err(fail("flow.initial", format!("Laminar(perturbation: {perturbation})"), "the perturbation must be ≥ 0"));
            }
        }
        if !(flow.statistics_from.is_finite() && flow.statistics_from >= 0.0) {
            return Err(fail("flow.statistics_from", flow.statistics_from.to_string(), "must be ≥ 0"));
        }
        if let (Some(t), Some(grains)) = (&flow.trajectories, &self.grains) {
            let count = match &grains.placement {
                Placement::Random { count, .. } => Some(*count),
                Placement::List(list) => Some(list.len()),
                Placement::Csv { .. } | Placement::Run { .. } | Placement::LammpsDump { .. } | Placement::LammpsData { .. } => None,
            };
            if let Some(bad) = t.grains.iter().find(|&&g| count.is_some_and(|c| g as usize >= c)) {
                return Err(fail(
                    "flow.trajectories.grains",
                    bad.to_string(),
                    &format!("grain rows run from 0 to {}", count.unwrap_or(0).saturating_sub(1)),
                ));
            }
            if t.every == 0 {
                return Err(fail("flow.trajectories.every", "0".into(), "must be ≥ 1 flow step"));
            }
        }
        if !(flow.interpolation_tolerance.is_finite() && (0.0..=1.0).contains(&flow.interpolation_tolerance)) {
            return Err(fail(
                "flow.interpolation_tolerance",
                flow.interpolation_tolerance.to_string(),
                "must lie in [0, 1] (a fraction of the smallest grid spacing)",
            ));
        }
        if !(flow.critical_velocity.is_finite() && flow.critical_velocity > 0.0) {
            return Err(fail("flow.critical_velocity", flow.critical_velocity.to_string(), "must be > 0 (m/s)"));
        }
        if let Some(x) = flow.control_plane {
            if !(x.is_finite() && (0.0..self.domain.lx).contains(&x)) {
                return Err(fail("flow.control_plane", x.to_string(), &format!("must lie in [0, lx = {})", self.domain.lx)));
            }
        }
        if let Some(dt) = flow.field_interval {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(fail("flow.field_interval", dt.to_string(), "must be > 0"));
            }
        }
        Ok(())
    }
}
