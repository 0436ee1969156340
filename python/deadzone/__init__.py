"""Adaptive fuzzy deadzone compensation of feedback-linearizable plants, from Python.

The library behind the ``deadzone`` command, with numpy arrays in and out:

* :func:`run` runs a scenario (TOML text, a path, or a dict with the TOML file's structure)
  and returns its runs with named signals, metrics, the resolved scenario and a status;
* :func:`analyze` gives the analysis ``deadzone analyze`` prints: relative degree, ``α``,
  ``β``, zero dynamics and the verdict, and ``T(x)``, ``α(x)``, ``β(x)`` at given points;
* :func:`compare`, :func:`sweep` and :func:`montecarlo` run the studies of the CLI and
  return :class:`Table` s (rows as dicts, ``to_numpy()``, ``to_pandas()``), in memory or
  written to the study folder as the CLI writes it;
* :class:`Controller` is the core's discrete controller, stepped one control period at a time
  for a user's own simulation loop or a lab rig; :class:`Difference`, :class:`Kalman` and
  :class:`Drive` are the core's estimators and drive, stepped the same way (the scenario's
  ``sensors``, ``actuator`` and ``estimator`` tables run them inside :func:`run`);
* :mod:`deadzone.control` (optional, needs python-control) wraps the compensated controller
  as a discrete ``NonlinearIOSystem``.

Errors in the input raise :class:`ValueError` with the library's message, which names the
field and the reason; a file or folder that cannot be read or written, or a study folder that
another process is writing to or that holds another study, raises :class:`OSError`. Runs and
studies release the GIL, and Ctrl-C stops them (within a few thousand control steps) with
:class:`KeyboardInterrupt`.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import Any, Dict, Iterator, List, Mapping, Optional, Sequence, Tuple, Union, overload

import numpy as np

from . import _native
from ._native import Controller, Difference, Drive, Kalman, Step

__all__ = [
    "Analyses",
    "Analysis",
    "Comparison",
    "Controller",
    "Difference",
    "Drive",
    "Kalman",
    "Run",
    "Runs",
    "Step",
    "Study",
    "Table",
    "__version__",
    "analyze",
    "compare",
    "montecarlo",
    "run",
    "sweep",
]
__version__: str = _native.__version__

ScenarioLike = Union[str, "os.PathLike[str]", Mapping[str, Any]]


def _plain(value: Any, path: str) -> Any:
    """`value` of the scenario field `path` as JSON takes it: numpy scalars and arrays as
    Python numbers and lists; a number that is not finite is a ValueError naming the field
    (JSON has no NaN, so the error would otherwise name a column of text never written)."""
    if isinstance(value, Mapping):
        return {k: _plain(v, f"{path}.{k}" if path else str(k)) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(v, f"{path}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"{path}: must be finite, got {value}")
    return value


def _scenario_text(scenario: ScenarioLike) -> Tuple[str, bool]:
    """The scenario as (text, is_json): a dict becomes JSON, a path is read, text is kept."""
    if isinstance(scenario, Mapping):
        return json.dumps(_plain(scenario, "")), True
    if isinstance(scenario, os.PathLike):
        with open(scenario, encoding="utf-8") as f:
            return f.read(), False
    if isinstance(scenario, str):
        # TOML text of a scenario has a '=' or a '['; one line without either is a path (a
        # missing one is FileNotFoundError, not a TOML error about text never written), or a
        # word that names nothing.
        if "\n" not in scenario and "=" not in scenario and "[" not in scenario:
            looks_like_a_path = "/" in scenario or os.sep in scenario or "." in scenario
            if os.path.isfile(scenario) or looks_like_a_path:
                with open(scenario, encoding="utf-8") as f:
                    return f.read(), False
            raise ValueError(
                f"scenario: {scenario!r} is not a built-in scenario (main, paper), "
                "a file or TOML text"
            )
        return scenario, False
    raise TypeError(
        f"scenario: expected TOML text, a path or a dict, not {type(scenario).__name__}"
    )


@dataclass(frozen=True)
class Run:
    """One run of a scenario: a case under a condition.

    ``signals`` holds one array per signal, one value a control instant ``t_k = k T_s``:
    ``t`` [s], ``y`` (the output ``h(x)``), ``zm1`` (the reference model's output), ``w``,
    ``v``, ``u`` (the plant input), ``dhat_plus``, ``dhat_minus``.
    ``x`` and ``ztilde`` are 2-D (a row an instant), ``states`` maps each state's name to its
    column. ``run["x1"]`` looks a name up in ``signals``, then among the plant's own names of
    its output and input (``run["angle"]`` is ``y`` for a plant with ``output = "angle"``),
    then in ``states``; ``run.keys()`` lists them all.
    """

    name: str
    case: str
    condition: str
    status: str
    failure: Optional[str]
    metrics: Dict[str, Any]
    spec: Dict[str, Any]
    signals: Dict[str, np.ndarray]
    x: np.ndarray
    ztilde: np.ndarray
    states: Dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True when the run reached its horizon."""
        return self.status == "ok"

    @property
    def error(self) -> np.ndarray:
        """The output's tracking error ``e = y - zm1``."""
        e: np.ndarray = self.signals["y"] - self.signals["zm1"]
        return e

    def _aliases(self) -> Dict[str, str]:
        """The plant's own names of its output and input (``angle``, ``voltage``), for the
        signals ``y`` and ``u``."""
        names = self.spec.get("signals", {})
        out = {}
        for key, signal in (("y", "output"), ("u", "input")):
            name = names.get(signal, {}).get("name")
            if name and name != key and name not in self.signals:
                out[name] = key
        return out

    def keys(self) -> List[str]:
        """Every name ``run[name]`` takes: the signals, the output's and input's own names,
        and the states."""
        return list(self.signals) + list(self._aliases()) + list(self.states)

    def __getitem__(self, name: str) -> np.ndarray:
        if name in self.signals:
            return self.signals[name]
        alias = self._aliases().get(name)
        if alias is not None:
            return self.signals[alias]
        if name in self.states:
            return self.states[name]
        raise KeyError(f"{name!r}: not a signal of this run (names: {', '.join(self.keys())})")

    def __repr__(self) -> str:
        rows = len(self.signals["t"])
        return f"Run({self.name!r}, status={self.status!r}, {rows} samples)"


class Runs(Sequence[Run]):
    """The runs of a scenario, in its order (case by case, condition by condition); also
    indexed by name, ``runs["flex_dzcomp"]``."""

    def __init__(self, runs: List[Run]):
        self._runs = runs

    def __len__(self) -> int:
        return len(self._runs)

    @overload
    def __getitem__(self, key: Union[int, str]) -> Run: ...
    @overload
    def __getitem__(self, key: slice) -> Sequence[Run]: ...

    def __getitem__(self, key: Union[int, str, slice]) -> Union[Run, Sequence[Run]]:
        if isinstance(key, str):
            for r in self._runs:
                if r.name == key:
                    return r
            names = ", ".join(r.name for r in self._runs)
            raise KeyError(f"{key!r}: no run of that name (runs: {names})")
        return self._runs[key]

    def __iter__(self) -> Iterator[Run]:
        return iter(self._runs)

    def keys(self) -> List[str]:
        """The runs' names, in order (``runs["flex_dzcomp"]``)."""
        return [r.name for r in self._runs]

    def __repr__(self) -> str:
        return "Runs([" + ", ".join(r.name for r in self._runs) + "])"

    @property
    def metrics(self) -> List[Dict[str, Any]]:
        """One row a run: its name, case, condition, status and metrics (a table for
        ``pandas.DataFrame``)."""
        return [
            {"name": r.name, "case": r.case, "condition": r.condition, "status": r.status, **r.metrics}
            for r in self._runs
        ]


def _run_from(report_json: str, arrays: Dict[str, Any], name: Optional[str] = None) -> Run:
    report = json.loads(report_json)
    spec = report["spec"]
    states = dict(arrays.pop("states"))
    x = arrays.pop("x")
    ztilde = arrays.pop("ztilde")
    case, condition = str(spec["case"]), str(spec["condition"])
    return Run(
        name=name if name is not None else f"{case}_{condition}",
        case=case,
        condition=condition,
        status=report["status"],
        failure=report.get("failure"),
        metrics=report["metrics"],
        spec=spec,
        signals=arrays,
        x=x,
        ztilde=ztilde,
        states=states,
    )


def _resolve(scenario: ScenarioLike) -> Tuple[str, bool]:
    """(text, is_json) of a scenario, the built-in names ``main`` and ``paper`` included."""
    if isinstance(scenario, str) and scenario in ("main", "paper"):
        return _native.builtin_scenario(scenario), False
    return _scenario_text(scenario)


def run(scenario: ScenarioLike) -> Runs:
    """Runs every case and condition of ``scenario`` (in parallel, without the GIL).

    ``scenario`` is TOML text, a path to a ``.toml`` file, or a dict with the file's
    structure (``{"case": "flex", "condition": ["dz", "dzcomp"], "horizon": 10.0}``);
    ``"main"`` and ``"paper"`` are the built-in scenarios. A run that stops early (divergence,
    a singular ``α``) is returned with ``status == "failed"``, its ``failure`` in words and
    the samples it reached. Bad input raises ``ValueError`` naming the field.
    """
    text, is_json = _resolve(scenario)
    return Runs([_run_from(r, a) for r, a in _native.run_scenario(text, json=is_json)])


# The rest of the API, built on the above (imported last: they use run's helpers).
from ._analysis import Analyses, Analysis, analyze  # noqa: E402
from ._studies import Comparison, Study, compare, montecarlo, sweep  # noqa: E402
from ._table import Table  # noqa: E402
