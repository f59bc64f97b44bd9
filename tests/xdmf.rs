//! The XDMF sidecars have the structure ParaView's default (XDMF3) reader draws (issue 11):
//! per snapshot one spatial collection of the bed and the grains, point sets with explicit
//! polyvertex connectivity, the flow on a rectilinear grid that includes the wall, the lid
//! and the periodic seam, and the velocity as one 3-component dataset. Every data item names
//! a dataset of the run file with the shape it declares. (`docs/paraview/render.py` opens the
//! same files in pvpython; see the README.)

use bedload::flow::output::viewer_velocity;
use bedload::systems::simulation::Simulation;
use std::path::Path;

/// Check every HDF data item under `node` against the file; returns the items seen.
fn check_items(node: roxmltree::Node, file: &hdf5::File, h5: &str) -> usize {
    let mut seen = 0;
    for item in node.descendants().filter(|n| n.has_tag_name("DataItem") && n.attribute("Format") == Some("HDF")) {
        let text = item.text().unwrap().trim();
        let path = text.strip_prefix(&format!("{h5}:")).unwrap_or_else(|| panic!("{text} does not point into {h5}"));
        let dataset = file.dataset(path).unwrap_or_else(|e| panic!("{path} is named in the XDMF but not in the file: {e}"));
        let declared: Vec<usize> = item.attribute("Dimensions").unwrap().split(' ').map(|d| d.parse().unwrap()).collect();
        assert_eq!(dataset.shape(), declared, "{path}");
        let precision: usize = item.attribute("Precision").unwrap().parse().unwrap();
        assert_eq!(dataset.dtype().unwrap().size(), precision, "{path}");
        seen += 1;
    }
    seen
}

/// A uniform point set: polyvertex topology with one connectivity item of n points, geometry
/// of n × 3; returns its attributes' names.
fn point_set(grid: roxmltree::Node, file: &hdf5::File, h5: &str) -> Vec<String> {
    let topology = grid.children().find(|n| n.has_tag_name("Topology")).unwrap();
    assert_eq!(topology.attribute("TopologyType"), Some("Polyvertex"));
    assert_eq!(topology.attribute("NodesPerElement"), Some("1"));
    let n: usize = topology.attribute("NumberOfElements").unwrap().parse().unwrap();
    let connectivity =
        topology.children().find(|c| c.has_tag_name("DataItem")).expect("polyvertex connectivity (without it the reader builds no cells)");
    let path = connectivity.text().unwrap().trim().split(':').nth(1).unwrap();
    let vertices: Vec<i32> = file.dataset(path).unwrap().read_raw().unwrap();
    assert_eq!(vertices, (0..n as i32).collect::<Vec<_>>());
    let geometry = grid.children().find(|c| c.has_tag_name("Geometry")).unwrap();
    assert_eq!(geometry.first_element_child().unwrap().attribute("Dimensions"), Some(format!("{n} 3").as_str()));
    check_items(grid, file, h5);
    grid.children().filter(|c| c.has_tag_name("Attribute")).map(|a| a.attribute("Name").unwrap().to_string()).collect()
}

#[test]
fn the_sidecars_have_the_structure_paraviews_default_reader_draws() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tiny.h5");
    let mut sim = Simulation::from_scene_file(Path::new("scenes/coupled_tiny.ron")).unwrap();
    sim.open_output(&path).unwrap();
    sim.run_until(0.012).unwrap();
    sim.finish("complete").unwrap();
    drop(sim);
    let file = hdf5::File::open(&path).unwrap();
    let snapshots = file.group("snapshots").unwrap().member_names().unwrap().len();
    let fields = file.group("flow/fields").unwrap().member_names().unwrap().len();
    assert!(snapshots >= 2 && fields >= 2, "{snapshots} snapshots, {fields} fields");

    // Grains and bed: a temporal collection of spatial collections, one per snapshot.
    let text = std::fs::read_to_string(dir.path().join("tiny.xmf")).unwrap();
    let xml = roxmltree::Document::parse(&text).unwrap();
    let domain = xml.root_element().first_element_child().unwrap();
    let temporal = domain.first_element_child().unwrap();
    assert_eq!(temporal.attribute("CollectionType"), Some("Temporal"));
    let steps: Vec<_> = temporal.children().filter(|c| c.has_tag_name("Grid")).collect();
    assert_eq!(steps.len(), snapshots);
    let mut times = Vec::new();
    for step in &steps {
        assert_eq!(step.attribute("CollectionType"), Some("Spatial"));
        times.push(step.children().find(|c| c.has_tag_name("Time")).unwrap().attribute("Value").unwrap().parse::<f64>().unwrap());
        let grids: Vec<_> = step.children().filter(|c| c.has_tag_name("Grid")).collect();
        let names: Vec<_> = grids.iter().map(|g| g.attribute("Name").unwrap()).collect();
        assert_eq!(names, ["bed", "grains"]);
        assert_eq!(point_set(grids[0], &file, "tiny.h5"), ["radius"]);
        assert_eq!(point_set(grids[1], &file, "tiny.h5"), ["velocity", "angular_velocity", "radius"]);
    }
    assert!(times.windows(2).all(|t| t[1] > t[0]), "{times:?}");

    // The flow: the viewer's grid spans wall to lid and seam to seam; velocity is one dataset.
    let text = std::fs::read_to_string(dir.path().join("tiny_flow.xmf")).unwrap();
    let xml = roxmltree::Document::parse(&text).unwrap();
    let temporal = xml.root_element().first_element_child().unwrap().first_element_child().unwrap();
    let steps: Vec<_> = temporal.children().filter(|c| c.has_tag_name("Grid")).collect();
    assert_eq!(steps.len(), fields);
    let flow = file.group("flow").unwrap();
    let attr = |name: &str| flow.attr(name).unwrap().read_scalar::<f64>().unwrap();
    let (x, y, z): (Vec<f64>, Vec<f64>, Vec<f64>) = (
        file.dataset("flow/grid/x_view").unwrap().read_raw().unwrap(),
        file.dataset("flow/grid/y_view").unwrap().read_raw().unwrap(),
        file.dataset("flow/grid/z_view").unwrap().read_raw().unwrap(),
    );
    assert_eq!((x[0], *x.last().unwrap(), y[0], *y.last().unwrap()), (0.0, attr("lx"), 0.0, attr("ly")));
    assert_eq!((z[0], *z.last().unwrap()), (0.0, attr("height")));
    for step in &steps {
        assert_eq!(check_items(*step, &file, "tiny.h5"), 4);
        let topology = step.children().find(|c| c.has_tag_name("Topology")).unwrap();
        assert_eq!(topology.attribute("TopologyType"), Some("3DRectMesh"));
        assert_eq!(topology.attribute("Dimensions"), Some(format!("{} {} {}", z.len(), y.len(), x.len()).as_str()));
        let velocity = step.children().find(|c| c.attribute("Name") == Some("velocity")).unwrap();
        assert_eq!(velocity.attribute("AttributeType"), Some("Vector"));
        let item = velocity.first_element_child().unwrap();
        assert_eq!(item.attribute("ItemType"), None, "a plain dataset, not a function of three");
        assert!(item.attribute("Dimensions").unwrap().ends_with(" 3"));
    }
    assert!(!text.contains("JOIN"));
}

/// The viewer's velocity: the stored centres inside, zero at the wall, the top cell's u, v
/// and w = 0 at a free-slip lid (zero at a no-slip one), and the seam a copy of x = 0, y = 0.
#[test]
fn the_viewer_velocity_adds_the_wall_the_lid_and_the_seam() {
    let (nx, ny, nz) = (3, 2, 2);
    let plane = nx * ny;
    let u: Vec<f64> = (0..nz * plane).map(|i| 1.0 + i as f64).collect();
    let v: Vec<f64> = u.iter().map(|x| 100.0 + x).collect();
    let w: Vec<f64> = (0..(nz + 1) * plane).map(|i| if i < plane || i >= nz * plane { 0.0 } else { 2.0 * i as f64 }).collect();
    let node = |out: &[f64], k: usize, j: usize, i: usize| -> [f64; 3] {
        let n = ((k * (ny + 1) + j) * (nx + 1) + i) * 3;
        [out[n], out[n + 1], out[n + 2]]
    };
    for no_slip in [false, true] {
        let out = viewer_velocity((nx, ny, nz), &u, &v, &w, no_slip);
        assert_eq!(out.len(), (nz + 2) * (ny + 1) * (nx + 1) * 3);
        for j in 0..=ny {
            for i in 0..=nx {
                assert_eq!(node(&out, 0, j, i), [0.0; 3], "wall");
                for k in 1..=nz {
                    let at = (k - 1) * plane + (j % ny) * nx + i % nx;
                    assert_eq!(node(&out, k, j, i), [u[at], v[at], 0.5 * (w[at] + w[at + plane])], "({k}, {j}, {i})");
                }
                let lid = node(&out, nz + 1, j, i);
                let top = node(&out, nz, j, i);
                assert_eq!(lid, if no_slip { [0.0; 3] } else { [top[0], top[1], 0.0] }, "lid");
            }
        }
    }
}
