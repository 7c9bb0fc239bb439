#!/usr/bin/env bash
# The main job. Until the simulated ride exists, it draws the velocity-space figure for the
# default configuration and profile (SPEC §6) into out/velocity-space.svg and .png.
set -euo pipefail
cd "$(dirname "$0")"
mkdir -p out
cargo build --release --locked -p torso-cli
./target/release/torso plot velocity-space --out out/velocity-space.svg "$@"
./target/release/torso plot velocity-space --out out/velocity-space.png "$@"
