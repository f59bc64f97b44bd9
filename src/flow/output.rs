//! The flow's part of a run file, under `/flow`, plus an XDMF sidecar for the velocity
//! fields (ParaView opens them as a rectilinear grid). Layout (documented in the README):
//!
//! ```text
//! /                   attrs: scene, scene_name, bedload_version, bedload_build, seed, status
//! /flow               attrs: nx, ny, nz, lx, ly, height, viscosity, top
//! /flow/grid/x (nx), y (ny), z_centres (nz), z_faces (nz+1)            m
//! /flow/series/<name> (rows,): step, time, dt, cfl, bulk_velocity, pressure_gradient,
//!                     wall_shear, friction_velocity, re_tau, kinetic_energy,
//!                     fluctuation_energy, max_divergence, wall_seconds
//! /flow/profiles/     z, u_mean, u_rms, v_rms, w_rms, uw (nz,), attrs samples, from, to
//! /flow/grid/x_view (nx+1), y_view (ny+1), z_view (nz+2): the viewer's nodes (seam, wall, lid)
//! /flow/fields/NNNNNN attrs time, step; u, v (nz, ny, nx) at the cell centres and
//!                     w (nz+1, ny, nx) on the faces (the exact state, for restarts);
//!                     velocity (nz+2, ny+1, nx+1, 3) on the viewer's nodes
//! /flow/control_plane coupled runs: time, crossings (per flow step), attr x
//! ```

use crate::output::OutputError;
use std::path::{Path, PathBuf};

/// One row of the flow's time series (the state after the step).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlowSeriesRow {
    /// Flow steps done.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Δt of the step (s).
    pub dt: f64,
    /// Δt times the advection rate of the state at the start of the step (RK3 limit √3).
    pub cfl: f64,
    /// U_b (m/s).
    pub bulk_velocity: f64,
    /// The mean driving pressure gradient G (m/s²).
    pub pressure_gradient: f64,
    /// ν ∂⟨u⟩/∂z at the wall (m²/s²).
    pub wall_shear: f64,
    /// u* = √(wall shear) (m/s).
    pub friction_velocity: f64,
    /// Re_τ = u* h / ν.
    pub re_tau: f64,
    /// Kinetic energy per unit mass, mean flow and fluctuations (m²/s²).
    pub kinetic_energy: f64,
    /// Of the fluctuations alone (m²/s²).
    pub fluctuation_energy: f64,
    /// Largest |∇·u| after the projection (1/s).
    pub max_divergence: f64,
    /// Wall-clock seconds since the run started.
    pub wall_seconds: f64,
}

/// A series dataset: its name and how to read it from a row.
type SeriesColumn = (&'static str, fn(&FlowSeriesRow) -> f64);

/// Grid facts written once.
pub struct FlowHeader<'a> {
    /// The scene's RON text.
    pub scene_text: &'a str,
    /// The scene's name.
    pub scene_name: &'a str,
    /// The scene's seed.
    pub seed: u64,
    /// Fourier modes in x.
    pub nx: usize,
    /// Fourier modes in y.
    pub ny: usize,
    /// Box length (m).
    pub lx: f64,
    /// Box width (m).
    pub ly: f64,
    /// Depth h (m).
    pub height: f64,
    /// ν (m²/s).
    pub viscosity: f64,
    /// "free-slip" or "no-slip".
    pub top: &'a str,
    /// Cell centres (m).
    pub z_centres: &'a [f64],
    /// Cell faces (m).
    pub z_faces: &'a [f64],
}

/// The flow's part of a run file: fields, series, profiles (and a coupled run's records).
pub struct FlowFile {
    path: PathBuf,
    file: hdf5::File,
    /// (step, time) of each field written.
    fields: Vec<(u64, f64)>,
    /// The XDMF sidecar of the fields: `run.xmf`, or `run_flow.xmf` beside a coupled run's
    /// grain sidecar.
    xdmf: PathBuf,
    dims: (usize, usize, usize),
    /// The lid is a wall (closed channel): the viewer's velocity is zero there too.
    no_slip_top: bool,
    /// Trajectory samples (times) already in the file from this session's writes.
    trajectory_rows: std::sync::atomic::AtomicUsize,
}

fn string_attr(location: &hdf5::Location, name: &str, value: &str) -> hdf5::Result<()> {
    crate::output::set_text_attr(location, name, value)
}

fn replace(group: &hdf5::Group, name: &str, data: &[f64]) -> hdf5::Result<()> {
    crate::output::replace(group, name, data.iter().copied())
}

impl FlowFile {
    /// A new file holding the flow only, with the scene attributes at its root.
    /// Written as `<path>.partial` until it is moved into place (`output::publish`), as a run
    /// file is.
    pub fn create(path: &Path, h: &FlowHeader) -> Result<FlowFile, OutputError> {
        let wrap = |source| OutputError { path: path.to_path_buf(), source };
        let file = hdf5::File::create(crate::output::partial_path(path)).map_err(wrap)?;
        (|| -> hdf5::Result<()> {
            string_attr(&file, "scene", h.scene_text)?;
            string_attr(&file, "scene_name", h.scene_name)?;
            string_attr(&file, "bedload_version", env!("CARGO_PKG_VERSION"))?;
            string_attr(&file, "bedload_build", crate::BUILD)?;
            string_attr(&file, "status", "running")?;
            string_attr(&file, "units", crate::output::UNITS_NOTE)?;
            file.new_attr::<u64>().create("seed")?.write_scalar(&h.seed)
        })()
        .map_err(wrap)?;
        let mut flow = FlowFile::attach(file, path, h)?;
        flow.xdmf = path.with_extension("xmf");
        Ok(flow)
    }

    /// The `/flow` part of the file of an interrupted run, to continue it from flow step
    /// `step`: later fields are removed (the resumed run writes them again).
    pub fn reopen(file: hdf5::File, path: &Path, step: u64, coupled: bool) -> Result<FlowFile, OutputError> {
        let wrap = |source| OutputError { path: path.to_path_buf(), source };
        let (dims, fields, no_slip_top) = (|| -> hdf5::Result<_> {
            let flow = file.group("flow")?;
            let n = |name: &str| -> hdf5::Result<usize> { Ok(flow.attr(name)?.read_scalar::<u64>()? as usize) };
            let top: hdf5::types::VarLenUnicode = flow.attr("top")?.read_scalar()?;
            write_view_grid(&flow)?;
            Ok(((n("nx")?, n("ny")?, n("nz")?), crate::output::keep_groups_up_to(&flow.group("fields")?, step)?, top.as_str() == "no-slip"))
        })()
        .map_err(wrap)?;
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let xdmf = if coupled { path.with_file_name(format!("{stem}_flow.xmf")) } else { path.with_extension("xmf") };
        if !coupled {
            string_attr(&file, "status", "running").map_err(wrap)?;
        }
        Ok(FlowFile { path: path.to_path_buf(), file, fields, dims, xdmf, no_slip_top, trajectory_rows: Default::default() })
    }

    /// The `/flow` part inside a file that already exists (a coupled run's file).
    pub fn attach(file: hdf5::File, path: &Path, h: &FlowHeader) -> Result<FlowFile, OutputError> {
        let wrap = |source| OutputError { path: path.to_path_buf(), source };
        let nz = h.z_centres.len();
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let xdmf = path.with_file_name(format!("{stem}_flow.xmf"));
        let no_slip_top = h.top == "no-slip";
        let out = FlowFile {
            path: path.to_path_buf(),
            file,
            fields: Vec::new(),
            dims: (h.nx, h.ny, nz),
            xdmf,
            no_slip_top,
            trajectory_rows: Default::default(),
        };
        (|| -> hdf5::Result<()> {
            let flow = out.file.create_group("flow")?;
            for (name, value) in [("nx", h.nx as u64), ("ny", h.ny as u64), ("nz", nz as u64)] {
                flow.new_attr::<u64>().create(name)?.write_scalar(&value)?;
            }
            for (name, value) in [("lx", h.lx), ("ly", h.ly), ("height", h.height), ("viscosity", h.viscosity)] {
                flow.new_attr::<f64>().create(name)?.write_scalar(&value)?;
            }
            string_attr(&flow, "top", h.top)?;
            let grid = flow.create_group("grid")?;
            let x: Vec<f64> = (0..h.nx).map(|i| i as f64 * h.lx / h.nx as f64).collect();
            let y: Vec<f64> = (0..h.ny).map(|j| j as f64 * h.ly / h.ny as f64).collect();
            replace(&grid, "x", &x)?;
            replace(&grid, "y", &y)?;
            replace(&grid, "z_centres", h.z_centres)?;
            replace(&grid, "z_faces", h.z_faces)?;
            write_view_grid(&flow)?;
            flow.create_group("series")?;
            flow.create_group("profiles")?;
            flow.create_group("fields")?;
            out.file.flush()
        })()
        .map_err(wrap)?;
        Ok(out)
    }

    /// The control plane's counts: the end time of each flow step and s, the grains that
    /// crossed downstream in it (`/flow/control_plane/{time, crossings}`, attr `x`).
    pub fn write_crossings(&self, plane: f64, counts: &[(f64, u64)]) -> Result<(), OutputError> {
        (|| -> hdf5::Result<()> {
            let group = match self.file.group("flow/control_plane") {
                Ok(g) => g,
                Err(_) => {
                    let g = self.file.create_group("flow/control_plane")?;
                    g.new_attr::<f64>().create("x")?.write_scalar(&plane)?;
                    g
                }
            };
            crate::output::replace(&group, "time", counts.iter().map(|c| c.0))?;
            crate::output::replace(&group, "crossings", counts.iter().map(|c| c.1))?;
            crate::output::label_units(&group)?;
            self.file.flush()
        })()
        .map_err(|source| OutputError { path: self.path.clone(), source })
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Fields written.
    pub fn field_count(&self) -> usize {
        self.fields.len()
    }

    /// Mark the last field as the closing state of the run (not one of the schedule's).
    pub fn mark_last_closing(&self) -> Result<(), OutputError> {
        let Some(k) = self.fields.len().checked_sub(1) else { return Ok(()) };
        crate::output::mark_closing(&self.file, &format!("flow/fields/{k:06}"))
            .map_err(|source| OutputError { path: self.path.clone(), source })
    }

    /// The step of the last field written.
    pub fn last_step(&self) -> Option<u64> {
        self.fields.last().map(|f| f.0)
    }

    /// One velocity field: u, v at the centres and w on the faces, each [z][y][x].
    pub fn write_field(&mut self, step: u64, time: f64, u: &[f64], v: &[f64], w: &[f64]) -> Result<(), OutputError> {
        let (nx, ny, nz) = self.dims;
        let view = viewer_velocity((nx, ny, nz), u, v, w, self.no_slip_top);
        crate::output::ensure_space(&self.path, 8 * (u.len() + v.len() + view.len() + w.len()) as u64)?;
        (|| -> hdf5::Result<()> {
            let group = self.file.group("flow/fields")?.create_group(&format!("{:06}", self.fields.len()))?;
            group.new_attr::<f64>().create("time")?.write_scalar(&time)?;
            group.new_attr::<u64>().create("step")?.write_scalar(&step)?;
            let centred = |name: &str, data: &[f64]| -> hdf5::Result<()> {
                let view = ndarray::ArrayView3::from_shape((nz, ny, nx), data).expect("nz × ny × nx");
                group.new_dataset_builder().with_data(view).create(name)?;
                Ok(())
            };
            centred("u", u)?;
            centred("v", v)?;
            let viewer = ndarray::ArrayView4::from_shape((nz + 2, ny + 1, nx + 1, 3), &view).expect("viewer grid × 3");
            group.new_dataset_builder().with_data(viewer).create("velocity")?;
            let faces = ndarray::ArrayView3::from_shape((nz + 1, ny, nx), w).expect("(nz + 1) × ny × nx");
            group.new_dataset_builder().with_data(faces).create("w")?;
            crate::output::label_units(&group)?;
            self.file.flush()
        })()
        .map_err(|source| OutputError { path: self.path.clone(), source })?;
        self.fields.push((step, time));
        let h5 = self.path.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        // Best effort: the HDF5 file is the record, the sidecar only a viewer's index into it.
        let _ = std::fs::write(&self.xdmf, xdmf_text(&h5, self.dims, &self.fields));
        Ok(())
    }

    /// Subsampled trajectories under `/trajectories`: grain (scene rows), time (n_t), and
    /// position (unwrapped x, y, z) and velocity as (n_t, n_grains, 3), replaced.
    pub fn write_trajectories(&self, grains: &[u32], times: &[f64], samples: &[[f64; 6]]) -> Result<(), OutputError> {
        (|| -> hdf5::Result<()> {
            let group = crate::output::group_in(&self.file, "trajectories")?;
            crate::output::replace(&group, "grain", grains.iter().map(|&g| g as u64))?;
            replace(&group, "time", times)?;
            // Only the samples since the last write are new (all of them after a reopen).
            let from = self.trajectory_rows.load(std::sync::atomic::Ordering::Relaxed);
            let columns = grains.len();
            for (name, offset) in [("position", 0), ("velocity", 3)] {
                let rows_from = |k: usize| samples[k * columns..].iter().flat_map(|s| [s[offset], s[offset + 1], s[offset + 2]]).collect();
                crate::output::extend_rows(&group, name, times.len(), columns, from, rows_from)?;
            }
            crate::output::label_units(&group)?;
            self.trajectory_rows.store(times.len(), std::sync::atomic::Ordering::Relaxed);
            self.file.flush()
        })()
        .map_err(|source| OutputError { path: self.path.clone(), source })
    }

    /// A run ended by `time.until_stationary`: attrs `stationary_from` (the end of the
    /// transient) and `stationary_judged_at` (the judgement that ended it) on `/statistics`.
    pub fn write_stationary_end(&self, from: f64, judged_at: f64) -> Result<(), OutputError> {
        use crate::output::{group_in, set_attr};
        (|| -> hdf5::Result<()> {
            let group = group_in(&self.file, "statistics")?;
            set_attr(&group, "stationary_from", &from)?;
            set_attr(&group, "stationary_judged_at", &judged_at)
        })()
        .map_err(|source| OutputError { path: self.path.clone(), source })
    }

    /// The online transport statistics under `/statistics` (README: layout), rewritten in place.
    pub fn write_statistics(&self, s: &crate::analysis::online::OnlineStatistics, ids_by_slot: &[u32]) -> Result<(), OutputError> {
        use crate::output::{self, group_in, set_attr};
        (|| -> hdf5::Result<()> {
            let group = group_in(&self.file, "statistics")?;
            set_attr(&group, "critical_velocity", &s.critical_velocity)?;
            set_attr(&group, "diameter", &s.diameter)?;
            output::replace(&group, "time", s.activity.iter().map(|a| a.0))?;
            output::replace(&group, "activity", s.activity.iter().map(|a| a.1))?;
            for (name, population) in [("all", &s.all), ("moving", &s.moving)] {
                let p = group_in(&group, name)?;
                output::replace(&p, "w_up_down", [population.w_up, population.w_down].into_iter())?;
                for (k, component) in ["u", "v", "w"].iter().enumerate() {
                    let c = group_in(&p, component)?;
                    let h = &population.histograms[k];
                    replace(&c, "edges", &h.edges())?;
                    output::replace(&c, "counts", h.counts.iter().copied())?;
                    let m = &population.moments[k];
                    let (mean, skewness) = if m.count > 0 { (m.mean(), m.skewness()) } else { (f64::NAN, f64::NAN) };
                    for (attr, value) in [
                        ("below", h.below as f64),
                        ("above", h.above as f64),
                        ("samples", m.count as f64),
                        ("sum", m.sum),
                        ("sum2", m.sum2),
                        ("sum3", m.sum3),
                        ("mean", mean),
                        ("skewness", skewness),
                    ] {
                        set_attr(&c, attr, &value)?;
                    }
                }
            }
            let mut jumps = s.jumps.clone();
            jumps.extend(s.open_events(ids_by_slot));
            let j = group_in(&group, "jumps")?;
            output::replace(&j, "grain", jumps.iter().map(|e| e.grain as u64))?;
            output::replace(&j, "t_start", jumps.iter().map(|e| e.t_start))?;
            output::replace(&j, "t_end", jumps.iter().map(|e| e.t_end))?;
            output::replace(&j, "lambda_d", jumps.iter().map(|e| e.lambda_d))?;
            // 0: a complete jump; 1 left-censored, 2 right-censored, 3 a single sample.
            let censored = jumps.iter().map(|e| match e.censored {
                None => 0u64,
                Some("left") => 1,
                Some("right") => 2,
                _ => 3,
            });
            output::replace(&j, "censored", censored)?;
            crate::output::label_units(&group)?;
            self.file.flush()
        })()
        .map_err(|source| OutputError { path: self.path.clone(), source })
    }

    /// Replace the series and profiles, and record the status (at the file's root); flushes.
    pub fn write_series(&mut self, rows: &[FlowSeriesRow], profiles: &Profiles, status: &str) -> Result<(), OutputError> {
        (|| -> hdf5::Result<()> {
            let series = self.file.group("flow/series")?;
            let columns: [SeriesColumn; 13] = [
                ("step", |r| r.step as f64),
                ("time", |r| r.time),
                ("dt", |r| r.dt),
                ("cfl", |r| r.cfl),
                ("bulk_velocity", |r| r.bulk_velocity),
                ("pressure_gradient", |r| r.pressure_gradient),
                ("wall_shear", |r| r.wall_shear),
                ("friction_velocity", |r| r.friction_velocity),
                ("re_tau", |r| r.re_tau),
                ("kinetic_energy", |r| r.kinetic_energy),
                ("fluctuation_energy", |r| r.fluctuation_energy),
                ("max_divergence", |r| r.max_divergence),
                ("wall_seconds", |r| r.wall_seconds),
            ];
            for (name, column) in columns {
                replace(&series, name, &rows.iter().map(column).collect::<Vec<_>>())?;
            }
            let group = self.file.group("flow/profiles")?;
            let nz = profiles.z.len();
            replace(&group, "z", &profiles.z)?;
            let names = ["u_mean", "u_rms", "v_rms", "w_rms", "uw"];
            let samples = profiles.samples.max(1) as f64;
            for (k, name) in names.iter().enumerate() {
                let column: Vec<f64> = (0..nz)
                    .map(|c| {
                        let m = profiles.sums[k * nz + c] / samples;
                        if (1..4).contains(&k) {
                            m.max(0.0).sqrt()
                        } else {
                            m
                        }
                    })
                    .collect();
                replace(&group, name, &column)?;
            }
            for (name, value) in [("samples", profiles.samples as f64), ("from", profiles.from), ("to", profiles.to)] {
                if group.attr(name).is_ok() {
                    group.delete_attr(name)?;
                }
                group.new_attr::<f64>().create(name)?.write_scalar(&value)?;
            }
            crate::output::label_units(&group)?;
            crate::output::label_units(&series)?;
            string_attr(&self.file, "status", status)?;
            self.file.flush()
        })()
        .map_err(|source| OutputError { path: self.path.clone(), source })
    }
}

/// Horizontal and time averages at the cell centres (sums of `ChannelFlow::accumulate_profiles`).
#[derive(Clone, Debug, Default)]
pub struct Profiles {
    /// Cell centres (m).
    pub z: Vec<f64>,
    /// ⟨u⟩, ⟨u'²⟩, ⟨v'²⟩, ⟨w'²⟩, ⟨u'w'⟩ summed over samples, n_z values each.
    pub sums: Vec<f64>,
    /// Samples summed.
    pub samples: u64,
    /// First and last sample times (s).
    pub from: f64,
    /// Last sample time (s).
    pub to: f64,
}

/// The last velocity field of a run file: (nx, ny, nz, u, v, w on faces).
pub type StoredField = (usize, usize, usize, Vec<f64>, Vec<f64>, Vec<f64>);

/// The box of a flow run file (`/flow` attrs lx, ly, height; m).
pub fn read_field_box(path: &Path) -> Result<(f64, f64, f64), String> {
    let fail = |e: hdf5::Error| format!("{}: {e}", path.display());
    let flow = hdf5::File::open(path).and_then(|f| f.group("flow")).map_err(fail)?;
    let length = |name: &str| flow.attr(name).and_then(|a| a.read_scalar::<f64>()).map_err(fail);
    Ok((length("lx")?, length("ly")?, length("height")?))
}

/// The last velocity field of a run file: its grid and u, v, w.
pub fn read_last_field(path: &Path) -> Result<StoredField, String> {
    let group = crate::output::last_group(path, "flow/fields", "a flow run file")?;
    let fail = |e: hdf5::Error| format!("{}: {e}", path.display());
    let read = |name: &str| -> Result<ndarray::ArrayD<f64>, String> { group.dataset(name).and_then(|d| d.read_dyn::<f64>()).map_err(fail) };
    let (u, v, w) = (read("u")?, read("v")?, read("w")?);
    let shape = u.shape().to_vec();
    let (nz, ny, nx) = (shape[0], shape[1], shape[2]);
    Ok((nx, ny, nz, u.into_raw_vec_and_offset().0, v.into_raw_vec_and_offset().0, w.into_raw_vec_and_offset().0))
}

/// `/flow/grid/{x,y,z}_view`, the nodes of the viewer's grid: x and y with the periodic
/// seam (x = l_x, y = l_y) added, z the cell centres with the wall (z = 0) and the lid (z = h)
/// added, so that a slice in ParaView reaches the bed and spans the whole box.
fn write_view_grid(flow: &hdf5::Group) -> hdf5::Result<()> {
    let grid = flow.group("grid")?;
    if !grid.link_exists("z_view") {
        let n = |name: &str| -> hdf5::Result<usize> { Ok(flow.attr(name)?.read_scalar::<u64>()? as usize) };
        let length = |name: &str| -> hdf5::Result<f64> { flow.attr(name)?.read_scalar::<f64>() };
        let (nx, ny, lx, ly, h) = (n("nx")?, n("ny")?, length("lx")?, length("ly")?, length("height")?);
        let centres: Vec<f64> = grid.dataset("z_centres")?.read_raw()?;
        let x: Vec<f64> = (0..=nx).map(|i| i as f64 * lx / nx as f64).collect();
        let y: Vec<f64> = (0..=ny).map(|j| j as f64 * ly / ny as f64).collect();
        let z: Vec<f64> = std::iter::once(0.0).chain(centres).chain(std::iter::once(h)).collect();
        replace(&grid, "x_view", &x)?;
        replace(&grid, "y_view", &y)?;
        replace(&grid, "z_view", &z)?;
    }
    crate::output::label_units(&grid)
}

/// The velocity on the viewer's grid (`write_view_grid`), [z][y][x][component] with
/// (n_z + 2) × (n_y + 1) × (n_x + 1) nodes: u, v at the cell centres and w averaged from the
/// two faces of each cell; zero at the wall; at the lid w = 0 with u, v of the top cell (the
/// free-slip condition ∂u/∂z = ∂v/∂z = 0) or zero (a no-slip lid); the seam repeats x = 0 and
/// y = 0. `w` is on the n_z + 1 faces.
pub fn viewer_velocity((nx, ny, nz): (usize, usize, usize), u: &[f64], v: &[f64], w: &[f64], no_slip_top: bool) -> Vec<f64> {
    let (vx, vy) = (nx + 1, ny + 1);
    let mut out = vec![0.0; (nz + 2) * vy * vx * 3];
    let plane = nx * ny;
    for k in 1..=nz {
        let c = k - 1;
        for j in 0..vy {
            for i in 0..vx {
                let at = c * plane + (j % ny) * nx + i % nx;
                let node = ((k * vy + j) * vx + i) * 3;
                out[node] = u[at];
                out[node + 1] = v[at];
                out[node + 2] = 0.5 * (w[at] + w[at + plane]);
            }
        }
    }
    if !no_slip_top {
        let (lid, top_cell) = ((nz + 1) * vy * vx * 3, nz * vy * vx * 3);
        for n in 0..vy * vx {
            out[lid + 3 * n] = out[top_cell + 3 * n];
            out[lid + 3 * n + 1] = out[top_cell + 3 * n + 1];
        }
    }
    out
}

/// XDMF 3: the fields as a temporal collection on the viewer's rectilinear grid (wall, cell
/// centres and lid in z; the periodic seam in x and y), the velocity as one 3-component
/// dataset (ParaView's default reader skips a JOIN of three scalars; it shows the components
/// and the magnitude of a vector itself).
pub fn xdmf_text(h5: &str, (nx, ny, nz): (usize, usize, usize), fields: &[(u64, f64)]) -> String {
    let real = |dims: &str, path: &str| crate::output::xdmf_item(h5, dims, "Float", 8, path);
    let (vx, vy, vz) = (nx + 1, ny + 1, nz + 2);
    let dims = format!("{vz} {vy} {vx}");
    let mut s = String::from("<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n<Domain>\n");
    s += "<Grid Name=\"flow\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (k, (_, time)) in fields.iter().enumerate() {
        let g = format!("/flow/fields/{k:06}");
        s += &format!(
            "<Grid Name=\"flow_{k:06}\" GridType=\"Uniform\">\n<Time Value=\"{time:.9e}\"/>\n<Topology TopologyType=\"3DRectMesh\" Dimensions=\"{dims}\"/>\n<Geometry GeometryType=\"VXVYVZ\">{}{}{}</Geometry>\n",
            real(&vx.to_string(), "/flow/grid/x_view"),
            real(&vy.to_string(), "/flow/grid/y_view"),
            real(&vz.to_string(), "/flow/grid/z_view"),
        );
        s += &format!(
            "<Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">{}</Attribute>\n",
            real(&format!("{dims} 3"), &format!("{g}/velocity"))
        );
        s += "</Grid>\n";
    }
    s += "</Grid>\n</Domain>\n</Xdmf>\n";
    s
}
