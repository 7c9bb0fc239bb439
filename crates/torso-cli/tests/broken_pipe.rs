//! `torso … | head -c1`: a closed stdout ends every printing command quietly (exit 0, nothing
//! on stderr), never with a panic. The pipe's read end is closed before the command starts, so
//! its first write meets `EPIPE` every time.

use std::process::{Command, Stdio};

const E: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../torso-eval/examples-data");

fn closed_pipe(args: &[&str], stdin: &str) {
    let (reader, writer) = std::io::pipe().expect("pipe");
    drop(reader);
    let mut child = Command::new(env!("CARGO_BIN_EXE_torso"))
        .args(args)
        .env("RUST_BACKTRACE", "1")
        .stdin(Stdio::piped())
        .stdout(writer)
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    if let Some(mut s) = child.stdin.take() {
        use std::io::Write;
        let _ = s.write_all(stdin.as_bytes());
    }
    let out = child.wait_with_output().expect("wait");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && !err.contains("panicked"),
        "{args:?}: {:?} {err}",
        out.status
    );
}

#[test]
fn every_printing_command_ends_quietly_on_a_closed_pipe() {
    let f = |n: &str| format!("{E}/{n}");
    let dir = tempfile::tempdir().expect("tmp");
    let cfg = dir.path().join("torso.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_torso"))
        .args(["config", "default"])
        .output()
        .expect("config default");
    std::fs::write(&cfg, &out.stdout).expect("write");
    let cfg = cfg.to_string_lossy().into_owned();
    let cases: Vec<Vec<String>> = vec![
        vec!["config".into(), "default".into()],
        vec!["config".into(), "check".into(), cfg.clone()],
        vec!["stats".into(), "sus".into(), f("sus.csv")],
        vec!["stats".into(), "preference".into(), f("preference.csv")],
        vec![
            "stats".into(),
            "wilcoxon".into(),
            "--x".into(),
            f("ct_torso.csv"),
            "--y".into(),
            f("ct_joystick.csv"),
        ],
        vec![
            "eval".into(),
            "path".into(),
            "--reference".into(),
            f("reference.csv"),
            "--track".into(),
            f("track.csv"),
        ],
        vec![
            "eval".into(),
            "accel".into(),
            "--odometry".into(),
            f("odometry.csv"),
        ],
        vec!["eval".into(), "runs".into(), "--runs".into(), f("runs.csv")],
        vec!["ride".into(), "--default-world".into()],
    ];
    for c in &cases {
        let args: Vec<&str> = c.iter().map(String::as_str).collect();
        closed_pipe(&args, "");
    }
    closed_pipe(
        &["map"],
        "{\"theta_b_deg\": 14, \"lambda_us\": [0, 0, 50, 0, 0]}\n",
    );
}
