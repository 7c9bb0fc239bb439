#!/usr/bin/env bash
# Installs what the rider's display test (crates/torso-cli/tests/display_cli.rs) needs: Debian's
# chromium (the test drives /usr/bin/chromium; no browser is ever downloaded) and the small
# Node package in tests/browser (playwright-core, from its package-lock.json). Each step is
# skipped when already done, so running it again costs a second.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x /usr/bin/chromium ]; then
  echo "installing Debian chromium (quietly) ..."
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq >/dev/null
  apt-get install -y -qq --no-install-recommends chromium fonts-dejavu-core >/dev/null
fi
lock=tests/browser/package-lock.json
stamp=tests/browser/node_modules/.installed-lock
if [ ! -f "$stamp" ] || ! cmp -s "$lock" "$stamp"; then
  (cd tests/browser && npm ci --silent --no-audit --no-fund)
  cp "$lock" "$stamp"
fi
