//! The campaign's report: per fault class, how many were injected and detected, how soon, how
//! far the device went before it stood still, and what the oracle found; in all, the control
//! steps checked. Serialises to the JSON `torso ride --campaign faults` writes.

use super::catalogue::FaultClass;
use super::oracle::Violation;
use super::{CampaignSpec, SessionOutcome};
use serde::Serialize;
use std::collections::BTreeMap;

/// Order statistics of a sample (nearest rank).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Quantiles {
    /// Median.
    pub p50: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest.
    pub max: f64,
}

impl Quantiles {
    /// Of `xs` (`None` when empty).
    pub fn of(xs: &[f64]) -> Option<Quantiles> {
        if xs.is_empty() {
            return None;
        }
        let mut v = xs.to_vec();
        v.sort_by(f64::total_cmp);
        let rank = |p: f64| v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
        Some(Quantiles {
            p50: rank(0.5),
            p99: rank(0.99),
            max: v[v.len() - 1],
        })
    }
}

/// One fault class's row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassReport {
    /// Faults that showed in the inputs of a step the controller ran.
    pub injected: u64,
    /// Of those, stopped for (the controller stopped the device while it was on, or after it
    /// for a fault the rules must stop for). `stopped` in JSON.
    #[serde(rename = "stopped")]
    pub detected: u64,
    /// Whether the rules are required to stop the device for it.
    pub must_stop: bool,
    /// From the fault showing in the inputs to its detection (s).
    pub latency_s: Option<Quantiles>,
    /// From detection to standstill (m).
    pub stop_distance_m: Option<Quantiles>,
    /// Violations the oracle found with this fault on.
    pub violations: u64,
}

/// A violation with where to find it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Found {
    /// The campaign session (rerun it with the same seed and `--faults`).
    pub session: usize,
    /// The faults of that session.
    pub faults: Vec<String>,
    /// What broke.
    pub violation: Violation,
}

/// One fault of the campaign, where and when, and what came of it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultRecord {
    /// The campaign session (`torso ride --campaign faults --session N` reruns it).
    pub session: usize,
    /// The fault and its outcome.
    #[serde(flatten)]
    pub outcome: super::FaultOutcome,
    /// Its onset came while the rider drives (else while they calibrate and arm).
    pub while_driving: bool,
}

/// The whole report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CampaignReport {
    /// The seed.
    pub seed: u64,
    /// Control steps checked by the oracle.
    pub steps: u64,
    /// Sessions run.
    pub sessions: usize,
    /// Per class (by name).
    pub classes: BTreeMap<String, ClassReport>,
    /// Every violation (at most the first 1,000).
    pub violations: Vec<Found>,
    /// Violations in all.
    pub violation_count: u64,
    /// Every fault drawn, in session order.
    pub faults: Vec<FaultRecord>,
}

impl CampaignReport {
    /// Sums the sessions up.
    pub fn from_sessions(spec: &CampaignSpec, sessions: &[SessionOutcome]) -> CampaignReport {
        let mut classes = BTreeMap::new();
        let chosen = if spec.classes.is_empty() {
            FaultClass::ALL.to_vec()
        } else {
            spec.classes.clone()
        };
        let mut lat: BTreeMap<FaultClass, Vec<f64>> = BTreeMap::new();
        let mut dist: BTreeMap<FaultClass, Vec<f64>> = BTreeMap::new();
        let mut rows: BTreeMap<FaultClass, (u64, u64, u64)> = BTreeMap::new();
        let mut violations = Vec::new();
        let mut count = 0;
        for s in sessions {
            for f in &s.faults {
                let r = rows.entry(f.fault.class).or_default();
                if f.injected {
                    r.0 += 1;
                }
                if f.detected {
                    r.1 += 1;
                }
                if let Some(l) = f.latency_s {
                    lat.entry(f.fault.class).or_default().push(l);
                }
                if let Some(d) = f.stop_distance_m {
                    dist.entry(f.fault.class).or_default().push(d);
                }
            }
            for (i, v) in &s.violations {
                count += 1;
                if let Some(f) = s.faults.get(*i) {
                    rows.entry(f.fault.class).or_default().2 += 1;
                }
                if violations.len() < 1000 {
                    violations.push(Found {
                        session: s.index,
                        faults: s
                            .faults
                            .iter()
                            .map(|f| f.fault.class.name().to_string())
                            .collect(),
                        violation: v.clone(),
                    });
                }
            }
        }
        for c in chosen {
            let (injected, detected, v) = rows.get(&c).copied().unwrap_or_default();
            classes.insert(
                c.name().to_string(),
                ClassReport {
                    injected,
                    detected,
                    must_stop: c.must_stop(),
                    latency_s: lat.get(&c).and_then(|x| Quantiles::of(x)),
                    stop_distance_m: dist.get(&c).and_then(|x| Quantiles::of(x)),
                    violations: v,
                },
            );
        }
        let faults = sessions
            .iter()
            .flat_map(|s| {
                s.faults.iter().map(move |f| FaultRecord {
                    session: s.index,
                    outcome: f.clone(),
                    while_driving: f.fault.onset_s >= super::DRIVE_FROM_S,
                })
            })
            .collect();
        CampaignReport {
            faults,
            seed: spec.seed,
            steps: sessions.iter().map(|s| s.steps).sum(),
            sessions: sessions.len(),
            classes,
            violations,
            violation_count: count,
        }
    }

    /// The report as a text table.
    pub fn table(&self) -> String {
        let mut out = format!(
            "{:<16} {:>5} {:>9} {:>9} {:>22} {:>16} {:>10}\n",
            "fault",
            "stop?",
            "injected",
            "stopped",
            "latency p50/p99/max s",
            "stop m p50/max",
            "violations"
        );
        let q = |x: &Option<Quantiles>, three: bool| match x {
            Some(q) if three => format!("{:.3}/{:.3}/{:.3}", q.p50, q.p99, q.max),
            Some(q) => format!("{:.3}/{:.3}", q.p50, q.max),
            None => "-".into(),
        };
        for (name, c) in &self.classes {
            out.push_str(&format!(
                "{:<16} {:>5} {:>9} {:>9} {:>22} {:>16} {:>10}\n",
                name,
                if c.must_stop { "yes" } else { "no" },
                c.injected,
                c.detected,
                q(&c.latency_s, true),
                q(&c.stop_distance_m, false),
                c.violations
            ));
        }
        out.push_str(&format!(
            "{} control steps checked in {} sessions (seed {}): {} violations\n",
            self.steps, self.sessions, self.seed, self.violation_count
        ));
        out
    }
}
