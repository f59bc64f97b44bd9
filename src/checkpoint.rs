//! Checkpoints: the whole state of a run as named arrays, written atomically to one HDF5 file.
//!
//! Floats are stored as f64 datasets and integers as u64 datasets, so every value comes back
//! with the same bits and a resumed run continues exactly as the uninterrupted one would.
//! Layout (it opens in h5py):
//!
//! ```text
//! /                 attrs: scene (RON text), bedload_version, bedload_build, step, time, output (run file path)
//! /floats/<name>    (len,) f64
//! /integers/<name>  (len,) u64
//! ```
//!
//! A checkpoint is written to `<path>.partial`, synced to disk and then renamed over `path`,
//! so a run killed while writing leaves the previous checkpoint whole.

use glam::DVec3;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
/// Why a checkpoint could not be written or read.
pub enum CheckpointError {
    #[error("{path}: {message}")]
    /// The file cannot be written or read.
    File {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    #[error("checkpoint entry `{name}`: {message}")]
    /// An entry is missing or does not fit the scene.
    Entry {
        /// The entry.
        name: String,
        /// What is wrong.
        message: String,
    },
}

fn missing(name: &str) -> CheckpointError {
    CheckpointError::Entry { name: name.into(), message: "missing (a checkpoint of another kind of run?)".into() }
}

fn wrong_length(name: &str, found: usize, expected: usize) -> CheckpointError {
    CheckpointError::Entry { name: name.into(), message: format!("{found} values where the scene needs {expected}") }
}

#[derive(Clone, Debug, Default, PartialEq)]
/// The whole state of a run as named arrays.
pub struct Checkpoint {
    /// The scene's RON text.
    pub scene: String,
    /// Steps of the finest clock done.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// The run file the checkpointed run was writing.
    pub output: String,
    /// Float arrays by name.
    pub floats: BTreeMap<String, Vec<f64>>,
    /// Integer arrays by name.
    pub integers: BTreeMap<String, Vec<u64>>,
}

/// State that goes into a checkpoint and comes back from one, under a name prefix.
pub trait Checkpointed {
    /// Put this state into `checkpoint` under `prefix`.
    fn save(&self, checkpoint: &mut Checkpoint, prefix: &str);
    /// Take this state back from `checkpoint`.
    fn restore(&mut self, checkpoint: &Checkpoint, prefix: &str) -> Result<(), CheckpointError>;
}

impl Checkpoint {
    /// Store floats under `name`.
    pub fn put_floats(&mut self, name: &str, values: impl IntoIterator<Item = f64>) {
        self.floats.insert(name.into(), values.into_iter().collect());
    }

    /// Store integers under `name`.
    pub fn put_integers(&mut self, name: &str, values: impl IntoIterator<Item = u64>) {
        self.integers.insert(name.into(), values.into_iter().collect());
    }

    /// Store vectors under `name`, three floats each.
    pub fn put_vectors(&mut self, name: &str, values: &[DVec3]) {
        self.put_floats(name, values.iter().flat_map(|v| v.to_array()));
    }

    /// The floats stored under `name`.
    pub fn floats(&self, name: &str) -> Result<&[f64], CheckpointError> {
        self.floats.get(name).map(|v| &v[..]).ok_or_else(|| missing(name))
    }

    /// The integers stored under `name`.
    pub fn integers(&self, name: &str) -> Result<&[u64], CheckpointError> {
        self.integers.get(name).map(|v| &v[..]).ok_or_else(|| missing(name))
    }

    /// Exactly `len` floats.
    pub fn floats_of(&self, name: &str, len: usize) -> Result<&[f64], CheckpointError> {
        let v = self.floats(name)?;
        if v.len() != len {
            return Err(wrong_length(name, v.len(), len));
        }
        Ok(v)
    }

    /// Copy exactly `into.len()` floats.
    pub fn floats_into(&self, name: &str, into: &mut [f64]) -> Result<(), CheckpointError> {
        into.copy_from_slice(self.floats_of(name, into.len())?);
        Ok(())
    }

    /// Exactly one float.
    pub fn float(&self, name: &str) -> Result<f64, CheckpointError> {
        Ok(self.floats_of(name, 1)?[0])
    }

    /// Exactly one integer.
    pub fn integer(&self, name: &str) -> Result<u64, CheckpointError> {
        let v = self.integers(name)?;
        if v.len() != 1 {
            return Err(wrong_length(name, v.len(), 1));
        }
        Ok(v[0])
    }

    /// Vectors stored by `put_vectors`; `len`: how many the scene needs, if it fixes that.
    pub fn vectors(&self, name: &str, len: Option<usize>) -> Result<Vec<DVec3>, CheckpointError> {
        let v = self.floats(name)?;
        if v.len() % 3 != 0 || len.is_some_and(|n| 3 * n != v.len()) {
            return Err(wrong_length(name, v.len(), 3 * len.unwrap_or(v.len() / 3)));
        }
        Ok(v.chunks_exact(3).map(|c| DVec3::new(c[0], c[1], c[2])).collect())
    }

    /// Copy exactly `into.len()` vectors.
    pub fn vectors_into(&self, name: &str, into: &mut [DVec3]) -> Result<(), CheckpointError> {
        into.copy_from_slice(&self.vectors(name, Some(into.len()))?);
        Ok(())
    }

    /// u32 values stored as integers.
    pub fn indices(&self, name: &str) -> Result<Vec<u32>, CheckpointError> {
        self.integers(name)?
            .iter()
            .map(|&i| u32::try_from(i).map_err(|_| CheckpointError::Entry { name: name.into(), message: format!("{i} is not an index") }))
            .collect()
    }

    /// Write atomically: `<path>.partial`, synced, then renamed over `path`.
    pub fn write(&self, path: &Path) -> Result<(), CheckpointError> {
        let partial = PathBuf::from(format!("{}.partial", path.display()));
        let written = self.write_partial(path, &partial);
        if written.is_err() {
            // The previous checkpoint stays; a broken new one is not left beside it.
            let _ = std::fs::remove_file(&partial);
        }
        written
    }

    fn write_partial(&self, path: &Path, partial: &Path) -> Result<(), CheckpointError> {
        let fail = |message: String| CheckpointError::File { path: path.to_path_buf(), message };
        let bytes = 8 * (self.floats.values().map(Vec::len).sum::<usize>() + self.integers.values().map(Vec::len).sum::<usize>()) as u64;
        crate::output::ensure_space(path, bytes).map_err(|e| fail(format!("{}; the previous checkpoint is kept", e.source)))?;
        let result = (|| -> hdf5::Result<()> {
            let file = hdf5::File::create(&partial)?;
            let text = |s: &str| s.parse::<hdf5::types::VarLenUnicode>().map_err(|e| hdf5::Error::from(format!("{e:?}")));
            file.new_attr::<hdf5::types::VarLenUnicode>().create("scene")?.write_scalar(&text(&self.scene)?)?;
            file.new_attr::<hdf5::types::VarLenUnicode>().create("output")?.write_scalar(&text(&self.output)?)?;
            file.new_attr::<hdf5::types::VarLenUnicode>().create("bedload_version")?.write_scalar(&text(env!("CARGO_PKG_VERSION"))?)?;
            file.new_attr::<hdf5::types::VarLenUnicode>().create("bedload_build")?.write_scalar(&text(crate::BUILD)?)?;
            file.new_attr::<u64>().create("step")?.write_scalar(&self.step)?;
            file.new_attr::<f64>().create("time")?.write_scalar(&self.time)?;
            let floats = file.create_group("floats")?;
            for (name, values) in &self.floats {
                floats.new_dataset_builder().with_data(&values[..]).create(name.as_str())?;
            }
            let integers = file.create_group("integers")?;
            for (name, values) in &self.integers {
                integers.new_dataset_builder().with_data(&values[..]).create(name.as_str())?;
            }
            file.flush()?;
            Ok(())
        })();
        result.map_err(|e| fail(format!("cannot write {}: {e}", partial.display())))?;
        std::fs::File::open(partial).and_then(|f| f.sync_all()).map_err(|e| fail(format!("cannot sync {}: {e}", partial.display())))?;
        std::fs::rename(partial, path).map_err(|e| fail(format!("cannot move {} into place: {e}", partial.display())))
    }

    /// Read a checkpoint written by `write`.
    pub fn read(path: &Path) -> Result<Checkpoint, CheckpointError> {
        let fail = |e: hdf5::Error| CheckpointError::File { path: path.to_path_buf(), message: format!("not a readable checkpoint: {e}") };
        let file = hdf5::File::open(path).map_err(fail)?;
        let text = |name: &str| -> hdf5::Result<String> { Ok(file.attr(name)?.read_scalar::<hdf5::types::VarLenUnicode>()?.to_string()) };
        let mut c = Checkpoint {
            scene: text("scene").map_err(fail)?,
            output: text("output").map_err(fail)?,
            step: file.attr("step").and_then(|a| a.read_scalar::<u64>()).map_err(fail)?,
            time: file.attr("time").and_then(|a| a.read_scalar::<f64>()).map_err(fail)?,
            ..Default::default()
        };
        let floats = file.group("floats").map_err(fail)?;
        for name in floats.member_names().map_err(fail)? {
            c.floats.insert(name.clone(), floats.dataset(&name).and_then(|d| d.read_raw::<f64>()).map_err(fail)?);
        }
        let integers = file.group("integers").map_err(fail)?;
        for name in integers.member_names().map_err(fail)? {
            c.integers.insert(name.clone(), integers.dataset(&name).and_then(|d| d.read_raw::<u64>()).map_err(fail)?);
        }
        Ok(c)
    }
}

/// Refuse a checkpoint of another scene (see `same_run`).
pub fn check_same_scene(checkpoint: &Checkpoint, scene: &crate::scene::Scene, path: &std::path::Path) -> Result<(), String> {
    let then = crate::scene::Scene::from_str(&checkpoint.scene, path).map_err(|e| format!("the checkpoint's scene does not parse: {e}"))?;
    if !same_run(scene, &then) {
        return Err(format!(
            "the checkpoint was written by another scene (only time.duration, time.until_stationary and output.checkpoint_interval may change); its scene is:\n{}",
            checkpoint.scene
        ));
    }
    Ok(())
}

/// The same run, extended or not: the scenes differ at most in when it ends (the duration and
/// `until_stationary`), the checkpoint interval and the output path.
pub fn same_run(a: &crate::scene::Scene, b: &crate::scene::Scene) -> bool {
    let mut a = a.clone();
    a.time.duration = b.time.duration;
    a.time.until_stationary = b.time.until_stationary;
    a.output.checkpoint_interval = b.output.checkpoint_interval;
    a.output.path = b.output.path.clone();
    a == *b
}

/// Refuse to continue a run file that another scene wrote: its records would be overwritten.
pub fn check_run_file(run_file: &std::path::Path, scene: &crate::scene::Scene) -> Result<(), String> {
    let text = hdf5::File::open(run_file)
        .and_then(|f| f.attr("scene")?.read_scalar::<hdf5::types::VarLenUnicode>())
        .map_err(|e| format!("{} is not a run file to continue: {e}", run_file.display()))?;
    let written = crate::scene::Scene::from_str(text.as_str(), run_file)
        .map_err(|e| format!("{}: its scene does not parse: {e}", run_file.display()))?;
    if !same_run(scene, &written) {
        return Err(format!("{} was written by another scene; give --out a new file to start one", run_file.display()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_keeps_every_bit_and_replaces_atomically() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.ckpt.h5");
        let mut c = Checkpoint { scene: "Scene()".into(), step: 7, time: 0.1 + 0.2, output: "run.h5".into(), ..Default::default() };
        let awkward = [f64::MIN_POSITIVE, -0.0, 1.0 / 3.0, f64::MAX, 5e-324, std::f64::consts::PI];
        c.put_floats("a.floats", awkward);
        c.put_vectors("a.vectors", &[DVec3::new(1e-300, -2.5, 0.1)]);
        c.put_integers("a.integers", [u64::MAX, 0, 3]);
        c.write(&path).unwrap();
        let back = Checkpoint::read(&path).unwrap();
        assert_eq!(back.floats["a.floats"].iter().map(|x| x.to_bits()).collect::<Vec<_>>(), awkward.map(f64::to_bits).to_vec());
        assert_eq!(back, c);
        assert!(!dir.path().join("run.ckpt.h5.partial").exists());

        // A second write replaces the first whole.
        c.step = 8;
        c.floats.remove("a.floats");
        c.write(&path).unwrap();
        let back = Checkpoint::read(&path).unwrap();
        assert_eq!((back.step, back.floats.contains_key("a.floats")), (8, false));
        assert!(matches!(back.float("a.floats"), Err(CheckpointError::Entry { .. })));
        assert!(matches!(back.floats_of("a.vectors", 4), Err(CheckpointError::Entry { .. })));
    }
}
