//! The command line: bad scenes get a clear error (file, line:column or field, value, what
//! is allowed) and exit code 2, never a panic; `check` prints the derived numbers; `run`
//! writes a file, and a run that stops leaves a valid one.

use std::path::Path;
use std::process::Command;

fn bedload(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_bedload")).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

const GOOD: &str = r#"Scene(
    name: "cli",
    domain: Domain(lx: 0.01, ly: 0.01, lz: 0.01),
    material: Material(youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: 0.5, friction: 0.6),
    grains: Grains(diameter: 8e-4, density: 1161, placement: Random(count: 20, z_min: 0.001, z_max: 0.005)),
    time: TimeStepping(dem_step: Auto(0.02), duration: 0.002),
)
"#;

fn refused(dir: &Path, name: &str, text: &str, expected: &[&str]) {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    for command in ["check", "run"] {
        let (code, _, err) = bedload(&[command, path.to_str().unwrap()]);
        assert_eq!(code, 2, "{command} {name}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(err.starts_with(&format!("error: {}", path.display())), "{name}: {err}");
        for e in expected {
            assert!(err.contains(e), "{name}: expected `{e}` in: {err}");
        }
    }
}

#[test]
fn bad_scenes_are_refused_with_where_and_why() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    refused(d, "syntax.ron", &GOOD.replace("lz: 0.01),", "lz: 0.01"), &[":4:"]);
    refused(d, "unknown.ron", &GOOD.replace("friction: 0.6", "friction: 0.6, colour: 3"), &[":4:", "colour", "friction"]);
    refused(d, "negative.ron", &GOOD.replace("diameter: 8e-4", "diameter: -8e-4"), &[":5:", "grains.diameter", "-8e-4", "> 0"]);
    refused(d, "crowded.ron", &GOOD.replace("count: 20", "count: 2000"), &["grains.placement", "2000 grains", "raise z_max to at least"]);
    refused(d, "step.ron", &GOOD.replace("Auto(0.02)", "Fixed(1e-4)"), &[":6:", "time.dem_step", "stability limit", "use Fixed("]);
    refused(
        d,
        "overlap.ron",
        &GOOD.replace(
            "Random(count: 20, z_min: 0.001, z_max: 0.005)",
            "List([GrainInit(position: (0.005, 0.005, 0.002)), GrainInit(position: (0.0055, 0.005, 0.002))])",
        ),
        &["grains.placement", "grains 0 and 1 overlap by 0.3750 d", "initial_overlap_fraction"],
    );
    refused(
        d,
        "missing.ron",
        &GOOD.replace("Random(count: 20, z_min: 0.001, z_max: 0.005)", "Csv(path: \"nowhere.csv\")"),
        &["nowhere.csv", "cannot read"],
    );
    std::fs::write(d.join("bad.csv"), "x,y,z\n0.005,0.005,0.002\n0.001,oops,0.003\n").unwrap();
    refused(
        d,
        "badcsv.ron",
        &GOOD.replace("Random(count: 20, z_min: 0.001, z_max: 0.005)", "Csv(path: \"bad.csv\")"),
        &["bad.csv:3", "oops"],
    );
    let (code, _, err) = bedload(&["check", d.join("absent.ron").to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("absent.ron") && err.contains("cannot read"), "{err}");
}

#[test]
fn check_prints_the_derived_numbers() {
    let (code, out, err) = bedload(&["check", "scenes/bench_bed_4998.ron"]);
    assert_eq!(code, 0, "{err}");
    for key in [
        "grains           4998",
        "bed hemispheres  512",
        "packing",
        "contact time",
        "Rayleigh time",
        "DEM step         5.0000e-7 s",
        "stability limit",
        "run time         about 2 s on one core: grains 9.996e6 grain-steps at 6.5e6/s",
    ] {
        assert!(out.contains(key), "missing `{key}` in:\n{out}");
    }
    // The bed surface and the bulk solid fraction of the LAMMPS peer's poured bed (measured
    // 4.18 d and 0.574; a random loose packing of frictional spheres lies near 0.55–0.60).
    let line = out.lines().find(|l| l.starts_with("bed surface")).unwrap_or_else(|| panic!("no bed surface in:\n{out}"));
    let number_after = |key: &str| -> f64 {
        let rest = &line[line.find(key).unwrap_or_else(|| panic!("{key} in {line}")) + key.len()..];
        rest.split_whitespace().next().unwrap().trim_end_matches(['d', ';']).parse().unwrap()
    };
    let (depth, fraction) = (number_after("m = "), number_after("solid fraction "));
    assert!((4.0..4.4).contains(&depth) && (0.55..0.60).contains(&fraction), "{line}");
    // A flow scene: the steps its fixed Δt gives on its grid.
    let (code, out, err) = bedload(&["check", "scenes/laminar_open_channel.ron"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("run time         under 1 s on one core: 100 steps of 5.000e-2 s on 2048 points"), "{out}");
}

#[test]
fn run_writes_the_file_and_a_stopped_run_leaves_a_valid_one() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.ron");
    std::fs::write(&good, GOOD).unwrap();
    let out = dir.path().join("good.h5");
    let (code, _, err) = bedload(&["run", good.to_str().unwrap(), "--out", out.to_str().unwrap(), "--threads", "2"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("done:"), "{err}");
    assert!(hdf5::File::open(&out).is_ok() && out.with_extension("xmf").exists());
    // The build that wrote the file: the version and the commit, as the banner and --version say.
    let build: hdf5::types::VarLenUnicode = hdf5::File::open(&out).unwrap().attr("bedload_build").unwrap().read_scalar().unwrap();
    let build = build.as_str();
    assert!(build.starts_with(concat!(env!("CARGO_PKG_VERSION"), " (")) && build.ends_with(')'), "{build}");
    assert!(err.starts_with(&format!("bedload {build}: ")), "{err}");
    let (code, version, _) = bedload(&["--version"]);
    assert_eq!((code, version.trim()), (0, format!("bedload {build}").as_str()));

    let bad = dir.path().join("escape.ron");
    std::fs::write(
        &bad,
        GOOD.replace(
            "Random(count: 20, z_min: 0.001, z_max: 0.005)",
            "List([GrainInit(position: (0.005, 0.005, 0.0095), velocity: (0, 0, 1000))])",
        ),
    )
    .unwrap();
    let out = dir.path().join("escape.h5");
    let (code, _, err) = bedload(&["run", bad.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("run stopped at step 1") && err.contains("left the domain"), "{err}");
    let file = hdf5::File::open(&out).unwrap();
    let status: hdf5::types::VarLenUnicode = file.attr("status").unwrap().read_scalar().unwrap();
    assert!(status.as_str().starts_with("stopped: step 1"), "{}", status.as_str());
}

/// `bedload sweep` runs each scene into DIR/<name>.h5 (DEM, flow-only and coupled alike); a
/// scene that fails does not stop the others, and the exit code says so.
#[test]
fn sweep_runs_each_scene_into_the_folder() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let (code, _, err) = bedload(&["sweep", "scenes/laminar_open_channel.ron", "scenes/single_bounce.ron", "--out", out]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("[1/2 laminar_open_channel]") || err.contains("sweep: 2 scenes done"), "{err}");
    for name in ["laminar_open_channel.h5", "single_bounce.h5"] {
        let file = hdf5::File::open(dir.path().join(name)).unwrap();
        let status: hdf5::types::VarLenUnicode = file.attr("status").unwrap().read_scalar().unwrap();
        assert_eq!(status.as_str(), "complete", "{name}");
    }
    let (code, _, err) = bedload(&["sweep", "scenes/missing.ron", "scenes/single_bounce.ron", "--out", out]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("1 of 2 scenes failed") && err.contains("missing.ron"), "{err}");
}

/// Every scene shipped in `scenes/` parses and passes the scene checks (the files it names,
/// such as a settled bed or a developed flow, are read at set-up, not here).
#[test]
fn every_shipped_scene_parses() {
    let mut count = 0;
    for entry in std::fs::read_dir("scenes").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "ron") {
            bedload::scene::Scene::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
            count += 1;
        }
    }
    assert!(count >= 30, "{count} scenes");
}

/// A scene whose input run file does not exist yet (issue 10, item 6): `check` checks the rest,
/// names the file and the scene beside it that writes it, and exits 0; `run` refuses it (2).
#[test]
fn check_accepts_a_scene_whose_input_run_is_not_written_yet() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("pour.ron"), GOOD.replace("time:", "output: Output(path: \"runs/bed.h5\"),\n    time:")).unwrap();
    let coupled = GOOD.replace("Random(count: 20, z_min: 0.001, z_max: 0.005)", "Run(path: \"runs/bed.h5\")");
    std::fs::write(d.join("on_bed.ron"), &coupled).unwrap();
    let scene = d.join("on_bed.ron");
    let (code, out, err) = bedload(&["check", scene.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let needs = format!("needs: {} (run {} first", d.join("runs/bed.h5").display(), d.join("pour.ron").display());
    assert!(out.contains(&needs), "expected `{needs}` in:\n{out}");
    assert!(out.contains("DEM step") && out.contains("bed hemispheres"), "the rest is checked:\n{out}");
    let (code, _, err) = bedload(&["run", scene.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(&needs), "{err}");
    // A bad field elsewhere is still an error.
    std::fs::write(&scene, coupled.replace("friction: 0.6", "friction: -0.6")).unwrap();
    let (code, _, err) = bedload(&["check", scene.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
}

/// Input that used to be accepted and should not be (issue 11): non-finite grain velocities,
/// overlapping hemispheres, a CSV whose first row has a typo, unknown fields inside nested
/// options, a negative grain density (blamed on the fluid before), and files that are not
/// UTF-8. A byte-order mark is accepted.
#[test]
fn more_bad_input_is_refused_with_where_and_why() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let one = |velocity: &str| {
        GOOD.replace(
            "Random(count: 20, z_min: 0.001, z_max: 0.005)",
            &format!("List([GrainInit(position: (0.005, 0.005, 0.002), velocity: {velocity})])"),
        )
    };
    refused(d, "nan.ron", &one("(NaN, 0, 0)"), &["grains.placement", "grain 0: velocity (NaN, 0, 0)", "finite"]);
    refused(d, "inf.ron", &one("(0, inf, 0)"), &["grains.placement", "grain 0: velocity (0, inf, 0)"]);
    let bed = |layout: &str| GOOD.replace("time:", &format!("bed: Bed(radius: 4e-4, layout: {layout}),\n    time:"));
    refused(
        d,
        "dense_bed.ron",
        &bed("Grid(nx: 20, ny: 20)"),
        &["bed.layout", "hemispheres 0 and 1 are 5.0000e-4 m apart", "must not overlap"],
    );
    std::fs::write(d.join("bed.csv"), "x,y,z\n0.001,0.001,0\n0.0015,0.001,0\n").unwrap();
    refused(d, "csv_bed.ron", &bed("Csv(path: \"bed.csv\")"), &["bed.layout", "hemispheres 0 and 1", "must not overlap"]);
    std::fs::write(d.join("typo.csv"), "0.OO24,0.005,0.002\n0.003,0.005,0.002\n").unwrap();
    let typo = GOOD.replace("Random(count: 20, z_min: 0.001, z_max: 0.005)", "Csv(path: \"typo.csv\")");
    refused(d, "typo.ron", &typo, &["typo.csv:1", "cell 1 `0.OO24` is not a number"]);
    let nested = GOOD.replace("z_max: 0.005)", "z_max: 0.005, seed: 7)");
    refused(d, "nested.ron", &nested, &[":5:", "seed"]);
    let negative = GOOD
        .replace("material:", "fluid: Fluid(density: 1000, kinematic_viscosity: 1e-6),\n    material:")
        .replace("density: 1161", "density: -1161");
    refused(d, "negative.ron", &negative, &["field `grains.density` = -1.161e3", "> 0"]);
    // A domain in millimetres would allocate terabytes: refused at `check` with the numbers.
    let millimetres = bed("Hexagonal").replace("Domain(lx: 0.01, ly: 0.01, lz: 0.01)", "Domain(lx: 60, ly: 60, lz: 10)");
    refused(d, "millimetres.ron", &millimetres, &["field `domain`", "would need about", "bed hemispheres", "lengths are in metres"]);
    let mut bytes = GOOD.replace("Scene(", "Scene( // caf\u{e9}").into_bytes();
    let at = bytes.iter().position(|&b| b == 0xc3).unwrap();
    bytes[at] = 0xff;
    let latin1 = d.join("latin1.ron");
    std::fs::write(&latin1, &bytes).unwrap();
    let (code, _, err) = bedload(&["check", latin1.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("latin1.ron:1:14") && err.contains("byte 0xff is not UTF-8"), "{err}");
    let bom = d.join("bom.ron");
    std::fs::write(&bom, format!("\u{feff}{GOOD}")).unwrap();
    let (code, _, err) = bedload(&["check", bom.to_str().unwrap()]);
    assert_eq!(code, 0, "a byte-order mark is accepted: {err}");
}

/// `bedload run` on a coupled scene records what the run achieved (issue 14): `/achieved` holds
/// θ at the bed surface and from the wall, u* both ways, z_b, Re_p*, ⟨U⟩, Re, Fr and St, each
/// with units, equal to what `analyze sweep` computes from the file, and the run prints them.
#[test]
fn a_coupled_run_records_what_it_achieved() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tiny.h5");
    let (code, _, err) = bedload(&["run", "scenes/coupled_tiny.ron", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("s (the second half; not stationary): θ = "), "{err}");
    let expected = bedload::analyze::laden_friction(&out, None).unwrap();
    let file = hdf5::File::open(&out).unwrap();
    for (name, value, units) in expected.named() {
        let d = file.dataset(&format!("achieved/{name}")).unwrap_or_else(|e| panic!("achieved/{name}: {e}"));
        assert_eq!(d.read_scalar::<f64>().unwrap(), value, "{name}");
        assert_eq!(d.attr("units").unwrap().read_scalar::<hdf5::types::VarLenUnicode>().unwrap().as_str(), units, "{name}");
    }
    // ⟨U⟩ is the scene's bulk velocity; θ at the bed surface is below the wall's, and held at U
    // the column does not speed up, so the drive alone gives the same θ.
    assert!((expected.bulk_velocity / 0.05 - 1.0).abs() < 1e-12 && expected.theta_bed < expected.theta_wall, "{expected:?}");
    assert_eq!(expected.theta_drive, Some(expected.theta_bed));
    assert!(err.contains(&format!("{:.4} from the drive alone", expected.theta_bed)), "{err}");
}

/// `bedload bench` times a coupled scene whose initial field is not made yet from a laminar
/// start, and says so (the full paper cases' field takes hours to make); grains from a file not
/// made yet are refused, as `run` refuses them.
#[test]
fn bench_times_a_scene_whose_initial_field_is_not_made_yet() {
    let dir = tempfile::tempdir().unwrap();
    let tiny = std::fs::read_to_string("scenes/coupled_tiny.ron").unwrap();
    let scene = dir.path().join("later.ron");
    std::fs::write(&scene, tiny.replace("field_interval: 0.01,", "field_interval: 0.01, initial: File(path: \"later_flow.h5\"),")).unwrap();
    let (code, out, err) = bedload(&["bench", "--scene", scene.to_str().unwrap(), "--steps", "20", "--threads", "1"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("later_flow.h5 is not made yet; timing from a laminar start"), "{err}");
    assert!(out.contains("wall time per simulated second") && out.contains("split by system set"), "{out}");
    let grains = dir.path().join("nograins.ron");
    std::fs::write(&grains, tiny.replace("Random(count: 30, z_min: 0.0013, z_max: 0.004)", "Run(path: \"bed.h5\")")).unwrap();
    let (code, _, err) = bedload(&["bench", "--scene", grains.to_str().unwrap(), "--steps", "20", "--threads", "1"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bed.h5"), "{err}");
}

/// `bedload check` on a coupled scene prints Re, Fr, St, θ and Re_p* (PAPER.md Table 1, Eqs. 6–7).
/// (Here and not in `tests/coupling.rs`: a child process inherits the HDF5 files its parent has
/// open, and with them their locks, so a test that spawns one beside tests that write and read
/// run files in the same process makes those reads fail now and then.)
#[test]
fn check_prints_the_dimensionless_numbers() {
    let out = Command::new(env!("CARGO_BIN_EXE_bedload")).args(["check", "scenes/coupled_tiny.ron"]).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    // Re = 0.05 × 0.01 / 1.003e-6 = 498.5; Fr = 0.05/√(9.81 × 0.01) = 0.160;
    // St = 1161 × (8e-4)² × 0.05 / (18 × 1000 × 1.003e-6 × 0.01) = 0.206.
    for expected in ["Re = U z_L/ν     498.5", "Fr = U/√(g z_L)  0.160", "St (Eq. 7)       0.206", "θ = ", "Re_p* = "] {
        assert!(text.contains(expected), "missing {expected:?} in\n{text}");
    }
}

/// Under a fixed gradient `check` prints the θ the drive sets, u*² = G (h − z_b) at the bed
/// surface it reports (issue 14). Its initial field not written yet, it checks the rest, though
/// the laminar state of this gradient (2.5 m/s at the lid) would fail the step's CFL, and says
/// Re, Fr and St wait for the field.
#[test]
fn check_prints_the_shields_number_that_a_fixed_gradient_sets() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("scenes/coupled_tiny.ron").unwrap().replace(
        "forcing: BulkVelocity(0.05),\n        step: Cfl(cfl: 1.0, max: 5e-4),",
        "forcing: PressureGradient(0.05),\n        step: Fixed(1e-3),\n        initial: File(path: \"runs/flow.h5\"),",
    );
    assert!(text.contains("PressureGradient(0.05)"));
    let scene = dir.path().join("driven.ron");
    std::fs::write(&scene, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_bedload")).args(["check", scene.to_str().unwrap()]).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("Re, Fr, St, u*   unknown until the initial field exists"), "{text}");
    let z_b: f64 = text.split("z_b = ").nth(1).and_then(|t| t.split_whitespace().next()).unwrap().parse().unwrap();
    assert!(z_b > 1e-3 && z_b < 4e-3, "{text}");
    // Eq. 6 by hand: ρ_f G (h − z_b) / ((ρ_s − ρ_f) g d).
    let theta = 1000.0 * 0.05 * (0.01 - z_b) / (161.0 * 9.81 * 8e-4);
    let line = text.lines().find(|l| l.starts_with("θ of the drive")).unwrap_or_else(|| panic!("{text}"));
    let printed: f64 = line.split_whitespace().nth(4).unwrap().parse().unwrap();
    assert!((printed / theta - 1.0).abs() < 1e-3, "{line}: by hand {theta}");
}

/// A build without the mpi feature under mpirun would run the scene once per copy, all
/// writing the same file: it refuses, saying how to build for ranks (issue 13).
#[cfg(not(feature = "mpi"))]
#[test]
fn a_build_without_mpi_refuses_to_run_as_several_copies() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_bedload"))
        .args(["run", "scenes/pile_settle.ron", "--out"])
        .arg(dir.path().join("pile.h5"))
        .env("OMPI_COMM_WORLD_SIZE", "2")
        .env("OMPI_COMM_WORLD_RANK", "0")
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{said}");
    assert!(said.contains("mpirun started 2 copies of a bedload built without MPI"), "{said}");
    assert!(said.contains("--features mpi"), "{said}");
    assert!(!dir.path().join("pile.h5").exists());
}
