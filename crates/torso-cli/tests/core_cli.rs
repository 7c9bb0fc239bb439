//! End-to-end tests of `torso config`, `torso map`, `torso plot velocity-space` and
//! `torso bench`, running the real binary as a user would.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};

fn torso(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_torso"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(stdin.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn write(dir: &Path, name: &str, body: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p.to_string_lossy().into_owned()
}

#[test]
fn config_default_passes_its_own_check() {
    let dir = tempfile::tempdir().unwrap();
    let out = torso(&["config", "default"], "");
    assert!(out.status.success());
    let cfg = write(dir.path(), "torso.toml", &text(&out.stdout));
    let prof = torso(&["config", "default", "--profile"], "");
    let prof = write(dir.path(), "rider.toml", &text(&prof.stdout));
    let check = torso(&["config", "check", &cfg, "--profile", &prof], "");
    assert!(check.status.success(), "{}", text(&check.stderr));
    assert!(text(&check.stdout).contains("valid"));
}

#[test]
fn config_check_names_file_key_and_expectation() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(
        dir.path(),
        "bad.toml",
        "[mapping]\ntheta_bm_deg = -25.0\n", // below theta_bst = -20
    );
    let out = torso(&["config", "check", &cfg], "");
    assert!(!out.status.success());
    let err = text(&out.stderr);
    assert!(err.contains("bad.toml"), "{err}");
    assert!(err.contains("mapping.theta_bm_deg"), "{err}");
    assert!(err.contains("above `mapping.theta_bst_deg` (-20)"), "{err}");

    let cfg = write(dir.path(), "typo.toml", "[safty]\narm_time_s = 1.0\n");
    let err = text(&torso(&["config", "check", &cfg], "").stderr);
    assert!(err.contains("typo.toml") && err.contains("safty"), "{err}");
}

#[test]
fn config_check_explains_the_options_beyond_the_paper() {
    let dir = tempfile::tempdir().unwrap();
    let plain = write(dir.path(), "plain.toml", "");
    let out = text(&torso(&["config", "check", &plain], "").stdout);
    for line in [
        "stop assist: off",
        "backward turning: off",
        "drive profiles: none",
        "offset tracking: off",
    ] {
        assert!(out.contains(line), "{line}: {out}");
    }
    let cfg = write(
        dir.path(),
        "on.toml",
        "[fsr.offset_tracking]\nenabled = true\n\n[mapping]\nsmoothing = \"one_euro\"\n\
         backward_turning = true\n\n[mapping.stop_assist]\nenabled = true\n\n\
         [[mapping.drive_profiles]]\nname = \"indoor\"\nv_max_mps = 0.4\nw_max_radps = 0.5\n\
         max_accel_mps2 = 0.5\n",
    );
    let o = torso(&["config", "check", &cfg], "");
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    for line in [
        "one euro: theta_b and delta filtered, cutoff 1 Hz at rest + 5 Hz per unit/s",
        "stop assist: on; a falling demand follows with tau 0.015 s, zero after 0.05 s",
        "backward turning: on, at most 0.3 rad/s while reversing",
        "drive profiles: 1 indoor (0.4 m/s, 0.5 rad/s, 0.5 m/s^2); indoor in force at start-up, a 3 s button hold",
        "offset tracking: on; after 5 s at rest",
    ] {
        assert!(out.contains(line), "{line}: {out}");
    }
    // A profile faster than the device is refused, naming the key.
    let bad = write(
        dir.path(),
        "fast.toml",
        "[[mapping.drive_profiles]]\nname = \"x\"\nv_max_mps = 1.2\nw_max_radps = 0.5\n\
         max_accel_mps2 = 0.5\n",
    );
    let err = text(&torso(&["config", "check", &bad], "").stderr);
    assert!(
        err.contains("fast.toml")
            && err.contains("drive_profiles[0].v_max_mps")
            && err.contains("1.2"),
        "{err}"
    );
}

#[test]
fn map_follows_the_spec_on_known_inputs() {
    let input = concat!(
        "{\"theta_b_deg\": 30.0, \"lambda_us\": [0, 0, 50, 0, 0]}\n",
        "{\"theta_b_deg\": 30.0, \"lambda_us\": [50, 0, 0, 0, 0]}\n",
        "{\"theta_b_deg\": -15.0, \"lambda_us\": [0, 0, 50, 0, 0]}\n",
        "{\"theta_b_deg\": 30.0, \"lambda_us\": [1, 1, 1, 1, 0.5]}\n",
        "{\"theta_b_deg\": 45.0, \"lambda_us\": [0, 0, 50, 0, 0]}\n",
        "{\"theta_b_deg\": 1.0, \"lambda_us\": [0, 0, 50, 0, 0]}\n",
    );
    let out = torso(&["map"], input);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let rows: Vec<serde_json::Value> = text(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), 6);
    // Forward posture, saturated: v = v_max.
    assert_eq!(rows[0]["v"], 1.0);
    assert_eq!(rows[0]["w"], 0.0);
    assert_eq!(rows[0]["delta"], 0.0);
    // Leftmost sensor: spin clockwise.
    assert_eq!(rows[1]["w"], -1.0);
    assert_eq!(rows[1]["v"], 0.0);
    // Backward saturated: v = -0.8 v_max, no turn.
    assert!((rows[2]["v"].as_f64().unwrap() + 0.8).abs() < 1e-12);
    assert_eq!(rows[2]["w"], 0.0);
    // Σλ = 4.5 < 5: no contact.
    assert!(rows[3]["delta"].is_null());
    assert_eq!(rows[3]["contact"], false);
    assert_eq!(rows[3]["v"], 0.0);
    // Over-bend.
    assert_eq!(rows[4]["over_bend"], true);
    assert_eq!(rows[4]["p"], 0.0);
    // Dead zone.
    assert_eq!(rows[5]["p"], 0.0);
    assert_eq!(rows[5]["contact"], true);
}

#[test]
fn map_malformed_line_names_the_line_and_fails() {
    let input = "{\"theta_b_deg\": 1.0, \"lambda_us\": [0, 0, 0, 0, 0]}\n\
                 {\"theta_b_deg\": \"x\", \"lambda_us\": [0, 0, 0, 0, 0]}\n";
    let out = torso(&["map"], input);
    assert!(!out.status.success());
    let err = text(&out.stderr);
    assert!(
        err.contains("stdin line 2, column 19: invalid type: string \"x\", expected a number"),
        "{err}"
    );
    // The line inside the one-line JSON text means nothing and is not given.
    assert!(!err.contains("line 1"), "{err}");
    // The good first line was still answered.
    assert_eq!(text(&out.stdout).lines().count(), 1);

    let out = torso(&["map"], "{\"theta_b_deg\": 1.0, \"lambda_us\": [0, 0]}\n");
    assert!(!out.status.success());
    let err = text(&out.stderr);
    assert!(err.contains("line 1") && err.contains("lambda_us"), "{err}");
}

#[test]
fn plot_writes_svg_and_png() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["vs.svg", "vs.png"] {
        let p = dir.path().join(name);
        let out = torso(
            &["plot", "velocity-space", "--out", &p.to_string_lossy()],
            "",
        );
        assert!(out.status.success(), "{}", text(&out.stderr));
        let bytes = std::fs::read(&p).unwrap();
        if name.ends_with(".svg") {
            let s = String::from_utf8(bytes).unwrap();
            assert!(s.contains("Joystick") && s.contains("Torso control"));
        } else {
            assert_eq!(&bytes[..4], b"\x89PNG");
        }
    }
    let bad = dir.path().join("vs.jpg");
    let out = torso(
        &["plot", "velocity-space", "--out", &bad.to_string_lossy()],
        "",
    );
    assert!(!out.status.success());
    assert!(!bad.exists());
}

#[test]
fn bench_reports_json() {
    let out = torso(&["bench", "--format", "json"], "");
    assert!(out.status.success(), "{}", text(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(text(&out.stdout).trim()).unwrap();
    assert_eq!(v["steps"], 1_000_000);
    assert!(v["map_step_ns"].as_f64().unwrap() > 0.0);
    assert!(v["controller_step_ns"].as_f64().unwrap() > 0.0);
}

#[test]
fn sensor_count_follows_the_config() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(
        dir.path(),
        "three.toml",
        "[fsr]\nlocations = [-1.0, 0.0, 1.0]\n",
    );
    let prof = write(
        dir.path(),
        "three-rider.toml",
        "[calibration]\nfsr_offsets_us = [0.0, 0.0, 0.0]\ntheta_b_offset_deg = 0.0\n\
         alpha = [1.0, 1.0, 1.0]\ndelta_postures = [-0.8, -0.4, 0.0, 0.4, 0.8]\n\
         beta = [-0.6, -0.2, 0.2, 0.6]\nk_fm = [0.6, 0.8, 1.0, 0.8, 0.6]\n",
    );
    let args = ["map", "--config", &cfg, "--profile", &prof];
    let out = torso(&args, "{\"theta_b_deg\": 30, \"lambda_us\": [0, 0, 40]}\n");
    assert!(out.status.success(), "{}", text(&out.stderr));
    let row: serde_json::Value = serde_json::from_str(text(&out.stdout).trim()).unwrap();
    assert_eq!(row["delta"], 1.0);
    assert_eq!(row["w"], 1.0);
    let out = torso(
        &args,
        "{\"theta_b_deg\": 30, \"lambda_us\": [0, 0, 40, 0, 0]}\n",
    );
    assert!(!out.status.success());
    // The five-sensor example profile does not fit a three-sensor device.
    let five = write(
        dir.path(),
        "five.toml",
        &text(&torso(&["config", "default", "--profile"], "").stdout),
    );
    let err = text(&torso(&["config", "check", &cfg, "--profile", &five], "").stderr);
    assert!(err.contains("calibration.fsr_offsets_us"), "{err}");
}

#[test]
fn an_error_is_printed_once() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.toml");
    let out = torso(&["config", "check", &missing.to_string_lossy()], "");
    assert!(!out.status.success());
    let err = text(&out.stderr);
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    let bad = write(dir.path(), "bad.toml", "[mapping]\ntheta_fst_deg = 10\n");
    let out = torso(&["config", "check", &bad], "");
    let err = text(&out.stderr);
    assert_eq!(err.matches("theta_fst_deg").count(), 1, "{err}");
}
