//! Online transport statistics of a coupled run (ANALYSIS.md §3, §4, §6), updated at every
//! flow step, because the paper's runs (120 s × 48,510 grains) cannot be kept as trajectories:
//! velocity histograms and moments (all samples, and moving ones with |v| ≥ v_cr), the counts
//! of w ≥ 0 and w < 0, the activity series, and jump episodes (runs of u ≥ v_cr per grain,
//! with unwrapped start and end x).

use crate::checkpoint::{Checkpoint, CheckpointError, Checkpointed};
use serde::Serialize;

/// A fixed-bin histogram with the samples below and above its range counted apart.
#[derive(Clone, Debug, PartialEq)]
pub struct Histogram {
    /// Lower edge.
    pub min: f64,
    /// Upper edge.
    pub max: f64,
    /// Counts per bin.
    pub counts: Vec<u64>,
    /// Samples below `min`.
    pub below: u64,
    /// Samples above `max`.
    pub above: u64,
}

impl Histogram {
    /// `bins` equal bins over [min, max).
    pub fn new(min: f64, max: f64, bins: usize) -> Self {
        Histogram { min, max, counts: vec![0; bins], below: 0, above: 0 }
    }

    /// Count one sample.
    pub fn add(&mut self, x: f64) {
        let bins = self.counts.len();
        let k = ((x - self.min) / (self.max - self.min) * bins as f64).floor();
        if k < 0.0 {
            self.below += 1;
        } else if k >= bins as f64 {
            self.above += 1;
        } else {
            self.counts[k as usize] += 1;
        }
    }

    /// The bin edges (bins + 1).
    pub fn edges(&self) -> Vec<f64> {
        let bins = self.counts.len();
        (0..=bins).map(|k| self.min + (self.max - self.min) * k as f64 / bins as f64).collect()
    }
}

/// Sums of x, x², x³ and the count, for the population skewness m3/m2^{3/2}.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    /// Samples.
    pub count: u64,
    /// Σ x.
    pub sum: f64,
    /// Σ x².
    pub sum2: f64,
    /// Σ x³.
    pub sum3: f64,
}

impl Moments {
    /// Count one sample.
    pub fn add(&mut self, x: f64) {
        self.count += 1;
        self.sum += x;
        self.sum2 += x * x;
        self.sum3 += x * x * x;
    }

    /// Add another set of samples' sums.
    pub fn merge(&mut self, other: &Moments) {
        self.count += other.count;
        self.sum += other.sum;
        self.sum2 += other.sum2;
        self.sum3 += other.sum3;
    }

    /// The mean (NaN without samples).
    pub fn mean(&self) -> f64 {
        self.sum / self.count as f64
    }

    /// g1 = m3/m2^{3/2} with central moments from the raw sums (ANALYSIS.md §3).
    pub fn skewness(&self) -> f64 {
        let n = self.count as f64;
        let mean = self.sum / n;
        let m2 = self.sum2 / n - mean * mean;
        let m3 = self.sum3 / n - 3.0 * mean * self.sum2 / n + 2.0 * mean.powi(3);
        m3 / m2.powf(1.5)
    }
}

/// The statistics of one population (all samples, or moving ones).
#[derive(Clone, Debug, PartialEq)]
pub struct Population {
    /// u, v, w.
    pub histograms: [Histogram; 3],
    /// Moments of u, v, w.
    pub moments: [Moments; 3],
    /// #{w ≥ 0}, #{w < 0}.
    pub w_up: u64,
    /// Samples with w < 0.
    pub w_down: u64,
}

impl Default for Population {
    /// Empty, over the recorded ranges: u in [−0.1, 0.4), v and w in [−0.25, 0.25) m/s, 500 bins.
    fn default() -> Self {
        Population {
            histograms: [Histogram::new(-0.1, 0.4, 500), Histogram::new(-0.25, 0.25, 500), Histogram::new(-0.25, 0.25, 500)],
            moments: [Moments::default(); 3],
            w_up: 0,
            w_down: 0,
        }
    }
}

impl Population {
    /// Count one sample (u, v, w).
    pub fn add(&mut self, v: [f64; 3]) {
        for ((h, m), x) in self.histograms.iter_mut().zip(&mut self.moments).zip(v) {
            h.add(x);
            m.add(x);
        }
        if v[2] >= 0.0 {
            self.w_up += 1;
        } else {
            self.w_down += 1;
        }
    }
}

/// One run of u ≥ v_cr of a grain: sample indices and times of its first and last samples,
/// and λ = (X_b − X_a)/D. `censored`: "left" (starts at the first sample), "right" (still
/// running at the end), "single" (one sample), or none.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JumpEvent {
    /// Scene row of the grain.
    pub grain: u32,
    /// Start of the episode (s).
    pub t_start: f64,
    /// End of the episode (s).
    pub t_end: f64,
    /// Jump length in diameters.
    pub lambda_d: f64,
    /// None, or how it is censored: "left", "right" or "single".
    pub censored: Option<&'static str>,
}

/// An episode in progress.
#[derive(Clone, Copy, Debug)]
struct Open {
    sample: u64,
    time: f64,
    x: f64,
    last_time: f64,
    last_x: f64,
}

/// The online transport statistics of a coupled run.
pub struct OnlineStatistics {
    /// v_cr (m/s): a grain with |v| ≥ v_cr is moving.
    pub critical_velocity: f64,
    /// d (m), the unit of jump lengths.
    pub diameter: f64,
    /// Every sample.
    pub all: Population,
    /// The samples of moving grains.
    pub moving: Population,
    /// (time, A_n) at every sample.
    pub activity: Vec<(f64, u64)>,
    /// Jump episodes, complete and censored.
    pub jumps: Vec<JumpEvent>,
    open: Vec<Option<Open>>,
    samples: u64,
    active_now: u64,
}

impl OnlineStatistics {
    /// Statistics for `grains` grains.
    pub fn new(grains: usize, critical_velocity: f64, diameter: f64) -> Self {
        OnlineStatistics {
            critical_velocity,
            diameter,
            all: Population::default(),
            moving: Population::default(),
            activity: Vec::new(),
            jumps: Vec::new(),
            open: vec![None; grains],
            samples: 0,
            active_now: 0,
        }
    }

    /// One grain's sample at this output time: its velocity and unwrapped x; `grain` names it
    /// (scene order), `slot` indexes it.
    pub fn sample(&mut self, slot: usize, grain: u32, time: f64, v: [f64; 3], unwrapped_x: f64) {
        self.all.add(v);
        let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if speed >= self.critical_velocity {
            self.moving.add(v);
            self.active_now += 1;
        }
        let running = v[0] >= self.critical_velocity;
        match (&mut self.open[slot], running) {
            (Some(open), true) => {
                open.last_time = time;
                open.last_x = unwrapped_x;
            }
            (slot_open @ None, true) => {
                *slot_open = Some(Open { sample: self.samples, time, x: unwrapped_x, last_time: time, last_x: unwrapped_x });
            }
            (slot_open @ Some(_), false) => {
                let open = slot_open.take().expect("matched Some");
                self.jumps.push(self.event(grain, open, false));
            }
            (None, false) => {}
        }
    }

    /// Close this output time's sample (after every grain's `sample`).
    pub fn end_sample(&mut self, time: f64) {
        self.activity.push((time, self.active_now));
        self.active_now = 0;
        self.samples += 1;
    }

    /// The episodes still running, as right-censored events (for the file; they stay open).
    pub fn open_events(&self, ids: &[u32]) -> Vec<JumpEvent> {
        self.open.iter().zip(ids).filter_map(|(o, &id)| o.map(|o| self.event(id, o, true))).collect()
    }

    fn event(&self, grain: u32, open: Open, still_running: bool) -> JumpEvent {
        let censored = if open.sample == 0 {
            Some("left")
        } else if still_running {
            Some("right")
        } else if open.last_time == open.time {
            Some("single")
        } else {
            None
        };
        JumpEvent { grain, t_start: open.time, t_end: open.last_time, lambda_d: (open.last_x - open.x) / self.diameter, censored }
    }
}

const CENSORING: [Option<&str>; 4] = [None, Some("left"), Some("right"), Some("single")];

impl Population {
    fn save(&self, c: &mut Checkpoint, prefix: &str) {
        for (k, (h, m)) in self.histograms.iter().zip(&self.moments).enumerate() {
            c.put_integers(&format!("{prefix}.histogram{k}"), h.counts.iter().copied().chain([h.below, h.above]));
            c.put_integers(&format!("{prefix}.moments{k}.count"), [m.count]);
            c.put_floats(&format!("{prefix}.moments{k}.sums"), [m.sum, m.sum2, m.sum3]);
        }
        c.put_integers(&format!("{prefix}.w_up_down"), [self.w_up, self.w_down]);
    }

    fn restore(&mut self, c: &Checkpoint, prefix: &str) -> Result<(), CheckpointError> {
        for (k, (h, m)) in self.histograms.iter_mut().zip(&mut self.moments).enumerate() {
            let name = format!("{prefix}.histogram{k}");
            let counts = c.integers(&name)?;
            if counts.len() != h.counts.len() + 2 {
                return Err(CheckpointError::Entry { name, message: format!("{} bins, the run has {}", counts.len() - 2, h.counts.len()) });
            }
            let bins = h.counts.len();
            h.counts.copy_from_slice(&counts[..bins]);
            (h.below, h.above) = (counts[bins], counts[bins + 1]);
            m.count = c.integer(&format!("{prefix}.moments{k}.count"))?;
            let s = c.floats_of(&format!("{prefix}.moments{k}.sums"), 3)?;
            (m.sum, m.sum2, m.sum3) = (s[0], s[1], s[2]);
        }
        let w = c.integers(&format!("{prefix}.w_up_down"))?;
        (self.w_up, self.w_down) = (w.first().copied().unwrap_or(0), w.get(1).copied().unwrap_or(0));
        Ok(())
    }
}

impl Checkpointed for OnlineStatistics {
    fn save(&self, c: &mut Checkpoint, prefix: &str) {
        self.all.save(c, &format!("{prefix}.all"));
        self.moving.save(c, &format!("{prefix}.moving"));
        c.put_floats(&format!("{prefix}.activity.time"), self.activity.iter().map(|a| a.0));
        c.put_integers(&format!("{prefix}.activity.count"), self.activity.iter().map(|a| a.1));
        c.put_integers(&format!("{prefix}.jumps.grain"), self.jumps.iter().map(|j| j.grain as u64));
        c.put_integers(
            &format!("{prefix}.jumps.censored"),
            self.jumps.iter().map(|j| CENSORING.iter().position(|&s| s == j.censored).unwrap_or(0) as u64),
        );
        c.put_floats(&format!("{prefix}.jumps.times_and_lambda"), self.jumps.iter().flat_map(|j| [j.t_start, j.t_end, j.lambda_d]));
        // Open episodes: grain slot, then sample, time, x, last time, last x.
        let open: Vec<(usize, Open)> = self.open.iter().enumerate().filter_map(|(k, o)| o.map(|o| (k, o))).collect();
        c.put_integers(&format!("{prefix}.open.slot_and_sample"), open.iter().flat_map(|(k, o)| [*k as u64, o.sample]));
        c.put_floats(&format!("{prefix}.open.times_and_x"), open.iter().flat_map(|(_, o)| [o.time, o.x, o.last_time, o.last_x]));
        c.put_integers(&format!("{prefix}.samples_and_active"), [self.samples, self.active_now]);
    }

    fn restore(&mut self, c: &Checkpoint, prefix: &str) -> Result<(), CheckpointError> {
        self.all.restore(c, &format!("{prefix}.all"))?;
        self.moving.restore(c, &format!("{prefix}.moving"))?;
        let times = c.floats(&format!("{prefix}.activity.time"))?;
        let counts = c.integers(&format!("{prefix}.activity.count"))?;
        self.activity = times.iter().copied().zip(counts.iter().copied()).collect();
        let grains = c.indices(&format!("{prefix}.jumps.grain"))?;
        let censored = c.integers(&format!("{prefix}.jumps.censored"))?;
        let values = c.floats_of(&format!("{prefix}.jumps.times_and_lambda"), 3 * grains.len())?;
        self.jumps = grains
            .iter()
            .zip(censored)
            .zip(values.chunks_exact(3))
            .map(|((&grain, &k), v)| JumpEvent {
                grain,
                t_start: v[0],
                t_end: v[1],
                lambda_d: v[2],
                censored: CENSORING[(k as usize).min(3)],
            })
            .collect();
        let slots = c.integers(&format!("{prefix}.open.slot_and_sample"))?;
        let values = c.floats_of(&format!("{prefix}.open.times_and_x"), 2 * slots.len())?;
        self.open.iter_mut().for_each(|o| *o = None);
        for (s, v) in slots.chunks_exact(2).zip(values.chunks_exact(4)) {
            let name = format!("{prefix}.open.slot_and_sample");
            let open = self.open.get_mut(s[0] as usize).ok_or(CheckpointError::Entry { name, message: format!("grain slot {}", s[0]) })?;
            *open = Some(Open { sample: s[1], time: v[0], x: v[1], last_time: v[2], last_x: v[3] });
        }
        let n = c.integers(&format!("{prefix}.samples_and_active"))?;
        (self.samples, self.active_now) = (n.first().copied().unwrap_or(0), n.get(1).copied().unwrap_or(0));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scripted samples with known histograms, skewness, activity and jumps.
    #[test]
    fn scripted_samples_give_known_statistics() {
        let mut s = OnlineStatistics::new(2, 0.0125, 1e-3);
        // Grain 0 at rest, then a jump of three samples moving 0.02 m/s (x 0 → 4e-3 m), then rest.
        // Grain 1 moving from the first sample on (left-censored) to the end (right-censored).
        let u0 = [0.0, 0.02, 0.02, 0.02, 0.0, 0.0];
        let x0 = [0.0, 0.0, 2e-3, 4e-3, 4e-3, 4e-3];
        for n in 0..6 {
            let t = 0.1 * n as f64;
            s.sample(0, 7, t, [u0[n], 0.0, if n % 2 == 0 { 0.001 } else { -0.001 }], x0[n]);
            s.sample(1, 9, t, [0.05, 0.0, 0.0], 0.005 * n as f64);
            s.end_sample(t);
        }
        assert_eq!(s.activity.iter().map(|a| a.1).collect::<Vec<_>>(), vec![1, 2, 2, 2, 1, 1]);
        assert_eq!(s.jumps.len(), 1);
        let j = &s.jumps[0];
        assert!(
            j.grain == 7
                && (j.t_start - 0.1).abs() < 1e-12
                && (j.t_end - 0.3).abs() < 1e-12
                && (j.lambda_d - 4.0).abs() < 1e-9
                && j.censored.is_none()
        );
        let open = s.open_events(&[7, 9]);
        assert_eq!(open.len(), 1);
        assert_eq!(open[0].censored, Some("left"));
        assert_eq!(s.all.moments[0].count, 12);
        assert_eq!((s.all.w_up, s.all.w_down), (9, 3));
        // u of all samples: six of 0.05, three of 0.02, three of 0: skewness from its definition.
        let u: Vec<f64> = [vec![0.05; 6], vec![0.02; 3], vec![0.0; 3]].concat();
        let mean = u.iter().sum::<f64>() / 12.0;
        let m2 = u.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 12.0;
        let m3 = u.iter().map(|x| (x - mean).powi(3)).sum::<f64>() / 12.0;
        assert!((s.all.moments[0].skewness() - m3 / m2.powf(1.5)).abs() < 1e-9);
        // Histogram: 0.05 falls in bin ⌊(0.05 + 0.1)/0.5 × 500⌋ = 150.
        assert_eq!(s.all.histograms[0].counts[150], 6);
        assert_eq!(s.all.histograms[0].counts.iter().sum::<u64>(), 12);
    }
}
