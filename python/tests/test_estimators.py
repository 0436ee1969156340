"""The measured world from Python: scenario dicts with sensors, a drive and an estimator run
through the library; the core's estimators and drive (deadzone.Difference, Kalman, Drive)
stepped one sample at a time."""

import math

import pytest

import deadzone

ENCODERS = {
    "channel": [
        {"name": "link encoder", "of": "x1", "counts": 65536, "rate": "x2"},
        {"name": "motor encoder", "of": "x3", "counts": 65536, "rate": "x4"},
    ]
}
BASE = {"case": "flex", "condition": "dzcomp", "horizon": 2.0}


@pytest.mark.parametrize("kind", ["difference", "ekf"])
def test_a_dict_with_sensors_a_drive_and_an_estimator_runs(kind):
    exact = deadzone.run(BASE)[0]
    measured = deadzone.run(
        {**BASE, "sensors": ENCODERS, "actuator": {"delay": 1, "v_max": 8.0}, "estimator": {"kind": kind}}
    )[0]
    assert measured.ok and measured.name == "flex_dzcomp"
    # The controller read the estimate, not the state: the run differs, and tracks.
    assert measured.metrics["rms"] != exact.metrics["rms"]
    assert measured.metrics["rms"] < 10 * exact.metrics["rms"]
    # The drive: the applied command is the one computed a period before, saturated.
    assert abs(measured["v"]).max() <= 8.0
    assert measured["v"][0] == 0.0


@pytest.mark.parametrize(
    "table, words",
    [
        ({"sensors": {"channel": [{"name": "link encoder", "of": "x1", "counts": -4}]}}, "counts"),
        ({"sensors": ENCODERS, "estimator": {"kind": "magic"}}, "kind"),
        ({"sensors": ENCODERS, "actuator": {"v_max": -1.0}}, "v_max"),
    ],
)
def test_bad_sensing_tables_raise_value_error_naming_the_field(table, words):
    with pytest.raises(ValueError, match=words):
        deadzone.run({**BASE, **table})


def test_difference_follows_its_definition():
    wf, ts = 500.0, 1e-3
    a = math.exp(-wf * ts)
    d = deadzone.Difference(wf, ts)
    assert d.pole == a
    assert d.update(0.1) == 0.0  # k = 0: no update
    v1 = a * 0.0 + (1.0 - a) * (0.25 - 0.1) / ts
    assert d.update(0.25) == v1 and v1 > 0.0
    assert d.update(0.2) == a * v1 + (1.0 - a) * (0.2 - 0.25) / ts
    with pytest.raises(ValueError, match="m is not finite"):
        d.update(float("nan"))
    assert d.velocity == a * v1 + (1.0 - a) * (0.2 - 0.25) / ts
    d.reset()
    assert d.update(3.0) == 0.0
    with pytest.raises(ValueError, match="omega_f"):
        deadzone.Difference(-1.0, ts)


def test_drive_delays_and_saturates():
    d = deadzone.Drive(v_max=1.0, delay=2)
    assert [d.command(v) for v in [0.5, -4.0, 0.2, 0.3, 0.0]] == [0.0, 0.0, 0.5, -1.0, 0.2]
    assert d.saturate(-3.0) == -1.0
    with pytest.raises(ValueError, match="v is not finite"):
        d.command(float("inf"))
    with pytest.raises(ValueError, match="delay"):
        deadzone.Drive(delay=9)
    with pytest.raises(ValueError, match="v_max"):
        deadzone.Drive(v_max=0.0)
    assert deadzone.Drive().command(1e300) == 1e300


def test_kalman_is_the_textbook_scalar_filter_and_refuses_bad_input():
    kf = deadzone.Kalman([1.0], [[4.0]])
    kf.predict([1.0], [[1.0]], [[0.0]])
    kf.update([3.0 - 1.0], [[1.0]], [1.0])
    k = 4.0 / 5.0
    # A flipped sign in the gain, the innovation or the covariance changes these.
    assert kf.state == pytest.approx([1.0 + k * 2.0], abs=1e-15)
    assert kf.covariance[0] == pytest.approx([(1.0 - k) * 4.0], abs=1e-15)
    before = (kf.state, kf.covariance)
    with pytest.raises(ValueError, match="r must be finite and > 0"):
        kf.update([1.0], [[1.0]], [0.0])
    with pytest.raises(ValueError, match="q must be finite and >= 0"):
        kf.predict([1.0], [[1.0]], [[-1.0]])
    with pytest.raises(ValueError, match="phi"):
        kf.predict([1.0], [[1.0, 2.0]], [[0.0]])
    with pytest.raises(ValueError, match="phi"):
        kf.predict([1.0], [[float("nan")]], [[0.0]])
    assert (kf.state, kf.covariance) == before
    with pytest.raises(ValueError, match="n"):
        deadzone.Kalman([0.0] * 9, [[1.0] * 9] * 9)


def test_kalman_estimates_an_unmeasured_velocity():
    ts = 1e-2
    kf = deadzone.Kalman([0.0, 0.0], [[1.0, 0.0], [0.0, 10.0]])
    for k in range(1, 500):
        x = kf.state
        kf.predict([x[0] + ts * x[1], x[1]], [[1.0, ts], [0.0, 1.0]], [[0.0, 0.0], [0.0, 1e-6]])
        kf.update([3.0 * k * ts - kf.state[0]], [[1.0, 0.0]], [1e-4])
    assert kf.state[1] == pytest.approx(3.0, abs=1e-2)
    assert kf.n == 2
