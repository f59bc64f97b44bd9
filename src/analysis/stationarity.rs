//! When a run's transport has become stationary (issue 14, part 3): the rule, applied to the
//! activity and control-plane series that a coupled run records once per flow step.
//!
//! The rule, for a span [t0, t_end] cut into `windows` equal windows of at least `min_window`:
//! 1. every window's mean activity lies within ±`tolerance` of the span's mean, which is > 0;
//! 2. the window means show no monotone trend (they neither rise nor fall throughout);
//! 3. the cumulative crossings grow linearly within their Poisson spread: each window's count
//!    n_k lies within 2√E of E = N/windows (N the span's crossings; with N = 0 nothing crosses,
//!    which the report says);
//! 4. the flow is balanced: the column's momentum, h dU/dt = G h − τ_w/ρ_f, changes over the span
//!    by at most `flow_tolerance` of its drive, |ΔU/T| ≤ 5 % of ⟨G⟩ (from the flow's series,
//!    where the record has one). Under a fixed gradient the stress on the bed is the drive's only
//!    once U stops drifting: without this, a steady activity under a column still speeding up
//!    passes at a θ that is not the drive's (reduced case 1, 17 % under it over 9.5–31 s).
//!
//! The transient ends at the earliest start t0, on a grid of `step` from the first sample, whose
//! span meets the rule; the statistics are then those of [t0, t_end]. A run that never meets it
//! has its statistics taken over its second half (`Stationarity::statistics_from`), which keeps
//! the start-up out without calling the run stationary.

use super::bootstrap::integrated_autocorrelation_time;
use serde::Serialize;

/// The rule's settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StationarityRule {
    /// Windows the span is cut into.
    pub windows: usize,
    /// Shortest window (s).
    pub min_window: f64,
    /// Largest relative departure of a window's mean activity from the span's.
    pub tolerance: f64,
    /// Spacing of the candidate starts (s).
    pub step: f64,
    /// Largest share of the drive ⟨G⟩ that the column's change of momentum ΔU/T may take over
    /// the span.
    pub flow_tolerance: f64,
}

impl Default for StationarityRule {
    /// Four windows of at least 1 s, ±15 %, starts every 0.5 s (the example rule), and
    /// the flow balanced to 5 % (issue 14's tolerance on θ).
    fn default() -> Self {
        StationarityRule { windows: 4, min_window: 1.0, tolerance: 0.15, step: 0.5, flow_tolerance: 0.05 }
    }
}

/// The flow's series as the rule reads it, row for row in ascending time (`flow/series`, or
/// the run's own record): the bulk velocity U and the driving gradient G.
#[derive(Clone, Copy, Debug)]
pub struct FlowSeries<'a> {
    /// Times of the rows (s).
    pub time: &'a [f64],
    /// U (m/s).
    pub bulk_velocity: &'a [f64],
    /// G (m/s²).
    pub pressure_gradient: &'a [f64],
}

impl FlowSeries<'_> {
    /// The first and last rows in [start, end], if they are two.
    fn rows_within(&self, start: f64, end: f64) -> Option<(usize, usize)> {
        let first = self.time.partition_point(|&t| t < start);
        let last = self.time.partition_point(|&t| t <= end).checked_sub(1)?;
        (last > first).then_some((first, last))
    }

    /// ΔU/T over the rows in [start, end], U's change from the first to the last (m/s²): what
    /// `analyze` takes off the bed's stress. None with fewer than two rows there.
    pub fn acceleration(&self, start: f64, end: f64) -> Option<f64> {
        let (first, last) = self.rows_within(start, end)?;
        Some((self.bulk_velocity[last] - self.bulk_velocity[first]) / (self.time[last] - self.time[first]))
    }

    /// |ΔU/T| / ⟨G⟩ over the rows in [start, end]: the share of the column's drive ⟨G⟩ h that
    /// went into changing its momentum h ΔU/T. None with fewer than two rows there.
    pub fn momentum_share(&self, start: f64, end: f64) -> Option<f64> {
        let (first, last) = self.rows_within(start, end)?;
        let mean_gradient = self.pressure_gradient[first..=last].iter().sum::<f64>() / (last + 1 - first) as f64;
        Some((self.acceleration(start, end)? / mean_gradient).abs())
    }
}

/// One window of a span.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Window {
    /// Start and end (s).
    pub start: f64,
    /// End (s).
    pub end: f64,
    /// Mean moving grains.
    pub mean_activity: f64,
    /// Crossings of the control plane.
    pub crossings: u64,
}

/// A span tested against the rule.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpanTest {
    /// Its windows, in time order.
    pub windows: Vec<Window>,
    /// The span's mean activity.
    pub mean_activity: f64,
    /// The largest |window mean / span mean − 1|.
    pub largest_departure: f64,
    /// The window means rise or fall throughout.
    pub monotone: bool,
    /// The largest |n_k − E| / √E over the windows (0 with no crossing).
    pub largest_crossing_departure: f64,
    /// Rule 1 holds.
    pub activity_steady: bool,
    /// Rule 3 holds.
    pub crossings_linear: bool,
    /// |ΔU/T| / ⟨G⟩ over the span (`FlowSeries::momentum_share`); none without a flow series.
    pub momentum_share: Option<f64>,
    /// Rule 4 holds (a record without a flow series has none to judge).
    pub flow_balanced: bool,
}

impl SpanTest {
    /// All four rules hold.
    pub fn passes(&self) -> bool {
        self.activity_steady && !self.monotone && self.crossings_linear && self.flow_balanced
    }
}

/// What the rule finds in a run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stationarity {
    /// The rule applied.
    pub rule: StationarityRule,
    /// The earliest start whose span meets the rule (the end of the transient), if any.
    pub stationary_from: Option<f64>,
    /// The span tested from that start, or when none meets the rule the span whose mean
    /// activity departs least from steady (starts up to t_end − windows × min_window); none
    /// when the run is shorter than four windows.
    pub span: Option<SpanTest>,
}

impl Stationarity {
    /// Where a run's statistics begin: the end of the transient, or the middle sample when the
    /// run never meets the rule (the first one when it has none).
    pub fn statistics_from(&self, time: &[f64]) -> f64 {
        self.stationary_from.unwrap_or_else(|| time.get(time.len() / 2).copied().unwrap_or(0.0))
    }
}

/// Test the span of samples with `time ≥ start` (`time` ascending, one `activity` and one
/// `crossings` value per sample), and the `flow` rows in it.
pub fn test_span(
    time: &[f64],
    activity: &[f64],
    crossings: &[f64],
    flow: Option<&FlowSeries>,
    start: f64,
    rule: &StationarityRule,
) -> SpanTest {
    let end = time.last().copied().unwrap_or(start);
    let length = (end - start) / rule.windows as f64;
    let first = time.partition_point(|&t| t < start);
    let mut windows: Vec<Window> = (0..rule.windows)
        .map(|k| Window { start: start + k as f64 * length, end: start + (k + 1) as f64 * length, mean_activity: 0.0, crossings: 0 })
        .collect();
    let mut samples = vec![0usize; rule.windows];
    for p in first..time.len() {
        let k = (((time[p] - start) / length) as usize).min(rule.windows - 1);
        windows[k].mean_activity += activity[p];
        windows[k].crossings += crossings[p] as u64;
        samples[k] += 1;
    }
    for (w, &n) in windows.iter_mut().zip(&samples) {
        w.mean_activity /= n.max(1) as f64;
    }
    let total: f64 = activity[first..].iter().sum();
    let mean_activity = total / (time.len() - first).max(1) as f64;
    // A span where nothing moves has no departure to speak of: infinite, so that it is never
    // shown as the closest (0/0 would have made it 0 %, a perfect-looking failure).
    let largest_departure = if mean_activity > 0.0 {
        windows.iter().map(|w| (w.mean_activity / mean_activity - 1.0).abs()).fold(0.0, f64::max)
    } else {
        f64::INFINITY
    };
    let pairs = || windows.windows(2).map(|p| (p[0].mean_activity, p[1].mean_activity));
    let monotone = pairs().all(|(a, b)| b > a) || pairs().all(|(a, b)| b < a);
    let expected = windows.iter().map(|w| w.crossings).sum::<u64>() as f64 / rule.windows as f64;
    let largest_crossing_departure = if expected > 0.0 {
        windows.iter().map(|w| (w.crossings as f64 - expected).abs() / expected.sqrt()).fold(0.0, f64::max)
    } else {
        0.0
    };
    let momentum_share = flow.and_then(|f| f.momentum_share(start, end));
    SpanTest {
        windows,
        mean_activity,
        largest_departure,
        monotone,
        largest_crossing_departure,
        activity_steady: mean_activity > 0.0 && largest_departure <= rule.tolerance,
        crossings_linear: largest_crossing_departure <= 2.0,
        momentum_share,
        // (NaN, a drive of zero, is not balanced.)
        flow_balanced: flow.is_none() || momentum_share.is_some_and(|m| m <= rule.flow_tolerance),
    }
}

/// The rule applied to a run's series: the earliest start on the grid whose span passes.
pub fn stationarity(time: &[f64], activity: &[f64], crossings: &[f64], flow: Option<&FlowSeries>, rule: &StationarityRule) -> Stationarity {
    let (Some(&t_first), Some(&t_end)) = (time.first(), time.last()) else {
        return Stationarity { rule: *rule, stationary_from: None, span: None };
    };
    let latest = t_end - rule.windows as f64 * rule.min_window;
    if latest < t_first {
        return Stationarity { rule: *rule, stationary_from: None, span: None };
    }
    let starts = (0..).map(|k| t_first + k as f64 * rule.step).take_while(|&s| s < latest).chain([latest]);
    let mut closest: Option<SpanTest> = None;
    for start in starts {
        let span = test_span(time, activity, crossings, flow, start, rule);
        if span.passes() {
            return Stationarity { rule: *rule, stationary_from: Some(start), span: Some(span) };
        }
        if closest.as_ref().is_none_or(|c| span.largest_departure < c.largest_departure) {
            closest = Some(span);
        }
    }
    Stationarity { rule: *rule, stationary_from: None, span: closest }
}

/// The rule's verdict on the record cut at `end`: how the run would have been judged had it
/// stopped there.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Verdict {
    /// End of the record judged (s).
    pub end: f64,
    /// Where the transient ends, if the rule holds.
    pub stationary_from: Option<f64>,
    /// The largest departure of a window's mean activity, of the passing span or the closest.
    pub largest_departure: f64,
    /// The largest crossing departure (in √E) of the same span.
    pub largest_crossing_departure: f64,
}

/// The verdicts on the record cut every `every` seconds, from the first end at which the rule
/// can be tested to the record's own end (included): whether the verdict holds as the record
/// grows, or turns with each burst.
pub fn verdicts(
    time: &[f64],
    activity: &[f64],
    crossings: &[f64],
    flow: Option<&FlowSeries>,
    rule: &StationarityRule,
    every: f64,
) -> Vec<Verdict> {
    let (Some(&t_first), Some(&t_end)) = (time.first(), time.last()) else {
        return Vec::new();
    };
    let shortest = t_first + rule.windows as f64 * rule.min_window;
    let ends = (0..).map(|k| shortest + k as f64 * every).take_while(|&e| e < t_end).chain([t_end]);
    ends.filter_map(|end| {
        let n = time.partition_point(|&t| t <= end);
        // (The flow's rows after `end` are not read: a span ends at its record's end.)
        let found = stationarity(&time[..n], &activity[..n], &crossings[..n], flow, rule);
        let span = found.span?;
        Some(Verdict {
            end,
            stationary_from: found.stationary_from,
            largest_departure: span.largest_departure,
            largest_crossing_departure: span.largest_crossing_departure,
        })
    })
    .collect()
}

/// How long (s) each of the rule's windows must be for its mean activity to fall inside the
/// rule's band by chance alone about 95 % of the time: the window whose mean has a relative
/// standard error of half the tolerance. The mean of a correlated series over T has the
/// standard error σ √(2τ/T) (τ its integrated autocorrelation time, Sokal), so
/// T = 2τ (σ/m)² / (tolerance/2)². Of `activity` sampled every `dt` seconds; `None` when nothing
/// moves (m = 0). A record much shorter than `rule.windows` such windows cannot be judged
/// stationary whatever its physics: near the threshold this is what ends a run at its
/// duration rather than by the rule.
pub fn window_needed(activity: &[f64], dt: f64, rule: &StationarityRule) -> Option<f64> {
    let n = activity.len() as f64;
    let mean = activity.iter().sum::<f64>() / n;
    let variance = activity.iter().map(|a| (a - mean) * (a - mean)).sum::<f64>() / n;
    if mean.is_nan() || mean <= 0.0 {
        return None;
    }
    if variance == 0.0 {
        return Some(0.0);
    }
    let tau = integrated_autocorrelation_time(activity) * dt;
    Some(2.0 * tau * variance / (mean * mean) / (0.5 * rule.tolerance).powi(2))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// A run of `seconds` at 1,000 samples per second: activity relaxing from `a0` to `a_inf`
    /// over `tau`, crossings Poisson at `rate` per second.
    fn run(seconds: f64, a0: f64, a_inf: f64, tau: f64, rate: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let mut rng = SplitMix64::new(7);
        let n = (seconds * 1000.0) as usize;
        let time: Vec<f64> = (0..n).map(|p| (p + 1) as f64 * 1e-3).collect();
        let activity = time.iter().map(|&t| rng.poisson(a_inf + (a0 - a_inf) * (-t / tau).exp()) as f64).collect();
        let crossings = time.iter().map(|_| rng.poisson(rate * 1e-3) as f64).collect();
        (time, activity, crossings)
    }

    #[test]
    fn a_relaxing_run_is_stationary_once_the_decay_is_inside_the_tolerance() {
        // Activity 40 → 8 over τ = 1 s: the decay's excess a0 e^(−t/τ) falls below a few % of 8
        // after about t = 4–5 s, so the first passing start lies there, not at 0.
        let (time, activity, crossings) = run(12.0, 40.0, 8.0, 1.0, 20.0);
        let rule = StationarityRule::default();
        let found = stationarity(&time, &activity, &crossings, None, &rule);
        let start = found.stationary_from.expect("stationary after the decay");
        assert!((2.0..=5.5).contains(&start), "stationary from {start} s");
        assert_eq!(found.statistics_from(&time), start);
        let span = found.span.unwrap();
        assert!(span.passes() && span.windows.len() == 4 && span.windows[0].end - span.windows[0].start >= 1.0);
        assert!((span.mean_activity - 8.0).abs() < 0.3, "{}", span.mean_activity);
        // From the start the first window holds the decay, far outside ±15 %.
        let early = test_span(&time, &activity, &crossings, None, 0.0, &rule);
        assert!(!early.activity_steady && early.largest_departure > 0.5, "{early:?}");
    }

    #[test]
    fn a_run_that_never_settles_is_reported_where_it_comes_closest() {
        // Activity still decaying at the end (τ = 20 s over 8 s): no start passes.
        let (time, activity, crossings) = run(8.0, 40.0, 0.0, 20.0, 5.0);
        let found = stationarity(&time, &activity, &crossings, None, &StationarityRule::default());
        assert_eq!(found.stationary_from, None);
        // Its statistics come from its second half: the 4,001st of 8,000 samples, at 4.001 s.
        assert_eq!(found.statistics_from(&time), time[4000]);
        assert!((found.statistics_from(&time) - 4.001).abs() < 1e-12);
        // A slow decay changes least, relative to its mean, over the latest span.
        let span = found.span.unwrap();
        assert!((span.windows[0].start - (8.0 - 4.0)).abs() < 1e-9, "{:?}", span.windows[0]);
        assert!(span.monotone, "a steady decay falls through every window");
        // Too short for four windows of 1 s: nothing to test.
        let (t, a, c) = run(3.5, 8.0, 8.0, 1.0, 5.0);
        assert_eq!(stationarity(&t, &a, &c, None, &StationarityRule::default()).span, None);
    }

    #[test]
    fn the_verdicts_follow_the_record_as_it_grows() {
        // The relaxing run of the first test: judged at short ends the decay fills the span;
        // from some end on the rule holds, and at the full record it is the verdict above.
        let (time, activity, crossings) = run(12.0, 40.0, 8.0, 1.0, 20.0);
        let rule = StationarityRule::default();
        let history = verdicts(&time, &activity, &crossings, None, &rule, 1.0);
        let ends: Vec<f64> = history.iter().map(|v| v.end).collect();
        assert_eq!(ends.len(), 9, "{ends:?}");
        assert!((ends[0] - 4.001).abs() < 1e-9 && ends[8] == 12.0, "{ends:?}");
        assert_eq!(history[0].stationary_from, None, "at 4 s the decay is in every span");
        let last = history.last().unwrap();
        let whole = stationarity(&time, &activity, &crossings, None, &rule);
        assert_eq!((last.stationary_from, last.largest_departure), (whole.stationary_from, whole.span.unwrap().largest_departure));
        assert!(history.iter().any(|v| v.stationary_from.is_none()) && last.stationary_from.is_some());
    }

    #[test]
    fn crossings_that_stop_are_not_linear() {
        // Steady activity, but the plane sees crossings only in the first half: the counts per
        // window are far outside 2√E.
        let (time, activity, mut crossings) = run(8.0, 8.0, 8.0, 1.0, 20.0);
        for (t, c) in time.iter().zip(crossings.iter_mut()) {
            if *t > 4.0 {
                *c = 0.0;
            }
        }
        let span = test_span(&time, &activity, &crossings, None, 0.0, &StationarityRule::default());
        assert!(span.activity_steady && !span.crossings_linear, "{span:?}");
        assert!(span.largest_crossing_departure > 4.0, "{}", span.largest_crossing_departure);
        // A bed at rest has no transport to be stationary.
        let zeros = vec![0.0; time.len()];
        let still = test_span(&time, &zeros, &zeros, None, 0.0, &StationarityRule::default());
        assert!(!still.passes() && still.largest_departure.is_infinite(), "{}", still.largest_departure);
    }

    /// Rule 4 on a steady activity and a fixed drive G: a column whose U rises at 10 % of G
    /// throughout fails it and one at 2 % passes, the share being a/G; where U rises at 20 %
    /// of G over the first 4 s of 12 only, a span from s has the share 0.2 (4 − s)/(12 − s),
    /// within 5 % from s = 4/3 s on, so the transient ends at the first start after that.
    #[test]
    fn a_column_still_speeding_up_is_not_stationary() {
        let (time, activity, crossings) = run(12.0, 8.0, 8.0, 1.0, 20.0);
        let rule = StationarityRule::default();
        let g = 2e-3;
        let rows: Vec<f64> = (0..=1200).map(|k| k as f64 / 100.0).collect();
        let gradient = vec![g; rows.len()];
        let rising = |share: f64, until: f64| -> Vec<f64> { rows.iter().map(|&t| 0.11 + share * g * t.min(until)).collect() };
        let steady = test_span(&time, &activity, &crossings, None, 0.0, &rule);
        assert!(steady.passes() && steady.momentum_share.is_none(), "{steady:?}");
        for (share, balanced) in [(0.10, false), (0.02, true)] {
            let u = rising(share, 12.0);
            let flow = FlowSeries { time: &rows, bulk_velocity: &u, pressure_gradient: &gradient };
            let span = test_span(&time, &activity, &crossings, Some(&flow), 0.0, &rule);
            let m = span.momentum_share.expect("a share");
            assert!((m / share - 1.0).abs() < 1e-9, "{m} against {share}");
            assert_eq!((span.flow_balanced, span.passes()), (balanced, balanced), "{span:?}");
        }
        let u = rising(0.20, 4.0);
        let flow = FlowSeries { time: &rows, bulk_velocity: &u, pressure_gradient: &gradient };
        let without = stationarity(&time, &activity, &crossings, None, &rule).stationary_from.expect("steady activity");
        let with = stationarity(&time, &activity, &crossings, Some(&flow), &rule).stationary_from.expect("balanced from 4/3 s");
        assert!(without < 4.0 / 3.0 && (4.0 / 3.0..4.0 / 3.0 + rule.step).contains(&with), "{without} s, then {with} s");
        // The verdicts read the flow too: at the full record's end, the same start.
        let history = verdicts(&time, &activity, &crossings, Some(&flow), &rule, 1.0);
        assert_eq!(history.last().and_then(|v| v.stationary_from), Some(with));
    }

    /// On an AR(1) activity of mean 5, σ 2 and φ = 0.9 (τ = 9.5 samples of 1 ms), the window
    /// needed is the formula's with the analytic τ, within the estimate's 10 %; and windows of
    /// that length have means within ±15 % of the true mean in about 95 % of 2,000 trials.
    #[test]
    fn windows_of_the_needed_length_fall_inside_the_band_nineteen_times_in_twenty() {
        let (mean, sd, phi, dt): (f64, f64, f64, f64) = (5.0, 2.0, 0.9, 1e-3);
        let mut rng = SplitMix64::new(11);
        let innovation = sd * (1.0 - phi * phi).sqrt();
        let mut x = 0.0;
        let mut series = |n: usize| -> Vec<f64> {
            (0..n)
                .map(|_| {
                    x = phi * x + innovation * rng.normal();
                    mean + x
                })
                .collect()
        };
        let rule = StationarityRule::default();
        let long = series(400_000);
        let needed = window_needed(&long, dt, &rule).unwrap();
        let tau = (1.0 + phi) / (2.0 * (1.0 - phi)) * dt;
        let analytic = 2.0 * tau * (sd / mean).powi(2) / (0.5f64 * 0.15).powi(2);
        assert!((needed / analytic - 1.0).abs() < 0.1, "{needed} s against {analytic} s");
        let samples = (analytic / dt).round() as usize;
        let inside = (0..2000)
            .filter(|_| {
                let w = series(samples);
                (w.iter().sum::<f64>() / samples as f64 / mean - 1.0).abs() <= rule.tolerance
            })
            .count();
        assert!((1860..=1940).contains(&inside), "{inside} of 2000 inside the band");
        // Nothing moving, or always the same number moving.
        assert_eq!(window_needed(&[0.0; 10], dt, &rule), None);
        assert_eq!(window_needed(&[3.0; 10], dt, &rule), Some(0.0));
    }
}
