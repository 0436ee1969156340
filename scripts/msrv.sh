#!/usr/bin/env bash
# The minimum supported Rust version the dependencies really need, from the lock file:
# the largest `rust-version` over the resolved dependency graph of the workspace
# (`cargo metadata`), once over the libraries' and the binary's normal and build
# dependencies (what a user of the crates builds) and once over everything (dev-dependencies
# too: what `cargo test` builds). Fails if the workspace declares a `rust-version` below the
# first; prints both with the packages that set them.
#
#   scripts/msrv.sh            # check
#   scripts/msrv.sh --quiet    # only the verdict line
#
# Where a toolchain of that version can be installed (`rustup toolchain install 1.89`), CI
# also builds with it; this script is the check that needs no second toolchain.
set -euo pipefail
cd "$(dirname "$0")/.."
quiet=${1:-}
meta=$(mktemp)
trap 'rm -f "$meta"' EXIT
cargo metadata --format-version 1 --locked >"$meta"
python3 - "$meta" "$quiet" <<'PY'
import json, sys

meta = json.load(open(sys.argv[1]))
quiet = sys.argv[2] == "--quiet"
packages = {p["id"]: p for p in meta["packages"]}
nodes = {n["id"]: n for n in meta["resolve"]["nodes"]}
members = meta["workspace_members"]


def version(text):
    """`1.89` and `1.89.0` alike, as (1, 89, 0); no rust-version is (0, 0, 0)."""
    parts = [int(x) for x in text.split(".")] if text else []
    return tuple((parts + [0, 0, 0])[:3])


def closure(roots, with_dev):
    """Package ids reachable from `roots` (dev edges from workspace members only)."""
    seen, stack = set(), [(m, True) for m in roots]
    while stack:
        pid, is_member = stack.pop()
        if pid in seen:
            continue
        seen.add(pid)
        for dep in nodes[pid]["deps"]:
            kinds = {k["kind"] for k in dep["dep_kinds"]}
            # A dependency's own dev-dependencies are never built by us.
            if kinds - {"dev"} or (with_dev and is_member):
                stack.append((dep["pkg"], dep["pkg"] in members))
    return seen


def needed(ids):
    best, who = (0, 0, 0), []
    for pid in ids:
        p = packages[pid]
        if pid in members:
            continue
        v = version(p.get("rust_version"))
        if v > best:
            best, who = v, [f'{p["name"]} {p["version"]}']
        elif v == best and v > (0, 0, 0):
            who.append(f'{p["name"]} {p["version"]}')
    return ".".join(map(str, best)), sorted(who)


def show(v):
    return ".".join(map(str, v))


lib, lib_who = needed(closure(members, with_dev=False))
full, full_who = needed(closure(members, with_dev=True))
low = []
for m in members:
    name, declared = packages[m]["name"], packages[m].get("rust_version")
    own, own_who = needed(closure([m], with_dev=False))
    if not quiet:
        print(f"{name}: declares {declared}, its dependencies need {own} ({', '.join(own_who)})")
    if version(declared) < version(own):
        low.append(f"{name} declares {declared} but needs {own}")
if not quiet:
    print(f"the workspace's crates need {lib} ({', '.join(lib_who)})")
    print(f"their tests and benches need {full} ({', '.join(full_who)})")
if low:
    print("MSRV too low: " + "; ".join(low))
    sys.exit(1)
print(f"MSRV ok: every crate declares at least what its dependencies need (at most {lib})")
PY
