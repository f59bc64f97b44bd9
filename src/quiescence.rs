//! Quiescent grains (scene `contact.quiescence`; README, "Quiescent grains"): the rule by which a
//! grain falls asleep and wakes, one grain and one step at a time.
//!
//! It is the sleeping of rigid-body engines (Bullet's deactivation: a body slower than a
//! threshold for a set time sleeps; a contact or a force wakes it), with the wake test on the
//! forces a DEM grain feels. A grain is *still* while |v| < s and |ω| R < s. A still grain falls
//! asleep after N still steps in a row if the net force on it (contacts, gravity, fluid) is
//! inside the band |F| ≤ b m g' and the net torque |τ| ≤ b m g' R: it is at rest and in
//! balance. Asleep, it is held (v = ω = 0, F and τ not applied), and its contacts with other
//! sleeping grains keep the forces they had. It wakes when the net force or torque on it leaves
//! the band: a grain landing on it, a neighbour that moves off or pushes, a gust of the fluid.
//! A neighbour that wakes and moves changes its contact with the sleeper, so waking spreads
//! through the bed as far as the disturbance reaches.

use glam::DVec3;

/// The rule, in the units it is tested in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SleepRule {
    /// s (m/s).
    pub speed: f64,
    /// N: still steps before sleeping.
    pub still_steps: u64,
    /// b: the band as a fraction of m g'.
    pub force_band: f64,
}

/// One grain's state as the rule sees it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Sleep {
    /// Asleep now.
    pub asleep: bool,
    /// Still steps in a row.
    pub still_steps: u64,
}

/// The grain's state after this step, from its velocity `v`, spin `w`, radius, the net force
/// and torque of the step and its buoyant weight m g' (N).
pub fn next_sleep(rule: &SleepRule, now: Sleep, v: DVec3, w: DVec3, radius: f64, force: DVec3, torque: DVec3, weight: f64) -> Sleep {
    let (f_band, t_band) = (rule.force_band * weight, rule.force_band * weight * radius);
    let balanced = force.length_squared() <= f_band * f_band && torque.length_squared() <= t_band * t_band;
    if now.asleep {
        return if balanced { now } else { Sleep { asleep: false, still_steps: 0 } };
    }
    let still = v.length_squared() < rule.speed * rule.speed && (w * radius).length_squared() < rule.speed * rule.speed;
    let still_steps = if still { now.still_steps + 1 } else { 0 };
    Sleep { asleep: still_steps >= rule.still_steps && balanced, still_steps }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RULE: SleepRule = SleepRule { speed: 1e-5, still_steps: 3, force_band: 0.1 };
    const R: f64 = 4e-4;

    fn run(steps: usize, v: DVec3, force: DVec3, from: Sleep) -> Sleep {
        (0..steps).fold(from, |s, _| next_sleep(&RULE, s, v, DVec3::ZERO, R, force, DVec3::ZERO, 1.0))
    }

    #[test]
    fn a_still_balanced_grain_sleeps_after_the_still_steps() {
        let slow = DVec3::new(0.9e-5, 0.0, 0.0);
        assert_eq!(run(2, slow, DVec3::ZERO, Sleep::default()), Sleep { asleep: false, still_steps: 2 });
        assert_eq!(run(3, slow, DVec3::new(0.0, 0.0, 0.09), Sleep::default()), Sleep { asleep: true, still_steps: 3 });
        // Moving, spinning or out of balance: awake.
        assert!(!run(10, DVec3::new(1.1e-5, 0.0, 0.0), DVec3::ZERO, Sleep::default()).asleep);
        let spinning = (0..10)
            .fold(Sleep::default(), |s, _| next_sleep(&RULE, s, DVec3::ZERO, DVec3::new(0.0, 0.03, 0.0), R, DVec3::ZERO, DVec3::ZERO, 1.0));
        assert!(!spinning.asleep && spinning.still_steps == 0, "|ω| R = 1.2e-5 m/s is not still");
        let pushed = run(10, slow, DVec3::new(0.11, 0.0, 0.0), Sleep::default());
        assert!(!pushed.asleep && pushed.still_steps == 10, "still but out of balance");
        let twisted = next_sleep(
            &RULE,
            Sleep { asleep: false, still_steps: 5 },
            slow,
            DVec3::ZERO,
            R,
            DVec3::ZERO,
            DVec3::new(0.0, 0.11 * R, 0.0),
            1.0,
        );
        assert!(!twisted.asleep);
    }

    #[test]
    fn a_sleeper_wakes_when_the_force_or_torque_leaves_the_band() {
        let asleep = Sleep { asleep: true, still_steps: 7 };
        assert_eq!(run(5, DVec3::ZERO, DVec3::new(0.0, 0.0, -0.1), asleep), asleep, "on the band's edge it sleeps on");
        assert_eq!(run(1, DVec3::ZERO, DVec3::new(0.0, 0.0, -0.1001), asleep), Sleep::default());
        let twisted = next_sleep(&RULE, asleep, DVec3::ZERO, DVec3::ZERO, R, DVec3::ZERO, DVec3::new(0.101 * R, 0.0, 0.0), 1.0);
        assert_eq!(twisted, Sleep::default());
        // Once awake it needs the still steps again.
        assert!(!run(2, DVec3::ZERO, DVec3::ZERO, Sleep::default()).asleep);
    }
}
