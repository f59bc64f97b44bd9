//! Particle trajectories (ANALYSIS.md §1–4, 6, 7): read `particle_id,t,x,y,z,u,v,w` rows in
//! any order, put every particle on the common grid of output times, unwrap x, and derive the
//! activity, the velocity samples, the jumps and the plane crossings.

use serde::Serialize;
use std::collections::BTreeMap;

/// Every particle on the same N_t output times; arrays are particle-major (p · N_t + n).
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectories {
    /// Δt, the output step (s).
    pub dt: f64,
    /// Particle id of each trajectory.
    pub particle_ids: Vec<u64>,
    /// The output times round(t/Δt), shared by every particle.
    pub time_index: Vec<i64>,
    /// Unwrapped streamwise position X (§2).
    pub x: Vec<f64>,
    /// u per particle and time (m/s).
    pub u: Vec<f64>,
    /// v per particle and time (m/s).
    pub v: Vec<f64>,
    /// w per particle and time (m/s).
    pub w: Vec<f64>,
}

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
/// What is wrong with a trajectory file.
pub enum TrajectoryError {
    #[error("line 1: the header must be `particle_id,t,x,y,z,u,v,w`, found `{0}`")]
    /// The header lacks a column.
    Header(String),
    #[error("line {line}: {message}")]
    /// A row that does not parse.
    Row {
        /// The line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    #[error("the file has no data rows")]
    /// No rows.
    Empty,
    #[error("particle {particle} has {found} samples on its own times, but particle {reference} has {expected}: every particle must share the same output times (first difference at t = {at})")]
    /// A particle sampled on another time grid.
    TimeGrid {
        /// The particle.
        particle: u64,
        /// Its samples.
        found: usize,
        /// The particle whose grid is the reference.
        reference: u64,
        /// Its samples.
        expected: usize,
        /// Where the grids part.
        at: String,
    },
    #[error("particle {particle} has two rows at output time index {index} (t ≈ {t})")]
    /// A particle sampled twice at one time.
    Duplicate {
        /// The particle.
        particle: u64,
        /// The output index.
        index: i64,
        /// The time (s).
        t: f64,
    },
    #[error("cannot tell the output step: {0}")]
    /// No output step can be found.
    Step(String),
}

impl Trajectories {
    /// Samples per particle.
    pub fn samples(&self) -> usize {
        self.time_index.len()
    }

    /// Parse the CSV text, with the output step `dt` if known (else the median gap between
    /// distinct times) and the periodic length `lx` for unwrapping.
    pub fn from_csv(text: &str, dt: Option<f64>, lx: f64) -> Result<Trajectories, TrajectoryError> {
        Self::from_reader(std::io::BufReader::new(text.as_bytes()), dt, lx)
    }

    /// As `from_csv`, reading line by line: memory holds the samples, not the text.
    pub fn from_reader(reader: impl std::io::BufRead, dt: Option<f64>, lx: f64) -> Result<Trajectories, TrajectoryError> {
        let mut header_seen = false;
        let mut by_particle: BTreeMap<u64, Vec<(f64, [f64; 4])>> = BTreeMap::new();
        let mut count = 0usize;
        for (k, line) in reader.lines().enumerate() {
            let line = line.map_err(|e| TrajectoryError::Row { line: k + 1, message: format!("cannot read: {e}") })?;
            let line = line.trim();
            if line.is_empty() {
                continue;
            }
            if !header_seen {
                let names: Vec<&str> = line.split(',').map(|s| s.trim()).collect();
                if names != ["particle_id", "t", "x", "y", "z", "u", "v", "w"] {
                    return Err(TrajectoryError::Header(line.to_string()));
                }
                header_seen = true;
                continue;
            }
            let mut fields = line.split(',').map(|s| s.trim());
            let mut next = |name: &str| fields.next().ok_or_else(|| name.to_string());
            let parsed = (|| -> Result<(u64, [f64; 7]), String> {
                let id_text = next("particle_id")?;
                let id: u64 = id_text.parse().map_err(|_| format!("particle_id `{id_text}` is not a non-negative integer"))?;
                let mut numbers = [0.0; 7];
                for (c, name) in ["t", "x", "y", "z", "u", "v", "w"].iter().enumerate() {
                    let text = next(name)?;
                    numbers[c] = text
                        .parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| format!("{name} = `{text}` is not a finite number"))?;
                }
                Ok((id, numbers))
            })();
            let columns = line.split(',').count();
            let (id, n) = match parsed {
                Ok(_) | Err(_) if columns != 8 => {
                    return Err(TrajectoryError::Row {
                        line: k + 1,
                        message: format!("{columns} columns, 8 expected (particle_id,t,x,y,z,u,v,w)"),
                    })
                }
                Ok(v) => v,
                Err(message) => return Err(TrajectoryError::Row { line: k + 1, message }),
            };
            by_particle.entry(id).or_default().push((n[0], [n[1], n[4], n[5], n[6]]));
            count += 1;
        }
        if count == 0 {
            return Err(TrajectoryError::Empty);
        }
        let dt = match dt {
            Some(dt) if dt > 0.0 => dt,
            Some(dt) => return Err(TrajectoryError::Step(format!("the given step {dt} is not positive"))),
            None => {
                // The median gap between distinct times: robust to jitter in the times and
                // to particles that miss an output.
                let mut times: Vec<f64> = by_particle.values().flatten().map(|s| s.0).collect();
                times.sort_by(f64::total_cmp);
                times.dedup();
                let mut gaps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).filter(|&d| d > 0.0).collect();
                if gaps.is_empty() {
                    return Err(TrajectoryError::Step("all rows share one time; give --dt".into()));
                }
                gaps.sort_by(f64::total_cmp);
                gaps[gaps.len() / 2]
            }
        };
        let mut reference: Option<(u64, Vec<i64>)> = None;
        let mut out = Trajectories {
            dt,
            particle_ids: Vec::new(),
            time_index: Vec::new(),
            x: Vec::with_capacity(count),
            u: Vec::with_capacity(count),
            v: Vec::with_capacity(count),
            w: Vec::with_capacity(count),
        };
        for (id, mut samples) in by_particle {
            samples.sort_by(|a, b| a.0.total_cmp(&b.0));
            let indices: Vec<i64> = samples.iter().map(|s| (s.0 / dt).round() as i64).collect();
            if let Some(k) = indices.windows(2).position(|p| p[0] == p[1]) {
                return Err(TrajectoryError::Duplicate { particle: id, index: indices[k + 1], t: samples[k + 1].0 });
            }
            match &reference {
                None => reference = Some((id, indices.clone())),
                Some((ref_id, ref_indices)) if *ref_indices != indices => {
                    let at = ref_indices
                        .iter()
                        .zip(&indices)
                        .find(|(a, b)| a != b)
                        .map(|(a, b)| format!("{} vs {}", *a as f64 * dt, *b as f64 * dt))
                        .unwrap_or_else(|| "the end".into());
                    return Err(TrajectoryError::TimeGrid {
                        particle: id,
                        found: indices.len(),
                        reference: *ref_id,
                        expected: ref_indices.len(),
                        at,
                    });
                }
                _ => {}
            }
            out.particle_ids.push(id);
            let mut previous: Option<(f64, f64)> = None;
            for (_, [x, u, v, w]) in samples {
                let unwrapped = match previous {
                    None => x,
                    Some((x_prev, unwrapped_prev)) => unwrap_step(unwrapped_prev, x_prev, x, lx),
                };
                previous = Some((x, unwrapped));
                out.x.push(unwrapped);
                out.u.push(u);
                out.v.push(v);
                out.w.push(w);
            }
        }
        out.time_index = reference.map(|r| r.1).unwrap_or_default();
        Ok(out)
    }

    /// From arrays already on a common time grid (particle-major, wrapped x), e.g. a run's
    /// snapshots; x is unwrapped here.
    #[allow(clippy::too_many_arguments)]
    pub fn from_grid(
        dt: f64,
        particle_ids: Vec<u64>,
        time_index: Vec<i64>,
        x: &[f64],
        u: Vec<f64>,
        v: Vec<f64>,
        w: Vec<f64>,
        lx: f64,
    ) -> Trajectories {
        let n_t = time_index.len();
        let mut unwrapped = Vec::with_capacity(x.len());
        for p in 0..particle_ids.len() {
            let track = &x[p * n_t..(p + 1) * n_t];
            for n in 0..n_t {
                unwrapped.push(if n == 0 { track[0] } else { unwrap_step(unwrapped[p * n_t + n - 1], track[n - 1], track[n], lx) });
            }
        }
        Trajectories { dt, particle_ids, time_index, x: unwrapped, u, v, w }
    }

    /// A_n = #{particles with |v| ≥ v_cr} at each output time (§4, inclusive).
    pub fn activity(&self, v_cr: f64) -> Vec<u64> {
        let n_t = self.samples();
        let mut a = vec![0u64; n_t];
        for k in 0..self.u.len() {
            if (self.u[k].powi(2) + self.v[k].powi(2) + self.w[k].powi(2)).sqrt() >= v_cr {
                a[k % n_t] += 1;
            }
        }
        a
    }

    /// Jumps (§6): maximal runs a..b of u ≥ v_cr per particle, λ = (X_b − X_a)/D; runs
    /// that start at the first sample, end at the last, or are one sample long are excluded
    /// and reported with the reason (checked in that order).
    pub fn jumps(&self, v_cr: f64, diameter: f64) -> (Vec<Jump>, Vec<Jump>) {
        let n_t = self.samples();
        let (mut kept, mut excluded) = (Vec::new(), Vec::new());
        for (p, &id) in self.particle_ids.iter().enumerate() {
            let base = p * n_t;
            let mut n = 0;
            while n < n_t {
                if self.u[base + n] < v_cr {
                    n += 1;
                    continue;
                }
                let a = n;
                while n + 1 < n_t && self.u[base + n + 1] >= v_cr {
                    n += 1;
                }
                let b = n;
                n += 1;
                let reason = if a == 0 {
                    Some("left-censored")
                } else if b == n_t - 1 {
                    Some("right-censored")
                } else if a == b {
                    Some("single-sample")
                } else {
                    None
                };
                let jump = Jump {
                    particle_id: id,
                    start_index: a,
                    end_index: b,
                    t_start: self.time_index[a] as f64 * self.dt,
                    t_end: self.time_index[b] as f64 * self.dt,
                    lambda_d: (self.x[base + b] - self.x[base + a]) / diameter,
                    reason,
                };
                match reason {
                    None => kept.push(jump),
                    Some(_) => excluded.push(jump),
                }
            }
        }
        (kept, excluded)
    }

    /// s_n for the T = N_t − 1 intervals (§7): downstream crossings of the plane's periodic
    /// images x_p + m L, per particle, with upstream ones discarded (not subtracted).
    pub fn crossings(&self, plane: f64, lx: f64) -> Vec<u64> {
        let n_t = self.samples();
        let mut s = vec![0u64; n_t.saturating_sub(1)];
        for p in 0..self.particle_ids.len() {
            let x = &self.x[p * n_t..(p + 1) * n_t];
            for n in 1..n_t {
                s[n - 1] += downstream_crossings(x[n - 1], x[n], plane, lx);
            }
        }
        s
    }
}

/// The downstream crossings of the plane's images x_p + m L between two unwrapped positions
/// (ANALYSIS.md §7): upstream crossings count zero, not minus one.
pub fn downstream_crossings(previous: f64, current: f64, plane: f64, lx: f64) -> u64 {
    let c = ((current - plane) / lx).floor() - ((previous - plane) / lx).floor();
    if c > 0.0 {
        c as u64
    } else {
        0
    }
}

/// X_n = X_{n−1} + d − L round(d/L), d = x_n − x_{n−1} (ANALYSIS.md §2).
pub fn unwrap_step(unwrapped_previous: f64, x_previous: f64, x: f64, lx: f64) -> f64 {
    let d = x - x_previous;
    unwrapped_previous + d - lx * (d / lx).round()
}

/// One episode of u ≥ v_cr: positions in the record, times, and its length in diameters.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Jump {
    /// Particle id.
    pub particle_id: u64,
    /// Index of the first sample of the jump.
    pub start_index: usize,
    /// Index of the last sample.
    pub end_index: usize,
    /// Start time (s).
    pub t_start: f64,
    /// End time (s).
    pub t_end: f64,
    /// Jump length in diameters.
    pub lambda_d: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    /// Why the episode is left out.
    pub reason: Option<&'static str>,
}

#[cfg(test)]
mod crossing_tests {
    use super::*;

    /// Down through the plane, back up, down again: two crossings (the upstream one is
    /// discarded, not subtracted); a long step over two images counts two; the seam x = L is
    /// no crossing of a plane elsewhere.
    #[test]
    fn downstream_crossings_of_scripted_paths() {
        let (plane, lx) = (0.5, 1.0);
        let path = [0.4, 0.6, 0.45, 0.55];
        let total: u64 = path.windows(2).map(|w| downstream_crossings(w[0], w[1], plane, lx)).sum();
        assert_eq!(total, 2);
        assert_eq!(downstream_crossings(0.4, 2.6, plane, lx), 3);
        assert_eq!(downstream_crossings(0.9, 1.1, plane, lx), 0);
        assert_eq!(downstream_crossings(0.9, 1.1, 0.0, lx), 1);
        // Unwrapping a wrapped step across the seam: 0.95 → 0.05 is +0.1.
        assert!((unwrap_step(3.95, 0.95, 0.05, lx) - 4.05).abs() < 1e-12);
    }
}
