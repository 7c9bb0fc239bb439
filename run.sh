#!/usr/bin/env bash
# The main job: a simulated ride. A synthetic rider's recorded stream (examples/streams/) is
# replayed through the real controller: calibration by button gestures, then driving. The
# outputs land in out/: ride.csv (every step's command and internals), rider.toml (the profile
# the calibration produced) and velocity-space.svg/.png for that profile.
set -euo pipefail
cd "$(dirname "$0")"
mkdir -p out
cargo build --release --locked -p torso-cli
torso="${CARGO_TARGET_DIR:-target}/release/torso"
$torso replay --input examples/streams/calibrate-then-drive.csv \
  --output out/ride.csv --save-profile out/rider.toml
$torso plot velocity-space --profile out/rider.toml --out out/velocity-space.svg
$torso plot velocity-space --profile out/rider.toml --out out/velocity-space.png
echo "ride: out/ride.csv  profile: out/rider.toml  figure: out/velocity-space.svg"
