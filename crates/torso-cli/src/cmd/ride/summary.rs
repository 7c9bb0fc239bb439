//! Per-session metrics, their summary per interface and the paired Wilcoxon tests over riders,
//! as the table `torso ride` prints and the JSON it writes.

use anyhow::{Context, Result};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use torso_eval::accel::{self, OdomSample};
use torso_eval::path::{self, Point, TrackSample, Window};
use torso_eval::wilcoxon::{Options, wilcoxon_paired};
use torso_sim::ride::{Interface, Session, Task};

/// What one session contributes, without its recording.
#[derive(Debug, Clone)]
pub struct SessionMetrics {
    /// Rider id.
    pub rider: String,
    /// Interface.
    pub interface: Interface,
    /// Task.
    pub task: Task,
    /// Path sets that crossed the finish: `(label, start, finish)`.
    pub path_sets: Vec<(String, f64, f64)>,
    /// `CT`, `A_e`, `A_e_max`, `A_a_paper`, `A_a_mean` of the path task, computed by
    /// `torso-eval` from the recording (the same functions `torso eval runs` runs on the files).
    pub path_values: Vec<(&'static str, f64)>,
    /// Mean signed stop error over the trials (m, positive = past the line).
    pub stop_overshoot: Option<f64>,
    /// Distance travelled while meaning to stand still at the tables (m).
    pub unintended_motion: Option<f64>,
    /// Time of the whole transfer task (s).
    pub transfer_time: Option<f64>,
    /// Safety stops (rules).
    pub safety_stops: Vec<String>,
    /// Falls.
    pub falls: usize,
    /// Why the session ended early.
    pub abandoned: Option<String>,
    /// The rider had a profile.
    pub calibrated: bool,
}

impl SessionMetrics {
    /// The metrics of `s`.
    pub fn of(s: &Session) -> Result<SessionMetrics> {
        let complete = s.abandoned.is_none();
        let path_sets: Vec<(String, f64, f64)> = s
            .path_sets()
            .into_iter()
            .map(|(label, a, b)| (label.to_string(), a, b))
            .collect();
        let mut path_values = Vec::new();
        let reference: Vec<Point> = s.reference.iter().map(|&(x, y)| Point { x, y }).collect();
        for (label, a, b) in &path_sets {
            let rows = s.rows_between(*a, *b);
            let track: Vec<TrackSample> = rows
                .clone()
                .map(|r| TrackSample {
                    t: r.t,
                    x: r.x,
                    y: r.y,
                })
                .collect();
            let m = path::evaluate(&reference, &track, Window::default())
                .with_context(|| format!("{} {label} set", s.spec.traits.id))?;
            match label.as_str() {
                "slow" => {
                    let odom: Vec<OdomSample> = rows
                        .map(|r| OdomSample {
                            t: r.t,
                            v: r.v,
                            w: r.w,
                        })
                        .collect();
                    let acc = accel::evaluate(&odom)
                        .with_context(|| format!("{} slow set", s.spec.traits.id))?;
                    path_values.push(("A_e", m.cross_error_mean_m));
                    path_values.push(("A_e_max", m.cross_error_max_m));
                    path_values.push(("A_a_paper", acc.a_a_paper));
                    path_values.push(("A_a_mean", acc.a_a_mean));
                }
                _ => path_values.push(("CT", m.completion_time_s)),
            }
        }
        let stops: Vec<f64> = s.legs.iter().filter_map(|l| l.stop_error).collect();
        let stop_overshoot = (s.spec.task == Task::Stop && complete && !stops.is_empty())
            .then(|| stops.iter().sum::<f64>() / stops.len() as f64);
        let (unintended_motion, transfer_time) = if s.spec.task == Task::Transfer && complete {
            let moved = s
                .legs
                .iter()
                .filter(|l| l.still && l.label != "pause")
                .map(|l| l.moved_m)
                .sum::<f64>();
            let first = s
                .legs
                .iter()
                .find(|l| l.label.starts_with("pick"))
                .map(|l| l.start);
            let last = s.legs.last().map(|l| l.end);
            (Some(moved), first.zip(last).map(|(a, b)| b - a))
        } else {
            (None, None)
        };
        Ok(SessionMetrics {
            rider: s.spec.traits.id.clone(),
            interface: s.spec.interface,
            task: s.spec.task,
            path_sets,
            path_values,
            stop_overshoot,
            unintended_motion,
            transfer_time,
            safety_stops: s.safety_stops.iter().map(|x| x.rule.clone()).collect(),
            falls: s.falls,
            abandoned: s.abandoned.clone(),
            calibrated: s.calibrated,
        })
    }

    /// The task metrics as rows of the long metrics table (name, value).
    pub fn task_values(&self) -> Vec<(&'static str, f64)> {
        let mut v = Vec::new();
        if let Some(x) = self.stop_overshoot {
            v.push(("stop_overshoot", x));
        }
        if let Some(x) = self.unintended_motion {
            v.push(("unintended_motion", x));
        }
        if let Some(x) = self.transfer_time {
            v.push(("T_transfer", x));
        }
        v
    }
}

/// The keys of the summary: (JSON key, metric name in the table, unit).
const METRICS: [(&str, &str, &str); 7] = [
    ("ct_s", "CT", "s"),
    ("a_e_m", "A_e", "m"),
    ("a_a", "A_a_paper", ""),
    ("a_a_mean", "A_a_mean", ""),
    ("stop_overshoot_m", "stop_overshoot", "m"),
    ("unintended_motion_m", "unintended_motion", "m"),
    ("transfer_time_s", "T_transfer", "s"),
];

/// Wilcoxon keys: (JSON key, metric name).
const TESTS: [(&str, &str); 6] = [
    ("ct", "CT"),
    ("a_e", "A_e"),
    ("a_a", "A_a_paper"),
    ("stop_overshoot", "stop_overshoot"),
    ("unintended_motion", "unintended_motion"),
    ("transfer_time", "T_transfer"),
];

/// Summary of per-rider differences `x − y`.
pub struct PairedDiffs {
    /// Mean difference.
    pub mean: f64,
    /// Median difference.
    pub median: f64,
    /// How many differences are below zero.
    pub below: usize,
}

/// The mean, median and count below zero of `x − y` (pairs in order; empty gives NaN).
pub fn paired_diffs(x: &[f64], y: &[f64]) -> PairedDiffs {
    let mut d: Vec<f64> = x.iter().zip(y).map(|(a, b)| a - b).collect();
    d.sort_by(f64::total_cmp);
    let n = d.len();
    let median = match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => d[n / 2],
        _ => 0.5 * (d[n / 2 - 1] + d[n / 2]),
    };
    PairedDiffs {
        mean: d.iter().sum::<f64>() / n as f64,
        median,
        below: d.iter().filter(|v| **v < 0.0).count(),
    }
}

/// The comparison of the interfaces.
pub struct Report {
    /// Per interface: metric → rider → value.
    values: BTreeMap<&'static str, BTreeMap<String, BTreeMap<String, f64>>>,
    counts: BTreeMap<&'static str, (usize, usize, usize, usize)>,
    riders: BTreeMap<&'static str, usize>,
}

fn mean_sd(v: &[f64]) -> Value {
    if v.is_empty() {
        return Value::Null;
    }
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let sd = if v.len() > 1 {
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        f64::NAN
    };
    json!({"mean": m, "sd": if sd.is_finite() { json!(sd) } else { Value::Null }, "n": v.len()})
}

impl Report {
    /// Builds the report from the session metrics.
    pub fn build(sessions: &[SessionMetrics]) -> Report {
        let mut values: BTreeMap<&'static str, BTreeMap<String, BTreeMap<String, f64>>> =
            BTreeMap::new();
        let mut counts = BTreeMap::new();
        let mut riders: BTreeMap<&'static str, std::collections::BTreeSet<String>> =
            BTreeMap::new();
        for s in sessions {
            let i = s.interface.name();
            riders.entry(i).or_default().insert(s.rider.clone());
            let c = counts.entry(i).or_insert((0, 0, 0, 0));
            c.0 += s.safety_stops.len();
            c.1 += s.falls;
            c.2 += usize::from(s.abandoned.is_some());
            c.3 += usize::from(!s.calibrated);
            for (m, v) in s
                .task_values()
                .into_iter()
                .chain(s.path_values.iter().copied())
            {
                values
                    .entry(i)
                    .or_default()
                    .entry(m.to_string())
                    .or_default()
                    .insert(s.rider.clone(), v);
            }
        }
        Report {
            values,
            counts,
            riders: riders.into_iter().map(|(k, v)| (k, v.len())).collect(),
        }
    }

    fn column(&self, iface: &str, metric: &str) -> Vec<f64> {
        self.values
            .get(iface)
            .and_then(|m| m.get(metric))
            .map(|m| m.values().copied().collect())
            .unwrap_or_default()
    }

    fn test(&self, metric: &str) -> Value {
        let (Some(t), Some(j)) = (
            self.values.get("torso").and_then(|m| m.get(metric)),
            self.values.get("joystick").and_then(|m| m.get(metric)),
        ) else {
            return Value::Null;
        };
        let (x, y): (Vec<f64>, Vec<f64>) = t
            .iter()
            .filter_map(|(p, a)| j.get(p).map(|b| (*a, *b)))
            .unzip();
        match wilcoxon_paired(&x, &y, Options::default()) {
            Ok(r) => json!({"statistic": r.statistic, "pvalue": r.pvalue, "n": r.n,
                            "method": r.used.distribution()}),
            Err(_) => Value::Null,
        }
    }

    /// Variant against baseline for one interface: per metric, the mean and the median of the
    /// per-rider differences `self − base` over the riders present in both, how many of them
    /// are below zero, and the Wilcoxon signed-rank p-value of those pairs (`null` where it is
    /// undefined, e.g. every pair ties).
    pub fn paired(&self, base: &Report, iface: &str) -> Value {
        let mut out = serde_json::Map::new();
        for (key, metric, _) in METRICS {
            let (Some(a), Some(b)) = (
                self.values.get(iface).and_then(|m| m.get(metric)),
                base.values.get(iface).and_then(|m| m.get(metric)),
            ) else {
                continue;
            };
            let (x, y): (Vec<f64>, Vec<f64>) = a
                .iter()
                .filter_map(|(p, v)| b.get(p).map(|w| (*v, *w)))
                .unzip();
            if x.is_empty() {
                continue;
            }
            let d = paired_diffs(&x, &y);
            let p = wilcoxon_paired(&x, &y, Options::default())
                .ok()
                .map(|r| r.pvalue)
                .filter(|p| p.is_finite());
            out.insert(
                key.into(),
                json!({"mean_diff": d.mean, "median_diff": d.median, "below_zero": d.below,
                       "n": x.len(), "pvalue": p}),
            );
        }
        Value::Object(out)
    }

    /// The printed lines of [`Self::paired`].
    pub fn paired_table(&self, base: &Report, iface: &str) -> String {
        let j = self.paired(base, iface);
        let mut s = String::new();
        for (key, metric, unit) in METRICS {
            let v = &j[key];
            let (Some(d), Some(med), Some(n)) = (
                v["mean_diff"].as_f64(),
                v["median_diff"].as_f64(),
                v["n"].as_u64(),
            ) else {
                continue;
            };
            let below = v["below_zero"].as_u64().unwrap_or(0);
            let name = if unit.is_empty() {
                metric.to_string()
            } else {
                format!("{metric} ({unit})")
            };
            let p = v["pvalue"]
                .as_f64()
                .map_or("-".to_string(), |p| format!("{p:.4}"));
            s.push_str(&format!(
                "  {name:<22} mean {d:>+10.4}, median {med:>+10.4}, lower for {below} of {n} riders, p {p}\n"
            ));
        }
        s
    }

    /// The JSON summary.
    pub fn json(&self) -> Value {
        let mut interfaces = serde_json::Map::new();
        for (iface, n) in &self.riders {
            let mut o = serde_json::Map::new();
            o.insert("riders".into(), json!(n));
            for (key, metric, _) in METRICS {
                o.insert(key.into(), mean_sd(&self.column(iface, metric)));
            }
            let c = self.counts.get(iface).copied().unwrap_or_default();
            o.insert("safety_stops".into(), json!(c.0));
            o.insert("falls".into(), json!(c.1));
            o.insert("abandoned_sessions".into(), json!(c.2));
            o.insert("uncalibrated_sessions".into(), json!(c.3));
            interfaces.insert((*iface).into(), Value::Object(o));
        }
        let mut tests = serde_json::Map::new();
        for (key, metric) in TESTS {
            tests.insert(key.into(), self.test(metric));
        }
        json!({"interfaces": interfaces, "wilcoxon": tests})
    }

    /// The printed table.
    pub fn table(&self) -> String {
        let j = self.json();
        let ifaces: Vec<&str> = self.riders.keys().copied().collect();
        let mut s = format!("{:<22}", "metric");
        for i in &ifaces {
            s.push_str(&format!("{:>22}", format!("{i} (n)")));
        }
        s.push_str(&format!("{:>10}\n", "p"));
        for (key, metric, unit) in METRICS {
            if ifaces.iter().all(|i| j["interfaces"][i][key].is_null()) {
                continue;
            }
            let name = if unit.is_empty() {
                metric.to_string()
            } else {
                format!("{metric} ({unit})")
            };
            s.push_str(&format!("{name:<22}"));
            for i in &ifaces {
                let v = &j["interfaces"][i][key];
                let cell = match (v["mean"].as_f64(), v["sd"].as_f64(), v["n"].as_u64()) {
                    (Some(m), Some(sd), Some(n)) => format!("{m:.3} ± {sd:.3} ({n})"),
                    (Some(m), None, Some(n)) => format!("{m:.3} ({n})"),
                    _ => "-".into(),
                };
                s.push_str(&format!("{cell:>22}"));
            }
            let p = TESTS
                .iter()
                .find(|t| t.1 == metric)
                .and_then(|t| j["wilcoxon"][t.0]["pvalue"].as_f64());
            s.push_str(&match p {
                Some(p) => format!("{p:>10.4}\n"),
                None => format!("{:>10}\n", "-"),
            });
        }
        for (key, name) in [
            ("safety_stops", "safety stops"),
            ("falls", "falls"),
            ("abandoned_sessions", "abandoned sessions"),
        ] {
            s.push_str(&format!("{name:<22}"));
            for i in &ifaces {
                s.push_str(&format!("{:>22}", j["interfaces"][i][key].to_string()));
            }
            s.push('\n');
        }
        s
    }
}
