//! The progress display of a long run: simulated time, steps/s and ETA.

use std::io::IsTerminal;
use std::time::Instant;

/// The progress display of a run: a bar on a terminal, else a plain line every 10 s.
pub struct Progress {
    pub bar: indicatif::ProgressBar,
    terminal: bool,
    started: Instant,
    last_log: Instant,
    /// The fraction done when this process started (a resumed run starts part-way).
    first_fraction: Option<f64>,
}

impl Progress {
    pub fn new() -> Self {
        let terminal = std::io::stderr().is_terminal();
        let bar = indicatif::ProgressBar::new(1000);
        if terminal {
            bar.set_style(indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% {msg}").expect("valid template"));
        } else {
            bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
        }
        Progress { bar, terminal, started: Instant::now(), last_log: Instant::now(), first_fraction: None }
    }

    /// The run resumes at `fraction`: the work before it is not this process's, and the first
    /// update after 10 s already has something to show.
    pub fn resuming_at(mut self, fraction: f64) -> Self {
        self.first_fraction = Some(fraction.clamp(0.0, 1.0));
        self
    }

    pub fn elapsed(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    fn eta(&self, fraction: f64) -> Option<f64> {
        seconds_left(self.elapsed(), self.first_fraction.unwrap_or(0.0), fraction)
    }

    /// `fraction` of the run done, with a message.
    pub fn update(&mut self, fraction: f64, msg: String) {
        let fraction = fraction.clamp(0.0, 1.0);
        let first = *self.first_fraction.get_or_insert(fraction);
        let eta = match self.eta(fraction) {
            Some(s) => format!("ETA {}", human_seconds(s)),
            None => "ETA -".to_string(),
        };
        if self.terminal {
            self.bar.set_position((1000.0 * fraction) as u64);
            self.bar.set_message(format!("{msg} {eta}"));
        } else if logs(self.last_log.elapsed().as_secs_f64(), first, fraction) {
            self.last_log = Instant::now();
            eprintln!("{:5.1}% {msg}, {eta}", 100.0 * fraction);
        }
    }
}

/// Whether a plain line is due: 10 s after the last, once this process has done some work.
fn logs(since_last: f64, first: f64, fraction: f64) -> bool {
    since_last > 10.0 && fraction > first
}

/// Seconds left at the average rate of this process so far: the work done before a
/// `--resume` (`first`, the fraction it started at) is not this process's.
fn seconds_left(elapsed: f64, first: f64, fraction: f64) -> Option<f64> {
    let done_here = fraction - first;
    (done_here > 0.0).then(|| elapsed * (1.0 - fraction) / done_here)
}

/// 42 s, 7 min 5 s, 3 h 20 min, 2 d 4 h.
fn human_seconds(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {} s", s / 60, s % 60),
        3600..86400 => format!("{} h {} min", s / 3600, s % 3600 / 60),
        _ => format!("{} d {} h", s / 86400, s % 86400 / 3600),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run resumed at half-way that did a tenth more in 10 s has 40 s left (not the 6.7 s
    /// that counting the first half as this process's work gives).
    /// A resumed run that starts at half-way logs at its first update past it (10 s on), not
    /// only at its second: its first update used to be taken as where it started.
    #[test]
    fn a_resumed_run_logs_from_its_first_update() {
        let p = Progress::new().resuming_at(0.5);
        assert_eq!(p.first_fraction, Some(0.5));
        assert!(logs(10.5, 0.5, 0.501));
        assert!(!logs(9.5, 0.5, 0.501) && !logs(10.5, 0.5, 0.5));
    }

    #[test]
    fn the_eta_of_a_resumed_run_counts_only_its_own_work() {
        assert_eq!(seconds_left(10.0, 0.5, 0.6).map(|s| s.round()), Some(40.0));
        assert_eq!(seconds_left(10.0, 0.0, 0.25), Some(30.0));
        assert_eq!(seconds_left(10.0, 0.5, 0.5), None);
        assert_eq!(human_seconds(42.4), "42 s");
        assert_eq!(human_seconds(425.0), "7 min 5 s");
        assert_eq!(human_seconds(12_000.0), "3 h 20 min");
        assert_eq!(human_seconds(187_200.0), "2 d 4 h");
    }
}
