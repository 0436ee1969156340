"""The compensated controller as a python-control system (needs python-control and SciPy: ``pip install control scipy``).

:func:`controller` returns a discrete ``control.NonlinearIOSystem`` (a
:class:`ControllerSystem`) whose input is the plant's state ``x``, whose output is the command
``v`` that goes to the deadzone, and whose state is ``[z_m, d̂₊, d̂₋]``: the reference model and
the width estimates. One update is one control period of the library's discrete map
(docs/scenario.md): ``ξ = T(x)``, ``α``, ``β`` from the scenario's nominal plant by automatic
differentiation, the tracking law, the fuzzy precompensator, the width update, and the
reference model's RK4 over ``[t_k, t_{k+1}]``.

**Sample time.** The controller is a sampled-data controller: its sample time ``sys.dt`` is
the scenario's control period ``T_s`` (``[sim] ts``, 1 ms in ``main``), and its design
(the reference model's RK4 over one period, the width update) assumes that the command ``v``
is held constant over each period. Close it with ``control.interconnect`` around a plant that
is **discrete with** ``dt = T_s`` **and a zero-order hold** on its input: a continuous plant
sampled with ``control.sample_system(plant, ctl.dt, method="zoh")`` (a linear one), or a
``NonlinearIOSystem(..., dt=ctl.dt)`` whose update integrates the plant over one period with
the input held (the tests' arm: one RK4 step of ``T_s``). python-control refuses to
interconnect a continuous plant (``dt = 0``) or one of another sample time with it::

    import control, deadzone.control
    ctl = deadzone.control.controller("main", run="flex_dzcomp")
    ts = ctl.dt                                    # T_s of the scenario, 1e-3 s

    def update(t, x, v, params):                   # the plant over [t, t + ts], u held
        u = deadzone_of(v[0])                      # the deadzone N(v), yours
        return rk4_step(x, u, ts)                  # yours: x(t + ts) from x(t)

    arm = control.NonlinearIOSystem(update, lambda t, x, v, p: x, inputs=["v"],
                                    outputs=["x1", "x2", "x3", "x4"],
                                    states=["x1", "x2", "x3", "x4"], dt=ts, name="arm")
    loop = control.interconnect([arm, ctl], inplist=[], outlist=["arm.x1", "deadzone.v"],
                                connections=[["arm.v", "deadzone.v"]]
                                + [[f"deadzone.x{i}", f"arm.x{i}"] for i in range(1, 5)])
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np
import numpy.typing as npt

from . import _native, _scenario_text, ScenarioLike

try:
    import control as _ct  # type: ignore[import-untyped,unused-ignore]
except ImportError as e:  # pragma: no cover - the extra is optional
    raise ImportError(
        "deadzone.control needs python-control and SciPy: pip install control scipy"
    ) from e

__all__ = ["ControllerSystem", "controller"]


class ControllerSystem(_ct.NonlinearIOSystem):  # type: ignore[misc,unused-ignore]
    """The compensated controller of one run as a discrete python-control
    ``NonlinearIOSystem`` (every method and attribute of one), made by :func:`controller`.

    ``dt`` is its sample time, the scenario's control period ``T_s``: the plant it is
    interconnected with must be discrete with the same ``dt`` and hold its input over each
    period (a zero-order hold). ``x0`` is its initial state ``[z_m(0); d̂(0)]``, ``law`` the
    native discrete map it steps (``law.update``, ``law.output``, ``law.normal_form``,
    ``law.rho``, ``law.ts``)."""

    dt: float
    x0: npt.NDArray[np.float64]
    law: _native.ControlLaw


def controller(scenario: ScenarioLike, run: Optional[str] = None, name: str = "deadzone") -> ControllerSystem:
    """The controller of one run of ``scenario`` (``run`` is its name, ``"flex_dzcomp"``;
    default: the first run) as a discrete ``NonlinearIOSystem``, a :class:`ControllerSystem`.

    Its sample time ``dt`` is the scenario's control period ``T_s``: close it around a plant
    that is discrete with ``dt = T_s`` and a zero-order hold on its input (see the module's
    doc). Inputs: the plant state, named as the scenario's states. Output: ``v``, the command
    to the deadzone, held over the period. States: the reference model ``zm1 … zmρ`` and
    ``dhat_plus``, ``dhat_minus``; ``sys.x0`` holds their initial values (``z_m(0)`` and
    ``d̂(0)`` of the scenario).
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
    sys = ControllerSystem(
        update,
        output,
        inputs=list(law.state_names),
        outputs=["v"],
        states=states,
        dt=law.ts,
        name=name,
    )
    sys.x0 = np.asarray(law.initial_state, dtype=np.float64)
    sys.law = law
    return sys
