//! LAMMPS and LIGGGHTS data in and out (issue 11): `bedload export` writes a run's snapshot as a
//! LAMMPS data file, a dump frame or CSV; the `LammpsData`, `LammpsDump` and `Csv` placements
//! and bed layouts read them back to the same bits, on the shared 4,998-grain bed that LAMMPS
//! settled; Debian's LAMMPS (`lmp`) reads what we write, and we read what it writes; bad files
//! are refused with the file, the line and what is allowed.

mod common;

use bedload::systems::simulation::Simulation;
use glam::DVec3;
use std::path::Path;
use std::process::Command;

const BOX: (f64, f64, f64) = (0.0388571428571414, 0.0190909090909089, 0.04);
const SHARED: &str = "../shared/bench/lammps";

fn scene(placement: &str, layout: &str) -> String {
    common::scene(
        "lammps_io",
        BOX,
        0.01,
        placement,
        &format!("bed: Bed(radius: 4e-4, layout: {layout}),\n    time: TimeStepping(dem_step: Fixed(5e-7), duration: 1e-5),"),
    )
}

fn shared(name: &str) -> String {
    std::fs::canonicalize(Path::new(SHARED).join(name)).unwrap().display().to_string()
}

fn bits(v: &[DVec3]) -> Vec<u64> {
    v.iter().flat_map(|p| p.to_array()).map(f64::to_bits).collect()
}

/// The grains (positions, velocities, spins) and the bed of a scene's initial state.
fn initial(text: &str) -> (Vec<u64>, Vec<u64>, Vec<u64>, Vec<u64>) {
    let mut sim = common::build(text);
    let g = sim.grains();
    (bits(&g.positions), bits(&g.velocities), bits(&g.angular_velocities), bits(&sim.contact_state().bed.centres))
}

fn export(run: &Path, format: &str, out: &Path) {
    let o =
        Command::new(env!("CARGO_BIN_EXE_bedload")).arg("export").arg(run).args(["--format", format, "--out"]).arg(out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The shared bed, run 20 steps so that every grain has a velocity and a spin, in a run file.
fn moving_bed(dir: &Path) -> (std::path::PathBuf, (Vec<u64>, Vec<u64>, Vec<u64>, Vec<u64>)) {
    let text = scene(&format!("Csv(path: {:?})", shared("bed_4998_mobile.csv")), &format!("Csv(path: {:?})", shared("bed_4998_fixed.csv")));
    let mut sim = Simulation::from_scene_text(&text, Path::new("test.ron")).unwrap();
    let run = dir.join("run.h5");
    sim.open_output(&run).unwrap();
    sim.run(20, |_| {}).unwrap();
    sim.finish("complete").unwrap();
    let g = sim.grains();
    let state = (bits(&g.positions), bits(&g.velocities), bits(&g.angular_velocities), bits(&sim.contact_state().bed.centres));
    assert_eq!(g.positions.len(), 4998);
    let spinning = g.angular_velocities.iter().filter(|w| w.length() > 0.0).count();
    assert!(spinning > 4000, "{spinning} grains spin after 20 steps");
    (run, state)
}

#[test]
fn exported_beds_read_back_to_the_same_bits() {
    let dir = tempfile::tempdir().unwrap();
    let (run, state) = moving_bed(dir.path());
    for (format, placement, layout) in [("lammps-data", "LammpsData", "LammpsData"), ("lammps-dump", "LammpsDump", "LammpsDump")] {
        let file = dir.path().join(format);
        export(&run, format, &file);
        let path = format!("{:?}", file.display().to_string());
        let back = initial(&scene(&format!("{placement}(path: {path})"), &format!("{layout}(path: {path})")));
        assert!(back == state, "{format}: the grains or the bed changed on the way");
    }
    let (grains, bed) = (dir.path().join("grains.csv"), dir.path().join("bed.csv"));
    export(&run, "csv", &grains);
    export(&run, "bed-csv", &bed);
    let back =
        initial(&scene(&format!("Csv(path: {:?})", grains.display().to_string()), &format!("Csv(path: {:?})", bed.display().to_string())));
    assert!((&back.0, &back.1, &back.3) == (&state.0, &state.1, &state.3), "csv: positions, velocities or bed changed");
}

/// Debian's LAMMPS (package `lammps`, installed by the README's set-up and `.ci/run`) reads
/// our data file and our dump, and writes them back as dumps that we read to the same bits.
#[test]
fn lammps_reads_what_we_write_and_we_read_what_it_writes() {
    let dir = tempfile::tempdir().unwrap();
    let (run, state) = moving_bed(dir.path());
    export(&run, "lammps-data", &dir.path().join("bed.data"));
    export(&run, "lammps-dump", &dir.path().join("bed.dump"));
    let deck = "units si\natom_style sphere\natom_modify map array\nboundary p p f\nread_data bed.data\n\
                write_dump all custom from_data.dump id type x y z vx vy vz omegax omegay omegaz radius modify format float %.17g sort id\n\
                delete_atoms group all\nread_dump bed.dump 20 x y z vx vy vz box yes add keep\n\
                write_dump all custom from_dump.dump id type xs ys zs vx vy vz modify format float %.17g sort id\n\
                clear\nunits si\natom_style sphere\natom_modify map array\nboundary p p f\nnewton off\ncomm_modify vel yes\n\
                read_data bed.data\ngroup mobile type 1\ngroup bed type 2\ninclude CONTACT\n\
                fix wall mobile wall/gran granular hertz ${kn} ${cor} tangential mindlin ${kt} ${xgt} ${mu} damping tsuji zplane 0.0 0.04\n\
                fix frozen bed freeze\nfix move mobile nve/sphere\nfix gravity mobile gravity 1.360388 vector 0 0 -1\n\
                neighbor 0.0002 bin\nneigh_modify delay 0 every 1 check yes exclude type 2 2\ntimestep 5e-7\nrun 20\n";
    // The second half runs the exported bed in LAMMPS with the shared contact law.
    let deck = deck.replace("CONTACT", &shared("contact.lmp"));
    std::fs::write(dir.path().join("in.read"), deck).unwrap();
    let lmp = Command::new("lmp").args(["-in", "in.read", "-log", "log.read", "-screen", "none"]).current_dir(dir.path()).output();
    let lmp = lmp.unwrap_or_else(|e| panic!("cannot run `lmp` ({e}): install Debian's lammps (README: set-up)"));
    let log = std::fs::read_to_string(dir.path().join("log.read")).unwrap_or_default();
    assert!(lmp.status.success(), "lmp failed:\n{log}");
    assert!(
        log.contains("  5510 atoms\n") && log.contains("5510 atoms after read"),
        "read_data and read_dump each read 4998 grains and 512 hemispheres:\n{log}"
    );
    assert!(log.contains("Loop time of") && log.contains("20 steps with 5510 atoms"), "LAMMPS ran the exported bed:\n{log}");
    let from_data = format!("{:?}", dir.path().join("from_data.dump").display().to_string());
    let back = initial(&scene(&format!("LammpsDump(path: {from_data})"), &format!("LammpsDump(path: {from_data})")));
    assert!(back == state, "through LAMMPS's read_data and write_dump");
    // A dump with scaled positions and no spins or radii: positions to round-off (x = lo + xs L),
    // velocities exactly.
    let from_dump = format!("{:?}", dir.path().join("from_dump.dump").display().to_string());
    let mut sim = common::build(&scene(&format!("LammpsDump(path: {from_dump})"), &format!("LammpsDump(path: {from_dump})")));
    let g = sim.grains();
    assert_eq!(bits(&g.velocities), state.1);
    let original: Vec<f64> = state.0.iter().map(|&b| f64::from_bits(b)).collect();
    let error = g.positions.iter().flat_map(|p| p.to_array()).zip(&original).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(error < 1e-17, "scaled positions off by {error:e} m");
}

/// A bad LAMMPS file stops set-up with the scene field, the file, the line and what is allowed.
#[test]
fn bad_lammps_files_are_refused_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let dump = |bounds: &str, rows: &str| {
        format!("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS {bounds}\nITEM: ATOMS id type x y z radius\n{rows}")
    };
    let good_box = format!("pp pp ff\n0 {}\n0 {}\n-4e-4 0.04", BOX.0, BOX.1);
    let cases = [
        ("long.dump", dump("pp pp ff\n0 38.857\n0 19.09\n-0.4 40", "1 1 0.001 0.001 0.001 4e-4\n2 1 0.003 0.001 0.001 4e-4\n"), "LammpsDump", "the box is 3.8857e1 m long in x, the scene's domain.lx is 3.88571428571414e-2 m (LAMMPS files must be in units si"),
        ("tilted.dump", dump(&format!("xy xz yz pp pp ff\n0 {} 0\n0 {} 0\n0 0.04 0", BOX.0, BOX.1), "1 1 0.001 0.001 0.001 4e-4\n2 1 0.003 0.001 0.001 4e-4\n"), "LammpsDump", "tilted.dump:5: a triclinic box"),
        ("big.dump", dump(&good_box, "1 1 0.001 0.001 0.001 4e-4\n2 1 0.003 0.001 0.001 5e-4\n"), "LammpsDump", "big.dump:11: atom 2 has radius 5e-4 m; the scene's is 4e-4 m"),
        ("typo.dump", dump(&good_box, "1 1 0.001 0.001 0.001 4e-4\n2 1 0.OO3 0.001 0.001 4e-4\n"), "LammpsDump", "typo.dump:11: x `0.OO3` is not a number"),
        ("short.dump", dump(&good_box, "1 1 0.001 0.001 0.001 4e-4\n2 1 0.003 0.001 4e-4\n"), "LammpsDump", "short.dump:11: 5 values for the 6 columns"),
        ("none.dump", dump(&good_box, "1 3 0.001 0.001 0.001 4e-4\n2 3 0.003 0.001 0.001 4e-4\n"), "LammpsDump", "no atoms of type [1]; the file has types {3}"),
        ("atomic.data", format!("title\n\n1 atoms\n1 atom types\n\n0 {} xlo xhi\n0 {} ylo yhi\n0 0.04 zlo zhi\n\nAtoms # atomic\n\n1 1 0.001 0.001 0.001\n", BOX.0, BOX.1), "LammpsData", "atomic.data:10: Atoms # atomic: only atom_style sphere"),
        ("count.data", format!("title\n\n2 atoms\n1 atom types\n\n0 {} xlo xhi\n0 {} ylo yhi\n0 0.04 zlo zhi\n\nAtoms # sphere\n\n1 1 8e-4 1161 0.001 0.001 0.001\n", BOX.0, BOX.1), "LammpsData", "the header declares 2 atoms, the Atoms section has 1"),
    ];
    for (name, text, placement, expected) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        let scene_text = scene(&format!("{placement}(path: {:?})", path.display().to_string()), "Hexagonal");
        let message = match Simulation::from_scene_text(&scene_text, Path::new("test.ron")) {
            Ok(_) => panic!("{name} was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(message.contains("grains.placement.path") && message.contains(expected), "{name}: {message}");
    }
}
