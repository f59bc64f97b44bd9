//! Checks of a scene that need more than its own numbers (those are range-checked when the
//! scene is parsed, `Scene::validate`): the box against the contact reach, the initial
//! overlaps, and the run files a scene starts from.

use super::dem::{hexagonal_counts, largest_initial_overlap, Derived, InitialGrains};
use crate::neighbours::BedGeometry;
use crate::scene::{BedLayout, FlowForcing, FlowInitial, Placement, Scene, SceneError};
use std::path::{Path, PathBuf};

/// Periodic images are unique only when the box exceeds twice the contact reach 2(d + skin).
pub fn domain_holds_the_contact_reach(scene: &Scene, derived: &Derived, path: &Path, text: &str) -> Result<(), SceneError> {
    let reach = 2.0 * derived.radius + derived.skin(scene);
    if scene.domain.lx <= 2.0 * reach || scene.domain.ly <= 2.0 * reach {
        return Err(SceneError::invalid(
            path,
            text,
            "domain",
            format!("lx = {:e}, ly = {:e}", scene.domain.lx, scene.domain.ly),
            format!("both must exceed twice the contact reach 2(d + skin) = {:e} m for periodic images to be unique", 2.0 * reach),
        ));
    }
    Ok(())
}

/// A start with large overlaps would blow the grains apart.
pub fn initial_overlaps_are_small(
    scene: &Scene,
    derived: &Derived,
    initial: &InitialGrains,
    bed: &BedGeometry,
    path: &Path,
    text: &str,
) -> Result<(), SceneError> {
    if let Some((ratio, what)) = largest_initial_overlap(&initial.positions, derived.radius, &derived.periodic, bed) {
        if ratio > scene.contact.initial_overlap_fraction {
            return Err(SceneError::invalid(
                path,
                text,
                "grains.placement",
                format!("{what} overlap by {ratio:.4} d"),
                format!(
                    "initial overlaps must not exceed contact.initial_overlap_fraction = {} of the diameter",
                    scene.contact.initial_overlap_fraction
                ),
            ));
        }
    }
    Ok(())
}

/// The run files a scene starts from (a poured bed, a developed flow) that do not exist yet,
/// with the scene field that names each.
pub fn missing_inputs(scene: &Scene, path: &Path) -> Vec<(&'static str, PathBuf)> {
    let mut missing = Vec::new();
    if let Some(Placement::Run { path: file, .. }) = scene.grains.as_ref().map(|g| &g.placement) {
        missing.push(("grains.placement", Scene::resolve(path, file)));
    }
    if let Some(FlowInitial::File { path: file, .. }) = scene.flow.as_ref().map(|f| &f.initial) {
        missing.push(("flow.initial", Scene::resolve(path, file)));
    }
    missing.retain(|(_, file)| !file.exists());
    missing
}

/// `a/b/../c` → `a/c`, without touching the file system (the file may not exist yet).
pub fn lexically_normal(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for part in path.components() {
        match part {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir if out.file_name().is_some() => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// The shipped scene beside `scene_path` whose `output.path` is `file`: the one to run first.
pub fn writer_of(file: &Path, scene_path: &Path) -> Option<PathBuf> {
    let dir = scene_path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(dir).ok()?.filter_map(|e| e.ok().map(|e| e.path())).collect();
    scenes.sort();
    let wanted = lexically_normal(file);
    scenes.into_iter().filter(|p| p.extension().is_some_and(|e| e == "ron")).find(|p| {
        Scene::from_file(p)
            .ok()
            .and_then(|(s, _)| s.output.path.map(|out| lexically_normal(&Scene::resolve(p, &out))))
            .is_some_and(|out| out == wanted)
    })
}

/// `needs: FILE (run SCENE first)` for each missing input of a scene, one per line.
pub fn needs_lines(missing: &[(&str, PathBuf)], scene_path: &Path) -> String {
    missing
        .iter()
        .map(|(field, file)| {
            let shown = lexically_normal(file);
            match writer_of(file, scene_path) {
                Some(writer) => format!("needs: {} (run {} first; field `{field}`)\n", shown.display(), writer.display()),
                None => format!("needs: {} (field `{field}`; no scene beside this one writes it)\n", shown.display()),
            }
        })
        .collect()
}

/// The scene with each missing input replaced by a stand-in (no grains; a laminar flow), so
/// that everything else can be checked before the inputs exist.
pub fn without_missing_inputs(scene: &Scene, missing: &[(&str, PathBuf)]) -> Scene {
    let mut scene = scene.clone();
    for (field, _) in missing {
        match *field {
            "grains.placement" => {
                if let Some(g) = scene.grains.as_mut() {
                    g.placement = Placement::List(Vec::new());
                }
                // The grains it follows are not there yet.
                if let Some(f) = scene.flow.as_mut() {
                    f.trajectories = None;
                }
            }
            _ => {
                // A fluid at rest: the laminar state of a fixed gradient can be far faster than
                // the turbulent field the scene will start from, and fail its step's CFL.
                if let Some(f) = scene.flow.as_mut() {
                    f.initial = FlowInitial::Laminar { perturbation: 0.0 };
                    f.forcing = FlowForcing::BulkVelocity(0.0);
                }
            }
        }
    }
    scene
}

/// What a scene's run will hold in memory, roughly, from its counts (measured per item with
/// `/usr/bin/time` on the paper bed, the 4,998-grain bed and a 64³ flow, with room to spare).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MemoryEstimate {
    /// Grains placed by count (a CSV or run file's grains are not counted).
    pub grains: u64,
    /// Bed hemispheres of a Grid or Hexagonal layout.
    pub hemispheres: u64,
    /// Cells of the neighbour search.
    pub cells: u64,
    /// Flow grid points.
    pub flow_points: u64,
}

/// Bytes per grain, hemisphere, neighbour cell and flow grid point.
const BYTES_PER_GRAIN: f64 = 1500.0;
const BYTES_PER_HEMISPHERE: f64 = 600.0;
const BYTES_PER_CELL: f64 = 16.0;
const BYTES_PER_FLOW_POINT: f64 = 400.0;

impl MemoryEstimate {
    /// The counts of a scene.
    pub fn of(scene: &Scene) -> MemoryEstimate {
        let (lx, ly, lz) = (scene.domain.lx, scene.domain.ly, scene.domain.lz);
        let mut estimate = MemoryEstimate::default();
        if let Some(g) = &scene.grains {
            let (count, z_span) = match &g.placement {
                Placement::Random { count, z_min, z_max } => (*count as u64, z_max - z_min),
                Placement::List(list) => (list.len() as u64, lz),
                Placement::Csv { .. } | Placement::Run { .. } | Placement::LammpsDump { .. } | Placement::LammpsData { .. } => (0, lz),
            };
            estimate.grains = count;
            let cutoff = g.diameter * (1.0 + scene.contact.skin_fraction);
            let layers = 1.0 + (z_span / cutoff).max(0.0);
            estimate.cells = ((lx / cutoff).max(1.0) * (ly / cutoff).max(1.0) * layers).min(u64::MAX as f64) as u64;
        }
        if let Some(bed) = &scene.bed {
            estimate.hemispheres = match &bed.layout {
                BedLayout::Grid { nx, ny } => (*nx as u64).saturating_mul(*ny as u64),
                BedLayout::Hexagonal => {
                    let (nx, ny) = hexagonal_counts(lx, ly, bed.radius);
                    (nx as u64).saturating_mul(ny as u64)
                }
                BedLayout::Csv { .. } | BedLayout::LammpsDump { .. } | BedLayout::LammpsData { .. } => 0,
            };
        }
        if let Some(f) = &scene.flow {
            estimate.flow_points = (f.grid.nx as u64).saturating_mul(f.grid.ny as u64).saturating_mul(f.grid.nz as u64);
        }
        estimate
    }

    /// Bytes, roughly.
    pub fn bytes(&self) -> f64 {
        self.grains as f64 * BYTES_PER_GRAIN
            + self.hemispheres as f64 * BYTES_PER_HEMISPHERE
            + self.cells as f64 * BYTES_PER_CELL
            + self.flow_points as f64 * BYTES_PER_FLOW_POINT
    }
}

/// Memory this machine has available now (bytes), from /proc/meminfo.
pub fn available_memory() -> Option<f64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// A scene whose grains, bed, cells or grid would not fit in memory is refused before anything
/// is allocated, with the numbers (a domain given in millimetres is the usual cause).
pub fn fits_in_memory(scene: &Scene, path: &Path, text: &str) -> Result<(), SceneError> {
    let estimate = MemoryEstimate::of(scene);
    let Some(available) = available_memory() else { return Ok(()) };
    let needed = estimate.bytes();
    if needed > available {
        let gb = |b: f64| b / 1e9;
        return Err(SceneError::invalid(
            path,
            text,
            "domain",
            format!("lx = {:e}, ly = {:e}, lz = {:e} m", scene.domain.lx, scene.domain.ly, scene.domain.lz),
            format!(
                "the run would need about {:.1} GB ({} grains, {} bed hemispheres, {} neighbour cells, {} flow points) and {:.1} GB are available; lengths are in metres",
                gb(needed),
                estimate.grains,
                estimate.hemispheres,
                estimate.cells,
                estimate.flow_points,
                gb(available)
            ),
        ));
    }
    Ok(())
}
