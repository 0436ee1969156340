#!/usr/bin/env bash
# Regenerates the figures the README shows (docs/*.png) from `deadzone paper`.
set -euo pipefail
cd "$(dirname "$0")/.."
out=target/docs-figures
cargo run --release -q -- paper --scenario main --out "$out" > /dev/null
cp "$out/main/flex.png" docs/flex.png
cp "$out/main/flexdamp_zoom.png" docs/flexdamp_zoom.png
echo "updated docs/flex.png docs/flexdamp_zoom.png"
