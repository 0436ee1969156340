"""deadzone.run: the acceptance table of `main`, named signals, failures, bad input, the GIL."""

import math
import threading
import time

import numpy as np
import pytest

import deadzone

# The acceptance table of the `main` scenario (docs/scenario.md): RMS e, RMS e over the
# last 20 %, max |e|, final dhat+, final dhat-; to the significant digits given there.
ACCEPTANCE = {
    "flex_nodz": ((5.285e-05, 4.749e-05, 8.608e-05), (0.0, 0.0), 4),
    "flex_dz": ((1.01e-02, 1.03e-02, 1.07e-02), (0.0, 0.0), 3),
    "flex_dzcomp": ((1.161e-03, 3.610e-05, 6.423e-03), (0.1982, 0.1989), 4),
    "flexdamp_nodz": ((1.825e-06, 1.654e-06, 2.964e-06), (0.0, 0.0), 4),
    "flexdamp_dz": ((3.574e-04, 3.633e-04, 3.755e-04), (0.0, 0.0), 4),
    "flexdamp_dzcomp": ((4.106e-05, 1.154e-06, 2.379e-04), (0.1985, 0.1988), 4),
}


def agrees(value, expected, digits):
    """`value` rounds to `expected` at `digits` significant digits."""
    if expected == 0.0:
        return abs(value) < 1e-12
    scale = 10.0 ** (math.floor(math.log10(abs(expected))) - digits + 1)
    return abs(value - expected) <= 0.5 * scale * (1 + 1e-9)


@pytest.fixture(scope="module")
def main_runs():
    return deadzone.run("main")


def test_main_reproduces_the_acceptance_table(main_runs):
    assert [r.name for r in main_runs] == list(ACCEPTANCE)
    for r in main_runs:
        (rms, last20, max_abs), (dp, dm), digits = ACCEPTANCE[r.name]
        m = r.metrics
        assert r.ok, r.failure
        for key, expected, d in [
            ("rms", rms, digits),
            ("rms_last20", last20, digits),
            ("max_abs", max_abs, digits),
            ("final_dhat_plus", dp, 4),
            ("final_dhat_minus", dm, 4),
        ]:
            assert agrees(m[key], expected, d), (r.name, key, m[key], expected)


def test_signals_are_named_arrays_of_one_length(main_runs):
    r = main_runs["flex_dzcomp"]
    n = len(r["t"])
    assert n == 72001  # 72 s at 1 ms, both ends
    assert r["t"][1] - r["t"][0] == pytest.approx(1e-3)
    for name in ["y", "zm1", "w", "v", "u", "dhat_plus", "dhat_minus", "x1", "x4"]:
        assert r[name].shape == (n,), name
    assert r.x.shape == (n, 4) and r.ztilde.shape == (n, 4)
    np.testing.assert_array_equal(r.x[:, 0], r["x1"])
    # For the arm the output is the link angle.
    np.testing.assert_array_equal(r["y"], r["x1"])
    assert r.spec["signals"]["output"]["name"] == "y"
    # The metrics agree with the signals they are computed from.
    e = r.error
    assert np.sqrt(np.mean(e**2)) == pytest.approx(r.metrics["rms"], rel=1e-12)
    assert r["dhat_plus"][-1] == pytest.approx(r.metrics["final_dhat_plus"], rel=1e-3)


def test_a_dict_and_toml_text_give_the_same_run():
    as_dict = {"name": "short", "case": "flexdamp", "condition": "dzcomp", "horizon": 2.0}
    as_text = 'name = "short"\ncase = "flexdamp"\ncondition = "dzcomp"\nhorizon = 2.0\n'
    a, b = deadzone.run(as_dict), deadzone.run(as_text)
    assert len(a) == len(b) == 1
    np.testing.assert_array_equal(a[0]["v"], b[0]["v"])
    assert a[0].metrics == b[0].metrics


def test_a_path_is_read(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('case = "flex"\ncondition = "nodz"\nhorizon = 0.5\n')
    runs = deadzone.run(p)
    assert runs[0].name == "flex_nodz" and len(runs[0]["t"]) == 501
    assert deadzone.run(str(p))[0].metrics == runs[0].metrics


@pytest.mark.parametrize(
    "scenario, words",
    [
        ({"sim": {"ts": -1.0}}, "sim.ts"),
        ({"case": "flexx"}, "flexx"),
        ({"deadzone": {"d_plus": "wide"}}, "d_plus"),
        ({"unknown_table": {"a": 1}}, "unknown_table"),
        ("[sim]\nts = \n", "line"),
        ("paperr", None),
    ],
)
def test_bad_input_raises_value_error_naming_the_field(scenario, words):
    with pytest.raises(ValueError) as info:
        deadzone.run(scenario)
    if words:
        assert words in str(info.value)


def test_a_parse_error_is_said_once():
    """The TOML parser's message (which ends in a newline) was repeated as its own cause."""
    with pytest.raises(ValueError) as info:
        deadzone.run("[sim]\nts = \n")
    message = str(info.value)
    assert message.count("TOML parse error") == 1, message


def test_a_run_that_diverges_is_returned_failed_with_what_it_reached():
    # An unstable design: poles in the right half plane.
    s = {"case": "flexdamp", "condition": "nodz", "design": {"poles": [2.0, 3.0, 4.0]}}
    try:
        runs = deadzone.run(s)
    except ValueError as e:  # a design the scenario refuses is also a clear answer
        assert "poles" in str(e)
        return
    r = runs[0]
    assert r.status == "failed" and r.failure
    assert 0 < len(r["t"]) < 72001


def test_the_gil_is_released_during_a_run():
    """A Python thread keeps counting while a run computes: with the GIL held for the whole
    native call it would stop (its rate during the call would be about zero)."""
    ticks = 0
    done = threading.Event()

    def count():
        nonlocal ticks
        while not done.is_set():
            ticks += 1

    t = threading.Thread(target=count)
    t.start()
    t0, k0 = time.perf_counter(), ticks
    time.sleep(0.2)
    t1, k1 = time.perf_counter(), ticks
    deadzone.run({"case": "flex", "condition": ["nodz", "dz", "dzcomp"], "horizon": 300.0})
    t2, k2 = time.perf_counter(), ticks
    done.set()
    t.join()
    alone = (k1 - k0) / (t1 - t0)
    during = (k2 - k1) / (t2 - t1)
    assert t2 - t1 > 0.05, "the run is too short to tell"
    assert during > 0.1 * alone, (during, alone)


TEXT_PLANT = """
name = "motor"
horizon = 1.0
condition = "dzcomp"
[model]
name = "motor"
states = ["theta", "omega"]
f = ["omega", "-omega"]
g = ["0", "1"]
h = "theta"
output = "angle"
input = "voltage"
"""


def test_a_plants_own_names_and_the_runs_names_are_keys():
    runs = deadzone.run(TEXT_PLANT)
    assert runs.keys() == ["motor_dzcomp"]
    r = runs["motor_dzcomp"]
    assert np.array_equal(r["angle"], r["y"]) and np.array_equal(r["voltage"], r["u"])
    assert {"t", "y", "u", "angle", "voltage", "theta", "omega"} <= set(r.keys())
    with pytest.raises(KeyError, match="angle"):
        r["nope"]


def test_a_path_without_toml_is_read_as_a_path(tmp_path):
    f = tmp_path / "scenario"
    f.write_text('name = "p"\ncase = "flex"\ncondition = "nodz"\nhorizon = 0.01\n')
    assert deadzone.run(str(f)).keys() == ["flex_nodz"]
    with pytest.raises(FileNotFoundError):
        deadzone.run(str(tmp_path / "missing"))
    with pytest.raises(ValueError, match="not a built-in scenario"):
        deadzone.run("paperr")


def test_a_dict_takes_numpy_values_and_names_a_field_that_is_not_finite():
    base = {"case": "flex", "condition": "nodz", "horizon": 0.01}
    runs = deadzone.run(
        {**base, "x0": np.zeros(4), "deadzone": {"d_plus": np.float32(0.25)}, "sim": {"substeps": np.int64(2)}}
    )
    assert runs.keys() == ["flex_nodz"]
    assert runs[0].spec["substeps"] == 2
    with pytest.raises(ValueError, match=r"^deadzone.d_plus: must be finite, got nan"):
        deadzone.run({**base, "deadzone": {"d_plus": float("nan")}})
    with pytest.raises(ValueError, match=r"^x0\[1\]: must be finite"):
        deadzone.run({**base, "x0": [0.0, np.inf, 0.0, 0.0]})


@pytest.mark.parametrize(
    "fields, message",
    [
        # An unknown key: its path and the keys its table knows.
        ({"deadzone": {"d_pluss": 0.2}}, "deadzone.d_pluss: unknown field `d_pluss`, expected `d_plus` or `d_minus`"),
        ({"horizonn": 1.0}, "horizonn: unknown field `horizonn`, expected one of `name`, `case`"),
        # A value of the wrong type, in a list too.
        ({"horizon": "ten"}, 'horizon: invalid type: string "ten", expected f64'),
        ({"flex": {"F": [1.0, "a", 1.0, 1.0]}}, 'flex.F[1]: invalid type: string "a", expected f64'),
        ({"case": ["flex", "stiff"]}, "case: unknown variant `stiff`, expected `flex` or `flexdamp`"),
        ({"x0": [0.0, [1.0], 0.0, 0.0]}, "x0[1]: invalid type: sequence, expected f64"),
        # In an array of tables, and in a table of one of its elements.
        (
            {"montecarlo": {"runs": 2, "vary": [
                {"field": "deadzone.d_plus", "uniform": [0.1, 0.2]},
                {"field": "plant.I", "normal": {"mean": 1.5, "sdd": 0.1}},
            ]}},
            "montecarlo.vary[1].normal.sdd: unknown field `sdd`",
        ),
        (
            {"montecarlo": {"runs": 2, "vary": [
                {"field": "deadzone.d_plus", "uniform": [0.1, 0.2]},
                {"field": "deadzone.d_minus", "uniform": [0.1, "wide"]},
            ]}},
            'montecarlo.vary[1].uniform[1]: invalid type: string "wide", expected f64',
        ),
    ],
)
def test_a_dict_names_a_bad_key_or_value_by_its_path(fields, message):
    """Not by a line and column of the TOML text the dict was turned into, which the user
    never wrote ("TOML parse error at line 5, column 1")."""
    base = {"case": "flex", "condition": "nodz", "horizon": 0.01}
    for call in (deadzone.run, deadzone.analyze, deadzone.compare):
        with pytest.raises(ValueError) as info:
            call({**base, **fields})
        text = str(info.value)
        assert text.startswith(message), text
        assert "TOML" not in text and "line" not in text, text
    # TOML text keeps the parser's line and column: that text is the user's.
    with pytest.raises(ValueError, match="line 2, column 1"):
        deadzone.run("horizon = 0.01\nhorizonn = 1.0\n")
