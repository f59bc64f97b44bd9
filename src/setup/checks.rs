//! Checks of a scene that need more than its own numbers (those are range-checked when the
//! scene is parsed, `Scene::validate`): the box against the contact reach, the initial
//! overlaps, and the run files a scene starts from.

use super::dem::{largest_initial_overlap, Derived, InitialGrains};
use crate::neighbours::BedGeometry;
use crate::scene::{FlowInitial, Placement, Scene, SceneError};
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
    if let Some(Placement::Run { path: file }) = scene.grains.as_ref().map(|g| &g.placement) {
        missing.push(("grains.placement", Scene::resolve(path, file)));
    }
    if let Some(FlowInitial::File { path: file }) = scene.flow.as_ref().map(|f| &f.initial) {
        missing.push(("flow.initial", Scene::resolve(path, file)));
    }
    missing.retain(|(_, file)| !file.exists());
    missing
}

/// `a/b/../c` → `a/c`, without touching the file system (the file may not exist yet).
fn lexically_normal(path: &Path) -> PathBuf {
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
                if let Some(f) = scene.flow.as_mut() {
                    f.initial = FlowInitial::Laminar { perturbation: 0.0 };
                }
            }
        }
    }
    scene
}
