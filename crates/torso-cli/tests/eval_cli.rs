//! End-to-end tests of `torso eval` and `torso stats`: the binary on small constructed inputs
//! with known answers, the committed example study, and bad inputs (the error must name the
//! file, row and column, exit non-zero and write nothing).

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn torso(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_torso"))
        .args(args)
        .output()
        .expect("run torso")
}

fn json(args: &[&str]) -> Value {
    let out = torso(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

fn fails(args: &[&str]) -> String {
    let out = torso(args);
    assert!(!out.status.success(), "{args:?} should fail");
    assert!(out.stdout.is_empty(), "{args:?} printed on failure");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../torso-eval/examples-data")
}

fn ex(name: &str) -> String {
    examples().join(name).to_str().unwrap().to_string()
}

fn near(v: &Value, expected: f64) -> bool {
    (v.as_f64().unwrap() - expected).abs() < 1e-9
}

#[test]
fn path_on_a_straight_track_offset_by_a_known_distance() {
    let d = tempfile::tempdir().unwrap();
    let mut reference = String::from("x,y\n");
    for i in 0..=200 {
        reference.push_str(&format!("{},{}\n", i as f64 * 0.05, 1.0));
    }
    let mut track = String::from("t,x,y\n");
    for i in 0..=40 {
        track.push_str(&format!(
            "{},{},{}\n",
            3.0 + i as f64 * 0.25,
            i as f64 * 0.2,
            1.4
        ));
    }
    let r = write(d.path(), "ref.csv", &reference);
    let t = write(d.path(), "track.csv", &track);
    let v = json(&[
        "eval",
        "path",
        "--reference",
        &r,
        "--track",
        &t,
        "--format",
        "json",
    ]);
    assert!(near(&v["completion_time_s"], 10.0), "{v}");
    assert!(near(&v["cross_error_mean_m"], 0.4), "{v}");
    assert!(near(&v["cross_error_max_m"], 0.4), "{v}");
    assert_eq!(v["samples"], 41);
    // An explicit start and end set CT.
    let v = json(&[
        "eval",
        "path",
        "--reference",
        &r,
        "--track",
        &t,
        "--start",
        "4",
        "--end",
        "10.5",
        "--format",
        "json",
    ]);
    assert!(near(&v["completion_time_s"], 6.5), "{v}");
    assert_eq!(v["samples"], 27);
    let table = torso(&["eval", "path", "--reference", &r, "--track", &t]);
    let text = String::from_utf8(table.stdout).unwrap();
    assert!(
        text.contains("CT") && text.contains("10.000 s") && text.contains("0.4000 m"),
        "{text}"
    );
}

#[test]
fn accel_on_a_constant_acceleration_ramp() {
    let d = tempfile::tempdir().unwrap();
    // 20 Hz for 5 s: v = 0.4 t, w = 0.2 t -> |vdot| = 0.4, |wdot| = 0.2.
    let mut odom = String::from("t,v,w\n");
    for i in 0..=100 {
        let t = i as f64 * 0.05;
        odom.push_str(&format!("{t},{},{}\n", 0.4 * t, 0.2 * t));
    }
    let o = write(d.path(), "odom.csv", &odom);
    let v = json(&["eval", "accel", "--odometry", &o, "--format", "json"]);
    assert!(near(&v["a_a_mean"], 0.3), "{v}");
    // 100 differences of each / (2 * 5 s) = 20 Hz * 0.3.
    assert!((v["a_a_paper"].as_f64().unwrap() - 6.0).abs() < 1e-6, "{v}");
    assert!(near(&v["duration_s"], 5.0));
    assert_eq!(v["samples"], 101);
}

fn column(dir: &Path, name: &str, header: &str, values: &[f64]) -> String {
    let mut s = format!("{header}\n");
    for v in values {
        s.push_str(&format!("{v}\n"));
    }
    write(dir, name, &s)
}

#[test]
fn wilcoxon_gives_the_papers_p_values() {
    let d = tempfile::tempdir().unwrap();
    let zeros = [0.0; 10];
    let w1: Vec<f64> = (1..=10)
        .map(|k| if k == 1 { -1.0 } else { k as f64 })
        .collect();
    let w6: Vec<f64> = (1..=10)
        .map(|k| if k <= 3 { -(k as f64) } else { k as f64 })
        .collect();
    let y = column(d.path(), "y.csv", "value", &zeros);
    for (vals, w, p) in [(w1, 1.0, 0.0039), (w6, 6.0, 0.0273)] {
        let x = column(d.path(), "x.csv", "value", &vals);
        let v = json(&[
            "stats", "wilcoxon", "--x", &x, "--y", &y, "--format", "json",
        ]);
        assert_eq!(v["method"], "exact");
        assert_eq!(v["n"], 10);
        assert!(near(&v["statistic"], w), "{v}");
        assert_eq!(
            format!("{:.4}", v["pvalue"].as_f64().unwrap()),
            format!("{p:.4}")
        );
        assert!(v["effect_size_r"].as_f64().unwrap() > 0.0);
    }
    // Forced normal approximation with continuity correction (scipy: 0.008045237486561697).
    let x = column(
        d.path(),
        "x.csv",
        "value",
        &[-1., 2., 3., 4., 5., 6., 7., 8., 9., 10.],
    );
    let v = json(&[
        "stats",
        "wilcoxon",
        "--x",
        &x,
        "--y",
        &y,
        "--method",
        "approx",
        "--correction",
        "--format",
        "json",
    ]);
    assert_eq!(v["method"], "approx");
    assert!(
        (v["pvalue"].as_f64().unwrap() - 0.008045237486561697).abs() < 1e-12,
        "{v}"
    );
}

#[test]
fn wilcoxon_picks_the_column_and_refuses_bad_pairs() {
    let d = tempfile::tempdir().unwrap();
    let x = write(d.path(), "x.csv", "participant,CT\nP1,10\nP2,12\nP3,13\n");
    let y = write(d.path(), "y.csv", "participant,CT\nP1,9\nP2,10\n");
    let e = fails(&["stats", "wilcoxon", "--x", &x, "--y", &y, "--column", "CT"]);
    assert!(
        e.contains("x.csv and ") && e.contains("y.csv") && e.contains("3 rows against 2"),
        "{e}"
    );
    // One column besides `participant`: --column may be left out.
    let e = fails(&["stats", "wilcoxon", "--x", &x, "--y", &y]);
    assert!(e.contains("3 rows against 2"), "{e}");
    let two = write(
        d.path(),
        "two.csv",
        "participant,CT,SUS\nP1,10,50\nP2,12,60\n",
    );
    let e = fails(&["stats", "wilcoxon", "--x", &two, "--y", &y]);
    assert!(
        e.contains("two.csv")
            && e.contains("2 columns besides `participant` (CT, SUS)")
            && e.contains("--column"),
        "{e}"
    );
    let y = write(d.path(), "y.csv", "participant,CT\nP1,9\nP2,ten\nP3,1\n");
    let e = fails(&["stats", "wilcoxon", "--x", &x, "--y", &y, "--column", "CT"]);
    assert!(
        e.contains("y.csv: row 2 (line 3), column `CT`: expected a finite number, found `ten`"),
        "{e}"
    );
    let y = write(d.path(), "y.csv", "participant,CT\nP1,9\nP3,10\nP2,1\n");
    let e = fails(&["stats", "wilcoxon", "--x", &x, "--y", &y, "--column", "CT"]);
    assert!(
        e.contains("y.csv: row 2 (line 3), column `participant`: `P3` is paired with `P2`"),
        "{e}"
    );
    let e = fails(&["stats", "wilcoxon", "--x", &x, "--y", &y, "--column", "SUS"]);
    assert!(e.contains("x.csv: column `SUS`: missing"), "{e}");
}

const SUS_HEADER: &str = "participant,q1,q2,q3,q4,q5,q6,q7,q8,q9,q10\n";

#[test]
fn sus_scores_known_answer_sets() {
    let d = tempfile::tempdir().unwrap();
    let f = write(
        d.path(),
        "sus.csv",
        &format!(
            "{SUS_HEADER}neutral,3,3,3,3,3,3,3,3,3,3\nbest,5,1,5,1,5,1,5,1,5,1\nworst,1,5,1,5,1,5,1,5,1,5\n"
        ),
    );
    let v = json(&["stats", "sus", &f, "--format", "json"]);
    let scores: Vec<(String, f64)> = v["scores"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            (
                s["participant"].as_str().unwrap().to_string(),
                s["score"].as_f64().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        scores,
        vec![
            ("neutral".into(), 50.0),
            ("best".into(), 100.0),
            ("worst".into(), 0.0)
        ]
    );
    assert!(near(&v["mean"], 50.0));
    assert!(near(&v["sd"], 50.0));
    let bad = write(
        d.path(),
        "bad.csv",
        &format!("{SUS_HEADER}P1,3,3,3,3,3,3,3,3,0,3\n"),
    );
    let e = fails(&["stats", "sus", &bad]);
    assert!(
        e.contains("bad.csv: row 1 (line 2), column `q9`: expected an answer 1 to 5"),
        "{e}"
    );
}

#[test]
fn sus_summarises_each_interface_and_task_apart() {
    let v = json(&["stats", "sus", &ex("sus.csv"), "--format", "json"]);
    let groups: Vec<(String, String, u64, f64)> = v["groups"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| {
            (
                g["interface"].as_str().unwrap().to_string(),
                g["task"].as_str().unwrap().to_string(),
                g["n"].as_u64().unwrap(),
                g["mean"].as_f64().unwrap(),
            )
        })
        .collect();
    // The paper's path-task SUS means are 64.25 (torso) and 75.75 (joystick).
    assert_eq!(
        groups,
        vec![
            ("torso".into(), "path".into(), 10, 65.0),
            ("joystick".into(), "path".into(), 10, 75.75),
            ("torso".into(), "transfer".into(), 10, 69.5),
            ("joystick".into(), "transfer".into(), 10, 67.25),
        ]
    );
    // No mean over both interfaces and tasks together.
    assert!(v["mean"].is_null() && v["sd"].is_null());
    let out = torso(&["stats", "sus", &ex("sus.csv")]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(!text.contains("\nall "), "{text}");
    assert!(
        text.contains("\ntorso / path                  65.00 ± 11.96 (mean ± SD, n = 10)\n"),
        "{text}"
    );
    // The README's example file: one group, "all".
    let out = torso(&["stats", "sus", &ex("answers.csv")]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.ends_with("all                           73.33 ± 25.17 (mean ± SD, n = 3)\n"),
        "{text}"
    );
}

#[test]
fn the_example_preferences_follow_the_papers_directions() {
    let v = json(&[
        "stats",
        "preference",
        &ex("preference.csv"),
        "--format",
        "json",
    ]);
    let q = v["tasks"][0]["questions"].as_array().unwrap();
    let torso_more: Vec<bool> = q
        .iter()
        .map(|q| q["counts"][0]["count"].as_u64() > q["counts"][1]["count"].as_u64())
        .collect();
    // Torso more often higher for natural, enjoyable, useful (q1, q2, q6) and, read literally,
    // for the negative q4 (uncomfortable) and q5 (demanding); the joystick for safe (q3).
    assert_eq!(torso_more, vec![true, true, false, true, true, true]);
    assert_eq!(v["tasks"][0]["interfaces"][0], "torso");
}

#[test]
fn preference_counts_higher_and_ties() {
    let d = tempfile::tempdir().unwrap();
    let f = write(
        d.path(),
        "pref.csv",
        "participant,interface,q1,q2,q3,q4,q5,q6\n\
         P1,torso,5,4,3,2,2,5\nP1,joystick,4,4,4,1,3,5\n\
         P2,torso,4,5,2,3,4,4\nP2,joystick,5,3,4,2,2,3\n",
    );
    let v = json(&["stats", "preference", &f, "--format", "json"]);
    let t = &v["tasks"][0];
    assert_eq!(t["interfaces"], serde_json::json!(["torso", "joystick"]));
    let counts: Vec<(u64, u64)> = t["questions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|q| {
            (
                q["counts"][0]["count"].as_u64().unwrap(),
                q["counts"][1]["count"].as_u64().unwrap(),
            )
        })
        .collect();
    // q1: P1 torso, P2 joystick; q2: tie, torso; q3: joystick, joystick;
    // q4: torso, torso (literal: the higher score wins although q4 is negative);
    // q5: joystick, torso; q6: tie, torso.
    assert_eq!(counts, vec![(1, 1), (2, 1), (0, 2), (2, 0), (1, 1), (2, 1)]);
}

#[test]
fn preference_and_sus_read_uppercase_question_columns() {
    let d = tempfile::tempdir().unwrap();
    let f = write(
        d.path(),
        "pref.csv",
        "participant,interface,q1,Q2\nP1,torso,5,2\nP1,joystick,4,4\n",
    );
    let v = json(&["stats", "preference", &f, "--format", "json"]);
    let questions = v["tasks"][0]["questions"].as_array().unwrap();
    assert_eq!(questions.len(), 2, "Q2 is counted: {v}");
    assert_eq!(questions[1]["question"], "q2");
    assert_eq!(questions[1]["counts"][1]["count"], 1, "{v}");
    let f = write(
        d.path(),
        "sus.csv",
        "participant,Q1,Q2,Q3,Q4,Q5,Q6,Q7,Q8,Q9,Q10\nP1,5,1,5,1,5,1,5,1,5,1\n",
    );
    let v = json(&["stats", "sus", &f, "--format", "json"]);
    assert!(near(&v["scores"][0]["score"], 100.0), "{v}");
}

#[test]
fn study_report_on_the_example_data() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("report");
    let o = out.to_str().unwrap();
    let run = torso(&[
        "eval",
        "study",
        "--metrics",
        &ex("metrics.csv"),
        "--sus",
        &ex("sus.csv"),
        "--preference",
        &ex("preference.csv"),
        "--out",
        o,
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let mut files: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(
        files,
        vec![
            "path.svg",
            "preference.svg",
            "report.md",
            "summary.json",
            "transfer.svg"
        ]
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    // The example data are built so that CT and A_e give W = 1 and path SUS W = 6 (n = 10).
    let ct = report.lines().find(|l| l.starts_with("| CT")).unwrap();
    assert!(
        ct.contains("| 1 | 0.0039 | signed-rank |") && ct.ends_with("| ** |"),
        "{ct}"
    );
    let sus = report.lines().find(|l| l.starts_with("| SUS")).unwrap();
    assert!(
        sus.contains("| 6 | 0.0273 |") && sus.ends_with("| * |"),
        "{sus}"
    );
    assert!(report.contains("![task path](path.svg)"));
    assert!(report.contains("## Experiment-specific questions"));
    assert!(report.contains("![experiment-specific questions](preference.svg)"));
    let svg = std::fs::read_to_string(out.join("path.svg")).unwrap();
    assert!(svg.contains("p = 0.0039") && svg.contains("CT: completion time (s)"));
    assert!(svg.contains("torso") && svg.contains("joystick"));
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let first = &summary["comparisons"][0];
    assert_eq!(
        (first["task"].as_str(), first["metric"].as_str()),
        (Some("path"), Some("CT"))
    );
    assert!(near(&first["test"]["pvalue"], 4.0 / 1024.0));
}

#[test]
fn study_removes_its_own_stale_figures_and_nothing_else() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("report");
    let o = out.to_str().unwrap();
    let both = write(
        d.path(),
        "both.csv",
        "participant,interface,task,metric,value\n\
         P1,torso,path,CT,120\nP1,joystick,path,CT,115\nP2,torso,path,CT,118\nP2,joystick,path,CT,110\n\
         P1,torso,transfer,CT,90\nP1,joystick,transfer,CT,80\nP2,torso,transfer,CT,91\nP2,joystick,transfer,CT,85\n",
    );
    let list = |dir: &Path| {
        let mut f: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        f.sort();
        f
    };
    let run = torso(&["eval", "study", "--metrics", &both, "--out", o]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    std::fs::write(out.join("mine.svg"), "a figure of the user's").unwrap();
    // The transfer task is gone and the figures become PNG: the old SVGs go, the user's stays.
    let path_only = write(
        d.path(),
        "path.csv",
        "participant,interface,task,metric,value\n\
         P1,torso,path,CT,120\nP1,joystick,path,CT,115\nP2,torso,path,CT,118\nP2,joystick,path,CT,110\n",
    );
    let run = torso(&[
        "eval",
        "study",
        "--metrics",
        &path_only,
        "--out",
        o,
        "--figures",
        "png",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert_eq!(
        list(&out),
        vec!["mine.svg", "path.png", "report.md", "summary.json"]
    );
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        err.contains(
            "removed figures of an earlier run that this one does not draw: path.svg, transfer.svg"
        ),
        "{err}"
    );
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["figures"], serde_json::json!(["path.png"]));
}

#[test]
fn study_with_bad_input_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("report");
    let o = out.to_str().unwrap();
    let m = write(
        d.path(),
        "m.csv",
        "participant,interface,task,metric,value\nP1,torso,path,CT,120\nP1,joystick,path,CT,1x5\n",
    );
    let e = fails(&["eval", "study", "--metrics", &m, "--out", o]);
    assert!(
        e.contains("m.csv: row 2 (line 3), column `value`: expected a finite number, found `1x5`"),
        "{e}"
    );
    assert!(!out.exists());
    // Valid metrics, but a SUS answer out of range: still nothing written.
    let m = write(
        d.path(),
        "m.csv",
        "participant,interface,task,metric,value\nP1,torso,path,CT,120\nP1,joystick,path,CT,115\n",
    );
    let s = write(
        d.path(),
        "s.csv",
        "participant,interface,task,q1,q2,q3,q4,q5,q6,q7,q8,q9,q10\nP1,torso,path,3,3,3,3,3,3,3,3,3,3\nP1,joystick,path,3,3,3,3,3,3,3,3,3,9\n",
    );
    let e = fails(&["eval", "study", "--metrics", &m, "--sus", &s, "--out", o]);
    assert!(e.contains("s.csv: row 2 (line 3), column `q10`"), "{e}");
    assert!(!out.exists());
    // An unpaired value.
    let m = write(
        d.path(),
        "m.csv",
        "participant,interface,task,metric,value\nP1,torso,path,CT,120\nP1,joystick,path,CT,115\nP2,torso,path,CT,118\n",
    );
    let e = fails(&["eval", "study", "--metrics", &m, "--out", o]);
    assert!(
        e.contains("m.csv: row 3 (line 4), column `interface`")
            && e.contains("no `joystick` value"),
        "{e}"
    );
    assert!(!out.exists());
}

#[test]
fn path_and_accel_errors_name_file_row_and_column() {
    let d = tempfile::tempdir().unwrap();
    let one = write(d.path(), "ref.csv", "x,y\n0,0\n");
    let track = write(d.path(), "track.csv", "t,x,y\n0,0,0\n1,1,0\n");
    let e = fails(&["eval", "path", "--reference", &one, "--track", &track]);
    assert!(
        e.contains("ref.csv: ") && e.contains("at least two points, found 1"),
        "{e}"
    );
    let r = write(d.path(), "ref2.csv", "x,y\n0,0\n1,0\n");
    let missing = write(d.path(), "t2.csv", "t,x\n0,0\n1,1\n");
    let e = fails(&["eval", "path", "--reference", &r, "--track", &missing]);
    assert!(e.contains("t2.csv: column `y`: missing"), "{e}");
    let back = write(d.path(), "t3.csv", "t,x,y\n0,0,0\n1,1,0\n1,2,0\n");
    let e = fails(&["eval", "path", "--reference", &r, "--track", &back]);
    assert!(
        e.contains("t3.csv: row 3 (line 4), column `t`: time must increase"),
        "{e}"
    );
    let gone = d.path().join("gone.csv");
    let e = fails(&["eval", "accel", "--odometry", gone.to_str().unwrap()]);
    assert_eq!(e.matches("gone.csv").count(), 1, "{e}");
    assert_eq!(e.matches("No such file").count(), 1, "{e}");
    let odom = write(d.path(), "o.csv", "t,v,w\n0,0,0\n0.1,abc,0\n");
    let e = fails(&["eval", "accel", "--odometry", &odom]);
    assert!(
        e.contains("o.csv: row 2 (line 3), column `v`: expected a finite number, found `abc`"),
        "{e}"
    );
}

#[test]
fn runs_turn_recordings_into_a_metrics_table() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("metrics.csv");
    let run = torso(&[
        "eval",
        "runs",
        "--runs",
        &ex("runs.csv"),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(
        rows[0],
        vec!["participant", "interface", "task", "metric", "value"]
    );
    let get = |iface: &str, metric: &str| -> f64 {
        rows.iter()
            .find(|r| r[1] == iface && r[3] == metric)
            .unwrap_or_else(|| panic!("{iface} {metric} in {text}"))[4]
            .parse()
            .unwrap()
    };
    // Fast lap: 40 s of track; the joystick row gives an explicit window 2..38.5 s.
    assert_eq!(get("torso", "CT"), 40.0);
    assert_eq!(get("joystick", "CT"), 36.5);
    // Slow lap: a circle of radius 2.1 m against a 720-gon of radius 2 m.
    assert!((get("torso", "A_e") - 0.1).abs() < 1e-4);
    // Odometry: v ramps at 0.2 m/s², w at 0.1 rad/s² for 5 of 10 s, sampled at 20 Hz.
    assert!((get("torso", "A_a_mean") - 0.075).abs() < 1e-9);
    assert!((get("torso", "A_a_paper") - 1.5).abs() < 1e-9);
    // The joystick's slow run asks for no A_e_max.
    assert!(!rows.iter().any(|r| r[1] == "joystick" && r[3] == "A_e_max"));
    assert_eq!(rows.len(), 10);

    // A run naming a broken track: the error names that file, nothing is written.
    let bad = write(d.path(), "t.csv", "t,x,y\n0,0,0\n1,1,zero\n");
    write(d.path(), "ref.csv", "x,y\n0,0\n1,0\n");
    let runs = write(
        d.path(),
        "runs.csv",
        "participant,interface,task,reference,track\nP1,torso,path,ref.csv,t.csv\n",
    );
    let out2 = d.path().join("m2.csv");
    let e = fails(&[
        "eval",
        "runs",
        "--runs",
        &runs,
        "--out",
        out2.to_str().unwrap(),
    ]);
    assert!(
        e.contains(&format!("{bad}: row 2 (line 3), column `y`")),
        "{e}"
    );
    assert!(!out2.exists());
}
