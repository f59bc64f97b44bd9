//! The grains and the bed of a scene: the bed, the grains, the material constants and the
//! numbers derived from them (contact time, step, stability limit, cost), and the checked
//! initial state in slot order (`initial_state`).

use crate::contact::{self, MaterialProperties, PairConstants};
use crate::neighbours::{BedGeometry, NeighbourLists, PeriodicBox};
use crate::rng::SplitMix64;
use crate::scene::{BedLayout, DemStep, Placement, Scene, SceneError, MAX_AUTO_FRACTION};
use glam::DVec3;
use std::path::Path;

/// Fewer DEM steps per contact than this make the restitution error large (README table).
pub const FEW_STEPS_PER_CONTACT: f64 = 20.0;

/// Initial position and velocity of every grain, in scene order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InitialGrains {
    /// Centres (m).
    pub positions: Vec<DVec3>,
    /// Velocities (m/s).
    pub velocities: Vec<DVec3>,
    /// Angular velocities (rad/s).
    pub angular_velocities: Vec<DVec3>,
}

/// The checked initial state of a scene's grains and bed, the grains in slot order.
#[derive(Clone, Debug)]
pub struct DemInitialState {
    /// The constants that follow from the scene.
    pub derived: Derived,
    /// The fixed bed.
    pub bed: BedGeometry,
    /// The grains, by slot.
    pub grains: InitialGrains,
    /// The scene row (`GrainId`) of the grain in each slot.
    pub ids: Vec<u32>,
}

/// The bed and the grains of a scene, checked (`setup::checks`), with the grains ordered by
/// their place in space (slots), for cache locality in the kernels.
pub fn initial_state(scene: &Scene, path: &Path, text: &str) -> Result<DemInitialState, SceneError> {
    let derived = Derived::from_scene(scene, path, text)?;
    let bed = build_bed(scene, path, text)?;
    let initial = place_grains(scene, path, text, &bed)?;
    super::checks::domain_holds_the_contact_reach(scene, &derived, path, text)?;
    super::checks::initial_overlaps_are_small(scene, &derived, &initial, &bed, path, text)?;
    let reach = 2.0 * derived.radius + derived.skin(scene);
    let order = spatial_order(&initial.positions, reach, &derived.periodic);
    let grains = InitialGrains {
        positions: order.iter().map(|&s| initial.positions[s]).collect(),
        velocities: order.iter().map(|&s| initial.velocities[s]).collect(),
        angular_velocities: order.iter().map(|&s| initial.angular_velocities[s]).collect(),
    };
    Ok(DemInitialState { derived, bed, grains, ids: order.iter().map(|&s| s as u32).collect() })
}

/// Numbers that follow from the scene; `bedload check` prints them.
#[derive(Clone, Debug)]
pub struct Derived {
    /// R (m).
    pub radius: f64,
    /// m (kg).
    pub mass: f64,
    /// I = (2/5) m R² (kg m²).
    pub inertia: f64,
    /// (1 − ρ_f/ρ_p) g: the buoyant acceleration of a grain (m/s²).
    pub buoyant_gravity: DVec3,
    /// The pair constants of the material.
    pub constants: PairConstants,
    /// Hertz contact time of a grain–grain impact at the scene's impact velocity (s).
    pub contact_time: f64,
    /// Rayleigh time of the grain (s).
    pub rayleigh_time: f64,
    /// Largest stable Δt_p (grain–grain and grain–wall impacts at the impact velocity).
    pub stable_step: f64,
    /// Δt_p (s).
    pub dem_step: f64,
    /// DEM steps for the scene's duration.
    pub steps: u64,
    /// The periodic box.
    pub periodic: PeriodicBox,
}

impl Derived {
    /// The derived constants of a scene; a DEM step above the stability limit is refused.
    pub fn from_scene(scene: &Scene, scene_path: &Path, text: &str) -> Result<Derived, SceneError> {
        let radius = 0.5 * scene.grains_spec().diameter;
        let volume = std::f64::consts::PI / 6.0 * scene.grains_spec().diameter.powi(3);
        let mass = scene.grains_spec().density * volume;
        let material = material_properties(scene);
        let constants = PairConstants::between(&material, &material, scene.contact.clip_attractive_normal);
        let fluid_density = scene.fluid.map(|f| f.density).unwrap_or(0.0);
        let g = DVec3::new(scene.gravity.0, scene.gravity.1, scene.gravity.2);
        let v = scene.time.impact_velocity;
        // Grain–grain: m* = m/2, R* = R/2. Grain–wall: m* = m, R* = R.
        let contact_time = contact::hertz_contact_time(0.5 * mass, 0.5 * radius, constants.effective_youngs, v);
        let stable_step = contact::stable_step_limit(&constants, 0.5 * mass, 0.5 * radius, v)
            .min(contact::stable_step_limit(&constants, mass, radius, v));
        let dem_step = match scene.dem_step_spec() {
            DemStep::Fixed(dt) => dt,
            DemStep::Auto(fraction) => fraction * contact_time,
        };
        if dem_step > stable_step {
            return Err(SceneError::invalid(
                scene_path,
                text,
                "time.dem_step",
                format!("{:?} = {dem_step:.4e} s", scene.dem_step_spec()),
                format!(
                    "above the stability limit {stable_step:.4e} s for impacts at {v} m/s (contact time {contact_time:.4e} s); use Fixed({:.3e}) or less, or Auto({:.4})",
                    0.9 * stable_step,
                    (0.9 * stable_step / contact_time).min(MAX_AUTO_FRACTION)
                ),
            ));
        }
        let steps = (scene.time.duration / dem_step).round().max(1.0) as u64;
        Ok(Derived {
            radius,
            mass,
            inertia: 0.4 * mass * radius * radius,
            buoyant_gravity: (1.0 - fluid_density / scene.grains_spec().density) * g,
            constants,
            contact_time,
            rayleigh_time: contact::rayleigh_time(
                radius,
                scene.grains_spec().density,
                scene.material_spec().youngs_modulus,
                scene.material_spec().poisson_ratio,
            ),
            stable_step,
            dem_step,
            steps,
            periodic: PeriodicBox { lx: scene.domain.lx, ly: scene.domain.ly, lz: scene.domain.lz },
        })
    }

    /// Coefficients of grain–grain, grain–hemisphere (radius `bed_radius`) and grain–wall contacts.
    pub fn contact_kinds(&self, bed_radius: f64) -> crate::contact_forces::ContactKinds {
        use crate::contact::PairCoefficients;
        let (r, m, c) = (self.radius, self.mass, &self.constants);
        crate::contact_forces::ContactKinds {
            grain_grain: PairCoefficients::spheres(c, r, m, r, m),
            grain_bed: PairCoefficients::against_fixed(c, r, m, if bed_radius > 0.0 { bed_radius } else { r }),
            grain_wall: PairCoefficients::against_fixed(c, r, m, f64::INFINITY),
        }
    }

    /// A warning when the step resolves a contact with few steps, or None.
    pub fn accuracy_warning(&self) -> Option<String> {
        let per_contact = self.contact_time / self.dem_step;
        (per_contact < FEW_STEPS_PER_CONTACT).then(|| {
            format!("warning: only {per_contact:.1} DEM steps per contact (fewer than {FEW_STEPS_PER_CONTACT}): stable, but the restitution error will be large; see the README's speed-against-error table")
        })
    }

    /// The Verlet skin (m).
    pub fn skin(&self, scene: &Scene) -> f64 {
        scene.contact.skin_fraction * scene.grains_spec().diameter
    }
}

/// The scene's material as the contact law takes it.
pub fn material_properties(scene: &Scene) -> MaterialProperties {
    let m = scene.material_spec();
    MaterialProperties {
        youngs_modulus: m.youngs_modulus,
        poisson_ratio: m.poisson_ratio,
        restitution: m.restitution,
        friction: m.friction,
    }
}

/// An error in a file that the scene names, with the scene's field that named it.
fn referenced(scene_path: &Path, text: &str, field: &str, source: SceneError) -> SceneError {
    SceneError::InFile {
        path: scene_path.to_path_buf(),
        location: crate::scene::locate_field(text, field).map(|(l, c)| format!(":{l}:{c}")).unwrap_or_default(),
        field: field.into(),
        source: Box::new(source),
    }
}

/// The atoms of `types` of a LAMMPS dump (`dump`) or data file named by the scene field
/// `field`, checked against the box and the radius (`lammps::select`).
#[allow(clippy::too_many_arguments)]
fn lammps_atoms(
    scene_path: &Path,
    text: &str,
    field: &str,
    path: &str,
    dump: bool,
    types: &[u32],
    box_xy: (f64, f64),
    radius: f64,
) -> Result<crate::lammps::Atoms, SceneError> {
    let file = Scene::resolve(scene_path, path);
    let atoms = if dump { crate::lammps::read_dump(&file) } else { crate::lammps::read_data(&file) };
    atoms.and_then(|a| crate::lammps::select(&a, &file, types, box_xy, radius)).map_err(|e| referenced(scene_path, text, field, e))
}

/// The fixed hemispheres, all of the scene's bed radius.
pub fn build_bed(scene: &Scene, scene_path: &Path, text: &str) -> Result<BedGeometry, SceneError> {
    let Some(bed) = &scene.bed else {
        return Ok(BedGeometry::default());
    };
    let (lx, ly) = (scene.domain.lx, scene.domain.ly);
    let r = bed.radius;
    let centres: Vec<DVec3> = match &bed.layout {
        BedLayout::Grid { nx, ny } => {
            let (ax, ay) = (lx / *nx as f64, ly / *ny as f64);
            (0..*ny).flat_map(|j| (0..*nx).map(move |i| DVec3::new((i as f64 + 0.5) * ax, (j as f64 + 0.5) * ay, 0.0))).collect()
        }
        BedLayout::Hexagonal => {
            let (nx, ny) = hexagonal_counts(lx, ly, r);
            hexagonal(nx, ny, lx, ly)
        }
        BedLayout::Csv { path } => {
            let file = Scene::resolve(scene_path, path);
            read_csv_rows(&file, 3)
                .map_err(|e| referenced(scene_path, text, "bed.layout.path", e))?
                .into_iter()
                .map(|row| DVec3::new(row[0], row[1], row[2]))
                .collect()
        }
        BedLayout::LammpsDump { path, types } | BedLayout::LammpsData { path, types } => {
            let dump = matches!(bed.layout, BedLayout::LammpsDump { .. });
            lammps_atoms(scene_path, text, "bed.layout.path", path, dump, types, (lx, ly), r)?.positions
        }
    };
    for (k, c) in centres.iter().enumerate() {
        if !(c.x >= 0.0 && c.x < lx && c.y >= 0.0 && c.y < ly && c.z.abs() <= r) {
            return Err(SceneError::invalid(
                scene_path,
                text,
                "bed.layout",
                format!("hemisphere {k} at ({:e}, {:e}, {:e})", c.x, c.y, c.z),
                format!("centres must lie in [0, {lx:e}) × [0, {ly:e}) with |z| ≤ the bed radius {r:e}"),
            ));
        }
    }
    if let Some((a, b, distance)) = closest_overlapping_pair(&centres, 2.0 * r, lx, ly) {
        return Err(SceneError::invalid(
            scene_path,
            text,
            "bed.layout",
            format!("hemispheres {a} and {b} are {distance:.4e} m apart"),
            format!("hemispheres of radius {r:e} m must not overlap: centres at least the diameter {:e} m apart", 2.0 * r),
        ));
    }
    let n = centres.len();
    Ok(BedGeometry { centres, radii: vec![r; n], max_radius: r })
}

/// Two centres closer than `diameter` in the x–y periodic box (the first such pair in index
/// order), through cells of at least `diameter` so that only neighbouring cells are compared.
fn closest_overlapping_pair(centres: &[DVec3], diameter: f64, lx: f64, ly: f64) -> Option<(usize, usize, f64)> {
    // Touching hemispheres (a hexagonal bed) sit at the diameter up to round-off.
    let limit = diameter * (1.0 - 1e-9);
    let distance = |a: DVec3, b: DVec3| {
        let mut d = a - b;
        d.x -= lx * (d.x / lx).round();
        d.y -= ly * (d.y / ly).round();
        d.length()
    };
    let (nx, ny) = (((lx / diameter).floor() as usize).max(1), ((ly / diameter).floor() as usize).max(1));
    let cell_of = |c: DVec3| (((c.x / lx * nx as f64) as usize).min(nx - 1), ((c.y / ly * ny as f64) as usize).min(ny - 1));
    let mut cells = vec![Vec::new(); nx * ny];
    for (k, &c) in centres.iter().enumerate() {
        let (i, j) = cell_of(c);
        cells[j * nx + i].push(k);
    }
    // The cells k − 1, k, k + 1 of n, periodic, each once (n may be 1 or 2).
    let near = |n: usize, k: usize| {
        let mut v = vec![(k + n - 1) % n, k, (k + 1) % n];
        v.sort_unstable();
        v.dedup();
        v
    };
    for (a, &c) in centres.iter().enumerate() {
        let (i, j) = cell_of(c);
        let mut partner: Option<(usize, f64)> = None;
        for jj in near(ny, j) {
            for ii in near(nx, i) {
                for &b in &cells[jj * nx + ii] {
                    if b > a && partner.is_none_or(|p| b < p.0) {
                        let d = distance(c, centres[b]);
                        if d < limit {
                            partner = Some((b, d));
                        }
                    }
                }
            }
        }
        if let Some((b, d)) = partner {
            return Some((a, b, d));
        }
    }
    None
}

/// Columns and rows of a hexagonal bed of radius `r`: whole ones that fit, so that no two
/// hemispheres overlap; an even number of rows keeps the staggered pattern periodic in y.
pub fn hexagonal_counts(lx: f64, ly: f64, r: f64) -> (usize, usize) {
    let nx = (lx / (2.0 * r)).floor().max(1.0) as usize;
    let ny = ((ly / (3f64.sqrt() * r)).floor() as usize / 2 * 2).max(2);
    (nx, ny)
}

/// Centres of an nx × ny staggered (close-packed when the box fits it) pattern.
fn hexagonal(nx: usize, ny: usize, lx: f64, ly: f64) -> Vec<DVec3> {
    let (ax, ay) = (lx / nx as f64, ly / ny as f64);
    (0..ny)
        .flat_map(|j| (0..nx).map(move |i| DVec3::new(((i as f64 + 0.25 + 0.5 * (j % 2) as f64) * ax) % lx, (j as f64 + 0.5) * ay, 0.0)))
        .collect()
}

/// Numeric CSV rows with at least `min_columns` columns; a first line that does not parse
/// as numbers is taken as a header. Errors give the line number.
pub fn read_csv_rows(path: &Path, min_columns: usize) -> Result<Vec<Vec<f64>>, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io { path: path.to_path_buf(), source })?;
    let mut rows = Vec::new();
    let mut header_seen = false;
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        // A header names columns: no cell of it is a number. A first row with one bad number
        // (`0.OO24`) is a data row with a typo, not a header.
        if rows.is_empty() && !header_seen && cells.iter().all(|c| c.parse::<f64>().is_err()) {
            header_seen = true;
            continue;
        }
        if let Some((column, cell)) = cells.iter().enumerate().find(|(_, c)| c.parse::<f64>().is_err()) {
            return Err(SceneError::DataFile {
                path: path.to_path_buf(),
                line: k + 1,
                message: format!("cell {} `{cell}` is not a number (in `{line}`)", column + 1),
            });
        }
        // Every cell parses (checked above).
        let v: Vec<f64> = cells.iter().map(|c| c.parse::<f64>().unwrap_or(f64::NAN)).collect();
        if v.len() < min_columns || !v.iter().all(|x| x.is_finite()) {
            return Err(SceneError::DataFile {
                path: path.to_path_buf(),
                line: k + 1,
                message: format!("{} finite numbers found, {min_columns} or more expected", v.iter().filter(|x| x.is_finite()).count()),
            });
        }
        rows.push(v);
    }
    if rows.is_empty() {
        return Err(SceneError::DataFile { path: path.to_path_buf(), line: 1, message: "no data rows".into() });
    }
    Ok(rows)
}

/// Place the grains as the scene says.
pub fn place_grains(scene: &Scene, scene_path: &Path, text: &str, bed: &BedGeometry) -> Result<InitialGrains, SceneError> {
    let mut grains = InitialGrains::default();
    let v3 = |t: (f64, f64, f64)| DVec3::new(t.0, t.1, t.2);
    match &scene.grains_spec().placement {
        Placement::List(list) => {
            for g in list {
                grains.positions.push(v3(g.position));
                grains.velocities.push(v3(g.velocity));
                grains.angular_velocities.push(v3(g.angular_velocity));
            }
        }
        Placement::Csv { path } => {
            let file = Scene::resolve(scene_path, path);
            for row in read_csv_rows(&file, 3).map_err(|e| referenced(scene_path, text, "grains.placement.path", e))? {
                grains.positions.push(DVec3::new(row[0], row[1], row[2]));
                grains.velocities.push(if row.len() >= 6 { DVec3::new(row[3], row[4], row[5]) } else { DVec3::ZERO });
                grains.angular_velocities.push(DVec3::ZERO);
            }
        }
        Placement::Run { path, tiles } => {
            let file = Scene::resolve(scene_path, path);
            let (x, v, w) = crate::output::read_last_snapshot(&file)
                .map_err(|e| SceneError::invalid(scene_path, text, "grains.placement", format!("Run(path: {path:?})"), e))?;
            let (a, b) = *tiles;
            if a == 0 || b == 0 {
                let allowed = "at least one copy each way, e.g. (1, 1)";
                return Err(SceneError::invalid(scene_path, text, "grains.placement.tiles", format!("({a}, {b})"), allowed));
            }
            let (tile_x, tile_y) = (scene.domain.lx / a as f64, scene.domain.ly / b as f64);
            let outside = x.iter().enumerate().find(|(_, p)| !(p.x < tile_x && p.y < tile_y));
            if let Some((i, p)) = outside.filter(|_| (a, b) != (1, 1)) {
                return Err(SceneError::invalid(
                    scene_path,
                    text,
                    "grains.placement.tiles",
                    format!("({a}, {b}), with grain {i} of {} at x = {:e}, y = {:e}", file.display(), p.x, p.y),
                    format!("the run's grains must lie in one tile, [0, {tile_x:e}) × [0, {tile_y:e}) m: the domain is the run's box times the tiles"),
                ));
            }
            for (ty, tx) in (0..b).flat_map(|ty| (0..a).map(move |tx| (ty, tx))) {
                let shift = DVec3::new(tx as f64 * tile_x, ty as f64 * tile_y, 0.0);
                grains.positions.extend(x.iter().map(|p| *p + shift));
                grains.velocities.extend_from_slice(&v);
                grains.angular_velocities.extend_from_slice(&w);
            }
        }
        Placement::Random { count, z_min, z_max } => {
            random_layer(scene, scene_path, text, bed, *count, *z_min, *z_max, &mut grains)?;
        }
        Placement::LammpsDump { path, types } | Placement::LammpsData { path, types } => {
            let dump = matches!(scene.grains_spec().placement, Placement::LammpsDump { .. });
            let radius = 0.5 * scene.grains_spec().diameter;
            let atoms =
                lammps_atoms(scene_path, text, "grains.placement.path", path, dump, types, (scene.domain.lx, scene.domain.ly), radius)?;
            (grains.positions, grains.velocities, grains.angular_velocities) =
                (atoms.positions, atoms.velocities, atoms.angular_velocities);
        }
    }
    let r = 0.5 * scene.grains_spec().diameter;
    let d = &scene.domain;
    for (i, p) in grains.positions.iter().enumerate() {
        if !(p.x >= 0.0 && p.x < d.lx && p.y >= 0.0 && p.y < d.ly && p.z >= 0.0 && p.z <= d.lz - r) {
            return Err(SceneError::invalid(
                scene_path,
                text,
                "grains.placement",
                format!("grain {i} at ({:e}, {:e}, {:e})", p.x, p.y, p.z),
                format!("centres must lie in [0, {:e}) × [0, {:e}) × [0, z_L − d/2 = {:e}]", d.lx, d.ly, d.lz - r),
            ));
        }
    }
    Ok(grains)
}

/// Random sequential addition in a layer: deterministic for a seed; refused up front when the
/// layer is too thin for the count, with the thickness that would do.
#[allow(clippy::too_many_arguments)]
fn random_layer(
    scene: &Scene,
    scene_path: &Path,
    text: &str,
    bed: &BedGeometry,
    count: usize,
    z_min: f64,
    z_max: f64,
    grains: &mut InitialGrains,
) -> Result<(), SceneError> {
    let d = scene.grains_spec().diameter;
    let (lx, ly) = (scene.domain.lx, scene.domain.ly);
    // Random sequential addition jams near a solid fraction of 0.38; stay well below it.
    let fraction_limit = 0.30;
    let grain_volume = std::f64::consts::PI / 6.0 * d.powi(3);
    let layer = lx * ly * (z_max - z_min + d);
    if count as f64 * grain_volume > fraction_limit * layer {
        let needed = count as f64 * grain_volume / (fraction_limit * lx * ly) - d + z_min;
        return Err(SceneError::invalid(scene_path, text, "grains.placement", format!("{count} grains in z ∈ [{z_min:e}, {z_max:e}]"), format!("cannot fit at a random solid fraction ≤ {fraction_limit}: raise z_max to at least {needed:.4e} m (≤ z_L − d/2) or place at most {} grains", (fraction_limit * layer / grain_volume) as usize)));
    }
    let periodic = PeriodicBox { lx, ly, lz: scene.domain.lz };
    let cell = d;
    let (nx, ny) = (((lx / cell) as usize).max(1), ((ly / cell) as usize).max(1));
    let nz = (((z_max - z_min) / cell) as usize + 1).max(1);
    let (cx, cy) = (lx / nx as f64, ly / ny as f64);
    let mut cells: Vec<Vec<u32>> = vec![Vec::new(); nx * ny * nz];
    let cell_of = |p: DVec3| {
        let i = ((p.x / cx) as usize).min(nx - 1);
        let j = ((p.y / cy) as usize).min(ny - 1);
        let k = (((p.z - z_min) / cell) as usize).min(nz - 1);
        (i, j, k)
    };
    let mut rng = SplitMix64::new(scene.seed);
    let max_attempts = 200 * count as u64 + 10_000;
    let mut attempts = 0u64;
    while grains.positions.len() < count {
        attempts += 1;
        if attempts > max_attempts {
            return Err(SceneError::invalid(
                scene_path,
                text,
                "grains.placement",
                format!("{count} grains"),
                format!("only {} could be placed without overlap after {max_attempts} attempts: thicken the layer", grains.positions.len()),
            ));
        }
        let p = DVec3::new(rng.uniform() * lx, rng.uniform() * ly, z_min + rng.uniform() * (z_max - z_min));
        let (i, j, k) = cell_of(p);
        let mut free = true;
        'search: for dk in -1i64..=1 {
            let kk = k as i64 + dk;
            if kk < 0 || kk >= nz as i64 {
                continue;
            }
            for dj in -1i64..=1 {
                for di in -1i64..=1 {
                    let ii = (i as i64 + di).rem_euclid(nx as i64) as usize;
                    let jj = (j as i64 + dj).rem_euclid(ny as i64) as usize;
                    for &q in &cells[(kk as usize * ny + jj) * nx + ii] {
                        if periodic.minimum_image(p - grains.positions[q as usize]).length_squared() < d * d {
                            free = false;
                            break 'search;
                        }
                    }
                }
            }
        }
        if free
            && bed
                .centres
                .iter()
                .any(|c| c.z + bed.max_radius + 0.5 * d > p.z && periodic.minimum_image(p - *c).length() < bed.max_radius + 0.5 * d)
        {
            free = false;
        }
        if free {
            cells[(k * ny + j) * nx + i].push(grains.positions.len() as u32);
            grains.positions.push(p);
            grains.velocities.push(DVec3::ZERO);
            grains.angular_velocities.push(DVec3::ZERO);
        }
    }
    Ok(())
}

/// The largest initial overlap, as a fraction of the smaller diameter, and where it is.
pub fn largest_initial_overlap(positions: &[DVec3], radius: f64, periodic: &PeriodicBox, bed: &BedGeometry) -> Option<(f64, String)> {
    let radii = vec![radius; positions.len()];
    let mut lists = NeighbourLists::new(positions.len(), radius, radius, 0.0, bed);
    if let Err(o) = lists.rebuild(positions, &radii, periodic, bed) {
        return Some((f64::INFINITY, format!("grain {} has {} neighbours within contact (room for {})", o.grain, o.count, o.capacity)));
    }
    let mut worst: Option<(f64, String)> = None;
    let mut consider = |ratio: f64, what: String| {
        if worst.as_ref().is_none_or(|(w, _)| ratio > *w) {
            worst = Some((ratio, what));
        }
    };
    for i in 0..positions.len() {
        for &j in lists.grains.row(i).0 {
            let j = j as usize;
            if j > i {
                let overlap = 2.0 * radius - periodic.minimum_image(positions[i] - positions[j]).length();
                consider(overlap / (2.0 * radius), format!("grains {i} and {j}"));
            }
        }
        for &k in lists.bed.row(i).0 {
            let k = k as usize;
            let overlap = radius + bed.radii[k] - periodic.minimum_image(positions[i] - bed.centres[k]).length();
            consider(overlap / (2.0 * radius.min(bed.radii[k])), format!("grain {i} and hemisphere {k}"));
        }
        consider((radius - positions[i].z) / (2.0 * radius), format!("grain {i} and the wall"));
        consider((positions[i].z + radius - periodic.lz) / (2.0 * radius), format!("grain {i} and the lid"));
    }
    worst
}

/// Kernel slots for the grains: scene indices sorted by the cell (of side `cell`) that holds
/// them, y slowest and z fastest, so that neighbours in space are near in memory. Ties keep
/// the scene order, so the permutation is fixed by the scene.
pub fn spatial_order(positions: &[DVec3], cell: f64, periodic: &PeriodicBox) -> Vec<usize> {
    let nx = ((periodic.lx / cell) as usize).max(1);
    let nz = ((periodic.lz / cell) as usize).max(1);
    let key = |p: DVec3| {
        let (cx, cy, cz) = ((p.x / cell) as usize, (p.y / cell) as usize, ((p.z / cell).max(0.0) as usize).min(nz));
        (cy * (nx + 1) + cx) * (nz + 1) + cz
    };
    let mut order: Vec<usize> = (0..positions.len()).collect();
    order.sort_by_key(|&i| (key(positions[i]), i));
    order
}

/// Solid fraction of the grains inside the slab z0 ≤ z ≤ z1 (exact sphere–slab volumes).
pub fn slab_solid_fraction(positions: &[DVec3], radius: f64, z0: f64, z1: f64, area: f64) -> f64 {
    // Volume of a sphere of radius r below height h above its lowest point (a cap).
    let cap = |h: f64| {
        let h = h.clamp(0.0, 2.0 * radius);
        std::f64::consts::PI * h * h * (3.0 * radius - h) / 3.0
    };
    let solid: f64 = positions.iter().map(|p| cap(z1 - (p.z - radius)) - cap(z0 - (p.z - radius))).sum();
    solid / (area * (z1 - z0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slab_fraction_of_a_simple_cubic_lattice_is_pi_over_six() {
        let r = 0.5;
        let mut p = Vec::new();
        for i in 0..10 {
            for j in 0..10 {
                for k in 0..10 {
                    p.push(DVec3::new(i as f64, j as f64, k as f64 + 0.5));
                }
            }
        }
        let f = slab_solid_fraction(&p, r, 2.0, 7.0, 100.0);
        assert!((f - std::f64::consts::PI / 6.0).abs() < 1e-12, "{f}");
    }

    #[test]
    fn hexagonal_bed_has_touching_neighbours_and_no_overlap() {
        let centres = hexagonal(10, 12, 0.01, 12.0 * 0.0005 * 3f64.sqrt());
        let periodic = PeriodicBox { lx: 0.01, ly: 12.0 * 0.0005 * 3f64.sqrt(), lz: 1.0 };
        let mut nearest = f64::INFINITY;
        for (a, &p) in centres.iter().enumerate() {
            for &q in &centres[a + 1..] {
                nearest = nearest.min(periodic.minimum_image(p - q).length());
            }
        }
        assert!((nearest - 0.001).abs() < 1e-12, "{nearest}");
    }
}
