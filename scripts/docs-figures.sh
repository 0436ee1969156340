#!/usr/bin/env bash
# Regenerates the figures the README and docs show (docs/*.png) from the commands they list.
set -euo pipefail
cd "$(dirname "$0")/.."
out=target/docs-figures
bin=target/release/deadzone
cargo build --release -q -p deadzone-cli
"$bin" paper --scenario main --out "$out" > /dev/null
cp "$out/main/flex.png" docs/flex.png
cp "$out/main/flexdamp_zoom.png" docs/flexdamp_zoom.png
"$bin" compare examples/compare.toml --out "$out" > /dev/null
cp "$out/compare/compare/flex_error.png" docs/compare_flex_error.png
cp "$out/compare/compare/flex_error_abs_log.png" docs/compare_flex_error_abs_log.png
"$bin" sweep examples/sweep_widths.toml --out "$out" > /dev/null
cp "$out/sweep_widths/sweep/sweep_rms_last20_flex_dzcomp.png" docs/sweep_widths.png
"$bin" montecarlo examples/montecarlo.toml --runs 1000 --seed 1 --out "$out" > /dev/null
cp "$out/montecarlo/montecarlo/hist_dhat_error_flex.png" docs/montecarlo_dhat_error_flex.png
"$bin" montecarlo examples/model_error.toml --out "$out" > /dev/null
cp "$out/model_error/montecarlo/bands_flex_dzcomp.png" docs/model_error_bands_flex_dzcomp.png
"$bin" sweep examples/sweep_model_error.toml --out "$out" > /dev/null
cp "$out/sweep_model_error/sweep/profile_flexdamp_dzcomp.png" docs/sweep_model_error_flexdamp.png
cp "$out/sweep_model_error/sweep/sweep_rms_last20_flex_log.png" docs/modes_flex.png
"$bin" run examples/two_tank.toml --out "$out" > /dev/null
cp "$out/two_tank/two_tank.png" docs/two_tank.png
"$bin" sweep examples/sweep_resolution.toml --out "$out" > /dev/null
cp "$out/sweep_resolution/sweep/sweep_rms_last20_flex_log.png" docs/sweep_resolution_flex.png
"$bin" run examples/two_link_arm.toml --out "$out" > /dev/null
cp "$out/two_link_arm/two_link_arm_dzcomp.png" docs/two_link_arm_dzcomp.png
echo "updated docs/*.png"
