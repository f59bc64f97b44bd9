//! `bedload`: run, check, benchmark and analyse scenes (see `cli`).

mod cli;

use clap::Parser;
use cli::arguments::{Cli, Command};
use std::process::ExitCode;

fn main() -> ExitCode {
    // HDF5's file lock would refuse every reader (h5py, `bedload analyze`) of a run file while
    // the run writes it. The run writes each record whole and flushes it, so readers need no
    // lock; a user's own setting is kept.
    if std::env::var_os("HDF5_USE_FILE_LOCKING").is_none() {
        std::env::set_var("HDF5_USE_FILE_LOCKING", "FALSE");
    }
    let cli = Cli::parse();
    #[cfg(feature = "mpi")]
    let _mpi = match start_mpi(&cli.command) {
        Ok(universe) => universe,
        Err(code) => return code,
    };
    #[cfg(not(feature = "mpi"))]
    if let Some(copies) = launched_copies().filter(|&n| n > 1) {
        // Each copy would run the whole scene alone and write the same files.
        if std::env::var("OMPI_COMM_WORLD_RANK").or_else(|_| std::env::var("PMI_RANK")).map_or(true, |r| r == "0") {
            eprintln!(
                "error: mpirun started {copies} copies of a bedload built without MPI; build it with `cargo build --release --features mpi` to split a run over ranks, or run it without mpirun"
            );
        }
        return ExitCode::from(2);
    }
    match cli.command {
        Command::Run { scene, out, threads, resume } => match resume {
            Some(checkpoint) => cli::run::resume_run(&scene, &checkpoint, out, threads),
            None => cli::run::run(&scene, out, threads, ""),
        },
        Command::Sweep { scenes, out, threads } => cli::run::sweep(&scenes, &out, threads),
        Command::Check { scene } => cli::check::check(&scene),
        Command::Export { run, format, snapshot, out } => cli::export::export(&run, &format, snapshot, &out),
        Command::Bench { flow: Some(size), steps, threads, .. } => cli::bench::flow_step(&size, steps, &threads),
        Command::Bench { scene, steps, warm_up, threads, flow: None } => {
            cli::bench::run(&cli::bench::locate(&scene), steps, warm_up, &threads)
        }
        Command::Analyze { what } => cli::analyze_report::analyze(what),
    }
}

/// Under a launcher (`mpirun -np N`), MPI is initialised for `bedload run`, which splits the
/// run over the ranks (`bedload::ranks`); without one the binary behaves as a build without
/// the feature. MPI ends when the returned universe is dropped, after the command.
#[cfg(feature = "mpi")]
fn start_mpi(command: &Command) -> Result<Option<mpi::environment::Universe>, ExitCode> {
    let launched = ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"].iter().any(|v| std::env::var_os(v).is_some());
    if !launched {
        return Ok(None);
    }
    let Some((universe, _)) = mpi::initialize_with_threading(mpi::Threading::Serialized) else {
        eprintln!("error: MPI could not be initialised");
        return Err(ExitCode::from(2));
    };
    let ranks = bedload::ranks::Ranks::world();
    if ranks.size > 1 && !matches!(command, Command::Run { .. } | Command::Bench { .. }) {
        if ranks.is_root() {
            eprintln!("error: only `bedload run` and `bedload bench` are split over ranks yet (issue 13); run this command without mpirun");
        }
        return Err(ExitCode::from(2));
    }
    Ok(Some(universe))
}

/// How many copies a launcher (mpirun) started, if one did.
#[cfg(not(feature = "mpi"))]
fn launched_copies() -> Option<usize> {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE"].iter().find_map(|v| std::env::var(v).ok()).and_then(|n| n.parse().ok())
}
