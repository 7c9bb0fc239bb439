//! End-to-end tests of `torso ride`, running the real binary as a user would: determinism,
//! the JSON summary, the files `torso eval` reads, the course export, the smoothing comparison
//! and errors in the world file.

use std::path::Path;
use std::process::{Command, Output};

fn torso(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_torso"))
        .args(args)
        .output()
        .expect("run torso")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("dir") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p
                    .strip_prefix(dir)
                    .expect("prefix")
                    .to_string_lossy()
                    .into_owned();
                out.push((rel, std::fs::read(&p).expect("file")));
            }
        }
    }
    out.sort();
    out
}

fn ride(out: &Path, extra: &[&str]) -> Output {
    let o = out.to_string_lossy().into_owned();
    let mut args = vec!["ride", "--out", o.as_str(), "--figures", "none"];
    args.extend_from_slice(extra);
    torso(&args)
}

#[test]
fn same_seed_same_bytes_different_seed_differs() {
    let d = tempfile::tempdir().expect("tmp");
    let args = [
        "--riders", "2", "--task", "stop", "--format", "json", "--seed", "3",
    ];
    let a = ride(&d.path().join("a"), &args);
    // One thread instead of all cores: the same bytes.
    let o = d.path().join("b").to_string_lossy().into_owned();
    let mut one = vec!["ride", "--out", o.as_str(), "--figures", "none"];
    one.extend_from_slice(&args);
    let b = Command::new(env!("CARGO_BIN_EXE_torso"))
        .args(&one)
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .expect("run torso");
    assert!(a.status.success(), "{}", text(&a.stderr));
    assert_eq!(a.stdout, b.stdout);
    let fa = files(&d.path().join("a"));
    assert!(fa.len() > 10, "{} files", fa.len());
    assert_eq!(fa, files(&d.path().join("b")));
    let mut other = args;
    other[7] = "4";
    let c = ride(&d.path().join("c"), &other);
    assert!(c.status.success());
    assert_ne!(a.stdout, c.stdout);
}

#[test]
fn json_summary_has_every_documented_key() {
    let d = tempfile::tempdir().expect("tmp");
    let o = ride(
        d.path(),
        &["--riders", "2", "--task", "stop", "--format", "json"],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_str(text(&o.stdout).trim()).expect("json");
    for iface in ["torso", "joystick"] {
        let i = &v["interfaces"][iface];
        assert_eq!(i["riders"], 2, "{v}");
        for k in [
            "ct_s",
            "a_e_m",
            "a_a",
            "stop_overshoot_m",
            "unintended_motion_m",
        ] {
            assert!(i.get(k).is_some(), "{iface}.{k} missing: {v}");
        }
        assert!(i["safety_stops"].is_u64() && i["falls"].is_u64());
        // The stop task ran: its overshoot has a mean and an sd over the two riders.
        assert!(i["stop_overshoot_m"]["mean"].is_f64(), "{v}");
        assert!(i["stop_overshoot_m"]["sd"].is_f64(), "{v}");
        // The path task did not run.
        assert!(i["ct_s"].is_null());
    }
    for k in ["ct", "a_e", "a_a"] {
        assert!(v["wilcoxon"].get(k).is_some(), "wilcoxon.{k}");
    }
    assert!(v["wilcoxon"]["stop_overshoot"]["pvalue"].is_f64(), "{v}");
    // The same object is in summary.json.
    let file: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.path().join("summary.json")).expect("summary"))
            .expect("json");
    assert_eq!(file, v);
}

#[test]
fn path_runs_feed_torso_eval_unchanged() {
    let d = tempfile::tempdir().expect("tmp");
    let o = ride(d.path(), &["--riders", "2", "--task", "path"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let stdout = text(&o.stdout);
    assert!(
        stdout.contains("CT (s)") && stdout.contains("A_e (m)"),
        "{stdout}"
    );
    let runs = d.path().join("runs.csv");
    let runs_text = std::fs::read_to_string(&runs).expect("runs.csv");
    assert_eq!(runs_text.lines().count(), 1 + 2 * 2 * 2, "{runs_text}");
    // `torso eval runs` over the written runs gives what ride put in metrics.csv.
    let e = torso(&["eval", "runs", "--runs", &runs.to_string_lossy()]);
    assert!(e.status.success(), "{}", text(&e.stderr));
    let metrics = std::fs::read_to_string(d.path().join("metrics.csv")).expect("metrics");
    for line in text(&e.stdout).lines() {
        assert!(
            metrics.lines().any(|m| m == line),
            "{line} not in metrics.csv"
        );
    }
    // The steering metrics of both interfaces are in metrics.csv and the summary, with the
    // riders' phase margins (mean and smallest, at least 20° for every rider).
    for metric in [
        "straight_w_rms_radps",
        "steering_reversals_per_min",
        "phase_margin_deg",
        "heading_crossover_radps",
    ] {
        for iface in ["torso", "joystick"] {
            let n = metrics
                .lines()
                .filter(|l| l.contains(&format!(",{iface},path,{metric},")))
                .count();
            assert_eq!(n, 2, "{metric} {iface}: {metrics}");
        }
    }
    // The same rider keeping the same margin through the torso's slower chain steers with a
    // lower heading gain than with the joystick.
    let crossover = |who: &str, iface: &str| -> f64 {
        let key = format!("{who},{iface},path,heading_crossover_radps,");
        metrics
            .lines()
            .find_map(|l| l.strip_prefix(key.as_str()))
            .and_then(|x| x.parse().ok())
            .unwrap_or_else(|| panic!("{key} in {metrics}"))
    };
    for who in ["P01", "P02"] {
        let (t, j) = (crossover(who, "torso"), crossover(who, "joystick"));
        assert!(t > 0.0 && t < j, "{who}: torso {t}, joystick {j} rad/s");
    }
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.path().join("summary.json")).expect("summary"))
            .expect("json");
    for iface in ["torso", "joystick"] {
        let i = &v["interfaces"][iface];
        assert!(
            i["straight_w_rms_radps"]["mean"].as_f64().expect("rms") < 0.2,
            "{v}"
        );
        assert!(i["steering_reversals_per_min"]["mean"].is_f64(), "{v}");
        let pm = &i["phase_margin_deg"];
        assert!(pm["min"].as_f64().expect("min") >= 20.0, "{v}");
        assert!(pm["mean"].as_f64().expect("mean") >= pm["min"].as_f64().expect("min"));
    }
    assert!(v["wilcoxon"].get("straight_w_rms").is_some(), "{v}");
    // And the study report works on it.
    let report = d.path().join("report");
    let s = torso(&[
        "eval",
        "study",
        "--metrics",
        &d.path().join("metrics.csv").to_string_lossy(),
        "--out",
        &report.to_string_lossy(),
    ]);
    assert!(s.status.success(), "{}", text(&s.stderr));
    let md = std::fs::read_to_string(report.join("report.md")).expect("report.md");
    assert!(md.contains("CT"), "{md}");
}

#[test]
fn export_course_writes_a_reference_eval_reads() {
    let d = tempfile::tempdir().expect("tmp");
    let path = d.path().join("course.csv");
    let o = torso(&["ride", "--export-course", &path.to_string_lossy()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let body = std::fs::read_to_string(&path).expect("course");
    let mut lines = body.lines();
    assert_eq!(lines.next(), Some("x,y"));
    assert_eq!(lines.next(), Some("0,0"));
    assert!(body.lines().count() > 500);
    // A track along the first straight is on the course: zero cross error.
    let track = d.path().join("track.csv");
    std::fs::write(&track, "t,x,y\n0,0,0\n1,1,0\n2,2,0\n").expect("track");
    let e = torso(&[
        "eval",
        "path",
        "--reference",
        &path.to_string_lossy(),
        "--track",
        &track.to_string_lossy(),
        "--format",
        "json",
    ]);
    assert!(e.status.success(), "{}", text(&e.stderr));
    let v: serde_json::Value = serde_json::from_str(text(&e.stdout).trim()).expect("json");
    assert!(v["cross_error_mean_m"].as_f64().expect("a_e") < 1e-9, "{v}");
}

#[test]
fn a_bad_world_value_names_the_file_and_key_and_writes_nothing() {
    let d = tempfile::tempdir().expect("tmp");
    let world = d.path().join("ride.toml");
    let out = d.path().join("out");
    for (body, needle) in [
        (
            "[course]\nradius_m = 0.1\n",
            "`course.radius_m`: expected a radius",
        ),
        ("[course]\nradius = 2.0\n", "unknown field `radius`"),
        ("[imu]\nloss = 1.5\n", "`imu.loss`: expected a fraction"),
        (
            "[torso_rider]\nmax_bend_deg = [15, 20, 45, 20, 15]\n",
            "max_bend_deg[2]",
        ),
    ] {
        std::fs::write(&world, body).expect("world");
        let o = ride(
            &out,
            &["--world", &world.to_string_lossy(), "--riders", "1"],
        );
        assert!(!o.status.success(), "{body}");
        let err = text(&o.stderr);
        assert!(err.contains("ride.toml"), "{err}");
        assert!(err.contains(needle), "{body}: {err}");
        assert!(!out.exists(), "nothing written for {body}");
    }
}

#[test]
fn default_world_is_a_valid_world_file() {
    let d = tempfile::tempdir().expect("tmp");
    let o = torso(&["ride", "--default-world"]);
    assert!(o.status.success());
    let world = d.path().join("ride.toml");
    std::fs::write(&world, &o.stdout).expect("write");
    let e = torso(&[
        "ride",
        "--world",
        &world.to_string_lossy(),
        "--export-course",
        &d.path().join("c.csv").to_string_lossy(),
    ]);
    assert!(e.status.success(), "{}", text(&e.stderr));
}

#[test]
fn compare_smoothing_reports_delay_per_variant() {
    let d = tempfile::tempdir().expect("tmp");
    let out = d.path().join("not-yet");
    let o = ride(
        &out,
        &[
            "--riders",
            "2",
            "--task",
            "stop",
            "--compare",
            "smoothing",
            "--format",
            "json",
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_str(text(&o.stdout).trim()).expect("json");
    assert_eq!(v["compare"], "smoothing");
    // --out is honoured: created, and the comparison kept there as printed.
    let kept = std::fs::read_to_string(out.join("compare-smoothing.json")).expect("kept");
    let kept: serde_json::Value = serde_json::from_str(&kept).expect("json");
    assert_eq!(kept, v);
    let delay = |k: &str| v["variants"][k]["smoothing_delay_s"].as_f64().expect(k);
    // The filter's own delay: none < fir < ema at the defaults (tau 0.095 s vs one step).
    assert!(
        delay("none") < delay("fir") && delay("fir") < delay("ema"),
        "{v}"
    );
    for k in ["none", "fir", "ema"] {
        assert!(v["variants"][k]["command_delay_s"].as_f64().expect(k) >= delay(k) - 1e-9);
        assert_eq!(v["variants"][k]["interfaces"]["torso"]["riders"], 2, "{v}");
    }
}

#[test]
fn compare_options_report_off_and_on_with_paired_differences() {
    let d = tempfile::tempdir().expect("tmp");
    for key in ["stop-assist", "one-euro"] {
        let o = ride(
            d.path(),
            &[
                "--riders",
                "2",
                "--task",
                "stop",
                "--compare",
                key,
                "--format",
                "json",
            ],
        );
        assert!(o.status.success(), "{}", text(&o.stderr));
        let v: serde_json::Value = serde_json::from_str(text(&o.stdout).trim()).expect("json");
        assert_eq!(v["compare"], key);
        let (off, on) = (&v["variants"]["off"], &v["variants"]["on"]);
        for x in [off, on] {
            assert_eq!(x["interfaces"]["torso"]["riders"], 2, "{v}");
            assert!(x["command_delay_s"].as_f64().is_some(), "{v}");
            assert!(x["interfaces"]["torso"]["safety_stops"].is_u64(), "{v}");
        }
        // Both options stop sooner than the paper's EMA, which only approaches zero.
        let stop = |x: &serde_json::Value| x["stop_delay_s"].as_f64().expect("stop delay");
        assert!(stop(on) < stop(off) - 0.3, "{key}: {v}");
        let paired = &on["torso_vs_off"]["stop_overshoot_m"];
        assert_eq!(paired["n"], 2, "{v}");
        assert!(paired["mean_diff"].as_f64().is_some(), "{v}");
        assert!(off.get("torso_vs_off").is_none());
        // The joystick does not change.
        assert_eq!(off["interfaces"]["joystick"], on["interfaces"]["joystick"]);
    }
    // The filter alone responds sooner with the One Euro filter than with the paper's EMA.
    let o = ride(
        d.path(),
        &[
            "--riders",
            "1",
            "--task",
            "stop",
            "--compare",
            "one-euro",
            "--format",
            "json",
        ],
    );
    let v: serde_json::Value = serde_json::from_str(text(&o.stdout).trim()).expect("json");
    let delay = |k: &str| v["variants"][k]["smoothing_delay_s"].as_f64().expect(k);
    assert!(delay("on") < delay("off") - 0.05, "{v}");
}

#[test]
fn compare_drift_reports_the_direction_error_at_the_end_of_a_long_session() {
    let d = tempfile::tempdir().expect("tmp");
    let world = d.path().join("ride.toml");
    std::fs::write(&world, "[tasks]\ndrift_duration_s = 300.0\n").expect("write");
    let w = world.to_string_lossy().into_owned();
    let o = ride(
        d.path(),
        &[
            "--riders",
            "1",
            "--task",
            "stop",
            "--compare",
            "drift",
            "--world",
            &w,
            "--format",
            "json",
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_str(text(&o.stdout).trim()).expect("json");
    assert_eq!(v["compare"], "drift");
    for k in ["off", "on"] {
        let x = &v["variants"][k];
        let end = x["direction_error_end"]["mean"]
            .as_f64()
            .expect("direction_error_end");
        assert!(end > 0.0 && end < 0.2, "{v}");
        assert_eq!(x["direction_error_end"]["n"], 1, "{v}");
        assert!(x["drift_session"]["duration_s"].as_f64().expect("duration") >= 300.0);
    }
    let adjusted = |k: &str| v["variants"][k]["drift_session"]["offset_adjustments"].as_u64();
    assert_eq!(adjusted("off"), Some(0), "{v}");
    assert!(adjusted("on") > Some(0), "{v}");
    assert_eq!(
        v["variants"]["on"]["direction_error_end_vs_off"]["n"], 1,
        "{v}"
    );
}

#[test]
fn compare_course_sizes_each_course_for_the_joystick_ct_and_reports_the_ratios() {
    let d = tempfile::tempdir().expect("tmp");
    let o = ride(
        d.path(),
        &["--riders", "1", "--compare", "course", "--format", "json"],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_str(text(&o.stdout).trim()).expect("json");
    assert_eq!(v["compare"], "course");
    let variants = v["variants"].as_object().expect("variants");
    assert!(variants.len() >= 5, "{v}");
    for k in ["R1.0", "R1.5", "R2.5"] {
        let x = &v["variants"][k];
        let r = x["radius_m"].as_f64().expect("radius");
        assert!((r - k[1..].parse::<f64>().expect("R")).abs() < 1e-9, "{v}");
        assert!(x["length_m"].as_f64().expect("length") > 0.5, "{v}");
        let ct = x["interfaces"]["joystick"]["ct_s"]["mean"]
            .as_f64()
            .expect("joystick CT");
        assert!((ct - 115.3).abs() <= 5.0, "{k}: joystick CT {ct}");
        for r in ["ct", "a_e", "a_a"] {
            assert!(x["ratios"][r].as_f64().expect(r) > 0.0, "{v}");
        }
    }
    // Larger half-circles with the joystick's CT held: shorter straights.
    let l = |k: &str| v["variants"][k]["length_m"].as_f64().expect(k);
    assert!(l("R1.0") > l("R2.5"), "{v}");
    assert!(d.path().join("compare-course.json").exists());
    // Only the path task and both interfaces make sense here.
    let e = ride(
        d.path(),
        &["--riders", "1", "--compare", "course", "--task", "stop"],
    );
    assert!(!e.status.success());
    assert!(text(&e.stderr).contains("--compare course rides the path task"));
}

#[test]
fn a_sessions_folder_it_did_not_write_is_left_alone() {
    let d = tempfile::tempdir().expect("tmp");
    let mine = d.path().join("sessions").join("notes.txt");
    std::fs::create_dir_all(mine.parent().expect("parent")).expect("dir");
    std::fs::write(&mine, "precious").expect("write");
    let o = ride(d.path(), &["--riders", "1", "--task", "stop"]);
    assert!(!o.status.success());
    assert!(
        text(&o.stderr).contains("was not written by torso ride"),
        "{}",
        text(&o.stderr)
    );
    assert_eq!(std::fs::read_to_string(&mine).expect("kept"), "precious");
    // A folder torso ride wrote is replaced on the next ride.
    let out = d.path().join("ride");
    assert!(
        ride(&out, &["--riders", "1", "--task", "stop"])
            .status
            .success()
    );
    let stale = out.join("sessions").join("P09-torso-stop");
    std::fs::create_dir_all(&stale).expect("dir");
    assert!(
        ride(&out, &["--riders", "1", "--task", "stop"])
            .status
            .success()
    );
    assert!(!stale.exists());
}

#[test]
fn a_ride_keeps_the_configuration_and_the_world_it_rode_with() {
    let d = tempfile::tempdir().expect("tmp");
    let cfg = d.path().join("t.toml");
    std::fs::write(&cfg, "[mapping.stop_assist]\nenabled = true\n").expect("config");
    let out = d.path().join("r");
    let o = ride(
        &out,
        &[
            "--riders",
            "1",
            "--task",
            "stop",
            "--config",
            cfg.to_str().expect("utf-8"),
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let kept = std::fs::read_to_string(out.join("config.toml")).expect("config.toml");
    assert!(
        kept.contains("[mapping.stop_assist]\nenabled = true"),
        "the option in force is recorded: {kept}"
    );
    // Both files are complete: they load back as a config and a world.
    let check = torso(&[
        "config",
        "check",
        out.join("config.toml").to_str().expect("utf-8"),
    ]);
    assert!(check.status.success(), "{}", text(&check.stderr));
    let again = ride(
        &d.path().join("again"),
        &[
            "--riders",
            "1",
            "--task",
            "stop",
            "--world",
            out.join("world.toml").to_str().expect("utf-8"),
            "--config",
            out.join("config.toml").to_str().expect("utf-8"),
        ],
    );
    assert!(again.status.success(), "{}", text(&again.stderr));
    let summary = |dir: &Path| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).expect("summary.json"))
            .expect("json")
    };
    let (mut again, mut first) = (summary(&d.path().join("again")), summary(&out));
    // Its provenance names what it read; every number is the first ride's.
    let said = again["provenance"].clone();
    assert_eq!(said["seed"], 1);
    assert_eq!(said["riders"], 1);
    assert!(
        said["world"]
            .as_str()
            .is_some_and(|w| w.ends_with("world.toml"))
            && said["config"]
                .as_str()
                .is_some_and(|c| c.ends_with("config.toml")),
        "{said}"
    );
    assert!(
        said["command"][0] == "torso" && said["command"][1] == "ride",
        "{said}"
    );
    assert!(
        first["provenance"]["world"].is_null(),
        "the first ride read no world file"
    );
    for v in [&mut again, &mut first] {
        v.as_object_mut().expect("an object").remove("provenance");
    }
    assert_eq!(again, first, "the kept files reproduce the ride");
}

#[test]
fn replicates_summarise_each_metric_across_seeds_as_the_seeds_own_summaries_say() {
    let d = tempfile::tempdir().expect("tmp");
    let o = ride(
        d.path(),
        &[
            "--replicates",
            "3",
            "--riders",
            "2",
            "--task",
            "stop",
            "--seed",
            "5",
            "--format",
            "json",
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let read = |name: &str| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(d.path().join(name)).expect(name)).expect("json")
    };
    let r = read("replicates.json");
    assert_eq!(r["seeds"], serde_json::json!([5, 6, 7]));
    assert_eq!(r["provenance"]["seed"], 5);
    assert!(
        !d.path().join("sessions").exists(),
        "replicates write no session files"
    );
    // Recomputed here from the three seeds' own summaries: the mean, and a t interval
    // (t(0.975, 2) = 4.303) around it.
    for iface in ["torso", "joystick"] {
        let per: Vec<f64> = (5..=7)
            .map(|s| {
                read(&format!("summary-seed-{s}.json"))["interfaces"][iface]["stop_overshoot_m"]
                    ["mean"]
                    .as_f64()
                    .expect("a seed's mean")
            })
            .collect();
        let mean = per.iter().sum::<f64>() / 3.0;
        let sd = (per.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 2.0).sqrt();
        let got = &r["interfaces"][iface]["stop_overshoot_m"];
        assert!(
            (got["mean"].as_f64().unwrap() - mean).abs() < 1e-12,
            "{got}"
        );
        let half = 4.303 * sd / 3f64.sqrt();
        assert!(
            (got["upper"].as_f64().unwrap() - (mean + half)).abs() < 1e-9,
            "{got}"
        );
        assert!(
            (got["lower"].as_f64().unwrap() - (mean - half)).abs() < 1e-9,
            "{got}"
        );
        assert_eq!(got["seeds"], 3);
    }
    // Two riders: the exact test's smallest p is 0.5, so no seed reaches p < 0.05.
    assert_eq!(r["wilcoxon"]["stop_overshoot"]["seeds"], 3);
    assert_eq!(r["wilcoxon"]["stop_overshoot"]["share_p_below_0_05"], 0.0);
}

#[test]
fn every_recording_level_gives_the_same_metrics_and_summary() {
    // Path (track files evaluated by `torso eval runs`) and stop (in-memory values) sessions.
    let d = tempfile::tempdir().expect("tmp");
    let args = ["--riders", "1", "--task", "all", "--seed", "6"];
    let mut kept = Vec::new();
    for level in ["full", "eval", "none"] {
        let out = d.path().join(level);
        let mut a = args.to_vec();
        a.extend(["--record", level]);
        let o = ride(&out, &a);
        assert!(o.status.success(), "{level}: {}", text(&o.stderr));
        let f = files(&out);
        let get = |name: &str| {
            f.iter()
                .find(|(n, _)| n == name)
                .map(|(_, b)| b.clone())
                .unwrap_or_else(|| panic!("{level}: no {name}"))
        };
        kept.push((get("metrics.csv"), get("summary.json")));
        let names: Vec<&str> = f.iter().map(|(n, _)| n.as_str()).collect();
        let controller = names.iter().any(|n| n.ends_with("controller.csv"));
        let tracks = names.iter().filter(|n| n.ends_with("track.csv")).count();
        match level {
            "full" => assert!(controller && tracks >= 4, "{names:?}"),
            // What `torso eval runs` needs, and it reads it.
            "eval" => {
                assert!(!controller && tracks == 4, "{names:?}");
                let runs = out.join("runs.csv").to_string_lossy().into_owned();
                let e = torso(&["eval", "runs", "--runs", &runs]);
                assert!(e.status.success(), "{}", text(&e.stderr));
            }
            _ => assert!(
                !controller && tracks == 0 && !names.contains(&"runs.csv"),
                "{names:?}"
            ),
        }
    }
    assert_eq!(kept[0], kept[1], "eval differs from full");
    assert_eq!(kept[0], kept[2], "none differs from full");
}

#[test]
fn a_ride_without_session_files_leaves_no_stale_runs_file() {
    let d = tempfile::tempdir().expect("tmp");
    let out = d.path().join("r");
    let args = ["--riders", "1", "--task", "path", "--interface", "torso"];
    assert!(ride(&out, &args).status.success());
    assert!(out.join("runs.csv").exists());
    let mut none = args.to_vec();
    none.extend(["--record", "none"]);
    assert!(ride(&out, &none).status.success());
    assert!(
        !out.join("runs.csv").exists(),
        "runs.csv names deleted track files"
    );
    assert!(!out.join("sessions").exists());
}

#[test]
fn a_campaign_session_reruns_by_its_index() {
    // Seed 1's session 2189: a shorted FSR hidden by a lost contact (the oracle once misjudged
    // it); rerun alone, the same draw and no violation.
    let o = torso(&["ride", "--campaign", "faults", "--session", "2189"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(out.contains("rider P19, path task"), "{out}");
    assert!(
        out.contains("fsr-shorted (FSR channel 4) from 60.34 s"),
        "{out}"
    );
    assert!(out.contains("rider-lets-go from 61.95 s"), "{out}");
    assert!(out.contains("no violation"), "{out}");
}

#[test]
fn a_campaign_session_written_as_frames_replays_through_the_controller_again() {
    // Session 5: an FSR shorted from 66.65 s, SAF-5 0.06 s after it showed; `torso replay`
    // over the frames the controller was given latches the same fault at the same time.
    let d = tempfile::tempdir().expect("tmp");
    let frames = d.path().join("s5.csv").to_string_lossy().into_owned();
    let o = torso(&[
        "ride",
        "--campaign",
        "faults",
        "--session",
        "5",
        "--frames",
        &frames,
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("fsr-shorted (FSR channel 1) from 66.65 s"));
    assert!(
        text(&o.stderr).contains("18788 steps"),
        "{}",
        text(&o.stderr)
    );
    let out = d.path().join("out.csv").to_string_lossy().into_owned();
    let r = torso(&["replay", "--input", &frames, "--output", &out]);
    assert!(r.status.success(), "{}", text(&r.stderr));
    let said = text(&r.stdout) + &text(&r.stderr);
    assert!(
        said.contains("t=66.71 (row 6672): fault SAF-5 latched"),
        "{said}"
    );
    assert!(said.contains("replayed 18788 rows"), "{said}");
}
