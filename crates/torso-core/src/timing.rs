//! Step timing (SAF-10): turns the caller's timestamps into a validated `dt` and a monotonic
//! controller time that never runs backwards, and counts overruns.
//!
//! A step whose `dt` is non-positive, non-finite or above `max_dt_s` is an overrun. Monotonic
//! time advances by every finite positive `dt` (a long gap is real elapsed time, so inputs age
//! across it) and not at all when time stands still or runs backwards; staleness (SAF-4) is
//! measured on it, and repeated overruns escalate to SAF-4 through the supervisor.

/// The timing of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tick {
    /// Monotonic controller time (s), starting at 0 on the first step.
    pub now: f64,
    /// The step's `dt` if it is usable (finite, > 0, <= `max_dt_s`).
    pub dt: Option<f64>,
    /// Consecutive overruns up to and including this step.
    pub consecutive_overruns: u32,
}

impl Tick {
    /// Whether this step was an overrun (the very first step has no `dt` but is not one).
    pub fn overrun(&self) -> bool {
        self.consecutive_overruns > 0
    }
}

/// The step clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepClock {
    max_dt_s: f64,
    last_t: Option<f64>,
    now: f64,
    overruns: u32,
}

impl StepClock {
    /// A clock that has not ticked yet.
    pub fn new(max_dt_s: f64) -> Self {
        StepClock {
            max_dt_s,
            last_t: None,
            now: 0.0,
            overruns: 0,
        }
    }

    /// Advances to the caller's timestamp `t` (seconds, any origin).
    ///
    /// The first step has no `dt` but is not an overrun (nothing can move yet anyway). A
    /// non-finite `t` is an overrun and is not remembered.
    pub fn tick(&mut self, t: f64) -> Tick {
        let Some(last) = self.last_t else {
            if t.is_finite() {
                self.last_t = Some(t);
                return Tick {
                    now: self.now,
                    dt: None,
                    consecutive_overruns: 0,
                };
            }
            self.overruns = self.overruns.saturating_add(1);
            return Tick {
                now: self.now,
                dt: None,
                consecutive_overruns: self.overruns,
            };
        };
        let dt = t - last;
        if t.is_finite() {
            self.last_t = Some(t);
        }
        if dt.is_finite() && dt > 0.0 {
            self.now += dt;
        }
        let ok = dt.is_finite() && dt > 0.0 && dt <= self.max_dt_s;
        if ok {
            self.overruns = 0;
        } else {
            self.overruns = self.overruns.saturating_add(1);
        }
        Tick {
            now: self.now,
            dt: ok.then_some(dt),
            consecutive_overruns: self.overruns,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regular_steps_have_dt_and_monotonic_time() {
        let mut c = StepClock::new(0.05);
        let first = c.tick(100.0);
        assert_eq!(first.dt, None);
        assert!(!first.overrun());
        let t = c.tick(100.01);
        assert!((t.dt.unwrap() - 0.01).abs() < 1e-9 && (t.now - 0.01).abs() < 1e-9);
        assert_eq!(t.consecutive_overruns, 0);
    }

    #[test]
    fn saf_10_backwards_zero_huge_and_nan_dt_are_overruns() {
        let mut c = StepClock::new(0.05);
        c.tick(0.0);
        c.tick(0.01);
        let back = c.tick(0.005);
        assert!(back.overrun() && back.consecutive_overruns == 1);
        assert!((back.now - 0.01).abs() < 1e-12, "time never runs backwards");
        let same = c.tick(0.005);
        assert!(same.overrun() && same.consecutive_overruns == 2);
        let nan = c.tick(f64::NAN);
        assert!(nan.overrun() && nan.consecutive_overruns == 3);
        let huge = c.tick(10.0);
        assert!(huge.overrun() && huge.consecutive_overruns == 4);
        assert!(
            (huge.now - (0.01 + 9.995)).abs() < 1e-9,
            "a gap is real elapsed time"
        );
        let ok = c.tick(10.01);
        assert!(!ok.overrun() && ok.consecutive_overruns == 0);
    }
}
