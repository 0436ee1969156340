#!/usr/bin/env python3
"""Speed of the Python binding, side by side with the library in-process (a script, not a
timed test). Run it in an environment where the package is installed in release (the
README's `pip install ./python`), from the repository's root:

    python python/bench/bench.py [--repeats 20] [--steps 200000] [--cargo]

1. `deadzone.run` of one run of `main` (`flex_dzcomp`, and `flexdamp_dzcomp`: 72 s, 72 001
   control instants) against the library's in-process time for the same run: the library's
   `deadzone::run::execute_all` (what the CLI's `deadzone run` runs, without its file
   output) timed inside the same native module (`_native.bench_execute`, the same build);
   with `--cargo` also `cargo run --release -p deadzone --example bench_main` (the
   library's own example, a separate build). Best of `--repeats` each. `deadzone.run`
   includes what the binding adds: parsing the scenario, the applicability check the CLI
   also makes, the report as JSON and the arrays handed to numpy.
2. `Controller.step` from a Python loop (ρ = 4, adaptive, crisp: the controller of
   `flex_dzcomp`) against a pure-Python implementation of the same step (floats and lists,
   the equations of docs/scenario.md: (31), (27), (21), (34)), per call, best of 5 loops.

Prints a table; quote it with the load (`uptime`) it was measured under.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import deadzone

ROOT = Path(__file__).resolve().parents[2]


def best(f, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def python_run_times(repeats):
    """(deadzone.run, the library's execute_all in the same module), best of `repeats`."""
    out = {}
    for case in ("flex", "flexdamp"):
        scenario = {"case": case, "condition": "dzcomp"}
        deadzone.run(scenario)  # warm up
        t_run = best(lambda: deadzone.run(scenario), repeats)
        t_lib = deadzone._native.bench_execute(json.dumps(scenario), json=True, repeats=repeats)
        out[case] = (t_run, t_lib)
    return out


def cli_run_times(repeats):
    """The library's in-process time of the same runs (bench_main, release)."""
    env = dict(os.environ)
    cmd = ["cargo", "run", "-q", "--release", "-p", "deadzone", "--example", "bench_main",
           "--", "--repeats", str(repeats)]
    res = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, check=True)
    out = {}
    for line in res.stdout.splitlines():
        line = line.strip()
        if not line.startswith("{"):
            continue
        rec = json.loads(line)
        if rec.get("linearization") == "hand":
            out[rec["case"]] = rec["wall_s"]
    return out


class PyController:
    """The core controller's step in plain Python (crisp membership, adaptive widths with
    e-modification, ERRATA E6): what a user would write without the binding."""

    def __init__(self, f, pb, gamma, k_e):
        self.f, self.pb, self.gamma, self.k_e = list(f), list(pb), gamma, k_e
        self.dhat = [0.0, 0.0]

    def step(self, xi, zm, alpha, beta, r_d, ts):
        f, pb = self.f, self.pb
        r = r_d - sum(fi * x for fi, x in zip(f, xi))            # (31)
        w = (r - beta) / alpha                                    # (27)
        x_plus = 1.0 if w >= 0.0 else 0.0                         # crisp X(w)
        x_minus = 1.0 - x_plus
        dp, dm = self.dhat
        v = w + dp * x_plus - dm * x_minus                        # (21)
        zt = [a - b for a, b in zip(xi, zm)]
        sigma = sum(z * p for z, p in zip(zt, pb))
        norm = math.sqrt(sum(z * z for z in zt))
        g, k = self.gamma, self.k_e
        self.dhat = [                                             # (34), E6
            dp + ts * (-alpha * g[0] * x_plus * sigma - g[0] * k * norm * dp),
            dm + ts * (alpha * g[1] * x_minus * sigma - g[1] * k * norm * dm),
        ]
        return v


def step_times(steps):
    spec = deadzone.run({"case": "flex", "condition": "dzcomp", "horizon": 0.01})[0].spec
    f, pb, g, k_e = spec["F"], spec["Pb"], spec["gamma"], spec["k_e"]
    gamma = (g, g) if isinstance(g, float) else tuple(g)
    assert spec["d_max"] is None  # no projection, as in PyController
    xi, zm = [0.01, 0.02, -0.03, 0.04], [0.0, 0.0, 0.0, 0.0]
    rust = deadzone.Controller(f, pb, gamma=gamma, k_e=k_e)
    py = PyController(f, pb, gamma, k_e)

    def loop_rust():
        step = rust.step
        for _ in range(steps):
            step(xi, zm, 33.3, 0.5, 0.1, 1e-3)

    def loop_py():
        step = py.step
        for _ in range(steps):
            step(xi, zm, 33.3, 0.5, 0.1, 1e-3)

    def loop_empty():
        for _ in range(steps):
            pass

    # The same command from both, on the same inputs (a check that they do the same work).
    a = deadzone.Controller(f, pb, gamma=gamma, k_e=k_e).step(xi, zm, 33.3, 0.5, 0.1, 1e-3).v
    b = PyController(f, pb, gamma, k_e).step(xi, zm, 33.3, 0.5, 0.1, 1e-3)
    assert abs(a - b) <= 1e-12 * max(1.0, abs(a)), (a, b)
    empty = best(loop_empty, 5) / steps
    return best(loop_rust, 5) / steps, best(loop_py, 5) / steps, empty


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--steps", type=int, default=200_000)
    ap.add_argument("--cargo", action="store_true", help="also time cargo's bench_main example")
    args = ap.parse_args()
    print(f"deadzone {deadzone.__version__}, Python {sys.version.split()[0]}, load {os.getloadavg()}")
    py = python_run_times(args.repeats)
    cli = cli_run_times(args.repeats) if args.cargo else {}
    print("\n| run (main, 72 s) | deadzone.run [ms] | library execute_all, in process [ms] | ratio | bench_main [ms] |")
    print("|---|---|---|---|---|")
    for case, (t, lib) in py.items():
        c = cli.get(case)
        cs = f"{1e3 * c:.1f}" if c else "-"
        print(f"| {case}_dzcomp | {1e3 * t:.1f} | {1e3 * lib:.1f} | {t / lib:.2f} | {cs} |")
    rust, pure, empty = step_times(args.steps)
    print("\n| Controller.step (rho = 4), per call | [us] |")
    print("|---|---|")
    print(f"| deadzone.Controller.step from Python | {1e6 * rust:.3f} |")
    print(f"| the same step in pure Python | {1e6 * pure:.3f} |")
    print(f"| the empty Python loop | {1e6 * empty:.3f} |")
    print(f"\nload after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
