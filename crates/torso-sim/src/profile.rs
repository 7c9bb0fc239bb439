//! The staged human force `h(t)`: a sequence of levels (fractions of `h_m`), each held for one
//! stage. The default is SPEC §4's ramp up and down in fifths, 10 s per stage (110 s).

use crate::SimError;
use crate::error::check;

/// SPEC §4's default levels, as fractions of `h_m`.
pub const PAPER_LEVELS: [f64; 11] = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 0.8, 0.6, 0.4, 0.2, 0.0];

/// The paper's stage length, seconds.
pub const PAPER_STAGE_S: f64 = 10.0;

/// A piecewise-constant force profile. Stage `k` covers `[k * stage_s, (k + 1) * stage_s)`.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceProfile {
    levels: Vec<f64>,
    stage_s: f64,
    h_max_n: f64,
}

impl ForceProfile {
    /// A profile of `levels` (fractions of `h_max_n`) held for `stage_s` seconds each.
    pub fn new(levels: Vec<f64>, stage_s: f64, h_max_n: f64) -> Result<Self, SimError> {
        if levels.is_empty() {
            return Err(SimError::Argument {
                name: "levels".into(),
                message: "expected at least one level".into(),
            });
        }
        for &l in &levels {
            check("levels", l, "a finite fraction of h_m", |_| true)?;
        }
        check("stage-s", stage_s, "a stage length > 0 s", |v| v > 0.0)?;
        check("hm-n", h_max_n, "a finite force in N", |_| true)?;
        Ok(ForceProfile {
            levels,
            stage_s,
            h_max_n,
        })
    }

    /// SPEC §4's default profile for a maximum force `h_max_n`.
    pub fn paper(h_max_n: f64) -> Result<Self, SimError> {
        Self::new(PAPER_LEVELS.to_vec(), PAPER_STAGE_S, h_max_n)
    }

    /// The levels, as fractions of `h_m`.
    pub fn levels(&self) -> &[f64] {
        &self.levels
    }

    /// Stage length, seconds.
    pub fn stage_s(&self) -> f64 {
        self.stage_s
    }

    /// The maximum force `h_m`, N.
    pub fn h_max_n(&self) -> f64 {
        self.h_max_n
    }

    /// Number of stages.
    pub fn stages(&self) -> usize {
        self.levels.len()
    }

    /// Total duration, seconds.
    pub fn duration_s(&self) -> f64 {
        self.levels.len() as f64 * self.stage_s
    }

    /// Start time of stage `k`, seconds.
    pub fn stage_start_s(&self, k: usize) -> f64 {
        k as f64 * self.stage_s
    }

    /// The force held during stage `k`, N.
    pub fn stage_force_n(&self, k: usize) -> f64 {
        self.levels.get(k).copied().unwrap_or(0.0) * self.h_max_n
    }

    /// The stage that time `t` falls in (clamped to the first and last stage). A time within
    /// a nanosecond-scale tolerance below a boundary counts as the later stage, so that
    /// `n * dt` grids land on the intended side of a boundary despite rounding.
    pub fn stage_at(&self, t: f64) -> usize {
        let k = (t / self.stage_s + 1e-9).floor();
        if k <= 0.0 {
            0
        } else {
            (k as usize).min(self.levels.len() - 1)
        }
    }

    /// The force at time `t`, N.
    pub fn force_at(&self, t: f64) -> f64 {
        self.stage_force_n(self.stage_at(t))
    }

    /// The first stage (index >= 1) whose level differs from the one before: the first force
    /// step, where the delay is measured.
    pub fn first_step(&self) -> Option<usize> {
        (1..self.levels.len()).find(|&k| self.levels[k] != self.levels[k - 1])
    }
}

/// Parses a comma-separated list of levels, e.g. `0,0.2,0.4`.
pub fn parse_levels(text: &str) -> Result<Vec<f64>, SimError> {
    text.split(',')
        .map(|s| {
            s.trim().parse::<f64>().map_err(|_| SimError::Argument {
                name: "levels".into(),
                message: format!("`{}` is not a number (expected e.g. 0,0.2,0.4)", s.trim()),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_profile_has_eleven_ten_second_stages() {
        let p = ForceProfile::paper(33.65).unwrap();
        assert_eq!(p.stages(), 11);
        assert_eq!(p.duration_s(), 110.0);
        assert_eq!(p.force_at(0.0), 0.0);
        assert!((p.force_at(10.0) - 33.65 / 5.0).abs() < 1e-12);
        assert!((p.force_at(9.999) - 0.0).abs() < 1e-12);
        assert!((p.force_at(55.0) - 33.65).abs() < 1e-12);
        // n * dt rounding just below a boundary still counts as the new stage.
        assert_eq!(p.stage_at(10_000.0 * 0.001), 1);
        assert_eq!(p.stage_at(200.0), 10);
        assert_eq!(p.first_step(), Some(1));
    }

    #[test]
    fn bad_profiles_are_refused() {
        assert!(ForceProfile::new(vec![], 10.0, 1.0).is_err());
        assert!(ForceProfile::new(vec![0.0], 0.0, 1.0).is_err());
        assert!(ForceProfile::new(vec![f64::NAN], 1.0, 1.0).is_err());
        assert!(parse_levels("0, 0.5,x").is_err());
        assert_eq!(parse_levels("0, 0.5,1").unwrap(), vec![0.0, 0.5, 1.0]);
    }

    #[test]
    fn constant_profile_has_no_step() {
        let p = ForceProfile::new(vec![0.5, 0.5], 1.0, 10.0).unwrap();
        assert_eq!(p.first_step(), None);
    }
}
