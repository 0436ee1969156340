#!/usr/bin/env bash
# The target tests (issues 14 and 29), run by .ci/run from the repository root:
#   1. the recorded sequences of the host simulation (main, flex_dzcomp, 20 000 steps): the
#      controller's measurements (sequence.bin), and the counter registers of two 16-bit
#      encoders of the same arm run through the difference estimator (counts.bin);
#   2. the Rust replay images (embedded/src/bin/replay.rs, replay_counts.rs) in
#      qemu-system-arm -M netduinoplus2 (an STM32F405, Cortex-M4F), their semihosting output
#      judged by the host;
#   3. the C test on the host: c/replay.c, c/replay_counts.c + libdeadzone_ffi.a built with
#      `cc`, judged the same;
#   4. the C firmware images: the same C against libdeadzone_ffi.a for thumbv7em-none-eabihf,
#      linked by arm-none-eabi-gcc, in QEMU, judged the same;
#   5. flash and RAM of the firmware example and of the images; instructions of one step,
#      without an estimator, with the difference estimator and with the Kalman filter
#      (replay_ekf and c/replay_counts.c on version 3: the same run recorded with
#      [estimator] kind = "ekf", counts_ekf.bin).
# Every judgement is bit for bit against the host's f32 path and within the f32 bound
# against the host's f64 simulation; any difference, or a missing tool, fails the script.
set -euo pipefail
cd "$(dirname "$0")/../.."
root="$PWD"
target="${CARGO_TARGET_DIR:-$root/target}"
work="$target/target-tests"
mkdir -p "$work"

if ! tools=$(embedded/ci/install-tools.sh); then
  echo "FAILED: qemu-system-arm or arm-none-eabi-gcc could not be installed (see above);"
  echo "        the target tests did NOT run."
  exit 1
fi
eval "$tools"
qemu() {
  LD_LIBRARY_PATH="${DEADZONE_QEMU_LD_LIBRARY_PATH:-}" timeout 300 "$DEADZONE_QEMU" \
    -M netduinoplus2 -nographic -monitor none -serial none \
    -semihosting-config enable=on,target=native "$@"
}
# The replay example as `cargo test --workspace` built it (features resolved for the whole
# workspace, so after the tests this costs nothing); a `cargo run -p deadzone-ffi` resolves
# other features and compiled the library again, about 7 of CI's minutes.
cargo build -q --workspace --example replay
replay() { "$target/debug/examples/replay" "$@"; }

echo "== target tests: recorded sequences"
replay record "$work/sequence.bin"
replay record-counts "$work/counts.bin"
replay record-counts-ekf "$work/counts_ekf.bin"

echo "== target tests: Rust replay image in qemu-system-arm (netduinoplus2, Cortex-M4F)"
# Its own target folder: the embedded project is not in the workspace.
emb_target="$target/embedded"
(cd embedded && DEADZONE_SEQUENCE="$work/sequence.bin" DEADZONE_COUNTS="$work/counts.bin" \
  DEADZONE_COUNTS_EKF="$work/counts_ekf.bin" CARGO_TARGET_DIR="$emb_target" cargo build -q --release)
elf_dir="$emb_target/thumbv7em-none-eabihf/release"
qemu -icount shift=0 -kernel "$elf_dir/replay" > "$work/rust-target.out"
replay check "Rust on QEMU Cortex-M4F" "$work/rust-target.out"
# One step's instructions: SysTick ticks around each step over the ticks of 1000 nops.
awk '/^CYCLES/ { printf "instructions per Controller::step (f32, rho = 4) on the Cortex-M4F: %.0f (mean of %d steps, -icount shift=0, SysTick calibrated by 1000 nops)\n", $5 / $7 * 1000 / $3, $7 }' "$work/rust-target.out"
qemu -icount shift=0 -kernel "$elf_dir/replay_counts" > "$work/rust-counts.out"
replay check-counts "Rust on QEMU Cortex-M4F, from encoder counts" "$work/rust-counts.out"
awk '/^CYCLES/ { per = $3; step = $5; n = $7 } /^ESTIMATE/ { est = $3 }
     END { printf "instructions per period from encoder counts (f32, rho = 4) on the Cortex-M4F: %.0f = estimate (counts, difference estimator, xi, alpha, beta with sinf/cosf) %.0f + Controller::step %.0f (mean of %d steps)\n", (est + step) / n * 1000 / per, est / n * 1000 / per, step / n * 1000 / per, n }' \
  "$work/rust-counts.out"
qemu -icount shift=0 -kernel "$elf_dir/replay_ekf" > "$work/rust-ekf.out"
replay check-counts-ekf "Rust on QEMU Cortex-M4F, from encoder counts, Kalman filter" \
  "$work/rust-ekf.out"
awk '/^CYCLES/ { per = $3; step = $5; n = $7 } /^ESTIMATE/ { est = $3 }
     END { printf "instructions per period from encoder counts with the Kalman filter (f32, rho = 4) on the Cortex-M4F: %.0f = estimate (counts, EKF predict and update, xi, alpha, beta) %.0f + Controller::step %.0f (mean of %d steps)\n", (est + step) / n * 1000 / per, est / n * 1000 / per, step / n * 1000 / per, n }' \
  "$work/rust-ekf.out"

echo "== target tests: C test on the host (cc + libdeadzone_ffi.a)"
cargo build -q -p deadzone-ffi --release
ffi=crates/deadzone-ffi
# -ffp-contract=off: no fused multiply-add in the arm's forms (Rust never fuses).
cc -std=c99 -O2 -ffp-contract=off -Wall -Wextra -Werror -I "$ffi/include" "$ffi/c/host.c" \
  "$ffi/c/replay.c" "$ffi/c/replay_counts.c" "$target/release/libdeadzone_ffi.a" \
  -lm -lpthread -ldl -o "$work/replay-c"
"$work/replay-c" "$work/sequence.bin" > "$work/c-host.out"
replay check "C on the host" "$work/c-host.out"
"$work/replay-c" "$work/counts.bin" > "$work/c-host-counts.out"
replay check-counts "C on the host, from encoder counts" "$work/c-host-counts.out"
"$work/replay-c" "$work/counts_ekf.bin" > "$work/c-host-ekf.out"
replay check-counts-ekf "C on the host, from encoder counts, Kalman filter" "$work/c-host-ekf.out"

echo "== target tests: C firmware image (arm-none-eabi-gcc + libdeadzone_ffi.a) in QEMU"
cargo build -q -p deadzone-ffi --release --target thumbv7em-none-eabihf
c_firmware() {
  arm-none-eabi-gcc -std=c99 -O2 -ffp-contract=off -Wall -Wextra -Werror -mcpu=cortex-m4 \
    -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -ffreestanding -nostdlib -ffunction-sections \
    -fdata-sections -Wl,--gc-sections -Wl,-z,noexecstack -T "$ffi/c/firmware/link.ld" \
    -I "$ffi/include" -DSEQUENCE="\"$1\"" \
    "$ffi/c/firmware/startup.c" "$ffi/c/firmware/main.c" "$ffi/c/firmware/sequence.S" \
    "$ffi/c/replay.c" "$ffi/c/replay_counts.c" \
    "$target/thumbv7em-none-eabihf/release/libdeadzone_ffi.a" -lgcc -o "$2"
}
c_firmware "$work/sequence.bin" "$work/c-firmware.elf"
qemu -kernel "$work/c-firmware.elf" > "$work/c-target.out"
replay check "C firmware on QEMU Cortex-M4F" "$work/c-target.out"
c_firmware "$work/counts.bin" "$work/c-firmware-counts.elf"
qemu -kernel "$work/c-firmware-counts.elf" > "$work/c-target-counts.out"
replay check-counts "C firmware on QEMU Cortex-M4F, from encoder counts" "$work/c-target-counts.out"
c_firmware "$work/counts_ekf.bin" "$work/c-firmware-ekf.elf"
qemu -kernel "$work/c-firmware-ekf.elf" > "$work/c-target-ekf.out"
replay check-counts-ekf "C firmware on QEMU Cortex-M4F, from encoder counts, Kalman filter" \
  "$work/c-target-ekf.out"

echo "== target tests: flash and RAM (text+data in flash, data+bss in RAM, stack not counted)"
arm-none-eabi-size "$elf_dir/deadzone-embedded" "$elf_dir/replay" "$elf_dir/replay_counts" \
  "$elf_dir/replay_ekf" "$work/c-firmware.elf" "$work/c-firmware-counts.elf" \
  "$work/c-firmware-ekf.elf" \
  | awk 'NR == 1 { print "   flash     RAM  file (flash = text + data, RAM = data + bss)"; next }
         { printf "%8d %7d  %s\n", $1 + $2, $2 + $3, $6 }'
echo "(replay and c-firmware.elf include the 880 kB recorded sequence in flash,"
echo " replay_counts, replay_ekf, c-firmware-counts.elf and c-firmware-ekf.elf the 480 kB"
echo " recorded counts)"
