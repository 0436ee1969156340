"""The compensated controller as a python-control system (needs python-control and SciPy: ``pip install control scipy``).

:func:`controller` returns a discrete ``control.NonlinearIOSystem`` (``dt = T_s``) whose input
is the plant's state ``x``, whose output is the command ``v`` that goes to the deadzone, and
whose state is ``[z_m, d̂₊, d̂₋]``: the reference model and the width estimates. One update is
one control period of the library's discrete map (docs/scenario.md): ``ξ = T(x)``, ``α``,
``β`` from the scenario's nominal plant by automatic differentiation, the tracking law, the
fuzzy precompensator, the width update, and the reference model's RK4 over ``[t_k, t_{k+1}]``.
Close it around your own plant with ``control.interconnect``.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

from . import _native, _scenario_text, ScenarioLike

try:
    import control as _ct  # type: ignore[import-untyped,unused-ignore]
except ImportError as e:  # pragma: no cover - the extra is optional
    raise ImportError(
        "deadzone.control needs python-control and SciPy: pip install control scipy"
    ) from e

__all__ = ["controller"]


def controller(scenario: ScenarioLike, run: Optional[str] = None, name: str = "deadzone") -> Any:
    """The controller of one run of ``scenario`` (``run`` is its name, ``"flex_dzcomp"``;
    default: the first run) as a discrete ``NonlinearIOSystem``.

    Inputs: the plant state, named as the scenario's states. Output: ``v``. States: the
    reference model ``zm1 … zmρ`` and ``dhat_plus``, ``dhat_minus``; ``sys.x0`` holds their
    initial values (``z_m(0)`` and ``d̂(0)`` of the scenario).
    """
    if isinstance(scenario, str) and scenario in ("main", "paper"):
        text, is_json = _native.builtin_scenario(scenario), False
    else:
        text, is_json = _scenario_text(scenario)
    law = _native.ControlLaw(text, json=is_json, run=run)

    def update(t: float, xc: np.ndarray, x: np.ndarray, params: Any) -> np.ndarray:
        return np.asarray(law.update(float(t), list(xc), list(x)))

    def output(t: float, xc: np.ndarray, x: np.ndarray, params: Any) -> np.ndarray:
        return np.asarray([law.output(float(t), list(xc), list(x))])

    states = [f"zm{i + 1}" for i in range(law.rho)] + ["dhat_plus", "dhat_minus"]
    sys = _ct.NonlinearIOSystem(
        update,
        output,
        inputs=list(law.state_names),
        outputs=["v"],
        states=states,
        dt=law.ts,
        name=name,
    )
    sys.x0 = np.asarray(law.initial_state)
    sys.law = law
    return sys
