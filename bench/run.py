#!/usr/bin/env python3
"""Side-by-side benchmark: deadzone (Rust) against Python peers on docs/scenario.md's `main`
scenario, condition dzcomp, cases flex and flexdamp.

    python3 bench/run.py            # default horizons: (c), (d), (e) over 18 s (see --help)
    python3 bench/run.py --full     # plain-Python RK4 peer on the full 72 s + acceptance check

Implementations:
  (a) deadzone, hand-coded T(x)/alpha/beta   (cargo example bench_main, best of --repeats)
  (b) deadzone, engine (automatic Lie derivatives)
  (a0) the bare loop of (a)'s map, (a1) (a) as a study's run, (a2) the bare loop of (a1)
       (timed by bench_main alongside (a); see crates/deadzone/examples/common/bare_loop.rs)
  (c) plain Python: floats + math, classical RK4, h = Ts
  (d) scipy.integrate.solve_ivp RK45 (rtol 1e-8, atol 1e-10) over each hold interval
  (e) python-control nlsys + input_output_response (RK45, same tolerances) per hold interval

The first run creates target/bench-venv and installs numpy, scipy and control into it from
PyPI, then re-executes itself inside that venv. Nothing is installed globally.
"""

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
VENV = ROOT / "target" / "bench-venv"
OUT = ROOT / "target" / "bench"
PACKAGES = ["numpy", "scipy", "control"]
CASES = ["flex", "flexdamp"]
# timed by bench_main beside (a), alternating with it (no trajectory to compare: each is
# checked bit for bit against (a) by crates/deadzone/tests/bare_loop.rs, and here by its RMS
# and final estimates, printed with every digit)
RUST_FLOORS = [
    ("bare", "(a0) bare loop of (a)'s map: no recording, metrics or guards"),
    ("metrics", "(a1) (a) as a study's run: metrics and error profile, reference model from a shared tape"),
    ("bare_taped", "(a2) bare loop of (a1), the same tape"),
]
# docs/scenario.md acceptance table (main, dzcomp): RMS e, final dhat_plus, final dhat_minus
ACCEPT = {
    "flex": ("1.161e-03", "0.1982", "0.1989"),
    "flexdamp": ("4.106e-05", "0.1985", "0.1988"),
}


# ---- venv bootstrap --------------------------------------------------------------------------
def venv_python():
    return VENV / ("Scripts/python.exe" if os.name == "nt" else "bin/python")


def ensure_venv():
    """Creates target/bench-venv if needed, installs the packages, re-executes inside it."""
    if Path(sys.prefix).resolve() == VENV.resolve():
        return
    py = venv_python()
    if not py.exists():
        print(f"[bench] creating virtual environment {VENV}", flush=True)
        subprocess.run([sys.executable, "-m", "venv", str(VENV)], check=True)
    probe = subprocess.run([str(py), "-c", "import numpy, scipy, control"], capture_output=True)
    if probe.returncode != 0:
        print(f"[bench] installing {' '.join(PACKAGES)} into {VENV} (from PyPI)", flush=True)
        subprocess.run([str(py), "-m", "pip", "install", "--quiet", *PACKAGES], check=True)
    os.execv(str(py), [str(py), str(Path(__file__).resolve()), *sys.argv[1:]])


# ---- Rust ------------------------------------------------------------------------------------
def run_rust(repeats):
    rust_out = OUT / "rust"
    cmd = ["cargo", "run", "--release", "-q", "-p", "deadzone", "--example", "bench_main",
           "--", "--repeats", str(repeats), "--out", str(rust_out)]
    print(f"[bench] {' '.join(cmd)}", flush=True)
    proc = subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.PIPE, text=True)
    rows = {}
    for line in proc.stdout.splitlines():
        line = line.strip()
        if line.startswith("{"):
            r = json.loads(line)
            rows[(r["case"], r["linearization"])] = r
    traj = {}
    for case, lin in rows:
        if lin not in ("hand", "engine"):
            continue  # the floors write no trajectory
        lines = (rust_out / f"{case}_{lin}.csv").read_text().split()[1:]
        traj[(case, lin)] = [float(l.split(",")[1]) for l in lines]  # every 10th instant
    return rows, traj


def max_diff(x1_every_instant, rust_every10):
    """max |x1 - x1_rust| over the control instants both have (k = 0, 10, 20, ...)."""
    n = min(len(rust_every10), (len(x1_every_instant) - 1) // 10 + 1)
    return max(abs(x1_every_instant[10 * i] - rust_every10[i]) for i in range(n))


def max_diff_rust(a, b):
    """max |a - b| of two Rust trajectories sampled alike."""
    return max(abs(u - v) for u, v in zip(a, b))


# ---- Python peers ----------------------------------------------------------------------------
def run_peer(label, case, horizon, make_integrator, repeats):
    """Best wall time of `repeats` runs (a fresh integrator each run)."""
    import scenario_main as sm

    print(f"[bench] {label} {case}: {horizon:g} s x {repeats} ...", flush=True)
    wall = float("inf")
    for _ in range(repeats):
        integrate = make_integrator()
        t0 = time.perf_counter()
        res = sm.simulate(case, horizon, integrate)
        wall = min(wall, time.perf_counter() - t0)
    res["wall"] = wall
    res["horizon"] = horizon
    return res


def fmt_e(v):
    return v if isinstance(v, str) else f"{v:.2e}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=20, help="Rust repeats, best time kept (20)")
    ap.add_argument("--python-horizon", type=float, default=18.0,
                    help="horizon [s] of peer (c), plain-Python RK4 (18 = one period)")
    ap.add_argument("--ivp-horizon", type=float, default=18.0,
                    help="horizon [s] of peers (d) solve_ivp and (e) python-control (18; "
                         "e.g. 1.8 for a quick run)")
    ap.add_argument("--python-repeats", type=int, default=3,
                    help="runs of each Python peer, best time kept (3)")
    ap.add_argument("--full", action="store_true",
                    help="run peer (c) on the full 72 s and check docs/scenario.md's acceptance numbers")
    args = ap.parse_args()
    if args.repeats < 1 or args.python_repeats < 1:
        ap.error("--repeats and --python-repeats must be at least 1")
    if args.full:
        args.python_horizon = 72.0
    for name in ("python_horizon", "ivp_horizon"):
        h = getattr(args, name)
        if not (0 < h <= 72.0) or abs(h * 1000 - round(h * 1000)) > 1e-9:
            ap.error(f"--{name.replace('_', '-')} must be a multiple of Ts = 1 ms in (0, 72]")

    ensure_venv()
    sys.path.insert(0, str(BENCH))
    import control
    import numpy
    import scipy

    import peers_scipy
    import scenario_main as sm

    OUT.mkdir(parents=True, exist_ok=True)
    rust, traj = run_rust(args.repeats)

    peers = [
        ("(c) plain Python RK4", args.python_horizon, lambda: sm.rk4_integrate),
        ("(d) scipy solve_ivp RK45", args.ivp_horizon, peers_scipy.solve_ivp_integrator),
        ("(e) python-control nlsys", args.ivp_horizon, peers_scipy.control_integrator),
    ]
    rows = []
    checks = []
    mismatches = []
    for case in CASES:
        ref = traj[(case, "engine")]
        b_rate = rust[(case, "engine")]["steps_per_s"]
        for lin, label in (("hand", "(a) deadzone, hand-coded"), ("engine", "(b) deadzone, engine")):
            r = rust[(case, lin)]
            rows.append((case, label, r["horizon"], r["steps"], r["wall_s"], r["steps_per_s"],
                         b_rate / r["steps_per_s"], max_diff_rust(traj[(case, lin)], ref)))
        a = rust[(case, "hand")]
        for lin, label in RUST_FLOORS:
            r = rust[(case, lin)]
            keys = ("rms", "final_dhat_plus", "final_dhat_minus")
            same = all(r[k] == a[k] for k in keys)  # the same printed digits: the same bits
            if not same:
                mismatches.append(f"{case} {lin}: {[r[k] for k in keys]} vs (a) {[a[k] for k in keys]}")
            rows.append((case, label, r["horizon"], r["steps"], r["wall_s"], r["steps_per_s"],
                         b_rate / r["steps_per_s"], "same bits as (a)" if same else "MISMATCH"))
        for label, horizon, make in peers:
            res = run_peer(label, case, horizon, make, args.python_repeats)
            rate = res["instants"] / res["wall"]
            rows.append((case, label, horizon, res["instants"], res["wall"], rate,
                         b_rate / rate, max_diff(res["x1"], ref)))
            if label.startswith("(c)"):
                checks.append((case, res))

    versions = (f"Python {sys.version.split()[0]}, numpy {numpy.__version__}, "
                f"scipy {scipy.__version__}, control {control.__version__}")
    head = ["case", "implementation", "horizon [s]", "control steps", "wall [s]", "steps/s",
            "cost/step vs (b)", "max abs dx1 vs (b)"]
    body = []
    for case, label, hz, n, wall, rate, ratio, dx in rows:
        body.append([case, label, f"{hz:g}", str(n), f"{wall:.4g}", f"{rate:.3g}",
                     f"{ratio:.3g}x", fmt_e(dx)])
    widths = [max(len(h), *(len(r[i]) for r in body)) for i, h in enumerate(head)]

    def line(cells):
        return "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths)) + " |"

    table = [line(head), "|" + "|".join("-" * (w + 2) for w in widths) + "|"]
    table += [line(r) for r in body]

    notes = [
        f"Scenario `main`, condition `dzcomp`, Ts = 1 ms. Rust: best of {args.repeats} runs of "
        "`deadzone::run::execute` over 72 s (72 001 control instants, including recording and "
        f"metrics). Python peers: best of {args.python_repeats} runs over the horizon shown "
        f"((c) {args.python_horizon:g} s, (d)/(e) {args.ivp_horizon:g} s); per-step rates are "
        "comparable across horizons.",
        "`cost/step vs (b)` = (time per control step) / (time per control step of (b), same case).",
        "(a0)-(a2) are timed alternating with (a), best of the same repeats: (a0) is the floor of "
        "(a) (the same functions and bits without the simulator's harness), (a2) the floor of "
        "(a1), which is what each run of a study costs.",
        "`max abs dx1 vs (b)` = max |x1 - x1_(b)| over the common time span, at every 10th control "
        "instant. (c) integrates exactly docs/scenario.md's discrete map (RK4, h = Ts) and should agree "
        "to rounding; (d)/(e) integrate the continuous hold intervals adaptively, so their "
        "difference is RK4's own discretization error at h = 1 ms plus the solver tolerance.",
        versions + f"; {os.cpu_count()} CPUs (machine shared, absolute times noisy).",
    ]
    accept = []
    for case, res in checks:
        rms, dp, dm = res["rms"], res["final_dhat"][0], res["final_dhat"][1]
        want = ACCEPT[case]
        got = (f"{rms:.3e}", f"{dp:.4f}", f"{dm:.4f}")
        if res["horizon"] == 72.0:
            ok = got == want
            verdict = "MATCH" if ok else "MISMATCH"
        else:
            verdict = f"(not checked: horizon {res['horizon']:g} s, acceptance needs 72 s, use --full)"
        accept.append(f"- (c) {case}/dzcomp over {res['horizon']:g} s: RMS e {got[0]}, final "
                      f"dhat_plus {got[1]}, dhat_minus {got[2]}; docs/scenario.md: {want[0]}, {want[1]}, "
                      f"{want[2]} -> {verdict}")

    text = "\n".join(["# deadzone vs Python peers (main, dzcomp)", "", *table, "",
                      *("- " + n for n in notes), "", "Acceptance check of peer (c):", *accept, ""])
    print()
    print(text)
    (OUT / "results.md").write_text(text)
    print(f"[bench] wrote {OUT / 'results.md'}")
    for m in mismatches:
        print(f"[bench] a floor differs from (a): {m}")
    if any("MISMATCH" in a for a in accept) or mismatches:
        sys.exit(1)


if __name__ == "__main__":
    main()
