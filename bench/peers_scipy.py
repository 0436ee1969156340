"""Step 8 by library integrators: peers (d) scipy.integrate.solve_ivp and (e) python-control.

Both integrate the continuous plant + reference model (r_d evaluated at the solver's own
times) over each hold interval [t_k, t_k + Ts] with u_k held, restarting at every control
instant; the controller (steps 1-7) is the shared pure-Python one in scenario_main.py.
"""

import math

import control
import numpy as np
from scipy.integrate import solve_ivp

from scenario_main import MGL, I, J, KE, TS

RTOL, ATOL = 1e-8, 1e-10


def _rhs_np(case):
    """Right-hand side for numpy state vectors (the solvers pass ndarrays)."""
    b, rho, F = case.b, case.rho, np.asarray(case.F)
    amp, omega = case.amp, case.omega

    def f(t, s, u):
        x1, x2, x3, x4 = s[0], s[1], s[2], s[3]
        d13, d24 = x1 - x3, x2 - x4
        out = np.empty_like(s)
        out[0] = x2
        out[1] = -(MGL / I) * math.sin(x1) - (KE / I) * d13 - (b / I) * d24
        out[2] = x4
        out[3] = (KE / J) * d13 + (b / J) * d24 + u / J
        zm = s[4:]
        out[4 : 4 + rho - 1] = zm[1:]
        out[4 + rho - 1] = amp * math.sin(omega * t) - F @ zm
        return out

    return f


def solve_ivp_integrator():
    """Peer (d): scipy.integrate.solve_ivp, RK45, rtol 1e-8, atol 1e-10, per hold interval."""
    cache = {}

    def integrate(case, t, s, u):
        f = cache.get(case.name)
        if f is None:
            f = cache[case.name] = _rhs_np(case)
        sol = solve_ivp(
            f, (t, t + TS), np.asarray(s, dtype=float), method="RK45",
            rtol=RTOL, atol=ATOL, args=(u,),
        )
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed at t = {t}: {sol.message}")
        return sol.y[:, -1].tolist()

    return integrate


def control_integrator():
    """Peer (e): a python-control nlsys of plant + reference model (input u, output = state),
    simulated over each hold interval by control.input_output_response (RK45, same tolerances).
    """
    cache = {}

    def system(case):
        sysd = cache.get(case.name)
        if sysd is None:
            f = _rhs_np(case)

            def updfcn(t, x, u, params):
                return f(t, x, u[0])

            sysd = control.nlsys(
                updfcn, None, inputs=["u"], states=case.n,
                outputs=case.n, name=f"arm_{case.name}",
            )
            cache[case.name] = sysd
        return sysd

    def integrate(case, t, s, u):
        sysd = system(case)
        resp = control.input_output_response(
            sysd, [t, t + TS], [u, u], X0=np.asarray(s, dtype=float),
            solve_ivp_method="RK45", solve_ivp_kwargs={"rtol": RTOL, "atol": ATOL},
        )
        return resp.states[:, -1].tolist()

    return integrate
