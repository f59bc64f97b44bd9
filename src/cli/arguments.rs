//! The command line: every command, argument and option, with its unit.

use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "bedload",
    version = bedload::BUILD,
    about = "Bedload transport: a DEM of grains on a rough bed, two-way coupled with a DNS of the open channel, and the statistics of intermittent transport",
    after_help = "Units are SI throughout (m, s, kg). Scenes are RON files (see the README's \"Scene format\")."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Run a scene and write its HDF5 file (and an XDMF sidecar for ParaView).
    Run {
        /// The scene file (RON).
        scene: PathBuf,
        /// Output file; default: the scene's output.path, else <scene name>.h5.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores). Results are identical for any count.
        #[arg(long)]
        threads: Option<usize>,
        /// Continue the run of SCENE from this checkpoint (written at the scene's
        /// output.checkpoint_interval): the same bits as a run that never stopped. Its run
        /// file (or `--out`) is continued when it exists, else a new one is started.
        #[arg(long, value_name = "CHECKPOINT")]
        resume: Option<PathBuf>,
    },
    /// Run several scenes one after another (e.g. the Shields series), one file each in DIR.
    Sweep {
        /// The scene files (RON), run in this order.
        scenes: Vec<PathBuf>,
        /// Folder for the run files, named <scene name>.h5.
        #[arg(long)]
        out: PathBuf,
        /// Worker threads per run (default: all cores). Results are identical for any count.
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Validate a scene and print the numbers derived from it (dimensionless groups, steps,
    /// cost, memory); exit 2 with the field, line and value when it is wrong.
    Check {
        /// The scene file (RON).
        scene: PathBuf,
    },
    /// Transport statistics: of a flux or activity series, trajectories, a run file's
    /// snapshots, a run's online record, a flow run's profiles, or a sweep of runs.
    Analyze {
        #[command(subcommand)]
        what: Analyze,
    },
    /// One snapshot of a run file as a LAMMPS data file (`read_data`, atom_style sphere), a
    /// LAMMPS `dump custom` frame (`read_dump`), or CSV (`x,y,z,u,v,w` grains, or `x,y,z` bed):
    /// grains are atom type 1 with ids 1 … n in scene order, the bed type 2; units si.
    Export {
        /// A run file (HDF5) with snapshots.
        run: PathBuf,
        /// lammps-data, lammps-dump, csv (the grains) or bed-csv (the bed).
        #[arg(long)]
        format: String,
        /// Snapshot index under /snapshots (0 is the first); default: the last.
        #[arg(long)]
        snapshot: Option<usize>,
        /// The file to write.
        #[arg(long)]
        out: PathBuf,
    },
    /// Speed: DEM throughput on a settled bed (grain-steps/s, split by phase) and restitution
    /// error against Δt_p; or the flow step's cost with `--flow`.
    Bench {
        /// Scene of the bed to time (found beside the binary's sources when not in the working
        /// folder).
        #[arg(long, default_value = "scenes/bench_bed_4998.ron")]
        scene: PathBuf,
        /// DEM steps (or flow steps with `--flow`) timed per thread count.
        #[arg(long, default_value_t = 2000)]
        steps: u64,
        /// DEM steps run before the timing starts (e.g. for grains of a scene with
        /// quiescence to fall asleep: they all start awake).
        #[arg(long, default_value_t = 50)]
        warm_up: u64,
        /// Thread counts to time, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "1,2")]
        threads: Vec<usize>,
        /// Time the flow solver's RK3 step and its FFT floor on an NXxNYxNZ grid instead
        /// (e.g. 128x256x128); `--steps` timed steps.
        #[arg(long)]
        flow: Option<String>,
    },
}

#[derive(Subcommand)]
pub enum Analyze {
    /// One non-negative integer per line (grains crossing the plane per step): D0 and the
    /// multifractal spectrum of the staircase.
    Flux {
        /// Text file: one count per line.
        file: PathBuf,
        /// Scales r in steps (default: powers of 2 up to T/16).
        #[arg(long, value_delimiter = ',')]
        scales: Option<Vec<u64>>,
        /// Smallest moment order q of the spectrum.
        #[arg(long, default_value_t = -5.0, allow_hyphen_values = true)]
        q_min: f64,
        /// Largest moment order q.
        #[arg(long, default_value_t = 5.0, allow_hyphen_values = true)]
        q_max: f64,
        /// Step in q.
        #[arg(long, default_value_t = 0.25)]
        q_step: f64,
        /// box (default) or event (the paper's Eq. 11).
        #[arg(long, default_value = "box")]
        partition: String,
        /// Print the report as JSON (keys in the README) instead of text.
        #[arg(long)]
        json: bool,
        /// Write PNG and SVG figures and report.md into this folder.
        #[arg(long)]
        plots: Option<PathBuf>,
    },
    /// One value per line (active grains per step): Gamma and negative-binomial fits.
    Activity {
        /// Text file: one activity (moving grains) per line.
        file: PathBuf,
        /// Print the report as JSON (keys in the README) instead of text.
        #[arg(long)]
        json: bool,
        /// Write PNG and SVG figures and report.md into this folder.
        #[arg(long)]
        plots: Option<PathBuf>,
    },
    /// A run's HDF5 file: its snapshots as trajectories, their activity fits and flux statistics.
    Run {
        /// A run file (HDF5) with snapshots.
        file: PathBuf,
        /// Critical velocity v_cr (m/s): a grain at |v| ≥ v_cr is moving.
        #[arg(long, default_value_t = 0.0125)]
        vcr: f64,
        /// Control plane x (m); default L/2.
        #[arg(long)]
        plane: Option<f64>,
        /// Print the report as JSON (keys in the README) instead of text.
        #[arg(long)]
        json: bool,
        /// Write PNG and SVG figures and report.md into this folder.
        #[arg(long)]
        plots: Option<PathBuf>,
    },
    /// Several runs: k(θ), β(θ), D0(θ), skewness(θ), P(w≥0)/P(w<0) against θ, and where k = 1.
    Sweep {
        /// Run files (HDF5), one per θ.
        files: Vec<PathBuf>,
        /// θ of each file, in order (default: each file's `theta` attribute).
        #[arg(long, value_delimiter = ',')]
        theta: Option<Vec<f64>>,
        /// Critical velocity v_cr (m/s): a grain at |v| ≥ v_cr is moving.
        #[arg(long, default_value_t = 0.0125)]
        vcr: f64,
        /// Print the report as JSON (keys in the README) instead of text.
        #[arg(long)]
        json: bool,
        /// Write PNG and SVG figures and report.md into this folder.
        #[arg(long)]
        plots: Option<PathBuf>,
        /// The block-bootstrap's block length (s; default five integrated autocorrelation times
        /// of the activity, at least eight blocks).
        #[arg(long, value_parser = parse_positive_seconds)]
        block: Option<f64>,
    },
    /// A coupled run's HDF5 file: the statistics it recorded as it ran (activity and its fits,
    /// the control plane's flux, velocity pdfs and skewness, jumps).
    Online {
        /// A coupled run's file (HDF5).
        file: PathBuf,
        /// Print the report as JSON (keys in the README) instead of text.
        #[arg(long)]
        json: bool,
        /// Write the activity and flux figures into this folder.
        #[arg(long)]
        plots: Option<PathBuf>,
        /// Take the activity and flux statistics from this time (s), or from where the run
        /// becomes stationary (`stationary`; the second half when it never does).
        #[arg(long, value_parser = parse_series_from, default_value = "0")]
        from: bedload::analyze::SeriesFrom,
        /// The block-bootstrap's block length (s; default five integrated autocorrelation times
        /// of the activity, at least eight blocks).
        #[arg(long, value_parser = parse_positive_seconds)]
        block: Option<f64>,
    },
    /// A flow run's HDF5 file: its averaged profiles in wall units against Spalding's law.
    Flow {
        /// A flow run's file (HDF5).
        file: PathBuf,
        /// Print the report as JSON (keys in the README) instead of text.
        #[arg(long)]
        json: bool,
        /// Write flow_profiles.png and .svg into this folder.
        #[arg(long)]
        plots: Option<PathBuf>,
    },
    /// CSV `particle_id,t,x,y,z,u,v,w` (SI): jumps, activity, crossings, velocity statistics.
    Trajectories {
        /// CSV file with the header `particle_id,t,x,y,z,u,v,w`.
        file: PathBuf,
        /// Periodic streamwise length (m).
        #[arg(long)]
        lx: f64,
        /// Grain diameter (m), the unit of jump lengths.
        #[arg(long)]
        diameter: f64,
        /// Critical velocity v_cr (m/s): a grain at |v| ≥ v_cr is moving.
        #[arg(long, default_value_t = 0.0125)]
        vcr: f64,
        /// Control plane x (m); default L/2.
        #[arg(long)]
        plane: Option<f64>,
        /// Output step (s); default: the median gap between distinct times.
        #[arg(long)]
        dt: Option<f64>,
        /// Print the report as JSON (keys in the README) instead of text.
        #[arg(long)]
        json: bool,
        /// Write PNG and SVG figures and report.md into this folder.
        #[arg(long)]
        plots: Option<PathBuf>,
    },
}

/// `--block`: a length of time, > 0.
fn parse_positive_seconds(text: &str) -> Result<f64, String> {
    text.parse::<f64>()
        .ok()
        .filter(|t| t.is_finite() && *t > 0.0)
        .ok_or_else(|| format!("{text:?} is not a length of time in seconds (> 0)"))
}

/// `--from` of `analyze online`: seconds, or `stationary`.
fn parse_series_from(text: &str) -> Result<bedload::analyze::SeriesFrom, String> {
    match text {
        "stationary" => Ok(bedload::analyze::SeriesFrom::Stationary),
        t => t
            .parse::<f64>()
            .ok()
            .filter(|t| t.is_finite() && *t >= 0.0)
            .map(bedload::analyze::SeriesFrom::Time)
            .ok_or_else(|| format!("{t:?} is neither a time in seconds (≥ 0) nor `stationary`")),
    }
}
