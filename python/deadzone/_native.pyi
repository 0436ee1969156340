"""Type stubs of the native module (crates/deadzone-py)."""

from os import PathLike
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

class Step:
    """One control step's signals: ``r = -F xi + r_d`` (31), ``w = (r - beta)/alpha`` (27),
    ``v = w + dhat . X(w)`` (21), ``sigma = ztilde . Pb``, and the ``dhat`` used."""

    r: float
    w: float
    w_f: float
    v: float
    sigma: float
    dhat: Tuple[float, float]

class Controller:
    """The adaptive fuzzy deadzone compensator with feedback linearization (f64), one step
    per control period ``ts``.

    ``f``: tracking gains (ascending coefficients of the closed-loop polynomial, one per
    relative degree); ``pb``: the last column of the Lyapunov matrix ``P``; ``mode``:
    ``"adaptive"`` (the width estimator with ``gamma`` and leakage ``k_e``, optionally
    projected onto ``[0, d_max]``), ``"fixed"`` (``dhat0`` held) or ``"off"`` (``v = w``);
    ``membership``: ``"crisp"`` or ``"tanh"`` with width ``epsilon``.
    """

    def __init__(
        self,
        f: Sequence[float],
        pb: Sequence[float],
        *,
        mode: str = "adaptive",
        gamma: Tuple[float, float] = (1.0, 1.0),
        k_e: float = 0.0,
        d_max: Optional[Tuple[float, float]] = None,
        membership: str = "crisp",
        epsilon: Optional[float] = None,
        dhat0: Tuple[float, float] = (0.0, 0.0),
        alpha_min: float = ...,
    ) -> None: ...
    def step(
        self,
        xi: Sequence[float],
        zm: Sequence[float],
        alpha: float,
        beta: float,
        r_d: float,
        ts: float,
    ) -> Step: ...
    @property
    def rho(self) -> int: ...
    @property
    def dhat(self) -> Tuple[float, float]: ...
    @dhat.setter
    def dhat(self, value: Tuple[float, float]) -> None: ...

class Difference:
    """The velocity of a measured channel by the filtered backward difference (f64):
    ``v_k = a v_{k-1} + (1 - a)(m_k - m_{k-1})/ts``, ``a = exp(-omega_f ts)``, ``v_0 = 0``,
    no update at ``k = 0``. A NaN sample raises ``ValueError``, the estimator unchanged."""

    def __init__(self, omega_f: float, ts: float) -> None: ...
    def update(self, m: float) -> float: ...
    @property
    def velocity(self) -> float: ...
    @property
    def pole(self) -> float: ...
    def reset(self) -> None: ...

class Drive:
    """The drive between the command and the actuator (f64): ``|v| <= v_max`` (None: no
    limit) and a delay of ``delay`` control periods (at most 8),
    ``applied_k = sat(v_{k - delay})``, 0 before the first arrives."""

    def __init__(self, v_max: Optional[float] = None, delay: int = 0) -> None: ...
    def command(self, v: float) -> float: ...
    def saturate(self, v: float) -> float: ...
    def reset(self) -> None: ...

class Kalman:
    """The numerics of a discrete extended Kalman filter of 1 to 8 states (f64) with the
    caller's model: ``predict(x_pred, phi, q)`` sets ``x = x_pred``,
    ``P = phi P phi^T + q``; ``update(residual, h, r)`` takes the channels in order in Joseph
    form (equal to the batch update with a diagonal R). Matrices are lists of rows; a refused
    call raises ``ValueError`` and leaves the filter unchanged."""

    def __init__(self, x0: Sequence[float], p0: Sequence[Sequence[float]]) -> None: ...
    def predict(
        self, x_pred: Sequence[float], phi: Sequence[Sequence[float]], q: Sequence[Sequence[float]]
    ) -> None: ...
    def update(
        self, residual: Sequence[float], h: Sequence[Sequence[float]], r: Sequence[float]
    ) -> None: ...
    def reset(self, x0: Sequence[float], p0: Sequence[Sequence[float]]) -> None: ...
    @property
    def state(self) -> List[float]: ...
    @property
    def covariance(self) -> List[List[float]]: ...
    @property
    def n(self) -> int: ...

class ControlLaw:
    """One run's controller as a discrete map (deadzone.control): state ``[z_m, d̂₊, d̂₋]``,
    input the plant state ``x``, output ``v``."""

    def __init__(self, text: str, json: bool = False, run: Optional[str] = None) -> None: ...
    def update(self, t: float, xc: Sequence[float], x: Sequence[float]) -> List[float]: ...
    def output(self, t: float, xc: Sequence[float], x: Sequence[float]) -> float: ...
    def normal_form(self, x: Sequence[float]) -> Tuple[List[float], float, float]: ...
    @property
    def ts(self) -> float: ...
    @property
    def rho(self) -> int: ...
    @property
    def n(self) -> int: ...
    @property
    def state_names(self) -> List[str]: ...
    @property
    def x0(self) -> List[float]: ...
    @property
    def initial_state(self) -> List[float]: ...
    @property
    def name(self) -> str: ...

_Path = Union[str, "PathLike[str]"]
_Row = Dict[str, Any]

def run_scenario(text: str, json: bool = False) -> List[Tuple[str, Dict[str, Any]]]: ...
def builtin_scenario(name: str) -> str: ...
def bench_execute(text: str, json: bool = False, repeats: int = 10) -> float: ...
def analyze_scenario(
    text: str,
    json: bool = False,
    points: Optional[npt.NDArray[np.float64]] = None,
    along_trajectory: bool = False,
) -> Tuple[List[Dict[str, Any]], bool, List[str], Optional[str]]: ...
def compare_scenario(
    text: str, json: bool = False, out: Optional[_Path] = None
) -> Tuple[
    List[_Row], List[Tuple[str, str, Dict[str, Any]]], Optional["PathLike[str]"], List["PathLike[str]"]
]: ...
def study_scenario(
    kind: str,
    text: str,
    json: bool = False,
    out: Optional[_Path] = None,
    runs: Optional[int] = None,
    seed: Optional[int] = None,
    shard: Optional[str] = None,
    start: str = "fresh",
    metric: str = "rms_last20",
) -> Tuple[
    List[_Row], List[_Row], List[_Row], Optional["PathLike[str]"], List["PathLike[str]"], Optional[str]
]: ...
