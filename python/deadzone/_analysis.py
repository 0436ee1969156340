"""deadzone.analyze: whether the method applies to a scenario's plant, as ``deadzone analyze``
computes it (the library's ``Scenario::analyze`` and ``check_applicable``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, Iterator, List, Optional, Sequence, Union, overload

import json

import numpy as np
import numpy.typing as npt

from . import ScenarioLike, _native, _resolve

ARM_CASES = ("flex", "flexdamp", "arm")


@dataclass(frozen=True)
class Analysis:
    """The analysis of one plant (an arm case, or a scenario's model).

    At ``x0``: ``rho`` (the relative degree, ``None`` where it is not defined), ``lg_lf``
    (``L_g L_f^k h(x0)``, ``k < ρ``), ``alpha = L_g L_f^{ρ−1} h(x0)``, ``beta = L_f^ρ h(x0)``,
    ``det`` and ``condition`` of ``∂[ξ; η]/∂x``, ``lg_eta`` (``max |L_g η_j|``). The zero
    dynamics: ``zero_dynamics``, the eigenvalues of their linearization at the equilibrium
    (complex), and ``equilibrium_residual``. Over the sampled region (``[analysis] lo, hi,
    samples``): ``region`` with ``samples``, ``rho_counts`` (relative degree → samples),
    ``undefined`` (states), ``near_singular`` (``(x, α)``), ``alpha_range``, ``nonsmooth``.

    ``verdict`` is ``"full"``, ``"partial_stable"``, ``"not_applicable"`` or
    ``"undetermined"``, ``reason`` says why (empty where it applies); ``text`` is what
    ``deadzone analyze`` prints.

    At the ``points`` given to :func:`analyze` (``(m, n)``), as the plant's controller
    computes them: ``xi = T(x)`` (``(m, ρ)``), ``alpha_at`` and ``beta_at`` (``(m,)``), and
    ``defined`` (``(m,)``, booleans): whether the relative degree at the point is ``rho``.
    Where it is not (``defined[k]`` is False), ``alpha_at[k]`` and ``beta_at[k]`` are still
    ``L_g L_f^{ρ−1} h`` and ``L_f^ρ h`` there, but ``α`` is zero (or below the analysis'
    tolerance ``analysis.rel_tol``: the input does not reach the output through ``ρ``
    derivatives) and the linearizing law ``w = (r − β)/α`` is not defined: mask those points,
    ``a.alpha_at[a.defined]``. Where ``rho`` is None (not defined at ``x0``) there is no
    normal form at all: ``xi`` has no columns, ``alpha_at`` and ``beta_at`` are NaN and
    ``defined`` is False everywhere. For one point (shape ``(n,)``) ``xi`` is ``(ρ,)`` and
    ``alpha_at``, ``beta_at``, ``defined`` are 0-d arrays (``float(a.alpha_at)``); without
    points every one of them has zero rows (``points`` is ``(0, n)``). They are arrays in
    every case, so that ``a.alpha_at[0]`` and ``a.xi[0]`` type-check.
    """

    plant: str
    n: int
    x0: np.ndarray
    rho: Optional[int]
    lg_lf: np.ndarray
    alpha: float
    beta: float
    det: float
    condition: float
    lg_eta: float
    zero_dynamics: np.ndarray
    equilibrium_residual: float
    region: Dict[str, Any]
    verdict: str
    reason: str
    verdict_text: str
    text: str
    points: npt.NDArray[np.float64]
    xi: npt.NDArray[np.float64]
    alpha_at: npt.NDArray[np.float64]
    beta_at: npt.NDArray[np.float64]
    defined: npt.NDArray[np.bool_]
    theorem: Optional[Dict[str, Any]] = None
    theorem_text: str = ""
    tuning: Optional[Dict[str, Any]] = None
    tuning_text: str = ""

    @property
    def applies(self) -> bool:
        """True when the verdict is full linearization or partial with stable zero dynamics."""
        return self.verdict in ("full", "partial_stable")

    @property
    def rho_region(self) -> Dict[int, int]:
        """The relative degree over the sampled region: degree → number of samples."""
        return dict(self.region["rho_counts"])

    def __str__(self) -> str:
        return self.text

    def __repr__(self) -> str:
        return f"Analysis({self.plant!r}, rho={self.rho}, verdict={self.verdict!r})"


class Analyses(Sequence[Analysis]):
    """The analyses of a scenario's plants, in its order (also indexed by plant name,
    ``a["flexdamp"]``), and the scenario's binding verdict: ``applicable`` is whether
    :func:`deadzone.run` and the studies accept it, ``refusal`` the library's message when
    they do not, ``warnings`` what they would warn about."""

    def __init__(
        self,
        analyses: List[Analysis],
        applicable: bool,
        warnings: List[str],
        refusal: Optional[str],
    ):
        self._analyses = analyses
        self.applicable = applicable
        self.warnings = warnings
        self.refusal = refusal

    def __len__(self) -> int:
        return len(self._analyses)

    @overload
    def __getitem__(self, key: Union[int, str]) -> Analysis: ...
    @overload
    def __getitem__(self, key: slice) -> Sequence[Analysis]: ...

    def __getitem__(self, key: Union[int, str, slice]) -> Union[Analysis, Sequence[Analysis]]:
        if isinstance(key, str):
            for a in self._analyses:
                if a.plant == key:
                    return a
            names = ", ".join(a.plant for a in self._analyses)
            raise KeyError(f"{key!r}: no plant of that name (plants: {names})")
        return self._analyses[key]

    def __iter__(self) -> Iterator[Analysis]:
        return iter(self._analyses)

    def __str__(self) -> str:
        return "\n\n".join(f"== {a.plant}\n{a.text}" for a in self._analyses)

    def __repr__(self) -> str:
        return "Analyses([" + ", ".join(repr(a) for a in self._analyses) + f"], applicable={self.applicable})"


def _analysis_from(d: Dict[str, Any], points: Optional[np.ndarray], single: bool) -> Analysis:
    zd = np.array([complex(re, im) for re, im in d["zero_dynamics"]], dtype=complex)
    n, rho = int(d["n"]), d["rho"]
    if points is None:
        # No points: every per-point array with zero rows.
        points = np.empty((0, n))
        xi = np.empty((0, rho or 0))
        alpha_at, beta_at = np.empty(0), np.empty(0)
        defined = np.empty(0, dtype=bool)
    else:
        xi, alpha_at, beta_at = d["xi"], d["alpha_at"], d["beta_at"]
        defined = np.asarray(d["defined"], dtype=bool)
        if single:
            # One point in, one point out: xi (ρ,), the rest 0-d arrays.
            points, xi = points[0], xi[0]
            alpha_at, beta_at, defined = alpha_at[0, ...], beta_at[0, ...], defined[0, ...]
    return Analysis(
        plant=d["plant"],
        n=d["n"],
        x0=d["x0"],
        rho=d["rho"],
        lg_lf=d["lg_lf"],
        alpha=d["alpha"],
        beta=d["beta"],
        det=d["det"],
        condition=d["condition"],
        lg_eta=d["lg_eta"],
        zero_dynamics=zd,
        equilibrium_residual=d["equilibrium_residual"],
        region=d["region"],
        verdict=d["verdict"],
        reason=d["reason"],
        verdict_text=d["verdict_text"],
        text=d["text"],
        points=points,
        xi=xi,
        alpha_at=alpha_at,
        beta_at=beta_at,
        defined=defined,
        theorem=json.loads(d["theorem_json"]) if "theorem_json" in d else None,
        theorem_text=d.get("theorem_text", ""),
        tuning=json.loads(d["tuning_json"]) if "tuning_json" in d else None,
        tuning_text=d.get("tuning_text", ""),
    )


def analyze(
    scenario: ScenarioLike,
    points: Optional[Union[np.ndarray, Sequence[float], Sequence[Sequence[float]]]] = None,
    *,
    along_trajectory: bool = False,
) -> Analyses:
    """The analysis of each plant of ``scenario``, as ``deadzone analyze`` prints it.

    ``scenario`` is what :func:`deadzone.run` takes, or ``"flex"``, ``"flexdamp"``,
    ``"arm"`` (the arm cases of ``main``, as the CLI). ``points`` are states: one (shape
    ``(n,)``; ``xi`` is then ``(ρ,)`` and ``alpha_at``, ``beta_at``, ``defined`` 0-d arrays)
    or several (shape ``(m, n)``; ``xi`` is ``(m, ρ)``, ``alpha_at``, ``beta_at`` and
    ``defined`` ``(m,)``). ``defined`` flags the points where the relative degree is ``rho``
    (see :class:`Analysis`).
    ``along_trajectory`` samples the region along the closed-loop run of condition ``nodz``
    instead of the box (``deadzone analyze --along-trajectory``).

    Bad input (a field, the points' length) raises ``ValueError`` naming it. A plant the
    method does not apply to is no error here, nor is one whose relative degree is not
    defined at ``x0`` (``rho`` is None, the verdict ``"not_applicable"`` with its reason, as
    ``deadzone analyze`` and its ``--json`` say): see each ``verdict`` and ``applicable``.
    """
    if isinstance(scenario, str) and scenario in ARM_CASES:
        text, is_json = _resolve("main" if scenario == "arm" else {"case": scenario})
    else:
        text, is_json = _resolve(scenario)
    array: Optional[np.ndarray] = None
    single = False
    if points is not None:
        array = np.asarray(points, dtype=np.float64)
        if array.ndim == 1:
            single = True
            array = array[np.newaxis, :]
        if array.ndim != 2:
            raise ValueError(f"points: expected a state (n,) or states (m, n), got shape {array.shape}")
        array = np.ascontiguousarray(array)
    dicts, applicable, warnings, refusal = _native.analyze_scenario(
        text, json=is_json, points=array, along_trajectory=along_trajectory
    )
    return Analyses([_analysis_from(d, array, single) for d in dicts], applicable, warnings, refusal)
