"""deadzone.Controller: the core controller stepped from Python."""

import re

import pytest

import deadzone


def test_fixed_inverse_as_in_the_core_doc_example():
    c = deadzone.Controller([4.0, 4.0], [2.0, 1.0], mode="fixed", dhat0=(0.1, 0.2))
    s = c.step([0.0, 0.0], [0.0, 0.0], alpha=2.0, beta=-1.0, r_d=1.0, ts=1e-3)
    # r = -F xi + r_d = 1, w = (r - beta)/alpha = 1, v = w + dhat+ (w > 0) = 1.1
    assert (s.r, s.w, s.v) == (1.0, 1.0, 1.1)
    assert s.dhat == (0.1, 0.2) and c.dhat == (0.1, 0.2)


def test_adaptive_update_follows_eq_34():
    gamma, k_e, ts, alpha = 2.0, 0.5, 1e-3, 3.0
    c = deadzone.Controller([1.0, 2.0], [0.5, 0.25], gamma=(gamma, gamma), k_e=k_e, dhat0=(0.1, 0.1))
    xi, zm = [0.2, -0.1], [0.0, 0.0]
    s = c.step(xi, zm, alpha=alpha, beta=0.0, r_d=0.0, ts=ts)
    # w = (-(1*0.2 + 2*(-0.1)) - 0)/3 = 0: the crisp basis gives X = (1, 0) for w >= 0.
    sigma = 0.2 * 0.5 + (-0.1) * 0.25
    norm = (0.2**2 + 0.1**2) ** 0.5
    assert s.sigma == pytest.approx(sigma)
    expected_plus = 0.1 + ts * (-alpha * gamma * 1.0 * sigma - gamma * k_e * norm * 0.1)
    expected_minus = 0.1 + ts * (-gamma * k_e * norm * 0.1)
    assert c.dhat == pytest.approx((expected_plus, expected_minus), rel=1e-14)
    # A sign error in the law would move dhat+ the other way.
    assert c.dhat[0] < 0.1


def test_refused_step_raises_and_keeps_the_state():
    c = deadzone.Controller([1.0], [1.0], dhat0=(0.2, 0.2))
    with pytest.raises(ValueError):
        c.step([float("nan")], [0.0], alpha=1.0, beta=0.0, r_d=0.0, ts=1e-3)
    with pytest.raises(ValueError, match="xi"):
        c.step([0.0, 0.0], [0.0], alpha=1.0, beta=0.0, r_d=0.0, ts=1e-3)
    assert c.dhat == (0.2, 0.2)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(f=[1.0, 2.0], pb=[1.0]), "pb"),
        (dict(f=[1.0] * 7, pb=[1.0] * 7), "relative degree"),
        (dict(f=[1.0], pb=[1.0], mode="magic"), "mode"),
        (dict(f=[1.0], pb=[1.0], membership="tanh"), "epsilon"),
        (dict(f=[1.0], pb=[1.0], gamma=(-1.0, 1.0)), "gamma"),
    ],
)
def test_bad_parameters_raise_value_error(kwargs, words):
    with pytest.raises(ValueError, match=words):
        deadzone.Controller(**kwargs)


@pytest.mark.parametrize(
    "xi, zm, message",
    [
        ([0.0], [0.0, 0.0], "xi: 1 values where the relative degree is 2"),
        ([0.0, 0.0], [0.0, 0.0, 0.0], "zm: 3 values where the relative degree is 2"),
    ],
)
def test_a_wrong_length_raises_value_error_naming_the_vector(xi, zm, message):
    c = deadzone.Controller([1.0, 2.0], [0.5, 0.25], dhat0=(0.2, 0.2))
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        c.step(xi, zm, alpha=1.0, beta=0.0, r_d=0.0, ts=1e-3)
    assert c.dhat == (0.2, 0.2)
    with pytest.raises(ValueError, match=r"^pb: 1 values where f has 2$"):
        deadzone.Controller([1.0, 2.0], [0.5])


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(mode="magic"), 'mode: "magic" is not one of "adaptive", "fixed", "off"'),
        (dict(membership="fuzzy"), 'membership: "fuzzy" is not one of "crisp", "tanh"'),
        (dict(d_max=(-1.0, 1.0)), "d_max: d_max[0] must be finite and > 0, got -1"),
    ],
)
def test_a_bad_keyword_raises_value_error_naming_it(kwargs, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        deadzone.Controller([1.0], [1.0], **kwargs)
