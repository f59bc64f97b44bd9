//! The progress display of a long run: simulated time, steps/s and ETA.

use std::io::IsTerminal;
use std::time::Instant;

/// The progress display of a run: a bar on a terminal, else a plain line every 10 s.
pub struct Progress {
    pub bar: indicatif::ProgressBar,
    terminal: bool,
    started: Instant,
    last_log: Instant,
}

impl Progress {
    pub fn new() -> Self {
        let terminal = std::io::stderr().is_terminal();
        let bar = indicatif::ProgressBar::new(1000);
        if terminal {
            bar.set_style(indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% {msg} ETA {eta}").expect("valid template"));
        } else {
            bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
        }
        Progress { bar, terminal, started: Instant::now(), last_log: Instant::now() }
    }

    pub fn elapsed(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// `fraction` of the run done, with a message.
    pub fn update(&mut self, fraction: f64, msg: String) {
        let fraction = fraction.clamp(0.0, 1.0);
        if self.terminal {
            self.bar.set_position((1000.0 * fraction) as u64);
            self.bar.set_message(msg);
        } else if self.last_log.elapsed().as_secs_f64() > 10.0 {
            self.last_log = Instant::now();
            let eta = self.elapsed() * (1.0 - fraction) / fraction.max(1e-9);
            eprintln!("{:5.1}% {msg}, ETA {eta:.0} s", 100.0 * fraction);
        }
    }
}
