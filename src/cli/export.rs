//! `bedload export`: one snapshot of a run file as a LAMMPS data or dump file, or as the CSV
//! a scene's `Csv` placement (or bed layout) reads.

use bedload::lammps::{bed_csv, data_text, dump_text, grains_csv};
use bedload::output::read_snapshot;
use std::path::Path;
use std::process::ExitCode;

/// The formats, as `--format` names them.
pub const FORMATS: [&str; 4] = ["lammps-data", "lammps-dump", "csv", "bed-csv"];

/// Write snapshot `snapshot` (default: the last) of `run` to `out` in `format`.
pub fn export(run: &Path, format: &str, snapshot: Option<usize>, out: &Path) -> ExitCode {
    if !FORMATS.contains(&format) {
        eprintln!("error: --format {format}: one of {} expected", FORMATS.join(", "));
        return ExitCode::from(2);
    }
    let state = match read_snapshot(run, snapshot) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let title = format!(
        "bedload export of {} (snapshot {}, t = {:.6e} s, step {}); units si, atom_style sphere",
        run.display(),
        state.index,
        state.time,
        state.step
    );
    let text = match format {
        "lammps-data" => data_text(&state, &title),
        "lammps-dump" => dump_text(&state),
        "csv" => grains_csv(&state),
        _ => bed_csv(&state),
    };
    if let Err(e) = std::fs::write(out, text) {
        eprintln!("error: {}: {e}", out.display());
        return ExitCode::from(1);
    }
    let (grains, bed) =
        (format!("{} grains (type 1)", state.positions.len()), format!("{} bed hemispheres (type 2)", state.bed_centres.len()));
    let held = match format {
        "csv" => grains,
        "bed-csv" => bed,
        _ => format!("{grains}, {bed}"),
    };
    println!("wrote {} ({format}): snapshot {} at t = {:.6e} s, {held}", out.display(), state.index, state.time);
    ExitCode::SUCCESS
}
