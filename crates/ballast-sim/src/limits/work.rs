//! What a scenario will do, from its keys alone, before the plant is loaded ([`Work`]), and its
//! check against the [`Limits`].
//!
//! The step estimate of a scenario: with duration T, step h, control period c (0 = continuous)
//! and record period r, `ceil(T/h) + ceil(T/c) + ceil(T/r)` (sample and record instants shorten
//! steps to land on them); dopri5 counts `ceil(T/(100 h))` for the first term (its largest step,
//! the fewest steps it can take). Rows: `ceil(T/r) + 2`.

use super::Limits;
use crate::scenario::{ControllerKind, IntegratorKind, Scenario};
use crate::SimError;

/// ceil(a / b) as a saturating u128 (b > 0, both finite positive).
fn ceil_div(a: f64, b: f64) -> u128 {
    let x = (a / b).ceil();
    if !x.is_finite() || x >= u128::MAX as f64 {
        u128::MAX
    } else {
        x.max(0.0) as u128
    }
}

/// What a scenario will do, computed from its keys alone (before the plant is loaded).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Work {
    /// Integration steps + control updates (+ N per dsdre update).
    pub steps: u128,
    /// Recorded rows.
    pub rows: u128,
    /// Discrete horizon N (0 when none).
    pub horizon: u128,
}

impl Work {
    /// The work of one run of `s`.
    pub fn of(s: &Scenario) -> Work {
        let sim = &s.sim;
        let t = sim.duration;
        let h = sim.step;
        let c = &s.controller;
        // Discrete kinds use their own sample time (dsdre: sample_time or horizon / steps).
        let horizon_t = c.horizon.unwrap_or(t);
        let (period, n_disc) = match c.kind {
            ControllerKind::Dlqr => (c.sample_time.unwrap_or(0.0), 0u128),
            ControllerKind::Dsdre => match (c.sample_time, c.steps) {
                (Some(ts), Some(n)) => (ts, n as u128),
                (Some(ts), None) => (ts, ceil_div(horizon_t, ts)),
                (None, Some(n)) => (horizon_t / n as f64, n as u128),
                (None, None) => (0.0, 0),
            },
            _ => (sim.resolved_control_period(), 0),
        };
        let rp = sim.resolved_record_period();
        let integ = match sim.integrator {
            IntegratorKind::Dopri5 => ceil_div(t, 100.0 * h),
            _ => ceil_div(t, h),
        };
        let updates = if period > 0.0 {
            ceil_div(t, period).saturating_add(1)
        } else {
            0
        };
        let records = ceil_div(t, rp);
        let steps = integ
            .saturating_add(updates)
            .saturating_add(records)
            .saturating_add(updates.saturating_mul(n_disc));
        Work {
            steps,
            rows: records.saturating_add(2),
            horizon: n_disc,
        }
    }

    /// Checks one run of `s` against `limits`, naming the keys that set each count.
    pub fn check(&self, s: &Scenario, limits: &Limits) -> Result<(), SimError> {
        limits.check(
            "horizon",
            &format!("{}: controller.steps", s.file),
            "the discrete horizon",
            self.horizon,
        )?;
        limits.check(
            "steps",
            &format!("{}: sim.duration / sim.step", s.file),
            &format!(
                "the run (duration {} s, step {} s, control period {}, record period {})",
                s.sim.duration,
                s.sim.step,
                s.sim
                    .control_period
                    .map_or("default".into(), |v| format!("{v} s")),
                s.sim
                    .record_period
                    .map_or("default".into(), |v| format!("{v} s"))
            ),
            self.steps,
        )?;
        limits.check(
            "rows",
            &format!("{}: sim.record_period", s.file),
            "recording the run",
            self.rows,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ceil_div_saturates() {
        assert_eq!(ceil_div(1.0, 1e-300), u128::MAX);
        assert_eq!(ceil_div(1.0, 0.001), 1000);
    }
}
