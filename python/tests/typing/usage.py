"""A typed use of the public API, checked by `mypy --strict` (tests/test_typing.py): every
name a user reaches has types, and wrong uses are errors."""

from __future__ import annotations

from typing import Any, Dict, List, Optional

import numpy as np

import deadzone
import deadzone.control


def use() -> None:
    runs: deadzone.Runs = deadzone.run({"case": "flex", "horizon": 1.0})
    r: deadzone.Run = runs["flex_dzcomp"]
    y: np.ndarray = r["y"]
    ok: bool = r.ok
    failure: Optional[str] = r.failure
    metrics: Dict[str, Any] = r.metrics
    rows: List[Dict[str, Any]] = runs.metrics

    c = deadzone.Controller([4.0, 4.0], [2.0, 1.0], mode="fixed", dhat0=(0.1, 0.2))
    s: deadzone.Step = c.step([0.0, 0.0], [0.0, 0.0], alpha=2.0, beta=-1.0, r_d=1.0, ts=1e-3)
    v: float = s.v
    rho: int = c.rho
    vel: float = deadzone.Difference(100.0, 1e-3).update(0.5)
    applied: float = deadzone.Drive(v_max=5.0, delay=1).command(v)
    kf = deadzone.Kalman([0.0, 0.0], [[1.0, 0.0], [0.0, 1.0]])
    kf.predict([0.0, 0.0], [[1.0, 1e-3], [0.0, 1.0]], [[0.0, 0.0], [0.0, 1e-6]])
    kf.update([0.1], [[1.0, 0.0]], [1e-4])
    x_hat: List[float] = kf.state
    p_hat: List[List[float]] = kf.covariance

    a: deadzone.Analyses = deadzone.analyze("flex", points=np.zeros((3, 4)))
    first: deadzone.Analysis = a["flex"]
    verdict: str = first.verdict
    applies: bool = first.applies and a.applicable
    xi: np.ndarray = first.xi
    # Indexing the per-point arrays, as a user does.
    alpha0: float = float(first.alpha_at[0])
    xi0: np.ndarray = first.xi[0]
    defined: bool = bool(first.defined[0])
    beta_ok: np.ndarray = first.beta_at[first.defined]
    rho_at_x0: Optional[int] = first.rho

    cmp: deadzone.Comparison = deadzone.compare({"horizon": 1.0})
    table: deadzone.Table = cmp
    arr: np.ndarray = table.to_numpy()
    col: np.ndarray = table["rms"]
    row: Dict[str, Any] = table[0]
    sw: deadzone.Study = deadzone.sweep("sweep.toml", out="results", shard=(0, 2), metric="rms")
    mc: deadzone.Study = deadzone.montecarlo("mc.toml", runs=10, seed=1, resume=True)
    stats: deadzone.Table = mc.stats
    files: List[str] = mc.files
    summary: Optional[str] = mc.summary

    ctl: deadzone.control.ControllerSystem = deadzone.control.controller("main", run="flex_dzcomp")
    ts: float = ctl.dt
    xc0: np.ndarray = ctl.x0
    law_rho: int = ctl.law.rho
    print(y, ok, failure, metrics, rows, v, rho, verdict, applies, xi, arr, col, row, sw, stats, files, summary, ctl)
    print(alpha0, xi0, defined, beta_ok, rho_at_x0, ts, xc0, law_rho)
