#!/usr/bin/env bash
# Makes qemu-system-arm (Debian's 7.2, Cortex-M4F boards netduinoplus2 and mps2-an386) and
# arm-none-eabi-gcc available, and prints the lines to put them on PATH:
#   eval "$(embedded/ci/install-tools.sh)"
#
# qemu-system-arm: a plain `apt-get install` would remove a newer qemu-utils on this machine,
# so the .deb of qemu-system-arm and of every shared library it lacks is downloaded
# (`apt-get download`) and unpacked (`dpkg -x`) into a local folder, never installed.
# arm-none-eabi-gcc (gcc-arm-none-eabi, no newlib needed: the C firmware is freestanding)
# installs without removing anything, so it is installed when missing.
#
# Exits non-zero, saying why on stderr, when either cannot be had: CI then FAILS.
set -euo pipefail
cache="${DEADZONE_TOOLS_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/deadzone-tools}"
root="$cache/qemu"
qemu="$root/usr/bin/qemu-system-arm"
libpath="$root/usr/lib/x86_64-linux-gnu:$root/lib/x86_64-linux-gnu"
log() { echo "install-tools: $*" >&2; }
updated=0
apt_update() {
  if [ "$updated" = 0 ]; then
    apt-get update -qq >&2 || log "apt-get update failed (going on with the lists there are)"
    updated=1
  fi
}

runs() { LD_LIBRARY_PATH="$libpath${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" "$qemu" --version >/dev/null 2>&1; }

if command -v qemu-system-arm >/dev/null 2>&1; then
  qemu="$(command -v qemu-system-arm)"
  libpath=""
elif ! { [ -x "$qemu" ] && runs; }; then
  apt_update
  mkdir -p "$cache/debs" "$root"
  (cd "$cache/debs" && apt-get download -qq qemu-system-arm >&2)
  for deb in "$cache"/debs/qemu-system-arm_*.deb; do dpkg -x "$deb" "$root"; done
  # Its dependencies that this machine lacks, and theirs (only through packages that are
  # not installed here), downloaded and unpacked beside it.
  direct() { apt-cache depends "$1" | awk '/^  (PreDepends|Depends):/ {print $2}' | tr -d '<>'; }
  queue=$(direct qemu-system-arm)
  seen=" "
  while [ -n "$queue" ]; do
    set -- $queue
    dep=$1
    shift
    queue="$*"
    case "$seen" in *" $dep "*) continue ;; esac
    seen="$seen$dep "
    case "$dep" in qemu-system-common|qemu-system-data) continue ;; esac
    dpkg -s "$dep" >/dev/null 2>&1 && continue
    (cd "$cache/debs" && apt-get download -qq "$dep" >&2) || { log "could not download $dep"; continue; }
    queue="$queue $(direct "$dep")"
  done
  for deb in "$cache"/debs/*.deb; do dpkg -x "$deb" "$root"; done
  if ! runs; then
    log "FAILED: qemu-system-arm unpacked into $root does not run:"
    LD_LIBRARY_PATH="$libpath" ldd "$qemu" | grep "not found" >&2 || true
    exit 1
  fi
fi

if ! command -v arm-none-eabi-gcc >/dev/null 2>&1; then
  apt_update
  if ! DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      gcc-arm-none-eabi >&2; then
    log "FAILED: gcc-arm-none-eabi could not be installed"
    exit 1
  fi
fi

echo "export DEADZONE_QEMU='$qemu'"
if [ -n "$libpath" ]; then
  echo "export DEADZONE_QEMU_LD_LIBRARY_PATH='$libpath'"
fi
