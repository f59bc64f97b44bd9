//! The run file: one HDF5 file per run with the scene text, the fixed bed, particle
//! snapshots and the time series, plus an XDMF sidecar so that ParaView opens the
//! snapshots. Layout (documented in the README):
//!
//! ```text
//! /                      attrs: scene (RON text), scene_name, bedload_version, bedload_build, dem_step, seed, status
//! /bed/centres           (n_bed, 3) f64, m          /bed/radii  (n_bed,) f64, m
//! /grains/radius         (n,) f64, m                /grains/mass (n,) f64, kg
//! /bed/vertices, /grains/vertices  0 … n−1, i32: point indices for the XDMF sidecar
//! /snapshots/NNNNNN/     attrs: time (s), step; datasets position, velocity,
//!                        angular_velocity, each (n, 3) f64 (m, m/s, rad/s)
//! /series/<name>         (rows,) f64 or u64: step, time, kinetic_energy, contacts,
//!                        max_overlap_ratio, wall_seconds, neighbour_builds, quiescent
//! ```

use glam::DVec3;
use hdf5::types::VarLenUnicode;
use std::path::{Path, PathBuf};

/// One row of the time series.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SeriesRow {
    /// DEM steps done.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Translational plus rotational kinetic energy of the grains (J).
    pub kinetic_energy: f64,
    /// Grain–grain, grain–bed and grain–wall contacts.
    pub contacts: u64,
    /// Largest overlap over the smaller diameter of the pair (δ_n / d).
    pub max_overlap_ratio: f64,
    /// Wall-clock seconds since the run started.
    pub wall_seconds: f64,
    /// Neighbour-list builds so far.
    pub neighbour_builds: u64,
    /// Grains asleep (scenes with `contact.quiescence`; 0 otherwise).
    pub quiescent: u64,
}

#[derive(Debug, thiserror::Error)]
#[error("{path}: HDF5 output failed: {source}")]
/// A run file could not be written.
pub struct OutputError {
    /// The file.
    pub path: PathBuf,
    #[source]
    /// HDF5's error, or ours.
    pub source: hdf5::Error,
}

/// The run file of a run with grains.
pub struct RunFile {
    path: PathBuf,
    file: hdf5::File,
    snapshots: Vec<(u64, f64)>,
    grain_count: usize,
    bed_count: usize,
}

fn flat(v: &[DVec3]) -> Vec<f64> {
    v.iter().flat_map(|p| [p.x, p.y, p.z]).collect()
}

/// What never changes during a run, written once when the file is created.
pub struct RunHeader<'a> {
    /// The scene's RON text.
    pub scene_text: &'a str,
    /// The scene's name.
    pub scene_name: &'a str,
    /// Δt_p (s).
    pub dem_step: f64,
    /// The scene's seed.
    pub seed: u64,
    /// Bed centres (m).
    pub bed_centres: &'a [DVec3],
    /// Bed radii (m).
    pub bed_radii: &'a [f64],
    /// Per grain, in scene order.
    pub radii: &'a [f64],
    /// Per grain, in scene order (kg).
    pub masses: &'a [f64],
    /// The box x_L, y_L, z_L (m).
    pub domain: [f64; 3],
    /// d (m).
    pub grain_diameter: f64,
    /// ρ_s (kg/m³).
    pub grain_density: f64,
}

impl RunFile {
    /// Create the file and write the header: scene, bed, grain properties. The file is written
    /// as `<path>.partial` until it is set up and moved into place (`publish`), so that an
    /// earlier file at `path` stays whole if the set-up fails.
    pub fn create(path: &Path, header: &RunHeader) -> Result<RunFile, OutputError> {
        let wrap = |source| OutputError { path: path.to_path_buf(), source };
        let file = hdf5::File::create(partial_path(path)).map_err(wrap)?;
        let run = RunFile {
            path: path.to_path_buf(),
            file,
            snapshots: Vec::new(),
            grain_count: header.radii.len(),
            bed_count: header.bed_centres.len(),
        };
        run.write_header(header).map_err(wrap)?;
        Ok(run)
    }

    /// Open the file of an interrupted run to continue it from DEM step `step`: the snapshots
    /// after that step are removed (the resumed run writes them again) and the status is
    /// "running" until the run closes it.
    pub fn reopen(path: &Path, step: u64) -> Result<RunFile, OutputError> {
        let wrap = |source| OutputError { path: path.to_path_buf(), source };
        let file = hdf5::File::open_rw(path).map_err(wrap)?;
        let (grain_count, bed_count, snapshots) = (|| -> hdf5::Result<_> {
            let grains = file.dataset("grains/radius")?.size();
            let bed = file.dataset("bed/radii")?.size();
            write_vertices(&file)?;
            Ok((grains, bed, keep_groups_up_to(&file.group("snapshots")?, step)?))
        })()
        .map_err(wrap)?;
        let run = RunFile { path: path.to_path_buf(), file, snapshots, grain_count, bed_count };
        run.string_attr("status", "running").map_err(wrap)?;
        run.write_xdmf();
        Ok(run)
    }

    /// Mark the last snapshot as the closing state of the run (not one of the schedule's).
    pub fn mark_last_closing(&self) -> Result<(), OutputError> {
        let Some(k) = self.snapshots.len().checked_sub(1) else { return Ok(()) };
        mark_closing(&self.file, &format!("snapshots/{k:06}")).map_err(|source| OutputError { path: self.path.clone(), source })
    }

    fn write_header(&self, h: &RunHeader) -> hdf5::Result<()> {
        self.string_attr("scene", h.scene_text)?;
        self.string_attr("scene_name", h.scene_name)?;
        self.string_attr("bedload_version", env!("CARGO_PKG_VERSION"))?;
        self.string_attr("bedload_build", crate::BUILD)?;
        self.string_attr("status", "running")?;
        self.file.new_attr::<f64>().create("dem_step")?.write_scalar(&h.dem_step)?;
        self.file.new_attr::<u64>().create("seed")?.write_scalar(&h.seed)?;
        // The numbers a reader needs without the scene text; lengths in m, densities in kg/m³.
        for (name, value) in [
            ("lx", h.domain[0]),
            ("ly", h.domain[1]),
            ("lz", h.domain[2]),
            ("grain_diameter", h.grain_diameter),
            ("grain_density", h.grain_density),
        ] {
            self.file.new_attr::<f64>().create(name)?.write_scalar(&value)?;
        }
        self.string_attr("units", UNITS_NOTE)?;
        let bed = self.file.create_group("bed")?;
        write_vectors(&bed, "centres", h.bed_centres)?;
        bed.new_dataset_builder().with_data(h.bed_radii).create("radii")?;
        let grains = self.file.create_group("grains")?;
        grains.new_dataset_builder().with_data(h.radii).create("radius")?;
        grains.new_dataset_builder().with_data(h.masses).create("mass")?;
        write_vertices(&self.file)?;
        self.file.create_group("snapshots")?;
        self.file.create_group("series")?;
        label_units(&self.file)
    }

    fn string_attr(&self, name: &str, value: &str) -> hdf5::Result<()> {
        set_text_attr(&self.file, name, value)
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Another handle on the open file (the flow of a coupled run writes into it too).
    pub fn handle(&self) -> hdf5::File {
        self.file.clone()
    }

    /// Snapshots written.
    pub fn snapshot_count(&self) -> usize {
        self.snapshots.len()
    }

    /// Write one particle snapshot and flush, so that the file is readable while running.
    pub fn write_snapshot(
        &mut self,
        step: u64,
        time: f64,
        positions: &[DVec3],
        velocities: &[DVec3],
        angular: &[DVec3],
    ) -> Result<(), OutputError> {
        ensure_space(&self.path, 8 * 3 * (positions.len() + velocities.len() + angular.len()) as u64)?;
        let result = (|| -> hdf5::Result<()> {
            let group = self.file.group("snapshots")?.create_group(&format!("{:06}", self.snapshots.len()))?;
            group.new_attr::<f64>().create("time")?.write_scalar(&time)?;
            group.new_attr::<u64>().create("step")?.write_scalar(&step)?;
            write_vectors(&group, "position", positions)?;
            write_vectors(&group, "velocity", velocities)?;
            write_vectors(&group, "angular_velocity", angular)?;
            label_units(&group)?;
            self.file.flush()
        })();
        result.map_err(|source| OutputError { path: self.path.clone(), source })?;
        self.snapshots.push((step, time));
        self.write_xdmf();
        Ok(())
    }

    /// Replace the time series with `rows` and record the run status; flushes the file.
    pub fn write_series(&mut self, rows: &[SeriesRow], status: &str) -> Result<(), OutputError> {
        // The status alone (a closing write) goes through whatever the space.
        if status == "running" {
            ensure_space(&self.path, 8 * 8 * rows.len() as u64)?;
        }
        let result = (|| -> hdf5::Result<()> {
            let series = self.file.group("series")?;
            replace(&series, "time", rows.iter().map(|r| r.time))?;
            replace(&series, "kinetic_energy", rows.iter().map(|r| r.kinetic_energy))?;
            replace(&series, "max_overlap_ratio", rows.iter().map(|r| r.max_overlap_ratio))?;
            replace(&series, "wall_seconds", rows.iter().map(|r| r.wall_seconds))?;
            replace(&series, "step", rows.iter().map(|r| r.step))?;
            replace(&series, "contacts", rows.iter().map(|r| r.contacts))?;
            replace(&series, "neighbour_builds", rows.iter().map(|r| r.neighbour_builds))?;
            replace(&series, "quiescent", rows.iter().map(|r| r.quiescent))?;
            label_units(&series)?;
            self.string_attr("status", status)?;
            self.file.flush()
        })();
        result.map_err(|source| OutputError { path: self.path.clone(), source })
    }

    /// The XDMF sidecar beside the HDF5 file (`run.h5` → `run.xmf`); best effort, since
    /// the HDF5 file is the record and the sidecar only a viewer's index into it.
    fn write_xdmf(&self) {
        let h5 = self.path.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let _ = std::fs::write(self.path.with_extension("xmf"), xdmf_text(&h5, self.grain_count, self.bed_count, &self.snapshots));
    }
}

/// The name a new run file is written under until it is set up.
pub fn partial_path(path: &Path) -> PathBuf {
    PathBuf::from(format!("{}.partial", path.display()))
}

/// The root attribute `units` of every run file.
pub const UNITS_NOTE: &str = "SI (m, s, kg); each dataset's `units` attribute gives its own; `1` is a count or a ratio";

/// The unit of a dataset from its path in a run file (numbered groups such as `000012` skipped).
pub fn units_of(path: &str) -> Option<&'static str> {
    let parts: Vec<&str> = path.split('/').filter(|p| !p.is_empty() && !p.bytes().all(|b| b.is_ascii_digit())).collect();
    let name = *parts.last()?;
    let parent = parts.len().checked_sub(2).map(|k| parts[k]).unwrap_or("");
    let top = parts.first().copied().unwrap_or("");
    Some(match (top, parent, name) {
        (_, _, "time" | "t_start" | "t_end" | "wall_seconds" | "dt") => "s",
        (
            _,
            _,
            "step" | "contacts" | "neighbour_builds" | "quiescent" | "grain" | "crossings" | "activity" | "counts" | "w_up_down" | "cfl"
            | "re_tau" | "max_overlap_ratio",
        ) => "1",
        (_, _, "vertices") => "1 (point index: the XDMF polyvertex connectivity)",
        ("bed", _, "centres" | "radii") | ("grains", _, "radius") | ("trajectories", _, "position") | ("snapshots", _, "position") => "m",
        ("flow", "grid", _) | ("flow", "profiles", "z") => "m",
        ("grains", _, "mass") => "kg",
        ("snapshots" | "trajectories", _, "velocity") => "m/s",
        ("snapshots", _, "angular_velocity") => "rad/s",
        ("series", _, "kinetic_energy") => "J",
        ("flow", "fields", _) | ("flow", "profiles", "u_mean" | "u_rms" | "v_rms" | "w_rms") => "m/s",
        ("flow", "profiles", "uw") | ("flow", "series", "kinetic_energy" | "fluctuation_energy" | "wall_shear") => "m2/s2",
        ("flow", "series", "bulk_velocity" | "friction_velocity") => "m/s",
        ("flow", "series", "pressure_gradient") => "m/s2",
        ("flow", "series", "max_divergence") => "1/s",
        ("statistics", "u" | "v" | "w", "edges") => "m/s",
        ("statistics", "jumps", "lambda_d") => "d (grain diameters)",
        ("statistics", "jumps", "censored") => "1 (0 complete, 1 left-censored, 2 right-censored, 3 one sample)",
        _ => return None,
    })
}

/// Give every dataset under `group` that has none its `units` attribute (see `units_of`).
pub(crate) fn label_units(group: &hdf5::Group) -> hdf5::Result<()> {
    for name in group.member_names()? {
        if let Ok(sub) = group.group(&name) {
            label_units(&sub)?;
        } else if let Ok(dataset) = group.dataset(&name) {
            if dataset.attr("units").is_err() {
                if let Some(units) = units_of(&dataset.name()) {
                    set_text_attr(&dataset, "units", units)?;
                }
            }
        }
    }
    Ok(())
}

/// Bytes free to an unprivileged writer on the file system that holds `path` (or its folder).
pub fn free_bytes(path: &Path) -> Option<u64> {
    let dir = if path.is_dir() { path } else { path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new(".")) };
    let c = std::ffi::CString::new(dir.as_os_str().as_encoded_bytes()).ok()?;
    let mut stat: libc::statvfs = unsafe { std::mem::zeroed() };
    // SAFETY: `c` is a valid NUL-terminated path and `stat` a properly sized out-parameter.
    (unsafe { libc::statvfs(c.as_ptr(), &mut stat) } == 0).then(|| stat.f_bavail as u64 * stat.f_frsize as u64)
}

/// Room left for the metadata and the status of a file whose next write is refused.
const SPACE_RESERVE: u64 = 64 * 1024;

/// Refuse a write of about `bytes` that would fill the disk: HDF5 cannot recover from a full
/// disk in the middle of a write (the file it leaves cannot be read), so the run stops before
/// it, with every earlier record whole and room left to write its status.
pub fn ensure_space(path: &Path, bytes: u64) -> Result<(), OutputError> {
    let need = 2 * bytes + SPACE_RESERVE;
    match free_bytes(path) {
        Some(free) if free < need => Err(OutputError {
            path: path.to_path_buf(),
            source: hdf5::Error::from(format!(
                "no space left on the device: {free} bytes free, the next write needs about {need} (twice its {bytes} bytes and a reserve); everything written before it is in the file"
            )),
        }),
        _ => Ok(()),
    }
}

/// Rename a file set up under its partial name into place.
pub fn publish(partial: &Path, path: &Path) -> Result<(), OutputError> {
    std::fs::rename(partial, path).map_err(|e| OutputError {
        path: path.to_path_buf(),
        source: hdf5::Error::from(format!("cannot move {} into place: {e}", partial.display())),
    })
}

pub(crate) fn mark_closing(file: &hdf5::File, group: &str) -> hdf5::Result<()> {
    let g = file.group(group)?;
    if g.attr("closing").is_err() {
        g.new_attr::<u8>().create("closing")?.write_scalar(&1u8)?;
    }
    file.flush()
}

/// The (step, time) of the numbered groups (snapshots, fields) of `group` up to `step`, in
/// order; the later ones and those marked by `mark_closing` are unlinked.
pub(crate) fn keep_groups_up_to(group: &hdf5::Group, step: u64) -> hdf5::Result<Vec<(u64, f64)>> {
    let mut names = group.member_names()?;
    names.sort();
    let mut kept = Vec::new();
    for name in names {
        let g = group.group(&name)?;
        let (s, t) = (g.attr("step")?.read_scalar::<u64>()?, g.attr("time")?.read_scalar::<f64>()?);
        // A closing write (the last state of a stopped run) is not part of the record a resumed
        // run continues.
        let closing = g.attr("closing").is_ok();
        if s <= step && !closing && name == format!("{:06}", kept.len()) {
            kept.push((s, t));
        } else {
            group.unlink(&name)?;
        }
    }
    Ok(kept)
}

/// Write `values` as the 1-D dataset `name`: resized and rewritten in place when it exists,
/// so that a reader of the running file never finds it missing; created extendable otherwise.
pub(crate) fn replace<T: hdf5::H5Type>(group: &hdf5::Group, name: &str, values: impl Iterator<Item = T>) -> hdf5::Result<()> {
    let data: Vec<T> = values.collect();
    if group.link_exists(name) {
        let dataset = group.dataset(name)?;
        if dataset.is_resizable() {
            dataset.resize(data.len())?;
            return dataset.write_raw(&data[..]);
        }
        group.unlink(name)?;
    }
    let dataset = group.new_dataset::<T>().chunk(1024).shape(0..).create(name)?;
    dataset.resize(data.len())?;
    dataset.write_raw(&data[..])
}

/// Set a number attribute, rewriting it in place when it exists.
pub(crate) fn set_attr<T: hdf5::H5Type>(location: &hdf5::Location, name: &str, value: &T) -> hdf5::Result<()> {
    match location.attr(name) {
        Ok(attr) => attr.write_scalar(value),
        Err(_) => location.new_attr::<T>().create(name)?.write_scalar(value),
    }
}

/// The group `name` of `parent`, created when missing.
pub(crate) fn group_in(parent: &hdf5::Group, name: &str) -> hdf5::Result<hdf5::Group> {
    if parent.link_exists(name) {
        parent.group(name)
    } else {
        parent.create_group(name)
    }
}

/// The dataset `name` of `rows` × `columns` × 3 values, resized in place (chunked along the
/// rows; a dataset of another shape is replaced), with rows `from..` written from
/// `rows_from(from)` (those rows, row-major): records that grow as a run goes on are extended,
/// never rewritten, so the file does not fill with the space of their earlier copies, and only
/// the new rows are gathered.
pub(crate) fn extend_rows(
    group: &hdf5::Group,
    name: &str,
    rows: usize,
    columns: usize,
    from: usize,
    rows_from: impl FnOnce(usize) -> Vec<f64>,
) -> hdf5::Result<()> {
    let existing = group.dataset(name).ok().filter(|d| d.is_resizable() && d.shape().get(1..) == Some(&[columns, 3][..]));
    let (dataset, from) = match existing {
        Some(d) => (d, from.min(rows)),
        None => {
            if group.link_exists(name) {
                group.unlink(name)?;
            }
            let chunk = (4096 / (3 * columns).max(1)).max(1);
            (group.new_dataset::<f64>().chunk((chunk, columns, 3)).shape((0.., columns, 3)).create(name)?, 0)
        }
    };
    dataset.resize((rows, columns, 3))?;
    if from < rows {
        let tail = rows_from(from);
        let tail = ndarray::ArrayView3::from_shape((rows - from, columns, 3), &tail).expect("rows × columns × 3");
        dataset.write_slice(tail, ndarray::s![from..rows, .., ..])?;
    }
    Ok(())
}

/// Set a text attribute, rewriting it in place when it exists (a reader never finds it missing).
pub(crate) fn set_text_attr(location: &hdf5::Location, name: &str, value: &str) -> hdf5::Result<()> {
    let v: VarLenUnicode = value.parse().map_err(|e| hdf5::Error::from(format!("{e:?}")))?;
    match location.attr(name) {
        Ok(attr) => attr.write_scalar(&v),
        Err(_) => location.new_attr::<VarLenUnicode>().create(name)?.write_scalar(&v),
    }
}

/// `/bed/vertices` and `/grains/vertices`, 0 … n−1: the polyvertex connectivity of the XDMF
/// point sets (a file from an earlier version gains them when it is resumed).
fn write_vertices(file: &hdf5::File) -> hdf5::Result<()> {
    for (group, count) in [("bed", "bed/radii"), ("grains", "grains/radius")] {
        let group = file.group(group)?;
        if !group.link_exists("vertices") {
            let n = file.dataset(count)?.size() as i32;
            let vertices: Vec<i32> = (0..n).collect();
            group.new_dataset_builder().with_data(&vertices[..]).create("vertices")?;
            label_units(&group)?;
        }
    }
    Ok(())
}

fn write_vectors(group: &hdf5::Group, name: &str, v: &[DVec3]) -> hdf5::Result<()> {
    let data = flat(v);
    let view = ndarray::ArrayView2::from_shape((v.len(), 3), &data).expect("n × 3");
    group.new_dataset_builder().with_data(view).create(name)?;
    Ok(())
}

/// The last of the numbered groups (snapshots, fields) under `under` in the run file `path`,
/// which an earlier scene wrote; `kind` names that kind of file in the message if it is not one.
pub(crate) fn last_group(path: &Path, under: &str, kind: &str) -> Result<hdf5::Group, String> {
    if !path.exists() {
        return Err(format!("{} does not exist: run the scene that writes it first (its scene file says which)", path.display()));
    }
    let fail = |e: hdf5::Error| format!("{}: {e}", path.display());
    let file = hdf5::File::open(path).map_err(fail)?;
    let groups = file.group(under).map_err(|_| format!("{}: no /{under} (not {kind})", path.display()))?;
    let last = groups.member_names().map_err(fail)?.into_iter().max().ok_or_else(|| format!("{}: /{under} is empty", path.display()))?;
    groups.group(&last).map_err(fail)
}

/// Positions, velocities and angular velocities in scene order.
pub type SnapshotState = (Vec<DVec3>, Vec<DVec3>, Vec<DVec3>);

/// An (n, 3) dataset of `group` as vectors.
fn read_vectors(group: &hdf5::Group, name: &str) -> hdf5::Result<Vec<DVec3>> {
    let a = group.dataset(name)?.read_2d::<f64>()?;
    Ok(a.rows().into_iter().map(|r| DVec3::new(r[0], r[1], r[2])).collect())
}

/// The last snapshot of a run file: only its three datasets are read, so any run file with
/// snapshots will do (a `Run` placement).
pub fn read_last_snapshot(path: &Path) -> Result<SnapshotState, String> {
    let group = last_group(path, "snapshots", "a bedload run file")?;
    let read = |name: &str| read_vectors(&group, name).map_err(|e| format!("{}: {e}", path.display()));
    Ok((read("position")?, read("velocity")?, read("angular_velocity")?))
}

/// One snapshot of a run file with what a reader needs beside it (the grains' radii, the bed,
/// the box), as `bedload export` writes it out.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StoredSnapshot {
    /// The snapshot's index under `/snapshots`.
    pub index: usize,
    /// DEM step of the snapshot.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Grain centres (m), scene order.
    pub positions: Vec<DVec3>,
    /// Velocities (m/s).
    pub velocities: Vec<DVec3>,
    /// Angular velocities (rad/s).
    pub angular_velocities: Vec<DVec3>,
    /// Grain radii (m).
    pub radii: Vec<f64>,
    /// Bed centres (m).
    pub bed_centres: Vec<DVec3>,
    /// Bed radii (m).
    pub bed_radii: Vec<f64>,
    /// The box l_x, l_y, l_z (m): x and y periodic from 0, z from the wall.
    pub domain: [f64; 3],
    /// ρ_s (kg/m³).
    pub density: f64,
}

/// Snapshot `index` (default: the last) of the run file `path`.
pub fn read_snapshot(path: &Path, index: Option<usize>) -> Result<StoredSnapshot, String> {
    if !path.exists() {
        return Err(format!("{} does not exist: run the scene that writes it first (its scene file says which)", path.display()));
    }
    let fail = |e: hdf5::Error| format!("{}: {e}", path.display());
    let file = hdf5::File::open(path).map_err(fail)?;
    let snapshots = file.group("snapshots").map_err(|_| format!("{}: no /snapshots (not a run file with grains)", path.display()))?;
    let count = snapshots.member_names().map_err(fail)?.len();
    let index = match index {
        Some(k) if k < count => k,
        Some(k) => {
            return Err(format!("{}: snapshot {k} asked for; the file has {count} (0 … {})", path.display(), count.saturating_sub(1)))
        }
        None => count.checked_sub(1).ok_or_else(|| format!("{}: /snapshots is empty", path.display()))?,
    };
    (|| -> hdf5::Result<StoredSnapshot> {
        let group = snapshots.group(&format!("{index:06}"))?;
        let bed = file.group("bed")?;
        let scalar = |name: &str| file.attr(name).and_then(|a| a.read_scalar::<f64>());
        Ok(StoredSnapshot {
            index,
            step: group.attr("step")?.read_scalar()?,
            time: group.attr("time")?.read_scalar()?,
            positions: read_vectors(&group, "position")?,
            velocities: read_vectors(&group, "velocity")?,
            angular_velocities: read_vectors(&group, "angular_velocity")?,
            radii: file.dataset("grains/radius")?.read_raw()?,
            bed_centres: if bed.dataset("radii")?.size() > 0 { read_vectors(&bed, "centres")? } else { Vec::new() },
            bed_radii: bed.dataset("radii")?.read_raw()?,
            domain: [scalar("lx")?, scalar("ly")?, scalar("lz")?],
            density: scalar("grain_density")?,
        })
    })()
    .map_err(fail)
}

/// An XDMF data item that points into the run file `h5`.
pub(crate) fn xdmf_item(h5: &str, dims: &str, number_type: &str, precision: u8, path: &str) -> String {
    format!("<DataItem Dimensions=\"{dims}\" NumberType=\"{number_type}\" Precision=\"{precision}\" Format=\"HDF\">{h5}:{path}</DataItem>")
}

/// XDMF 3 text in the shape ParaView's default (XDMF3) reader draws: a temporal collection
/// with, per snapshot, one spatial collection of the bed and the grains, each a point set
/// with explicit polyvertex connectivity (without it the reader builds no cells).
pub fn xdmf_text(h5: &str, grains: usize, bed: usize, snapshots: &[(u64, f64)]) -> String {
    let real = |dims: &str, path: &str| xdmf_item(h5, dims, "Float", 8, path);
    let points = |name: &str, n: usize, group: &str, position: &str, vectors: &[(&str, String)], radius: &str| {
        let mut s = format!(
            "<Grid Name=\"{name}\" GridType=\"Uniform\">\n<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{n}\" NodesPerElement=\"1\">{}</Topology>\n<Geometry GeometryType=\"XYZ\">{}</Geometry>\n",
            xdmf_item(h5, &n.to_string(), "Int", 4, &format!("/{group}/vertices")),
            real(&format!("{n} 3"), position),
        );
        for (attribute, path) in vectors {
            s += &format!(
                "<Attribute Name=\"{attribute}\" AttributeType=\"Vector\" Center=\"Node\">{}</Attribute>\n",
                real(&format!("{n} 3"), path)
            );
        }
        s += &format!(
            "<Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">{}</Attribute>\n</Grid>\n",
            real(&n.to_string(), radius)
        );
        s
    };
    let bed_grid = if bed > 0 { points("bed", bed, "bed", "/bed/centres", &[], "/bed/radii") } else { String::new() };
    let mut s = String::from("<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n<Domain>\n");
    s += "<Grid Name=\"run\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (k, (_, time)) in snapshots.iter().enumerate() {
        let g = format!("/snapshots/{k:06}");
        s += &format!("<Grid Name=\"snapshot_{k:06}\" GridType=\"Collection\" CollectionType=\"Spatial\">\n<Time Value=\"{time:.9e}\"/>\n");
        s += &bed_grid;
        if grains > 0 {
            let vectors = [("velocity", format!("{g}/velocity")), ("angular_velocity", format!("{g}/angular_velocity"))];
            s += &points("grains", grains, "grains", &format!("{g}/position"), &vectors, "/grains/radius");
        }
        s += "</Grid>\n";
    }
    s += "</Grid>\n</Domain>\n</Xdmf>\n";
    s
}
