//! A list of recorded runs turned into the long-format metrics table of [`crate::study`].
//!
//! File: columns `participant,interface,task` plus any of `reference`, `track`, `odometry`
//! (paths, relative to the runs file's directory; empty = not recorded), optional `start` and
//! `end` (s, the run's window on the track clock; empty = first/last sample) and optional
//! `metrics` (space-separated subset of `CT A_e A_e_max A_a_paper A_a_mean`; empty = all that
//! the recorded files give). One row per run. A track needs a reference. The paper takes `CT`
//! from the fast run and `A_e`, `A_a` from the slow run: give both runs the same task and split
//! the metrics between them. A recorded file that is missing or malformed is reported under the
//! runs file's row and column that name it.

use crate::csvio::Table;
use crate::error::EvalError;
use crate::path::{self, Window};
use crate::{accel, study::MetricRow};
use std::path::Path;

/// Metric names a run can produce.
pub const METRICS: [&str; 5] = ["CT", "A_e", "A_e_max", "A_a_paper", "A_a_mean"];

/// Reads the runs file, evaluates every run and returns the metric rows (in run order; `file`,
/// `row` and `line` of each row point at the run in the runs file).
pub fn evaluate(runs: &Path) -> Result<Vec<MetricRow>, EvalError> {
    let t = Table::read(runs)?;
    let base = runs.parent().unwrap_or(Path::new("."));
    let p = t.column("participant")?;
    let i = t.column("interface")?;
    let k = t.column("task")?;
    let opt = |name: &str| t.has(name).then(|| t.column(name)).transpose();
    let (rc, tc, oc) = (opt("reference")?, opt("track")?, opt("odometry")?);
    let (sc, ec, mc) = (opt("start")?, opt("end")?, opt("metrics")?);
    if rc.is_none() && tc.is_none() && oc.is_none() {
        return Err(t.file_error(
            "no `track` (with `reference`) or `odometry` column: nothing to evaluate",
        ));
    }
    if t.rows.is_empty() {
        return Err(t.file_error("no runs (only a header)"));
    }
    let mut out = Vec::new();
    for r in 0..t.rows.len() {
        let cell = |c: Option<usize>| c.map(|c| t.cell(r, c)).filter(|s| !s.is_empty());
        let number = |c: Option<usize>| -> Result<Option<f64>, EvalError> {
            match c {
                Some(c) if !t.cell(r, c).is_empty() => t.number(r, c).map(Some),
                _ => Ok(None),
            }
        };
        let wanted: Vec<String> = match cell(mc) {
            Some(s) => {
                let names: Vec<String> = s.split_whitespace().map(str::to_string).collect();
                if let Some(bad) = names.iter().find(|n| !METRICS.contains(&n.as_str())) {
                    return Err(t.error(
                        r,
                        "metrics",
                        format!("unknown metric `{bad}` (known: {})", METRICS.join(" ")),
                    ));
                }
                names
            }
            None => Vec::new(),
        };
        let want = |m: &str| wanted.is_empty() || wanted.iter().any(|w| w == m);
        let mut values: Vec<(&str, f64)> = Vec::new();
        match (cell(rc), cell(tc)) {
            (Some(rf), Some(tf)) => {
                let reference = path::load_reference(&base.join(rf))
                    .map_err(|e| t.error(r, "reference", e.to_string()))?;
                let track_file = base.join(tf);
                let track = path::load_track(&track_file)
                    .map_err(|e| t.error(r, "track", e.to_string()))?;
                let window = Window {
                    start: number(sc)?,
                    end: number(ec)?,
                };
                let m = path::evaluate(&reference, &track, window)
                    .map_err(|e| t.error(r, "track", format!("{}: {e}", track_file.display())))?;
                values.push(("CT", m.completion_time_s));
                values.push(("A_e", m.cross_error_mean_m));
                values.push(("A_e_max", m.cross_error_max_m));
            }
            (None, Some(_)) => {
                return Err(t.error(r, "reference", "a track needs a reference path"));
            }
            _ => {}
        }
        if let Some(of) = cell(oc) {
            let odom_file = base.join(of);
            let s = accel::load_odometry(&odom_file)
                .map_err(|e| t.error(r, "odometry", e.to_string()))?;
            let m = accel::evaluate(&s)
                .map_err(|e| t.error(r, "odometry", format!("{}: {e}", odom_file.display())))?;
            values.push(("A_a_paper", m.a_a_paper));
            values.push(("A_a_mean", m.a_a_mean));
        }
        for w in &wanted {
            if !values.iter().any(|(m, _)| m == w) {
                return Err(t.error(
                    r,
                    "metrics",
                    format!("`{w}` asked for, but this run has no file that gives it"),
                ));
            }
        }
        for (metric, value) in values.into_iter().filter(|(m, _)| want(m)) {
            out.push(MetricRow {
                participant: t.text(r, p)?.to_string(),
                interface: t.text(r, i)?.to_string(),
                task: t.text(r, k)?.to_string(),
                metric: metric.to_string(),
                value,
                file: runs.to_path_buf(),
                row: r,
                line: t.lines[r],
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_give_metric_rows_and_bad_metric_names_are_refused() {
        let d = tempfile::tempdir().unwrap();
        let w = |n: &str, s: &str| std::fs::write(d.path().join(n), s).unwrap();
        w("ref.csv", "x,y\n0,0\n10,0\n");
        w("fast.csv", "t,x,y\n0,0,0.5\n8,5,0.5\n");
        w("slow.csv", "t,x,y\n0,0,0.1\n20,5,0.3\n");
        w("odom.csv", "t,v,w\n0,0,0\n2,1,0.5\n");
        w(
            "runs.csv",
            "participant,interface,task,reference,track,odometry,metrics\n\
             P1,torso,path,ref.csv,fast.csv,,CT\n\
             P1,torso,path,ref.csv,slow.csv,odom.csv,A_e A_a_mean\n",
        );
        let rows = evaluate(&d.path().join("runs.csv")).unwrap();
        let got: Vec<(&str, f64)> = rows.iter().map(|r| (r.metric.as_str(), r.value)).collect();
        assert_eq!(got, vec![("CT", 8.0), ("A_e", 0.2), ("A_a_mean", 0.375)]);
        w(
            "runs.csv",
            "participant,interface,task,track,metrics\nP1,torso,path,fast.csv,CT\n",
        );
        let e = evaluate(&d.path().join("runs.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 1 (line 2), column `reference`"), "{e}");
        w(
            "runs.csv",
            "participant,interface,task,odometry,metrics\nP1,torso,path,odom.csv,A_x\n",
        );
        let e = evaluate(&d.path().join("runs.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("column `metrics`: unknown metric `A_x`"), "{e}");
    }

    #[test]
    fn a_missing_recording_names_the_runs_row() {
        let d = tempfile::tempdir().unwrap();
        let w = |n: &str, s: &str| std::fs::write(d.path().join(n), s).unwrap();
        w("ref.csv", "x,y\n0,0\n10,0\n");
        w("odom.csv", "t,v,w\n0,0,0\n2,1,0.5\n");
        w(
            "runs.csv",
            "participant,interface,task,reference,track,odometry\n\
             P1,torso,path,ref.csv,,odom.csv\n\
             P1,joystick,path,ref.csv,gone.csv,\n",
        );
        let runs = d.path().join("runs.csv");
        let e = evaluate(&runs).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!(
                "{}: row 2 (line 3), column `track`: ",
                runs.display()
            )),
            "{e}"
        );
        assert!(e.contains("gone.csv"), "{e}");
        w(
            "runs.csv",
            "participant,interface,task,odometry\nP1,torso,path,nope.csv\n",
        );
        let e = evaluate(&runs).unwrap_err().to_string();
        assert!(e.contains("row 1 (line 2), column `odometry`: "), "{e}");
    }
}
