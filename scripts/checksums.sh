#!/usr/bin/env bash
# Behaviour pin: runs every command the product ships (the paper, every example under `run`,
# `compare`, `sweep` and a small `montecarlo`) and writes the SHA-256 of every output file.
#
#   scripts/checksums.sh            # compare with scripts/checksums.txt; exit 1 on a difference
#   scripts/checksums.sh --record   # write scripts/checksums.txt anew (after an intended change)
#
# The lock file of a study folder is left out (its content is a process id);
# `scripts/checksums.txt` lists every other file. A refactor must keep this list unchanged; an
# intended change of an output records the list again and says why in the commit.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${DEADZONE_BIN:-target/release/deadzone}
out=${CHECKSUM_OUT:-target/checksums}
list=scripts/checksums.txt
if [[ -z ${DEADZONE_BIN:-} ]]; then cargo build --release -q -p deadzone-cli; fi
rm -rf "$out"
mkdir -p "$out"
# Run inside $out with relative names, so that what the commands print does not depend on
# where the repository is checked out.
root=$PWD
[[ $bin == /* ]] || bin=$root/$bin
list=$root/$list
cd "$out"
ln -s "$root/examples" examples

# Every command runs to completion even if a run in it stops (exit 4 is a result too).
step() { "$bin" "$@" > "stdout_$(echo "$*" | tr -c 'A-Za-z0-9_.-' '_').txt" 2>&1 || echo "exit $? : $*" >> exit_codes.txt; }

step paper --scenario all --out paper
for f in examples/*.toml; do
  case $(basename "$f") in
    paper.toml) continue ;;  # the 1800 s reference: the same runs as `paper --scenario paper`
    # Study files of model error (issue 11), run by the acceptance, not pinned here.
    *model_error*.toml) continue ;;
    # Plants of several inputs: `analyze` only until their controller is built (docs/mimo.md).
    two_link_arm.toml|three_tank.toml|gantry.toml) continue ;;
  esac
  step run "$f" --out run
done
step compare examples/compare.toml --out compare
step sweep examples/sweep_widths.toml --out sweep
step montecarlo examples/montecarlo.toml --runs 24 --seed 5 --out montecarlo

find . -type f ! -name '.lock' ! -name SHA256SUMS ! -name checksums.diff -print0 | sort -z \
  | xargs -0 sha256sum > SHA256SUMS

if [[ ${1:-} == --record ]]; then
  cp SHA256SUMS "$list"
  echo "recorded $(wc -l < "$list") checksums in scripts/checksums.txt"
else
  if diff "$list" SHA256SUMS > checksums.diff; then
    echo "checksums: all $(wc -l < "$list") output files identical to scripts/checksums.txt"
  else
    echo "checksums: files differ from scripts/checksums.txt (see '$out/checksums.diff'):"
    cat checksums.diff
    exit 1
  fi
fi
