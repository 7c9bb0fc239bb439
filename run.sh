#!/usr/bin/env bash
# The main job: a simulated ride. Ten simulated riders calibrate and ride the paper's figure-8
# (two slow laps, two fast) with the torso interface, through the real controller, and with
# the joystick; the comparison is printed and everything lands in out/ride/: per session the
# controller, odometry and track CSVs, runs.csv (for `torso eval runs`), metrics.csv,
# summary.json, the figures, and the study report in out/ride/report/.
set -euo pipefail
cd "$(dirname "$0")"
cargo build --release --locked -p torso-cli
torso="${CARGO_TARGET_DIR:-target}/release/torso"
$torso ride --riders 10 --interface both --task path --out out/ride
$torso eval study --metrics out/ride/metrics.csv --out out/ride/report
echo "ride: out/ride/  report: out/ride/report/report.md"
