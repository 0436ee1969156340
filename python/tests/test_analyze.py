"""deadzone.analyze: the analysis deadzone analyze prints, the binding verdict, T(x) at points."""

import pathlib

import numpy as np
import pytest

import deadzone

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples"
MGL, I, J, KE, B = 1.0 * 9.8 * 1.0, 1.5, 0.2, 10.0, 0.07


def test_the_arm_cases_as_the_cli_names_them():
    both = deadzone.analyze("arm")
    assert [a.plant for a in both] == ["flex", "flexdamp"]
    assert both.applicable and both.refusal is None
    flex, damp = both["flex"], both["flexdamp"]
    # Full linearization of the undamped arm: rho = n = 4, alpha = ke/(I J) (docs/errata.md B).
    assert (flex.n, flex.rho, flex.verdict, flex.reason) == (4, 4, "full", "")
    assert flex.alpha == pytest.approx(KE / (I * J), rel=1e-12)
    assert flex.applies and flex.rho_region == {4: flex.region["samples"]}
    # With damping the output sees the input one derivative earlier: rho = 3 < n, and the
    # zero dynamics (one real pole, -ke/b = -142.9) are stable.
    assert (damp.rho, damp.verdict) == (3, "partial_stable")
    assert damp.alpha == pytest.approx(B / (I * J), rel=1e-12)
    assert damp.zero_dynamics.shape == (1,)
    assert damp.zero_dynamics[0].real == pytest.approx(-KE / B, rel=1e-9)
    assert damp.zero_dynamics[0].real < 0  # a sign error would make them unstable
    # The text is what `deadzone analyze flexdamp` prints.
    assert damp.text.startswith("states n                 4\n")
    assert damp.text.endswith(
        "verdict: the method applies: partial feedback linearization with exponentially stable zero dynamics"
    )
    assert str(deadzone.analyze("flex")[0]) == flex.text


def test_t_of_x_alpha_and_beta_at_points_follow_the_arm_equations():
    """At random states of the undamped arm (46), xi = [x1, x2, dx2/dt, d2x2/dt2] with u = 0,
    alpha = ke/(I J) and beta = L_f^4 h, written out here."""
    rng = np.random.default_rng(1)
    x = rng.uniform(-1.0, 1.0, size=(7, 4))
    a = deadzone.analyze("flex", points=x)[0]
    x1, x2, x3, x4 = x.T
    dx2 = -(MGL / I) * np.sin(x1) - (KE / I) * (x1 - x3)
    dx4 = (KE / J) * (x1 - x3)
    xi4 = -(MGL / I) * np.cos(x1) * x2 - (KE / I) * (x2 - x4)
    beta = (MGL / I) * np.sin(x1) * x2**2 - (MGL / I) * np.cos(x1) * dx2 - (KE / I) * (dx2 - dx4)
    assert a.xi.shape == (7, 4) and a.alpha_at.shape == (7,) and a.beta_at.shape == (7,)
    np.testing.assert_array_equal(a.points, x)
    np.testing.assert_allclose(a.xi, np.column_stack([x1, x2, dx2, xi4]), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(a.alpha_at, KE / (I * J), rtol=1e-12)
    np.testing.assert_allclose(a.beta_at, beta, rtol=1e-10, atol=1e-10)
    assert a.defined.dtype == bool and a.defined.all()
    # One point in, one point out: xi (ρ,), alpha, beta and defined 0-d arrays.
    one = deadzone.analyze("flex", points=x[2])[0]
    assert one.xi.shape == (4,) and one.alpha_at.shape == () and one.defined.shape == ()
    assert float(one.alpha_at) == a.alpha_at[2] and bool(one.defined)
    np.testing.assert_array_equal(one.xi, a.xi[2])
    # No points: every per-point array has zero rows (arrays, never None).
    none = deadzone.analyze("flex")[0]
    assert (none.points.shape, none.xi.shape, none.alpha_at.shape, none.defined.shape) == (
        (0, 4), (0, 4), (0,), (0,))


def test_a_text_plant_and_its_verdict_with_reasons():
    cart = deadzone.analyze(EXAMPLES / "cartpole.toml")[0]
    assert (cart.n, cart.rho, cart.verdict) == (4, 2, "not_applicable")
    assert "zero dynamics are unstable" in cart.reason
    # The file accepts it: runs go ahead, with the reason as a warning.
    a = deadzone.analyze(EXAMPLES / "cartpole.toml")
    assert a.applicable and any("does not apply" in w for w in a.warnings)
    # Without that, the run is refused, and the refusal names the plant and the reason.
    text = (EXAMPLES / "cartpole.toml").read_text().replace(
        "accept_not_applicable = true", "accept_not_applicable = false"
    )
    refused = deadzone.analyze(text)
    assert not refused.applicable
    assert "the method does not apply to" in refused.refusal and "zero dynamics" in refused.refusal
    with pytest.raises(ValueError, match="does not apply"):
        deadzone.run(text)
    tank = deadzone.analyze(EXAMPLES / "two_tank.toml", points=[[0.2, 0.2], [0.3, 0.1]])[0]
    assert (tank.rho, tank.verdict) == (2, "full")
    # y = h2: the first coordinate of T(x) is the second state.
    np.testing.assert_array_equal(tank.xi[:, 0], [0.2, 0.1])


@pytest.mark.parametrize(
    "scenario, points, words",
    [
        ("flex", [[0.0, 0.0, 0.0]], "points: 3 values"),
        ("flex", np.zeros((2, 2, 4)), "points"),
        ({"analysis": {"rel_tol": -1.0}}, None, "analysis.rel_tol"),
        ({"analysis": {"lo": [0.0]}}, None, "analysis.lo"),
        ({"plant": {"I": -1.5}}, None, "plant.I"),
    ],
)
def test_bad_input_raises_value_error_naming_it(scenario, points, words):
    with pytest.raises(ValueError, match=words.replace(".", r"\.")):
        deadzone.analyze(scenario, points=points)


# g = x1: the input reaches y = x1 only where x1 != 0 (L_g h = x1).
VANISHING = {"name": "vanishing", "condition": "nodz", "horizon": 1.0,
             "model": {"f": ["0"], "g": ["x1"], "h": "x1"}}


def test_a_relative_degree_not_defined_at_x0_is_rho_none_and_a_verdict():
    """As `deadzone analyze` (and --json: rho null, verdict not_applicable with its reason),
    not a ValueError; at given points nothing is defined."""
    a = deadzone.analyze({**VANISHING, "x0": [0.0]})
    v = a[0]
    assert v.rho is None and v.verdict == "not_applicable" and not v.applies
    assert "relative degree is not defined at x = [0]" in v.reason
    assert np.isnan(v.alpha) and "undefined" in v.text
    assert not a.applicable and "does not apply" in a.refusal
    at = deadzone.analyze({**VANISHING, "x0": [0.0]}, points=[[0.0], [1.0]])[0]
    assert at.rho is None and at.xi.shape == (2, 0)
    assert np.isnan(at.alpha_at).all() and np.isnan(at.beta_at).all()
    assert at.defined.tolist() == [False, False]


def test_a_point_where_the_relative_degree_is_not_rho_is_flagged():
    """rho = 1 at x0 = 1, but at x = 0 alpha = beta = 0: the input does not reach the output
    there. The values are the Lie derivatives; defined says the law is not."""
    a = deadzone.analyze({**VANISHING, "x0": [1.0]}, points=[[0.0], [1.0], [-2.0]])[0]
    assert (a.rho, a.verdict) == (1, "full")
    np.testing.assert_array_equal(a.alpha_at, [0.0, 1.0, -2.0])
    np.testing.assert_array_equal(a.beta_at, [0.0, 0.0, 0.0])
    assert a.defined.tolist() == [False, True, True]
    np.testing.assert_array_equal(a.alpha_at[a.defined], [1.0, -2.0])


def test_theorem_bounds_come_with_their_quantities():
    """Theorem 1's radii (docs/theorem.md) from the quantities returned beside them."""
    for a in deadzone.analyze("arm"):
        t = a.theorem
        assert t is not None and t["no_bound"] is None
        g = t["alpha_sup"] * t["pb_norm"]
        c = g * t["delta_m"] + t["k_e"] * t["d_m"]
        assert t["b_z"] == pytest.approx((c * c / (4 * t["k_e"]) + g * t["eps_m"]) / t["q_min"], rel=1e-12)
        # The paper's corrected form (43), (42): alpha |Pb| c0^2 / (4 Q_min k), c0 / k.
        k = t["k_e"] / g
        c0 = k * t["d_m"] + t["delta_m"]
        assert t["c0"] == pytest.approx(c0, rel=1e-12)
        assert t["b_z"] == pytest.approx(g * c0 * c0 / (4 * t["q_min"] * k), rel=1e-12)
        assert t["b_d"] == pytest.approx(c0 / k, rel=1e-12)
        assert t["derivatives"]["dbz_dgamma"] == 0.0 and t["derivatives"]["dbd_dke"] < 0
        holds = {x["name"]: x["holds"] for x in t["assumptions"]}
        assert holds["zero dynamics stable"] and holds["widths bounded, |d| <= d_M"]
        assert "B_z" in a.theorem_text
    assert deadzone.analyze("flexdamp")[0].theorem["b_z"] == pytest.approx(32.5826, rel=1e-5)


def test_analyze_returns_the_tuning_and_the_margins():
    """The adaptation rate and the robustness margin of docs/tuning.md, beside the analysis."""
    joint = str(EXAMPLES / "robot_joint.toml")
    t = deadzone.analyze(joint)[0].tuning
    assert t["rate"]["auto"] and t["rate"]["lambda"] == 10.0
    assert t["rate"]["lambda_b"] == pytest.approx(11.7267, rel=1e-4)
    r = next(m for m in t["margins"] if m["name"] == "R")
    assert r["below"] == pytest.approx(0.0072, abs=2e-4) and r["above"] is None
    # The recipe's lambda = 1 for the paper's arm.
    for a in deadzone.analyze("arm"):
        assert a.tuning["rate"]["lambda"] == 1.0
        assert "robustness margin" in a.tuning_text

