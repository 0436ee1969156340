#!/usr/bin/env python3
"""Which compiled units the Python wheel's build does not share with `cargo test --workspace`.

`.ci/run` builds the wheel (`pip install ./python`, cargo with `-p deadzone-py` only) right
after the tests. Cargo unifies features over the packages it is asked to build, so a feature
that a test build's dev-dependency turns on in a shared crate (serde, syn, ...) makes the wheel's
build compile that crate, and everything above it, a second time. deadzone-py's Cargo.toml names
those features itself (its "Feature unification" block); this script shows what is left.

    scripts/feature-unification.py

Expected output: only the Python-specific crates (pyo3*, numpy, ndarray, target-lexicon,
rustc-hash, the extension itself). It reads cargo's unit graph, which stable cargo prints only
with RUSTC_BOOTSTRAP=1 (`-Z unstable-options --unit-graph`); nothing is built.
"""
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PYTHON_ONLY = ("pyo3", "numpy", "ndarray", "target-lexicon", "rustc-hash", "0.1.0")


def units(args):
    """The identity of every unit: package, target, mode, features, and its dependencies'
    identities (a unit whose dependency is built differently is built again itself)."""
    env = dict(os.environ, RUSTC_BOOTSTRAP="1")
    out = subprocess.run(
        ["cargo", *args, "-Z", "unstable-options", "--unit-graph"],
        cwd=ROOT, env=env, check=True, capture_output=True, text=True,
    ).stdout
    graph = json.loads(out)["units"]
    memo = {}

    def identity(i):
        if i not in memo:
            u = graph[i]
            deps = tuple(sorted(identity(d["index"]) for d in u["dependencies"]))
            # The profile's settings (its name, test or dev, is not part of what is built).
            profile = json.dumps({k: v for k, v in u["profile"].items() if k != "name"}, sort_keys=True)
            memo[i] = (u["pkg_id"].split("#")[-1], u["target"]["name"], u["mode"],
                       tuple(sorted(u["features"])), hash((profile, u["platform"], deps)))
        return memo[i]

    return {identity(i) for i in range(len(graph))}


tests = units(["test", "--workspace", "--no-run"])
wheel = units(["build", "-p", "deadzone-py", "--lib"])
extra = sorted(k for k in wheel - tests if not k[0].startswith(PYTHON_ONLY))
for pkg, target, mode, features, _ in extra:
    print(f"{pkg} {target} ({mode}), features {list(features)}: not as in the test build")
print(f"{len(extra)} shared unit(s) built twice")
sys.exit(1 if extra else 0)
