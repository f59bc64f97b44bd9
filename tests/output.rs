//! The run file opens, holds the scene text, the snapshots and the series, and the XDMF
//! sidecar points at datasets that exist.

use bedload::systems::simulation::Simulation;
use std::path::Path;

#[test]
fn run_file_layout() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bounce.h5");
    let scene_path = Path::new("scenes/single_bounce.ron");
    let mut sim = Simulation::from_scene_file(scene_path).unwrap();
    sim.open_output(&out).unwrap();
    sim.run_until(0.005).unwrap();
    sim.finish("complete").unwrap();
    let snapshots_expected = 1 + 5; // t = 0 and every 1 ms
    drop(sim);

    let file = hdf5::File::open(&out).unwrap();
    let scene: hdf5::types::VarLenUnicode = file.attr("scene").unwrap().read_scalar().unwrap();
    assert_eq!(scene.as_str(), std::fs::read_to_string(scene_path).unwrap());
    let status: hdf5::types::VarLenUnicode = file.attr("status").unwrap().read_scalar().unwrap();
    assert_eq!(status.as_str(), "complete");
    let snapshots = file.group("snapshots").unwrap();
    assert_eq!(snapshots.member_names().unwrap().len(), snapshots_expected);
    let last = snapshots.group("000005").unwrap();
    let time: f64 = last.attr("time").unwrap().read_scalar().unwrap();
    assert!((time - 0.005).abs() < 1e-6, "time {time}");
    let position = last.dataset("position").unwrap();
    assert_eq!(position.shape(), vec![1, 3]);
    let z = position.read_raw::<f64>().unwrap()[2];
    // Free fall from 2.4 mm: z = z0 − g t²/2, exact for velocity Verlet.
    assert!((z - (0.0024 - 0.5 * 9.81 * time * time)).abs() < 1e-15, "z = {z}");
    let series = file.group("series").unwrap();
    let n = series.dataset("time").unwrap().shape()[0];
    for name in ["step", "kinetic_energy", "contacts", "max_overlap_ratio", "wall_seconds", "neighbour_builds"] {
        assert_eq!(series.dataset(name).unwrap().shape(), vec![n], "{name}");
    }
    assert!(n >= 50);
    let xmf = std::fs::read_to_string(out.with_extension("xmf")).unwrap();
    assert_eq!(xmf.matches("<Grid Name=\"grains\"").count(), snapshots_expected);
    for reference in xmf.split("bounce.h5:").skip(1) {
        let path = &reference[..reference.find('<').unwrap()];
        assert!(file.dataset(path).is_ok(), "sidecar names {path}, which is not in the file");
    }
}

/// Every dataset of a run file carries its `units`, and the root the box and the grain (issue
/// 11: a file explains itself without the README). The coupled run has every record switched
/// on (snapshots, fields, trajectories, statistics, control plane); the flow-only one too.
#[test]
fn every_dataset_says_its_units() {
    fn visit(group: &hdf5::Group, missing: &mut Vec<String>, count: &mut usize) {
        for name in group.member_names().unwrap() {
            if let Ok(g) = group.group(&name) {
                visit(&g, missing, count);
            } else {
                let d = group.dataset(&name).unwrap();
                *count += 1;
                let units = d.attr("units").and_then(|a| a.read_scalar::<hdf5::types::VarLenUnicode>()).map(|u| u.to_string());
                if units.map_or(true, |u| u.is_empty()) {
                    missing.push(d.name());
                }
            }
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let coupled = std::fs::read_to_string("scenes/coupled_tiny.ron")
        .unwrap()
        .replace("field_interval: 0.01,", "field_interval: 0.005,\n        trajectories: Trajectories(grains: [0, 7], every: 1),")
        .replace("output: Output(series_interval: 0.001)", "output: Output(series_interval: 0.001, snapshot_interval: 0.005)");
    for (name, text) in [("coupled", coupled), ("flow", std::fs::read_to_string("scenes/laminar_open_channel.ron").unwrap())] {
        let out = dir.path().join(format!("{name}.h5"));
        let mut sim = Simulation::from_scene_text(&text, &dir.path().join(format!("{name}.ron"))).unwrap();
        sim.open_output(&out).unwrap();
        sim.run(u64::MAX, |_| {}).unwrap();
        sim.finish("complete").unwrap();
        drop(sim);
        let file = hdf5::File::open(&out).unwrap();
        let (mut missing, mut count) = (Vec::new(), 0);
        visit(&file, &mut missing, &mut count);
        assert!(count > 20, "{name}: {count} datasets");
        assert!(missing.is_empty(), "{name}: no units on {missing:?}");
        assert!(file.attr("units").is_ok(), "{name}: root units note");
        if name == "coupled" {
            for attr in ["lx", "ly", "lz", "grain_diameter", "grain_density"] {
                assert!(file.attr(attr).is_ok(), "{name}: root attribute {attr}");
            }
            let d: f64 = file.attr("grain_diameter").unwrap().read_scalar().unwrap();
            assert_eq!(d, 8e-4);
        }
    }
}
