//! LAMMPS and LIGGGHTS files, for beds and grain sets made by those codes or to be continued
//! in them: `dump custom` text files and data files (`read_data`, atom_style sphere), read
//! into atoms and written from a run's snapshot. Units are LAMMPS's `units si` (m, s, kg),
//! the units of a scene; the box must be orthogonal (no tilt).
//!
//! The files written here open in LAMMPS with `read_data FILE` (atom_style sphere) and
//! `read_dump FILE STEP x y z vx vy vz box yes add keep`; grains are atom type 1 with ids 1 … n
//! in the scene's order, the bed's hemispheres type 2 after them (frozen in LAMMPS with
//! `fix freeze`, as `../shared/bench/lammps/in.bed_bench` does).

use crate::output::StoredSnapshot;
use crate::scene::SceneError;
use glam::DVec3;
use std::fmt::Write as _;
use std::path::Path;

/// Atoms read from a LAMMPS file, sorted by id.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Atoms {
    /// Atom ids.
    pub ids: Vec<u64>,
    /// Atom types.
    pub types: Vec<u32>,
    /// Centres (m), as the file gives them (not wrapped).
    pub positions: Vec<DVec3>,
    /// Velocities (m/s); zero where the file has none.
    pub velocities: Vec<DVec3>,
    /// Angular velocities (rad/s); zero where the file has none.
    pub angular_velocities: Vec<DVec3>,
    /// Radii (m), when the file gives them (a dump's `radius` or `diameter`, a data file's
    /// diameter).
    pub radii: Option<Vec<f64>>,
    /// The line of the file each atom was read from, for messages.
    pub lines: Vec<usize>,
    /// The box's lower corner (m).
    pub box_lo: DVec3,
    /// The box's upper corner (m).
    pub box_hi: DVec3,
}

fn data_error(path: &Path, line: usize, message: impl Into<String>) -> SceneError {
    SceneError::DataFile { path: path.to_path_buf(), line, message: message.into() }
}

fn number<T: std::str::FromStr>(path: &Path, line: usize, cell: &str, what: &str) -> Result<T, SceneError> {
    cell.parse().map_err(|_| data_error(path, line, format!("{what} `{cell}` is not a number")))
}

/// A box's bounds line (`lo hi ...`).
fn bounds(path: &Path, line: usize, text: &str) -> Result<(f64, f64), SceneError> {
    let cells: Vec<&str> = text.split_whitespace().collect();
    if cells.len() < 2 {
        return Err(data_error(path, line, format!("box bounds `{text}`: two numbers (lo hi) expected")));
    }
    if cells.len() > 2 && cells[2].parse::<f64>().is_ok() {
        return Err(data_error(path, line, "a triclinic box (tilt factors): only orthogonal boxes can be read"));
    }
    Ok((number(path, line, cells[0], "lo")?, number(path, line, cells[1], "hi")?))
}

fn sort_by_id(mut atoms: Atoms) -> Atoms {
    let mut order: Vec<usize> = (0..atoms.ids.len()).collect();
    order.sort_by_key(|&k| atoms.ids[k]);
    let pick = |v: &[DVec3]| order.iter().map(|&k| v[k]).collect::<Vec<_>>();
    atoms.positions = pick(&atoms.positions);
    atoms.velocities = pick(&atoms.velocities);
    atoms.angular_velocities = pick(&atoms.angular_velocities);
    atoms.radii = atoms.radii.as_ref().map(|r| order.iter().map(|&k| r[k]).collect());
    atoms.types = order.iter().map(|&k| atoms.types[k]).collect();
    atoms.lines = order.iter().map(|&k| atoms.lines[k]).collect();
    atoms.ids = order.iter().map(|&k| atoms.ids[k]).collect();
    atoms
}

/// The last complete frame of a `dump custom` file. Columns come from its `ITEM: ATOMS`
/// header: `id`, `type`, the position as `x y z`, `xu yu zu` (unwrapped) or `xs ys zs`
/// (scaled), and optionally `vx vy vz`, `omegax omegay omegaz` and `radius` or `diameter`.
pub fn read_dump(path: &Path) -> Result<Atoms, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io { path: path.to_path_buf(), source })?;
    let lines: Vec<&str> = text.lines().collect();
    let mut last: Option<Atoms> = None;
    let mut k = 0;
    let (mut count, mut lo, mut hi) = (None::<usize>, DVec3::ZERO, DVec3::ZERO);
    while k < lines.len() {
        let line = lines[k].trim();
        if line.starts_with("ITEM: NUMBER OF ATOMS") {
            let n = lines.get(k + 1).ok_or_else(|| data_error(path, k + 1, "the atom count is missing"))?;
            count = Some(number(path, k + 2, n.trim(), "atom count")?);
            k += 2;
        } else if line.starts_with("ITEM: BOX BOUNDS") {
            if line.contains("xy") {
                return Err(data_error(path, k + 1, "a triclinic box (xy xz yz): only orthogonal boxes can be read"));
            }
            for axis in 0..3 {
                let row = lines.get(k + 1 + axis).ok_or_else(|| data_error(path, k + 1, "three bounds lines expected"))?;
                let (a, b) = bounds(path, k + 2 + axis, row)?;
                lo[axis] = a;
                hi[axis] = b;
            }
            k += 4;
        } else if let Some(columns) = line.strip_prefix("ITEM: ATOMS") {
            let n = count.ok_or_else(|| data_error(path, k + 1, "ITEM: ATOMS before ITEM: NUMBER OF ATOMS"))?;
            let names: Vec<&str> = columns.split_whitespace().collect();
            let column = |options: &[&str]| options.iter().find_map(|o| names.iter().position(|c| c == o));
            let need = |name: &str| column(&[name]).ok_or_else(|| data_error(path, k + 1, format!("no `{name}` column in `{line}`")));
            let (id, kind) = (need("id")?, need("type")?);
            let triple = |[a, b, c]: [&str; 3]| Some([column(&[a])?, column(&[b])?, column(&[c])?]);
            let (position, scaled) = match (triple(["x", "y", "z"]), triple(["xu", "yu", "zu"]), triple(["xs", "ys", "zs"])) {
                (Some(p), _, _) | (None, Some(p), _) => (p, false),
                (None, None, Some(p)) => (p, true),
                _ => return Err(data_error(path, k + 1, format!("no position columns (x y z, xu yu zu or xs ys zs) in `{line}`"))),
            };
            let velocity = triple(["vx", "vy", "vz"]);
            let omega = triple(["omegax", "omegay", "omegaz"]);
            let (radius, diameter) = (column(&["radius"]), column(&["diameter"]));
            let mut atoms =
                Atoms { box_lo: lo, box_hi: hi, radii: (radius.is_some() || diameter.is_some()).then(Vec::new), ..Default::default() };
            if lines.len() < k + 1 + n {
                break; // a frame cut short (a dump being written): the previous one stands
            }
            for (offset, row) in lines[k + 1..k + 1 + n].iter().enumerate() {
                let at = k + 2 + offset;
                let cells: Vec<&str> = row.split_whitespace().collect();
                if cells.len() != names.len() {
                    return Err(data_error(path, at, format!("{} values for the {} columns of `{line}`", cells.len(), names.len())));
                }
                let value = |c: usize| number::<f64>(path, at, cells[c], names[c]);
                let vector = |c: Option<[usize; 3]>| -> Result<DVec3, SceneError> {
                    Ok(match c {
                        Some([a, b, d]) => DVec3::new(value(a)?, value(b)?, value(d)?),
                        None => DVec3::ZERO,
                    })
                };
                let mut p = vector(Some(position))?;
                if scaled {
                    p = lo + p * (hi - lo);
                }
                atoms.ids.push(number(path, at, cells[id], "id")?);
                atoms.types.push(number(path, at, cells[kind], "type")?);
                atoms.positions.push(p);
                atoms.velocities.push(vector(velocity)?);
                atoms.angular_velocities.push(vector(omega)?);
                if let Some(r) = atoms.radii.as_mut() {
                    r.push(match (radius, diameter) {
                        (Some(c), _) => value(c)?,
                        (_, Some(c)) => 0.5 * value(c)?,
                        _ => unreachable!("radii only when a column exists"),
                    });
                }
                atoms.lines.push(at);
            }
            last = Some(atoms);
            k += 1 + n;
        } else {
            k += 1;
        }
    }
    last.map(sort_by_id).ok_or_else(|| data_error(path, 1, "no complete `ITEM: ATOMS` frame: not a LAMMPS dump custom file"))
}

/// A LAMMPS data file of atom_style sphere: the header's box, the `Atoms` section
/// (`id type diameter density x y z [ix iy iz]`) and, when present, `Velocities`
/// (`id vx vy vz wx wy wz`). Other sections are skipped.
pub fn read_data(path: &Path) -> Result<Atoms, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io { path: path.to_path_buf(), source })?;
    let mut atoms = Atoms { radii: Some(Vec::new()), ..Default::default() };
    let mut declared = None::<usize>;
    let mut section = "header";
    let mut velocities: Vec<(u64, DVec3, DVec3, usize)> = Vec::new();
    // The first line is a title, whatever it says.
    for (k, raw) in text.lines().enumerate().skip(1) {
        let at = k + 1;
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split_whitespace().collect();
        if cells[0].parse::<f64>().is_err() {
            section = cells[0];
            if section == "Atoms" {
                if let Some(style) = raw.split('#').nth(1).map(str::trim).filter(|s| !s.is_empty()) {
                    if style != "sphere" {
                        return Err(data_error(
                            path,
                            at,
                            format!("Atoms # {style}: only atom_style sphere (id type diameter density x y z) can be read"),
                        ));
                    }
                }
            }
            continue;
        }
        match section {
            "header" => {
                let keyword = cells[cells.len().saturating_sub(2)..].join(" ");
                match keyword.as_str() {
                    "xlo xhi" | "ylo yhi" | "zlo zhi" => {
                        let axis = match keyword.as_bytes()[0] {
                            b'x' => 0,
                            b'y' => 1,
                            _ => 2,
                        };
                        let (a, b) = bounds(path, at, line)?;
                        atoms.box_lo[axis] = a;
                        atoms.box_hi[axis] = b;
                    }
                    "xy xz" | "xz yz" => return Err(data_error(path, at, "a triclinic box (xy xz yz): only orthogonal boxes can be read")),
                    _ if cells.len() == 2 && cells[1] == "atoms" => declared = Some(number(path, at, cells[0], "atom count")?),
                    _ => {}
                }
            }
            "Atoms" => {
                if cells.len() != 7 && cells.len() != 10 {
                    return Err(data_error(
                        path,
                        at,
                        format!("{} values: atom_style sphere has 7 (id type diameter density x y z) or 10 (and ix iy iz)", cells.len()),
                    ));
                }
                let value = |c: usize, what: &str| number::<f64>(path, at, cells[c], what);
                atoms.ids.push(number(path, at, cells[0], "id")?);
                atoms.types.push(number(path, at, cells[1], "type")?);
                atoms.radii.as_mut().expect("data files give diameters").push(0.5 * value(2, "diameter")?);
                atoms.positions.push(DVec3::new(value(4, "x")?, value(5, "y")?, value(6, "z")?));
                atoms.lines.push(at);
            }
            "Velocities" => {
                if cells.len() != 7 {
                    return Err(data_error(
                        path,
                        at,
                        format!("{} values: atom_style sphere velocities have 7 (id vx vy vz wx wy wz)", cells.len()),
                    ));
                }
                let value = |c: usize| number::<f64>(path, at, cells[c], "velocity");
                let v = DVec3::new(value(1)?, value(2)?, value(3)?);
                let w = DVec3::new(value(4)?, value(5)?, value(6)?);
                velocities.push((number(path, at, cells[0], "id")?, v, w, at));
            }
            _ => {}
        }
    }
    if let Some(n) = declared.filter(|&n| n != atoms.ids.len()) {
        return Err(data_error(path, 1, format!("the header declares {n} atoms, the Atoms section has {}", atoms.ids.len())));
    }
    if atoms.ids.is_empty() {
        return Err(data_error(path, 1, "no Atoms section: not a LAMMPS data file"));
    }
    let mut atoms = sort_by_id(Atoms {
        velocities: vec![DVec3::ZERO; atoms.ids.len()],
        angular_velocities: vec![DVec3::ZERO; atoms.ids.len()],
        ..atoms
    });
    for (id, v, w, at) in velocities {
        let k =
            atoms.ids.binary_search(&id).map_err(|_| data_error(path, at, format!("a velocity for atom {id}, which is not in Atoms")))?;
        atoms.velocities[k] = v;
        atoms.angular_velocities[k] = w;
    }
    Ok(atoms)
}

/// The atoms of `types`, checked against the scene: the box's x and y lengths must be the
/// domain's (to 1e-9), a radius in the file must be `radius` (to 1e-6); positions are moved
/// so that the box starts at x = y = 0 and wrapped into it, z as the file gives it.
pub fn select(atoms: &Atoms, path: &Path, types: &[u32], (lx, ly): (f64, f64), radius: f64) -> Result<Atoms, SceneError> {
    let size = atoms.box_hi - atoms.box_lo;
    for (axis, length, name) in [(0, lx, "lx"), (1, ly, "ly")] {
        if (size[axis] - length).abs() > 1e-9 * length {
            return Err(data_error(
                path,
                1,
                format!("the box is {:e} m long in {}, the scene's domain.{name} is {length:e} m (LAMMPS files must be in units si, periodic box = domain)", size[axis], ["x", "y"][axis]),
            ));
        }
    }
    let mut out = Atoms { box_lo: atoms.box_lo, box_hi: atoms.box_hi, ..Default::default() };
    for k in (0..atoms.ids.len()).filter(|&k| types.contains(&atoms.types[k])) {
        if let Some(r) = atoms.radii.as_ref().map(|r| r[k]).filter(|r| (r - radius).abs() > 1e-6 * radius) {
            return Err(data_error(
                path,
                atoms.lines[k],
                format!("atom {} has radius {r:e} m; the scene's is {radius:e} m (one grain size per scene)", atoms.ids[k]),
            ));
        }
        let p = atoms.positions[k] - DVec3::new(atoms.box_lo.x, atoms.box_lo.y, 0.0);
        // Unwrapped coordinates (xu) may lie many boxes away, beyond the single shift of
        // `PeriodicBox::wrap`; rem_euclid can round up to the length itself.
        let wrapped = DVec3::new(p.x.rem_euclid(lx), p.y.rem_euclid(ly), p.z);
        let wrapped = DVec3::new(if wrapped.x >= lx { 0.0 } else { wrapped.x }, if wrapped.y >= ly { 0.0 } else { wrapped.y }, wrapped.z);
        out.ids.push(atoms.ids[k]);
        out.types.push(atoms.types[k]);
        out.positions.push(wrapped);
        out.velocities.push(atoms.velocities[k]);
        out.angular_velocities.push(atoms.angular_velocities[k]);
        out.lines.push(atoms.lines[k]);
    }
    if out.ids.is_empty() {
        let present: std::collections::BTreeSet<u32> = atoms.types.iter().copied().collect();
        return Err(data_error(path, 1, format!("no atoms of type {types:?}; the file has types {present:?}")));
    }
    Ok(out)
}

impl StoredSnapshot {
    /// The box's bottom: low enough for the bed's centres (on z = 0) and every grain.
    pub(crate) fn z_low(&self) -> f64 {
        let lowest = self.positions.iter().chain(&self.bed_centres).map(|p| p.z).fold(0.0, f64::min);
        let reach = self.radii.iter().chain(&self.bed_radii).copied().fold(0.0, f64::max);
        lowest - reach
    }

    /// (id, type, centre, velocity, spin, radius) of every atom: grains, then the bed.
    fn atoms(&self) -> impl Iterator<Item = (usize, u32, DVec3, DVec3, DVec3, f64)> + '_ {
        let grains =
            (0..self.positions.len()).map(|k| (k + 1, 1, self.positions[k], self.velocities[k], self.angular_velocities[k], self.radii[k]));
        let n = self.positions.len();
        let bed =
            (0..self.bed_centres.len()).map(move |k| (n + k + 1, 2, self.bed_centres[k], DVec3::ZERO, DVec3::ZERO, self.bed_radii[k]));
        grains.chain(bed)
    }
}

// Numbers are written in Rust's shortest round-trip form (`{:e}`), so that a file read back
// gives the same bits.

/// A LAMMPS data file (atom_style sphere) of the state: grains type 1, the bed type 2.
pub fn data_text(s: &StoredSnapshot, title: &str) -> String {
    let n = s.positions.len() + s.bed_centres.len();
    let types = if s.bed_centres.is_empty() { 1 } else { 2 };
    let mut t = format!("{title}\n\n{n} atoms\n{types} atom types\n\n");
    let _ = write!(
        t,
        "0 {:e} xlo xhi\n0 {:e} ylo yhi\n{:e} {:e} zlo zhi\n\nAtoms # sphere\n\n",
        s.domain[0],
        s.domain[1],
        s.z_low(),
        s.domain[2]
    );
    for (id, kind, p, _, _, r) in s.atoms() {
        let _ = writeln!(t, "{id} {kind} {:e} {:e} {:e} {:e} {:e}", 2.0 * r, s.density, p.x, p.y, p.z);
    }
    t += "\nVelocities\n\n";
    for (id, _, _, v, w, _) in s.atoms() {
        let _ = writeln!(t, "{id} {:e} {:e} {:e} {:e} {:e} {:e}", v.x, v.y, v.z, w.x, w.y, w.z);
    }
    t
}

/// A LAMMPS `dump custom` frame of the state: id type x y z vx vy vz omegax omegay omegaz radius.
pub fn dump_text(s: &StoredSnapshot) -> String {
    let n = s.positions.len() + s.bed_centres.len();
    let mut t = format!("ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS pp pp ff\n", s.step);
    let _ = write!(
        t,
        "0 {:e}\n0 {:e}\n{:e} {:e}\nITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius\n",
        s.domain[0],
        s.domain[1],
        s.z_low(),
        s.domain[2]
    );
    for (id, kind, p, v, w, r) in s.atoms() {
        let _ =
            writeln!(t, "{id} {kind} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e}", p.x, p.y, p.z, v.x, v.y, v.z, w.x, w.y, w.z, r);
    }
    t
}

/// The grains as the CSV a `Csv` placement reads: `x,y,z,u,v,w`.
pub fn grains_csv(s: &StoredSnapshot) -> String {
    let mut t = String::from("x,y,z,u,v,w\n");
    for (p, v) in s.positions.iter().zip(&s.velocities) {
        let _ = writeln!(t, "{:e},{:e},{:e},{:e},{:e},{:e}", p.x, p.y, p.z, v.x, v.y, v.z);
    }
    t
}

/// The bed as the CSV a `Csv` bed layout reads: `x,y,z`.
pub fn bed_csv(s: &StoredSnapshot) -> String {
    let mut t = String::from("x,y,z\n");
    for p in &s.bed_centres {
        let _ = writeln!(t, "{:e},{:e},{:e}", p.x, p.y, p.z);
    }
    t
}
