//! The declarative scene: what a RON file may say, its defaults, and the checks made before
//! step one. Every error names the file, the place (line:column or field path) and the value,
//! and says what would be valid.

mod validation;

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A whole scene file. Unknown fields are errors.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// A short name, used in logs and as the default output file name.
    pub name: String,
    /// The box.
    pub domain: Domain,
    /// The carrier fluid. Absent for a dry DEM scene; present, it makes gravity buoyant.
    #[serde(default)]
    pub fluid: Option<Fluid>,
    /// Gravitational acceleration (m/s²). Default (0, 0, −9.81).
    #[serde(default = "default_gravity")]
    pub gravity: (f64, f64, f64),
    /// One material for grains, bed and walls (the paper's setting). Needed with grains.
    #[serde(default)]
    pub material: Option<Material>,
    /// The mobile grains. Absent: a flow-only scene (no DEM runs).
    #[serde(default)]
    pub grains: Option<Grains>,
    /// The carrier-phase flow solver. Absent: a DEM-only scene (no flow solver runs).
    #[serde(default)]
    pub flow: Option<FlowSpec>,
    /// Fixed roughness hemispheres centred on the wall. Absent: a flat wall.
    #[serde(default)]
    pub bed: Option<Bed>,
    /// Steps and duration.
    pub time: TimeStepping,
    /// Particle forces, applied in this order. Default: [Gravity].
    #[serde(default = "default_forces")]
    pub forces: Vec<ForceSpec>,
    #[serde(default)]
    /// Neighbour lists and contact-law options. Default: `Contact()`.
    pub contact: ContactSettings,
    #[serde(default)]
    /// What is written and when. Default: `Output()`.
    pub output: OutputSpec,
    /// Seed of every random choice the scene makes (grain placement). Default 1.
    #[serde(default = "default_seed")]
    pub seed: u64,
}

/// Box x_L × y_L × z_L (m), periodic in x and y, wall at z = 0 and a lid at z = z_L.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// x_L (m), streamwise.
    pub lx: f64,
    /// y_L (m), spanwise.
    pub ly: f64,
    /// z_L (m), the depth.
    pub lz: f64,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
/// The carrier fluid.
pub struct Fluid {
    /// ρ_f (kg/m³).
    pub density: f64,
    /// ν (m²/s).
    pub kinematic_viscosity: f64,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
/// The material of grains, bed and walls (PAPER.md Table 1).
pub struct Material {
    /// Y (Pa).
    pub youngs_modulus: f64,
    /// Poisson ratio, in (−1, 0.5).
    pub poisson_ratio: f64,
    /// Normal coefficient of restitution e, in (0, 1].
    pub restitution: f64,
    /// Coulomb friction coefficient μ_f ≥ 0.
    pub friction: f64,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
/// One species of mobile grains.
pub struct Grains {
    /// d (m).
    pub diameter: f64,
    /// ρ_s (kg/m³).
    pub density: f64,
    /// Where they start.
    pub placement: Placement,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
/// Where the grains start.
pub enum Placement {
    /// `count` grains at random, non-overlapping, centres in z_min ≤ z ≤ z_max, at rest.
    Random {
        /// How many.
        count: usize,
        /// Lowest centre (m).
        z_min: f64,
        /// Highest centre (m).
        z_max: f64,
    },
    /// Rows `x,y,z[,u,v,w]` (SI, header line optional); a relative path is taken from the
    /// scene file's folder.
    Csv {
        /// The file.
        path: String,
    },
    /// Grains given one by one.
    List(Vec<GrainInit>),
    /// The grains of the last snapshot of an earlier run file (positions, velocities and
    /// spins), e.g. a bed settled by a DEM-only scene; relative to the scene file's folder.
    /// With `tiles: (a, b)` the scene's box is a × b of the run's, and each grain is copied
    /// into every tile, tile by tile (x fastest).
    Run {
        /// The run file.
        path: String,
        /// Copies along x and y. Default (1, 1).
        #[serde(default = "one_tile")]
        tiles: (usize, usize),
    },
    /// The atoms of `types` (default `[1]`) in the last frame of a LAMMPS or LIGGGHTS
    /// `dump custom` file (columns from its `ITEM: ATOMS` line: id, type, x y z and optionally
    /// vx vy vz, omegax omegay omegaz, radius), in id order; units si, relative to the scene
    /// file's folder. The dump's box must have the domain's x and y lengths.
    LammpsDump {
        /// The dump file.
        path: String,
        /// The atom types that are grains.
        #[serde(default = "grain_atom_types")]
        types: Vec<u32>,
    },
    /// The atoms of `types` (default `[1]`) of a LAMMPS data file (atom_style sphere, with
    /// its Velocities section when present), in id order; units si.
    LammpsData {
        /// The data file.
        path: String,
        /// The atom types that are grains.
        #[serde(default = "grain_atom_types")]
        types: Vec<u32>,
    },
}

fn grain_atom_types() -> Vec<u32> {
    vec![1]
}

fn bed_atom_types() -> Vec<u32> {
    vec![2]
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
/// One grain of a `List` placement.
pub struct GrainInit {
    /// Centre (m).
    pub position: (f64, f64, f64),
    #[serde(default)]
    /// Velocity (m/s). Default 0.
    pub velocity: (f64, f64, f64),
    #[serde(default)]
    /// Angular velocity (rad/s). Default 0.
    pub angular_velocity: (f64, f64, f64),
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
/// The fixed roughness hemispheres, centred on the wall.
pub struct Bed {
    /// Radius of the hemispheres (m).
    pub radius: f64,
    /// Where their centres are.
    pub layout: BedLayout,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
/// Where the bed's hemispheres are.
pub enum BedLayout {
    /// Touching hemispheres in a close-packed triangular pattern; rows are fitted to the
    /// periodic box, so the spacing is stretched slightly where the box is not commensurate.
    Hexagonal,
    /// n_x × n_y centres on a rectangular grid filling the box (the paper: 99 × 49).
    Grid {
        /// Centres in x.
        nx: usize,
        /// Centres in y.
        ny: usize,
    },
    /// Rows `x,y,z` (header optional), relative to the scene file's folder.
    Csv {
        /// The file.
        path: String,
    },
    /// The atoms of `types` (default `[2]`, as `bedload export` writes the bed) in the last
    /// frame of a LAMMPS `dump custom` file; see `Placement::LammpsDump`.
    LammpsDump {
        /// The dump file.
        path: String,
        /// The atom types that are the bed.
        #[serde(default = "bed_atom_types")]
        types: Vec<u32>,
    },
    /// The atoms of `types` (default `[2]`) of a LAMMPS data file (atom_style sphere).
    LammpsData {
        /// The data file.
        path: String,
        /// The atom types that are the bed.
        #[serde(default = "bed_atom_types")]
        types: Vec<u32>,
    },
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
/// The steps and the duration.
pub struct TimeStepping {
    /// The DEM step Δt_p. Needed with grains.
    #[serde(default)]
    pub dem_step: Option<DemStep>,
    /// Simulated time to run (s).
    pub duration: f64,
    /// The largest impact speed the run should withstand (m/s); it sets the Hertz contact
    /// time and the stability limit. Default 1 m/s. Lower it for a gentle bed to allow a
    /// larger step; raise it for violent impacts.
    #[serde(default = "default_impact_velocity")]
    pub impact_velocity: f64,
    /// Coupled runs: end before `duration` once the transport is stationary over a span of at
    /// least `span` (issue 14: each case runs until it meets the rule). Default None.
    #[serde(default)]
    pub until_stationary: Option<UntilStationary>,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
/// When a coupled run may end early: the stationarity rule of `analyze online`
/// (`analysis::stationarity`; README, "The stationarity rule") applied to the run's own record every
/// `every` seconds of simulated time. The run ends, complete, at the first judgement whose
/// stationary span (from the end of the transient to the judgement) is at least `span` long.
pub struct UntilStationary {
    /// Shortest stationary span that ends the run (s); at least the rule's four windows of 1 s.
    pub span: f64,
    /// Simulated time between judgements (s). Default 1.
    #[serde(default = "default_judgement_interval")]
    pub every: f64,
}

fn default_judgement_interval() -> f64 {
    1.0
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
/// How Δt_p is chosen.
pub enum DemStep {
    /// A fixed step (s), refused if above the stability limit.
    Fixed(f64),
    /// This fraction of the Hertz contact time at `impact_velocity`: 0.02 resolves a contact
    /// with about 50 steps (restitution error ≲ 1 % for e ≥ 0.5; see the README's table).
    Auto(f64),
}

/// The flow solver of PAPER.md Eqs. 1–2 in the domain: the wall at z = 0, the top at z = lz.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "Flow")]
pub struct FlowSpec {
    /// Fourier modes in x and y (even, ≥ 4) and cells in z (≥ 4).
    pub grid: FlowGrid,
    /// γ of the tanh clustering of the z faces at the wall(s); 0 is uniform. Default 1.5.
    #[serde(default = "default_stretching")]
    pub stretching: f64,
    /// Default FreeSlip (the open channel); NoSlip makes a closed channel.
    #[serde(default)]
    pub top: FlowTop,
    /// How the flow is driven.
    pub forcing: FlowForcing,
    /// How Δt is chosen.
    pub step: FlowStep,
    #[serde(default)]
    /// The initial field. Default `Laminar(perturbation: 0)`.
    pub initial: FlowInitial,
    /// Mean profiles and rms are averaged over t ≥ this (s), and with grains the transport
    /// statistics (velocity pdfs and moments, activity, jumps) and the control-plane counts
    /// start here too, after the start-up transient. Default 0.
    #[serde(default)]
    pub statistics_from: f64,
    /// Simulated time between velocity-field snapshots (s). Default: first and last only.
    #[serde(default)]
    pub field_interval: Option<f64>,
    /// With grains: whether their drag acts back on the flow (PAPER.md Eq. 3). Default TwoWay.
    #[serde(default)]
    pub coupling: Coupling,
    /// With grains: the control plane x = x_p (m) normal to the flow, where the grains that
    /// cross downstream are counted per flow step. Default lx/2.
    #[serde(default)]
    pub control_plane: Option<f64>,
    /// With grains: v_cr (m/s), the speed that makes a grain moving (activity, moving-sample
    /// pdfs) and the streamwise velocity that makes a jump (ANALYSIS.md). Default 0.0125.
    #[serde(default = "default_critical_velocity")]
    pub critical_velocity: f64,
    /// With grains: within a flow step a grain's fluid velocity is interpolated again once it
    /// has moved this fraction of the smallest grid spacing. Default 0.01; 0 interpolates at
    /// every DEM substep.
    #[serde(default = "default_interpolation_tolerance")]
    pub interpolation_tolerance: f64,
    /// With grains: record these grains (scene rows) every `every` flow steps as trajectories
    /// (`/trajectories` in the run file). Default: none.
    #[serde(default)]
    pub trajectories: Option<TrajectorySpec>,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "Trajectories")]
/// Grains whose trajectories are recorded.
pub struct TrajectorySpec {
    /// Scene rows of the grains.
    pub grains: Vec<u32>,
    #[serde(default = "default_every")]
    /// Flow steps between records. Default 1.
    pub every: u64,
}

fn default_every() -> u64 {
    1
}

fn default_interpolation_tolerance() -> f64 {
    0.01
}

fn default_critical_velocity() -> f64 {
    0.0125
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, Default)]
/// Whether the grains act back on the flow.
pub enum Coupling {
    /// The flow moves the grains and the grains' drag acts back on the flow.
    #[default]
    TwoWay,
    /// The flow moves the grains and ignores them.
    OneWay,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
/// The flow grid.
pub struct FlowGrid {
    /// Fourier modes in x (even, ≥ 4).
    pub nx: usize,
    /// Fourier modes in y (even, ≥ 4).
    pub ny: usize,
    /// Cells in z (≥ 4).
    pub nz: usize,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Default)]
/// The top boundary.
pub enum FlowTop {
    /// Rigid lid: w = 0, ∂u/∂z = ∂v/∂z = 0.
    #[default]
    FreeSlip,
    /// A second wall (closed channel of height lz).
    NoSlip,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
/// How the flow is driven.
pub enum FlowForcing {
    /// Hold the bulk velocity at U (m/s) by adjusting the mean pressure gradient every substep.
    BulkVelocity(f64),
    /// A constant mean pressure gradient −(1/ρ) dp/dx = G (m/s²).
    PressureGradient(f64),
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
/// How the flow step is chosen.
pub enum FlowStep {
    /// Δt (s), refused if the initial field would exceed the RK3 limit CFL √3.
    Fixed(f64),
    /// Δt = cfl / (advection rate), at most `max` (s); cfl must be ≤ √3 (1.0 is a safe choice).
    Cfl {
        /// The CFL number aimed at (≤ √3).
        cfl: f64,
        /// The largest Δt (s).
        max: f64,
    },
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
/// The initial field of the flow.
pub enum FlowInitial {
    /// The laminar profile of the forcing plus seeded divergence-free perturbations of rms
    /// `perturbation` (m/s) in the lowest modes (0: the exact laminar state).
    Laminar {
        /// rms of the perturbations (m/s).
        perturbation: f64,
    },
    /// The last velocity field of a run file written by an earlier run on the same grid and
    /// box (relative to the scene file's folder). With `tiles: (a, b)` the scene's box and
    /// grid are a × b of the run's in x and y, and the field is repeated into every tile: the
    /// same flow, periodic on the smaller box, from which a larger box's turbulence develops.
    File {
        /// The run file.
        path: String,
        /// Copies along x and y. Default (1, 1).
        #[serde(default = "one_tile")]
        tiles: (usize, usize),
    },
}

fn one_tile() -> (usize, usize) {
    (1, 1)
}

impl Default for FlowInitial {
    fn default() -> Self {
        FlowInitial::Laminar { perturbation: 0.0 }
    }
}

fn default_stretching() -> f64 {
    1.5
}

/// A particle force, applied by its own system in scene order.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
pub enum ForceSpec {
    /// (ρ_p − ρ_f) ∀_p g: gravity with buoyancy (PAPER.md Eq. 4, first term).
    Gravity,
    /// A uniform force per unit mass a (m/s²) on every grain, F = m a: a stand-in for a
    /// driving flow in DEM-only tests (as LAMMPS's `fix addforce` in shared/bench/lammps).
    BodyAcceleration((f64, f64, f64)),
    /// The fluid's drag, ½ ρ_f C_D A |u_f − v_p| (u_f − v_p) with C_D of Eq. 5 (PAPER.md Eqs. 4–5),
    /// u_f interpolated at the grain centre from the flow (sixth-order Lagrange). Needs a flow.
    Drag,
    /// Saffman–Mei shear lift (`coupling::lift`), from the slip and the fluid vorticity at the
    /// grain. Not in PAPER.md's model (it neglects lift). Needs a flow.
    Lift,
    /// Added mass C_M ρ_f ∀_p (Du/Dt − dv_p/dt), C_M = 1/2, solved with the other forces rather
    /// than lagged (`coupling::added_mass`). Not in PAPER.md's model. Needs a flow.
    AddedMass,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default, rename = "Contact")]
/// Neighbour lists and contact-law options.
pub struct ContactSettings {
    /// Verlet skin as a fraction of the grain diameter. Default 0.1: a larger skin rebuilds
    /// less often but checks more candidate pairs every step.
    pub skin_fraction: f64,
    /// Clip the normal force at zero so that it never pulls (LIGGGHTS does not). Default false.
    pub clip_attractive_normal: bool,
    /// Stop the run when an overlap exceeds this fraction of the smaller radius. Default 0.25.
    pub max_overlap_fraction: f64,
    /// Evaluate contact damping with the full-step velocity predicted from the last force,
    /// v ≈ v_{n+½} + ½Δt F_n/m, instead of the half-step velocity v_{n+½} that LIGGGHTS and
    /// LAMMPS use. Default false (the paper's code). True cuts the restitution error of
    /// e = 0.01 about 15-fold at the same Δt_p (README, speed against error).
    pub predict_velocity: bool,
    /// Refuse a start whose overlaps exceed this fraction of the smaller diameter. Default
    /// 0.01: settled beds rest with overlaps far below it.
    pub initial_overlap_fraction: f64,
    /// Quiescent grains: a grain at rest in the bed stops moving and its contacts with other
    /// quiescent grains stop being evaluated, until the forces on it leave balance (README,
    /// "Quiescent grains"). Default `None`: every grain is integrated every step.
    pub quiescence: Option<Quiescence>,
}

impl Default for ContactSettings {
    fn default() -> Self {
        ContactSettings {
            skin_fraction: 0.1,
            clip_attractive_normal: false,
            predict_velocity: false,
            max_overlap_fraction: 0.25,
            initial_overlap_fraction: 0.01,
            quiescence: None,
        }
    }
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default, rename = "Quiescence")]
/// When a grain falls asleep and when it wakes (README, "Quiescent grains").
pub struct Quiescence {
    /// A grain is still while |v| and |ω| R both stay below this (m/s). Default 1e-5 m/s: a
    /// grain at it moves 0.0125 d in a second, slower than most of the creep of a sheared bed
    /// (README, "Quiescent grains").
    pub speed: f64,
    /// A grain still for this long, with the net force and torque on it inside the band,
    /// falls asleep (s). Default 2e-4 s (400 steps at the paper's Δt_p, 110 at the fast step).
    pub still_time: f64,
    /// The band, as a fraction of the grain's buoyant weight m g' (and of m g' R for the
    /// torque): a sleeping grain wakes when the net force on it (contacts, gravity, fluid)
    /// or the net torque leaves it. Default 0.3: the turbulent drag on bed grains (about two
    /// weights each in the coupled cases, by estimate) moves by more than 0.1 within a few
    /// flow steps, and with 0.1 they wake as fast as they sleep (README, "Quiescent grains").
    pub force_band: f64,
}

impl Default for Quiescence {
    fn default() -> Self {
        Quiescence { speed: 1e-5, still_time: 2e-4, force_band: 0.3 }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, Default)]
#[serde(deny_unknown_fields, default, rename = "Output")]
/// What a run writes, and when.
pub struct OutputSpec {
    /// HDF5 file to write; `bedload run --out` overrides it. Default: `<name>.h5`.
    pub path: Option<String>,
    /// Simulated time between particle snapshots (s). Default: first and last state only.
    pub snapshot_interval: Option<f64>,
    /// Simulated time between rows of the time series (s). Default: 200 rows per run.
    pub series_interval: Option<f64>,
    /// Simulated time between checkpoints (s), written to `<output stem>.checkpoint.h5` and
    /// replaced atomically each time, plus one at the end; `bedload run --resume` continues
    /// from one. Default: none.
    pub checkpoint_interval: Option<f64>,
}

fn default_gravity() -> (f64, f64, f64) {
    (0.0, 0.0, -9.81)
}
fn default_forces() -> Vec<ForceSpec> {
    vec![ForceSpec::Gravity]
}
fn default_seed() -> u64 {
    1
}
fn default_impact_velocity() -> f64 {
    1.0
}

/// The largest `Auto` fraction of the contact time a scene may ask for.
pub const MAX_AUTO_FRACTION: f64 = 0.2;

/// What is wrong with a scene, with where and what would be valid.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{path}: cannot read: {source}")]
    /// The file cannot be read.
    Io {
        /// The file.
        path: PathBuf,
        /// Why it cannot be read.
        source: std::io::Error,
    },
    #[error("{path}:{line}:{column}: {message}")]
    /// The RON does not parse.
    Syntax {
        /// The file.
        path: PathBuf,
        /// Line.
        line: usize,
        /// Column.
        column: usize,
        /// What the parser expected.
        message: String,
    },
    #[error("{path}{location}: field `{field}` = {value}: {allowed}")]
    /// A value is not allowed.
    Invalid {
        /// The file.
        path: PathBuf,
        /// `:line:column`, when the field is found in the text.
        location: String,
        /// The field, as a dotted path.
        field: String,
        /// Its value.
        value: String,
        /// What is allowed, or what would work.
        allowed: String,
    },
    #[error("{path}:{line}: {message}")]
    /// A data file the scene names has a bad line.
    DataFile {
        /// The data file.
        path: PathBuf,
        /// Line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    #[error("{path}{location}: field `{field}`: {source}")]
    /// A file the scene names is wrong.
    InFile {
        /// The scene file.
        path: PathBuf,
        /// `:line:column` of the field.
        location: String,
        /// The field that names the file.
        field: String,
        /// The error in that file.
        source: Box<SceneError>,
    },
}

impl SceneError {
    /// The value of `field` (a dotted path) is not allowed; the location is looked up in the
    /// scene's text.
    pub fn invalid(path: &Path, text: &str, field: &str, value: String, allowed: impl Into<String>) -> SceneError {
        SceneError::Invalid {
            path: path.to_path_buf(),
            location: locate_field(text, field).map(|(l, c)| format!(":{l}:{c}")).unwrap_or_default(),
            field: field.to_string(),
            value,
            allowed: allowed.into(),
        }
    }
}

impl Scene {
    /// Parse a scene from RON text; `path` is used in messages only.
    pub fn from_str(text: &str, path: &Path) -> Result<Scene, SceneError> {
        let options = ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
        let scene: Scene = options.from_str(text).map_err(|e| SceneError::Syntax {
            path: path.to_path_buf(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        })?;
        scene.validate(text, path)?;
        Ok(scene)
    }

    /// Read and parse a scene file; its text comes back too (it is stored in run files).
    pub fn from_file(path: &Path) -> Result<(Scene, String), SceneError> {
        let bytes = std::fs::read(path).map_err(|source| SceneError::Io { path: path.to_path_buf(), source })?;
        let text = utf8_text(&bytes, path)?;
        Ok((Scene::from_str(&text, path)?, text))
    }

    /// The grains of a scene that has them. The DEM is only built for such scenes
    /// (the DEM plugin is built only for those), and validation guarantees that grains come
    /// with a material and a DEM step.
    pub fn grains_spec(&self) -> &Grains {
        self.grains.as_ref().expect("the DEM is built only for scenes with grains")
    }

    /// The material of a scene with grains.
    pub fn material_spec(&self) -> &Material {
        self.material.as_ref().expect("validated: grains come with a material")
    }

    /// The DEM step of a scene with grains.
    pub fn dem_step_spec(&self) -> DemStep {
        self.time.dem_step.expect("validated: grains come with a DEM step")
    }

    /// A path named in the scene, resolved against the scene file's folder.
    pub fn resolve(scene_path: &Path, relative: &str) -> PathBuf {
        let p = Path::new(relative);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            scene_path.parent().unwrap_or(Path::new(".")).join(p)
        }
    }
}

/// A scene file's text: UTF-8, with a byte-order mark (as some editors write) dropped; a file
/// that is not UTF-8 is refused with the line and column of the first bad byte.
pub fn utf8_text(bytes: &[u8], path: &Path) -> Result<String, SceneError> {
    let bytes = bytes.strip_prefix("\u{feff}".as_bytes()).unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(text) => Ok(text.to_string()),
        Err(e) => {
            let good = &bytes[..e.valid_up_to()];
            let line = 1 + good.iter().filter(|&&b| b == b'\n').count();
            let column = 1 + good.iter().rev().take_while(|&&b| b != b'\n').count();
            Err(SceneError::Syntax {
                path: path.to_path_buf(),
                line,
                column,
                message: format!("byte 0x{:02x} is not UTF-8: save the scene as UTF-8 (plain ASCII is fine)", bytes[e.valid_up_to()]),
            })
        }
    }
}

/// Line and column (1-based) of a dotted field path such as `time.dem_step`, found by
/// looking for each name followed by `:` after the previous one. A best effort for messages.
pub fn locate_field(text: &str, dotted: &str) -> Option<(usize, usize)> {
    let mut from = 0;
    let mut found = None;
    for name in dotted.split('.') {
        let mut search = from;
        loop {
            let k = text[search..].find(name)? + search;
            let before_ok = k == 0 || !text.as_bytes()[k - 1].is_ascii_alphanumeric() && text.as_bytes()[k - 1] != b'_';
            let after = text[k + name.len()..].trim_start();
            if before_ok && after.starts_with(':') {
                found = Some(k);
                from = k + name.len();
                break;
            }
            search = k + name.len();
        }
    }
    let k = found?;
    let line = text[..k].matches('\n').count() + 1;
    let column = k - text[..k].rfind('\n').map(|p| p + 1).unwrap_or(0) + 1;
    Some((line, column))
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"Scene(
    name: "t",
    domain: Domain(lx: 0.01, ly: 0.01, lz: 0.02),
    material: Material(youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: 0.5, friction: 0.6),
    grains: Grains(diameter: 8e-4, density: 1161, placement: List([GrainInit(position: (0.005, 0.005, 0.001))])),
    time: TimeStepping(dem_step: Auto(0.02), duration: 0.01),
)"#;

    #[test]
    fn minimal_scene_parses_with_defaults() {
        let s = Scene::from_str(MINIMAL, Path::new("t.ron")).unwrap();
        assert_eq!(s.gravity, (0.0, 0.0, -9.81));
        assert_eq!(s.forces, vec![ForceSpec::Gravity]);
        assert!(s.fluid.is_none() && s.bed.is_none());
    }

    #[test]
    fn unknown_field_names_line_and_alternatives() {
        let text = MINIMAL.replace("lz: 0.02", "lz: 0.02, lw: 1");
        let e = Scene::from_str(&text, Path::new("t.ron")).unwrap_err().to_string();
        assert!(e.starts_with("t.ron:3:"), "{e}");
        assert!(e.contains("lw") && e.contains("lz"), "{e}");
    }

    #[test]
    fn negative_size_names_the_field_and_its_line() {
        let text = MINIMAL.replace("ly: 0.01", "ly: -0.01");
        let e = Scene::from_str(&text, Path::new("t.ron")).unwrap_err().to_string();
        assert!(e.contains("t.ron:3:30") && e.contains("`domain.ly`") && e.contains("-1e-2") && e.contains("> 0"), "{e}");
    }

    #[test]
    fn restitution_out_of_range_is_refused() {
        let text = MINIMAL.replace("restitution: 0.5", "restitution: 1.5");
        let e = Scene::from_str(&text, Path::new("t.ron")).unwrap_err().to_string();
        assert!(e.contains("material.restitution") && e.contains("(0, 1]"), "{e}");
    }
}
