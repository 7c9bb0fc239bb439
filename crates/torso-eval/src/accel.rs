//! Average acceleration `A_a` from odometry (SPEC §5, erratum E10).
//!
//! Accelerations are finite differences between consecutive samples over their own
//! timestamps: `vdot_i = (v_{i+1} - v_i) / (t_{i+1} - t_i)` for `i = 1..N-1` (same for `w`), so
//! `N` samples give `N - 1` accelerations. `T = t_N - t_1`. Two values are reported:
//!
//! - `a_a_paper` = `1/(2T) (Σ|vdot_i| + Σ|wdot_i|)`, the paper's formula as printed. Its sums grow
//!   with the number of samples, so it scales with the sampling rate (unit 1/s × m/s² mixed with
//!   rad/s³; only comparable between recordings at the same rate).
//! - `a_a_mean` = `1/2 (mean|vdot_i| + mean|wdot_i|)`, the rate-independent mean (m/s² and
//!   rad/s² added as numbers).

use crate::csvio::Table;
use crate::error::{DataError, EvalError};
use crate::path::check_increasing;
use serde::Serialize;
use std::path::Path;

/// An odometry sample: time (s), linear velocity (m/s), angular velocity (rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdomSample {
    /// Time (s).
    pub t: f64,
    /// Linear velocity (m/s).
    pub v: f64,
    /// Angular velocity (rad/s, + = counter-clockwise).
    pub w: f64,
}

/// Both forms of `A_a` for one run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AccelMetrics {
    /// `1/(2T) (Σ|vdot| + Σ|wdot|)` as printed in the paper (grows with the sampling rate).
    pub a_a_paper: f64,
    /// `1/2 (mean|vdot| + mean|wdot|)`, independent of the sampling rate.
    pub a_a_mean: f64,
    /// `T`: last minus first sample time (s).
    pub duration_s: f64,
    /// Odometry samples used.
    pub samples: usize,
}

/// Computes both forms of `A_a`.
pub fn evaluate(samples: &[OdomSample]) -> Result<AccelMetrics, DataError> {
    if samples.len() < 2 {
        return Err(DataError::whole(format!(
            "odometry needs at least two samples, found {}",
            samples.len()
        )));
    }
    check_increasing(samples.iter().map(|s| s.t))?;
    let (mut sv, mut sw) = (0.0, 0.0);
    for p in samples.windows(2) {
        let dt = p[1].t - p[0].t;
        sv += ((p[1].v - p[0].v) / dt).abs();
        sw += ((p[1].w - p[0].w) / dt).abs();
    }
    let duration = samples[samples.len() - 1].t - samples[0].t;
    let m = (samples.len() - 1) as f64;
    Ok(AccelMetrics {
        a_a_paper: (sv + sw) / (2.0 * duration),
        a_a_mean: 0.5 * (sv / m + sw / m),
        duration_s: duration,
        samples: samples.len(),
    })
}

/// Reads odometry: columns `t,v,w` (s, m/s, rad/s), times strictly increasing.
pub fn load_odometry(path: &Path) -> Result<Vec<OdomSample>, EvalError> {
    let t = Table::read(path)?;
    let rows = t.number_rows(["t", "v", "w"])?;
    let s: Vec<OdomSample> = rows
        .into_iter()
        .map(|[t, v, w]| OdomSample { t, v, w })
        .collect();
    check_increasing(s.iter().map(|x| x.t)).map_err(|e| t.locate(e))?;
    if s.len() < 2 {
        return Err(t.file_error(format!(
            "odometry needs at least two samples, found {}",
            s.len()
        )));
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(rate: f64, seconds: f64, a: f64, b: f64) -> Vec<OdomSample> {
        let n = (seconds * rate).round() as usize;
        (0..=n)
            .map(|i| {
                let t = i as f64 / rate;
                OdomSample {
                    t,
                    v: a * t,
                    w: -b * t,
                }
            })
            .collect()
    }

    #[test]
    fn constant_acceleration_ramp() {
        // v = 0.3 t, w = -0.8 t for 10 s at 50 Hz: |vdot| = 0.3, |wdot| = 0.8 everywhere.
        let m = evaluate(&ramp(50.0, 10.0, 0.3, 0.8)).unwrap();
        assert!((m.a_a_mean - 0.55).abs() < 1e-9, "{m:?}");
        // Paper form: 500 differences of each, / (2 * 10 s) = 50 Hz * 0.55.
        assert!((m.a_a_paper - 27.5).abs() < 1e-9, "{m:?}");
        assert!((m.duration_s - 10.0).abs() < 1e-12);
        assert_eq!(m.samples, 501);
    }

    #[test]
    fn paper_form_scales_with_rate_and_mean_does_not() {
        let slow = evaluate(&ramp(10.0, 4.0, 1.0, 0.0)).unwrap();
        let fast = evaluate(&ramp(100.0, 4.0, 1.0, 0.0)).unwrap();
        assert!((slow.a_a_mean - fast.a_a_mean).abs() < 1e-9);
        assert!((fast.a_a_paper / slow.a_a_paper - 10.0).abs() < 1e-9);
    }

    #[test]
    fn uneven_timestamps_use_their_own_dt() {
        let s = [
            OdomSample {
                t: 0.0,
                v: 0.0,
                w: 0.0,
            },
            OdomSample {
                t: 0.5,
                v: 1.0,
                w: 0.0,
            },
            OdomSample {
                t: 2.5,
                v: 0.0,
                w: 1.0,
            },
        ];
        // |vdot| = 2, 0.5; |wdot| = 0, 0.5. mean = (1.25 + 0.25)/2; paper = 3/(2*2.5).
        let m = evaluate(&s).unwrap();
        assert!((m.a_a_mean - 0.75).abs() < 1e-12);
        assert!((m.a_a_paper - 0.6).abs() < 1e-12);
    }

    #[test]
    fn repeated_timestamp_is_refused_at_its_row() {
        let s = [
            OdomSample {
                t: 0.0,
                v: 0.0,
                w: 0.0,
            },
            OdomSample {
                t: 1.0,
                v: 0.0,
                w: 0.0,
            },
            OdomSample {
                t: 1.0,
                v: 0.0,
                w: 0.0,
            },
        ];
        assert_eq!(evaluate(&s).unwrap_err().index, Some(2));
        assert!(evaluate(&s[..1]).is_err());
    }
}
