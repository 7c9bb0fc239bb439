//! `torso run --foxglove`: an independent Foxglove WebSocket client (Python `websockets`, in the
//! test venv `./test.sh` makes) watches a simulated run live; what it receives must be the MCAP
//! log of the same run: the same channels with the same schemas, and the same bytes at the same
//! log times. Everything binds 127.0.0.1.

use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

mod common;

fn peer() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/foxglove_peer.py")
}

#[test]
fn a_foxglove_client_sees_the_channels_and_bytes_of_the_log_live() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("run.mcap");
    let mut child = Command::new(env!("CARGO_BIN_EXE_torso"))
        .args([
            "run",
            "--duration",
            "8",
            "--foxglove",
            "127.0.0.1:0",
            "--log",
        ])
        .arg(&log)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start torso run");
    // The server prints where it listens (port 0: the system chose one).
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut url = None;
    let mut line = String::new();
    while err.read_line(&mut line).unwrap_or(0) > 0 {
        if let Some(rest) = line.trim().strip_prefix("foxglove: ") {
            url = rest.split_whitespace().next().map(str::to_string);
            break;
        }
        line.clear();
    }
    let url = url.expect("torso run prints the foxglove address");
    assert!(url.starts_with("ws://127.0.0.1:"), "{url}");
    let recorded = dir.path().join("live.json");
    let o = Command::new(common::python("websockets, mcap"))
        .arg(peer())
        .args(["listen", &url])
        .arg(&recorded)
        .args([
            "--topics",
            "/cmd_vel,/torso/state,/torso/inputs,/torso/config",
            "--count",
            "150",
            "--timeout",
            "30",
        ])
        .output()
        .expect("run the foxglove peer");
    assert!(
        o.status.success(),
        "peer: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    // Drain stderr so the run never blocks on a full pipe, then wait for its end.
    std::thread::spawn(move || for _ in err.lines() {});
    let status = child.wait().unwrap();
    assert!(status.success());
    let o = Command::new(common::python("websockets, mcap"))
        .arg(peer())
        .arg("compare")
        .arg(&recorded)
        .arg(&log)
        .output()
        .expect("compare");
    assert!(
        o.status.success(),
        "compare: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let r: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["advertised"], r["log_channels"], "{r}");
    assert!(r["log_channels"].as_array().unwrap().len() >= 10, "{r}");
    assert_eq!(r["channels_match"], true, "{r}");
    for topic in ["/cmd_vel", "/torso/state", "/torso/inputs"] {
        let t = &r["topics"][topic];
        assert_eq!(t["received"], 150, "{topic}: {r}");
        assert_eq!(t["matched"], t["received"], "{topic}: {r}");
    }
    let c = &r["topics"]["/torso/config"];
    assert!(c["received"].as_u64().unwrap() >= 1, "{r}");
    assert_eq!(c["matched"], c["received"], "{r}");
}
