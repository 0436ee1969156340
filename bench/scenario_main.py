"""The `main` scenario of docs/scenario.md, condition `dzcomp`, written out by hand.

Pure Python (floats + math). Shared by all three Python peers: the plant and reference-model
right-hand side, the normal form T(x), alpha, beta (docs/errata.md part B), the deadzone, and the
controller steps 1-7 of docs/scenario.md (compensator + corrected adaptive law, forward Euler).
Only step 8 (integration over [t_k, t_k + Ts] with u_k held) differs between the peers.
"""

import math

# Plant (46)
M, G, L, I, J, KE = 1.0, 9.8, 1.0, 1.5, 0.2, 10.0
MGL = M * G * L
B_DAMP = {"flex": 0.0, "flexdamp": 0.07}
RHO = {"flex": 4, "flexdamp": 3}

TS = 1e-3
PERIOD, A_ZM1 = 18.0, 1.0
D_PLUS = D_MINUS = 0.2
P_POLE, LAMBDA, KAPPA, D_NOM = 5.0, 1.0, 0.01, 0.2


def binom_coeffs(p, n):
    """Ascending coefficients of (s + p)^n without the leading 1 (length n)."""
    return [math.comb(n, i) * p ** (n - i) for i in range(n)]


class Case:
    """Everything fixed for one case: plant parameters and the design recipe."""

    def __init__(self, name):
        self.name = name
        self.b = B_DAMP[name]
        self.rho = RHO[name]
        # alpha = L_g L_f^{rho-1} h (constant in both cases)
        self.alpha = KE / (I * J) if name == "flex" else self.b / (I * J)
        self.F = binom_coeffs(P_POLE, self.rho)  # (s+p)^rho
        c = binom_coeffs(P_POLE, self.rho - 1) + [1.0]  # (s+p)^(rho-1), with leading 1
        self.Pb = [float(v) for v in c]  # P b = C
        self.gamma = LAMBDA * P_POLE / self.alpha**2
        self.k_e = KAPPA * self.alpha * self.F[0] / (P_POLE * D_NOM)
        self.amp = self.F[0] * A_ZM1
        self.omega = 2.0 * math.pi / PERIOD
        self.n = 4 + self.rho  # stacked state s = [x; zm]

    def r_d(self, t):
        return self.amp * math.sin(self.omega * t)

    # ---- normal form, docs/errata.md part B --------------------------------------------------------
    def normal_form(self, x):
        """(xi, beta) at x; alpha is the constant self.alpha."""
        x1, x2, x3, x4 = x[0], x[1], x[2], x[3]
        s1, c1 = math.sin(x1), math.cos(x1)
        if self.name == "flex":
            xi = [
                x1,
                x2,
                -(MGL / I) * s1 - (KE / I) * (x1 - x3),
                -(MGL / I) * x2 * c1 - (KE / I) * (x2 - x4),
            ]
            beta = (MGL / I) * s1 * (x2 * x2 + (MGL / I) * c1 + KE / I) + (KE / I) * (x1 - x3) * (
                KE / I + KE / J + (MGL / I) * c1
            )
        else:
            b = self.b
            xi = [x1, x2, -(MGL / I) * s1 - (KE / I) * (x1 - x3) - (b / I) * (x2 - x4)]
            beta = (
                -(MGL / I) * x2 * c1
                + (b / I) * (MGL / I) * s1
                + (b / I) * (KE / I + KE / J) * (x1 - x3)
                + ((b / I) * (b / I + b / J) - KE / I) * (x2 - x4)
            )
        return xi, beta

    # ---- continuous right-hand side of s = [x; zm] with u held ------------------------------
    def rhs(self, t, s, u):
        """ds/dt as a list (pure Python); r_d evaluated at t."""
        x1, x2, x3, x4 = s[0], s[1], s[2], s[3]
        b = self.b
        d13, d24 = x1 - x3, x2 - x4
        out = [
            x2,
            -(MGL / I) * math.sin(x1) - (KE / I) * d13 - (b / I) * d24,
            x4,
            (KE / J) * d13 + (b / J) * d24 + u / J,
        ]
        rho, F = self.rho, self.F
        acc = self.r_d(t)
        for i in range(rho):
            acc -= F[i] * s[4 + i]
        for i in range(rho - 1):
            out.append(s[5 + i])
        out.append(acc)
        return out


def deadzone(v):
    """Deadzone (10): breakpoints -d_minus and +d_plus."""
    if v < -D_MINUS:
        return v + D_MINUS
    if v < D_PLUS:
        return 0.0
    return v - D_PLUS


def control_step(case, k, s, dhat):
    """Steps 1-7 of docs/scenario.md at t_k = k Ts: returns (u_k, dhat_{k+1}, e_k)."""
    t = k * TS
    rho = case.rho
    xi, beta = case.normal_form(s)
    zt = [xi[i] - s[4 + i] for i in range(rho)]  # 1. ztilde
    r = case.r_d(t)  # 2. r = -F xi + r_d
    for i in range(rho):
        r -= case.F[i] * xi[i]
    w = (r - beta) / case.alpha  # 3.
    if w >= 0.0:  # 4. X(w)
        x_p, x_m = 1.0, 0.0
        v = w + dhat[0]  # 5.
    else:
        x_p, x_m = 0.0, -1.0
        v = w - dhat[1]
    u = deadzone(v)  # 6.
    sigma = 0.0  # 7. corrected adaptive law, forward Euler
    nrm = 0.0
    for i in range(rho):
        sigma += zt[i] * case.Pb[i]
        nrm += zt[i] * zt[i]
    nrm = math.sqrt(nrm)
    a, g, ke = case.alpha, case.gamma, case.k_e
    dhat_next = [
        dhat[0] + TS * (-a * g * x_p * sigma - g * ke * nrm * dhat[0]),
        dhat[1] + TS * (-a * g * x_m * sigma - g * ke * nrm * dhat[1]),
    ]
    return u, dhat_next, s[0] - s[4]


def simulate(case_name, horizon, integrate):
    """Runs the sampled-data loop over `horizon` seconds.

    `integrate(case, t_k, s_k, u_k) -> s_{k+1}` is step 8. Returns a dict with the x1 samples
    (every control instant), RMS e, final dhat and the number of control instants.
    """
    case = Case(case_name)
    steps = int(round(horizon / TS))
    s = [0.0] * case.n
    dhat = [0.0, 0.0]
    x1 = []
    ss = 0.0
    for k in range(steps + 1):
        u, dhat_next, e = control_step(case, k, s, dhat)
        x1.append(s[0])
        ss += e * e
        last_dhat = dhat  # the dhat_k used at the last control instant
        if k == steps:
            break
        s = integrate(case, k * TS, s, u)
        dhat = dhat_next
    return {
        "x1": x1,
        "instants": steps + 1,
        "rms": math.sqrt(ss / (steps + 1)),
        "final_dhat": last_dhat,
        "case": case,
    }


# ---- step 8, peer (c): one classical RK4 step of h = Ts, plain Python --------------------------
def rk4_integrate(case, t, s, u):
    h = TS
    half = h / 2.0
    f = case.rhs
    n = case.n
    k1 = f(t, s, u)
    k2 = f(t + half, [s[i] + half * k1[i] for i in range(n)], u)
    k3 = f(t + half, [s[i] + half * k2[i] for i in range(n)], u)
    k4 = f(t + h, [s[i] + h * k3[i] for i in range(n)], u)
    sixth = h / 6.0
    return [s[i] + sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) for i in range(n)]
