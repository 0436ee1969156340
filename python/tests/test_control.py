"""deadzone.control: the compensated controller as a python-control system, closed around
python-control's own model of the arm (written here from docs/scenario.md, eq. (46)), matches
deadzone.run."""

import pathlib

import numpy as np
import pytest

control = pytest.importorskip("control")

import deadzone
import deadzone.control

MGL, I, J, KE = 1.0 * 9.8 * 1.0, 1.5, 0.2, 10.0


def arm(b, ts, d_plus, d_minus):
    """The arm (46) behind the deadzone (10), as a discrete python-control system: input v,
    u = N(v) held over the period, one RK4 step of T_s; output the whole state."""

    def deadzone_(v):
        return v - d_plus if v > d_plus else (v + d_minus if v < -d_minus else 0.0)

    def f(x, u):
        x1, x2, x3, x4 = x
        return np.array([
            x2,
            -(MGL / I) * np.sin(x1) - (KE / I) * (x1 - x3) - (b / I) * (x2 - x4),
            x4,
            (KE / J) * (x1 - x3) + (b / J) * (x2 - x4) + u / J,
        ])

    def update(t, x, v, params):
        u = deadzone_(float(v[0]))
        k1 = f(x, u)
        k2 = f(x + ts / 2 * k1, u)
        k3 = f(x + ts / 2 * k2, u)
        k4 = f(x + ts * k3, u)
        return x + ts / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    return control.NonlinearIOSystem(
        update, lambda t, x, v, p: x, inputs=["v"], outputs=["x1", "x2", "x3", "x4"],
        states=["x1", "x2", "x3", "x4"], dt=ts, name="arm",
    )


@pytest.mark.parametrize("case, b", [("flex", 0.0), ("flexdamp", 0.07)])
def test_interconnect_matches_deadzone_run(case, b):
    scenario = {"case": case, "condition": "dzcomp", "horizon": 4.0}
    reference = deadzone.run(scenario)[0]
    ctl = deadzone.control.controller(scenario)
    ts = ctl.dt
    plant = arm(b, ts, 0.2, 0.2)
    loop = control.interconnect(
        [plant, ctl],
        connections=[["arm.v", "deadzone.v"]] + [[f"deadzone.x{i}", f"arm.x{i}"] for i in range(1, 5)],
        inplist=[], outlist=["arm.x1", "deadzone.v"], outputs=["y", "v"],
    )
    t = reference["t"]
    x0 = np.concatenate([np.zeros(4), ctl.x0])
    resp = control.input_output_response(loop, t, 0, x0, return_x=True)
    y = resp.outputs[0]
    # Rounding differences of two implementations of the same map, no more.
    np.testing.assert_allclose(y, reference["y"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(resp.outputs[1], reference["v"], rtol=0, atol=1e-7)
    # The controller's state holds the width estimates: they follow the library's too.
    dhat_plus = resp.states[4 + ctl.law.rho]
    np.testing.assert_allclose(dhat_plus, reference["dhat_plus"], rtol=0, atol=1e-9)
    assert reference["dhat_plus"][-1] > 0.05  # the widths were being learned


def test_control_law_replays_a_text_plant_whose_output_is_not_its_first_state():
    """The control law of deadzone.control, fed the states of a run of the two-tank plant
    (a text plant, output y = h2, the second state), gives the run's v bit for bit: the
    same normal form by the engine, the same controller step, the same reference model."""

    path = pathlib.Path(__file__).resolve().parents[2] / "examples" / "two_tank.toml"
    runs = deadzone.run(path)
    r = runs["two_tank_dzcomp"]
    np.testing.assert_array_equal(r["y"], r["h2"])
    ctl = deadzone.control.controller(path, run="two_tank_dzcomp")
    law = ctl.law
    assert (law.n, law.rho, list(ctl.input_labels)) == (2, 2, ["h1", "h2"])
    xc = list(law.initial_state)
    steps = 5000
    v = np.empty(steps)
    for k in range(steps):
        x = list(r.x[k])
        v[k] = law.output(r["t"][k], xc, x)
        xc = law.update(r["t"][k], xc, x)
        assert xc[law.rho] == r["dhat_plus"][k + 1] and xc[law.rho + 1] == r["dhat_minus"][k + 1]
    np.testing.assert_array_equal(v, r["v"][:steps])


def test_control_law_refuses_bad_input_naming_it():
    with pytest.raises(ValueError, match='^run: "flex_dzcompp" is not a run of this scenario'):
        deadzone.control.controller("main", run="flex_dzcompp")
    law = deadzone.control.controller("main", run="flex_dzcomp").law
    with pytest.raises(ValueError, match="x: 3 values"):
        law.output(0.0, law.initial_state, [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="controller state"):
        law.update(0.0, [0.0], [0.0] * 4)


@pytest.mark.parametrize("condition", ["robust", "adrc", "pid"])
def test_control_law_refuses_the_robust_family(condition):
    # These controllers have states (observer, identifier, integrator) the paper's discrete
    # map has not: run as a control law they would silently be the uncompensated controller.
    text = f'name = "r"\ncase = "flexdamp"\ncondition = "{condition}"\n'
    with pytest.raises(ValueError, match=f"condition {condition} is not available"):
        deadzone.control.controller(text)


def test_the_docs_say_the_plant_is_discrete_at_t_s_with_a_zero_order_hold():
    for doc in (deadzone.control.__doc__, deadzone.control.controller.__doc__):
        assert "dt = T_s" in doc and "zero-order hold" in doc, doc
    readme = (pathlib.Path(__file__).resolve().parents[1] / "README.md").read_text()
    section = readme.split("## deadzone.control")[1]
    assert "dt = T_s" in section and "zero-order hold" in section


def test_the_readme_example_closes_the_loop_as_deadzone_run():
    """The README's python-control example runs as written, and its loop (a ZOH-sampled
    plant at dt = T_s) is deadzone.run's to rounding."""
    readme = (pathlib.Path(__file__).resolve().parents[1] / "README.md").read_text()
    section = readme.split("## deadzone.control")[1]
    code = section.split("```python\n")[1].split("```")[0]
    scope = {}
    exec(compile(code, "README.md", "exec"), scope)
    ctl, run, resp = scope["ctl"], scope["run"], scope["resp"]
    assert ctl.dt == run.spec["ts"] == 1e-3
    np.testing.assert_allclose(resp.outputs[0], run["y"], rtol=0, atol=1e-12)
    assert abs(run["y"]).max() > 0.1  # the loop tracked something
