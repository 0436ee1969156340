"""deadzone.compare, deadzone.sweep, deadzone.montecarlo: the CLI's studies, returning tables.

Each runs in memory by default; with ``out`` it writes the study folder the CLI writes
(``<out>/<name>/compare``, ``…/sweep``, ``…/montecarlo``: CSV, Markdown, figures, and for
sweeps and Monte Carlo the run records that ``resume`` continues from).
"""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Tuple, Union

from . import Run, Runs, ScenarioLike, _native, _resolve, _run_from
from ._table import Table

PathLike = Union[str, "os.PathLike[str]"]
ShardLike = Union[str, Tuple[int, int]]


class Comparison(Table):
    """The rows of ``compare.csv`` (``case``, ``condition``, every metric, ``status``,
    ``failure``), one a run, and :attr:`runs`, the runs themselves (named
    ``"<case>: <condition>"``) with their signals. ``condition`` is the compared condition's
    label (``"no deadzone"``, ``"fixed inverse, true widths"``, ``"adaptive fuzzy, crisp"``,
    …; ``compare.csv`` calls that column ``compensator``), the column the rows of
    :func:`sweep` and :func:`montecarlo` name ``condition`` too."""

    def __init__(self, rows: List[Dict[str, Any]], runs: Runs, dir: Optional[str], files: List[str]):
        super().__init__(rows)
        self.runs = runs
        self.dir = dir
        self.files = files


class Study(Table):
    """The records of a sweep or Monte Carlo study, one row a run: the columns of
    ``summary.csv`` (``index``, the study's fields, ``case``, ``condition``, ``d_plus``,
    ``d_minus``, ``status``, every metric, NaN where a run computed none, ``failure``).

    For a complete Monte Carlo study (not a shard) :attr:`stats` has the rows of
    ``stats.csv`` (``case``, ``condition``, ``metric``, ``n``, ``mean``, ``median``, ``p5``,
    ``p95`` over the runs that completed) and :attr:`convergence` per case and condition
    ``runs``, ``failed`` and ``converged`` (the share of runs whose final ``d̂`` is within
    ``montecarlo.converged_within`` of the true widths; ``None`` without compensator).
    With ``out``: :attr:`dir`, :attr:`files` written, and :attr:`summary` (``summary.md``)."""

    def __init__(
        self,
        rows: List[Dict[str, Any]],
        stats: List[Dict[str, Any]],
        convergence: List[Dict[str, Any]],
        dir: Optional["os.PathLike[str]"],
        files: List["os.PathLike[str]"],
        summary: Optional[str],
    ):
        super().__init__(rows)
        self.stats = Table(stats)
        self.convergence = Table(convergence)
        self.dir: Optional[str] = None if dir is None else os.fspath(dir)
        self.files: List[str] = [os.fspath(f) for f in files]
        self.summary: Optional[str] = summary

    @property
    def failed(self) -> int:
        """How many runs failed (diverged, stopped early, or could not be set up)."""
        return sum(1 for r in self if r["status"] != "ok")


def _out(out: Optional[PathLike]) -> Optional[str]:
    return None if out is None else os.fspath(out)


def compare(scenario: ScenarioLike, *, out: Optional[PathLike] = None) -> Comparison:
    """``deadzone compare``: on every case of ``scenario``, no deadzone, the uncompensated
    deadzone, the fixed inverse with the true and with the nominal widths, and the adaptive
    compensator with crisp and tanh memberships. With ``out``, ``compare.md``, ``compare.csv``
    and the overlay figures are written to ``<out>/<name>/compare``.

    A plant the method does not apply to, and bad input, raise ``ValueError``; a folder that
    cannot be written raises ``OSError`` (its subclass for the cause, such as
    ``NotADirectoryError``); Ctrl-C raises ``KeyboardInterrupt``."""
    text, is_json = _resolve(scenario)
    rows, runs, dir, files = _native.compare_scenario(text, json=is_json, out=_out(out))
    named: List[Run] = []
    for (label, report, signals), row in zip(runs, rows):
        named.append(_run_from(report, signals, name=f"{row['case']}: {label}"))
    return Comparison(
        rows, Runs(named), None if dir is None else os.fspath(dir), [os.fspath(f) for f in files]
    )


def _shard(shard: Optional[ShardLike]) -> Optional[str]:
    if shard is None or isinstance(shard, str):
        return shard
    index, count = shard
    return f"{index}/{count}"


def _start(resume: bool, overwrite: bool) -> str:
    if resume and overwrite:
        raise ValueError("resume, overwrite: give one of them (resume continues, overwrite deletes)")
    return "resume" if resume else "overwrite" if overwrite else "fresh"


def sweep(
    scenario: ScenarioLike,
    *,
    out: Optional[PathLike] = None,
    shard: Optional[ShardLike] = None,
    resume: bool = False,
    overwrite: bool = False,
    metric: str = "rms_last20",
) -> Study:
    """``deadzone sweep``: the grid of the scenario's ``[[sweep]]`` axes, every case and
    condition at every point. ``shard`` (``"i/N"`` or ``(i, N)``) runs the runs ``k ≡ i
    (mod N)``; ``"auto"`` (or ``"auto/N"``) is the shard of the batch system's job array task,
    as ``--shard auto``. With ``out`` the study folder ``<out>/<name>/sweep`` is written as the
    CLI writes it (records as they finish, a line each in ``runs/records.jsonl``;
    ``summary.csv`` and the figure of ``metric`` when the study is complete); ``resume``
    continues from its records, ``overwrite`` deletes them.

    Bad input raises ``ValueError`` naming the field. A folder that cannot be written, or
    that another process is writing to, holds another study's records (unless
    ``overwrite``) or records that do not parse, raises ``OSError``. Ctrl-C raises
    ``KeyboardInterrupt`` (with ``out``, the records written so far stay, and
    ``resume=True`` continues)."""
    text, is_json = _resolve(scenario)
    return Study(
        *_native.study_scenario(
            "sweep",
            text,
            json=is_json,
            out=_out(out),
            shard=_shard(shard),
            start=_start(resume, overwrite),
            metric=metric,
        )
    )


def montecarlo(
    scenario: ScenarioLike,
    *,
    runs: Optional[int] = None,
    seed: Optional[int] = None,
    shard: Optional[ShardLike] = None,
    out: Optional[PathLike] = None,
    resume: bool = False,
    overwrite: bool = False,
) -> Study:
    """``deadzone montecarlo``: ``runs`` draws (default: the file's ``montecarlo.runs``) of
    the fields of ``[[montecarlo.vary]]``, draw ``k`` from a ChaCha8 generator seeded with
    ``seed`` (default: the file's) on stream ``k``; the controller keeps its nominal design.
    ``shard``, ``out``, ``resume`` and ``overwrite`` as in :func:`sweep`; with ``out`` a
    complete study also writes ``summary.md``, ``stats.csv``, histograms and the worst
    runs under ``worst/``. The same draws give the same table in memory and in the folder.
    Errors as in :func:`sweep`.
    """
    text, is_json = _resolve(scenario)
    return Study(
        *_native.study_scenario(
            "montecarlo",
            text,
            json=is_json,
            out=_out(out),
            runs=runs,
            seed=seed,
            shard=_shard(shard),
            start=_start(resume, overwrite),
        )
    )
