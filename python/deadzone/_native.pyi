"""Type stubs of the native module (crates/deadzone-py)."""

from typing import Any, Dict, List, Optional, Sequence, Tuple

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

def run_scenario(text: str, json: bool = False) -> List[Tuple[str, Dict[str, Any]]]: ...
def builtin_scenario(name: str) -> str: ...
