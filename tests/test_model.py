"""PlanarArm: the reference values, every validation path, value semantics, with_payload."""

from __future__ import annotations

import math

import numpy as np
import pytest

from peintre.errors import ConfigError, PeintreError
from peintre.model import LINK_FIELDS, PlanarArm, bar_inertia, check_value

BASE = {"lengths": [0.5, 0.4], "masses": [1.0, 2.0], "com": [0.25, 0.2], "inertia": [0.02, 0.03]}


def make(**changes):
    return PlanarArm(**{**BASE, **changes})


def test_default_is_the_study_table():
    arm = PlanarArm.default()
    assert arm.name == "peintre-4r" and arm.n == 4
    assert arm.lengths.tolist() == [0.8, 0.6, 0.4, 0.2]
    assert arm.masses.tolist() == [4.0, 3.0, 2.0, 1.0]
    assert arm.width.tolist() == [0.05] * 4
    assert arm.com.tolist() == [0.4, 0.3, 0.2, 0.1]
    expected = [m * (l * l + 0.05 * 0.05) / 12 for l, m in zip([0.8, 0.6, 0.4, 0.2], [4, 3, 2, 1], strict=True)]
    assert np.allclose(arm.inertia, expected, rtol=1e-15, atol=0)
    assert arm.inertia[0] == pytest.approx(0.2141666666666667, rel=1e-15)
    assert arm.gravity.tolist() == [0.0, -9.81]
    assert np.all(arm.q_min == -np.inf) and np.all(arm.q_max == np.inf)
    assert np.all(arm.qd_max == np.inf) and np.all(arm.tau_max == np.inf)
    assert np.all(arm.viscous == 0) and np.all(arm.coulomb == 0)
    assert arm.reach == pytest.approx(2.0, abs=1e-15)


def test_bar_inertia_closed_form():
    assert float(bar_inertia(12.0, 1.0, 0.0)) == 1.0
    assert float(bar_inertia(6.0, 1.0, 1.0)) == 1.0  # 6 (1 + 1) / 12
    assert bar_inertia([1.0, 2.0], [1.0, 1.0], 0.0).tolist() == [1 / 12, 2 / 12]


def test_from_bars_defaults_and_massless_link():
    arm = PlanarArm.from_bars([1.0, 0.5], [12.0, 0.0], width=1.0)
    assert arm.com.tolist() == [0.5, 0.25]
    assert arm.inertia[0] == 2.0  # 12 (1 + 1) / 12
    assert arm.inertia[1] == 1e-12  # massless bar: tiny positive inertia keeps M definite
    arm = PlanarArm.from_bars([1.0, 0.5], [1.0, 1.0], width=[0.1, 0.2], q_max=[1.0, 2.0], name="w")
    assert arm.width.tolist() == [0.1, 0.2] and arm.q_max.tolist() == [1.0, 2.0] and arm.name == "w"


def test_scalars_broadcast_to_every_link():
    arm = make(width=0.1, viscous=0.5, tau_max=10.0)
    assert arm.width.tolist() == [0.1, 0.1]
    assert arm.viscous.tolist() == [0.5, 0.5]
    assert arm.tau_max.tolist() == [10.0, 10.0]
    assert PlanarArm(lengths=1.0, masses=1.0, com=0.5, inertia=0.1).n == 1


# -- validation: every path of PlanarArm.__post_init__ ---------------------------------------
def raises(match: str, **changes) -> ConfigError:
    with pytest.raises(ConfigError, match=match) as exc:
        make(**changes)
    assert isinstance(exc.value, ValueError) and isinstance(exc.value, PeintreError)
    return exc.value


@pytest.mark.parametrize("bad", [0.0, -0.5, float("nan"), float("inf"), -float("inf")])
def test_non_positive_or_non_finite_length(bad):
    e = raises(r"lengths\[0\]: expected a positive finite number", lengths=[bad, 0.5])
    assert e.key == "lengths[0]" and (e.value == bad or math.isnan(e.value))


@pytest.mark.parametrize("bad", [-0.5, float("nan"), float("inf")])
def test_the_last_link_may_have_zero_length_but_no_less(bad):
    arm = PlanarArm.from_bars([0.5, 0.0], [1.0, 1.0]).replace(com=[0.25, 0.1], inertia=[0.02, 0.01])
    assert arm.lengths.tolist() == [0.5, 0.0] and arm.reach == 0.5
    e = raises(r"lengths\[1\]: expected a non-negative finite number", lengths=[0.5, bad])
    assert e.key == "lengths[1]"


@pytest.mark.parametrize("bad", [-1e-9, -2.0, float("nan"), float("inf")])
def test_negative_or_non_finite_mass(bad):
    e = raises(r"masses\[0\]: expected a non-negative finite number", masses=[bad, 1.0])
    assert e.key == "masses[0]"


def test_zero_mass_is_allowed():
    assert make(masses=[0.0, 1.0]).masses[0] == 0.0


@pytest.mark.parametrize("bad", [0.0, -0.01, float("nan"), float("inf")])
def test_non_positive_inertia(bad):
    e = raises(r"inertia\[1\]: expected a positive finite number", inertia=[0.1, bad])
    assert e.key == "inertia[1]"


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_non_finite_com(bad):
    raises(r"com\[0\]: expected a finite number", com=[bad, 0.1])


def test_negative_width():
    raises(r"width\[0\]: expected a positive finite number", width=[-0.01, 0.1])


def test_limits_rules():
    raises(r"q_min\[0\]: expected a finite angle in radians \(or -inf for no limit\), got inf", q_min=[np.inf, 0])
    raises(r"q_max\[1\]: expected a finite angle in radians \(or inf for no limit\), got -inf", q_max=[1, -np.inf])
    raises(r"qd_max\[0\]: expected a positive number \(or inf for no limit\), got 0.0", qd_max=[0.0, 1.0])
    raises(r"tau_max\[1\]: expected a positive number", tau_max=[1.0, -5.0])
    raises(r"tau_max\[0\]: expected a positive number .*nan", tau_max=[float("nan"), 1.0])
    raises(r"viscous\[0\]: expected a non-negative", viscous=[-0.1, 0.0])
    raises(r"coulomb\[1\]: expected a non-negative", coulomb=[0.0, -0.1])


def test_q_min_greater_than_q_max():
    e = raises(r"q_min\[1\]: q_min = 1.0 > q_max = 0.5: expected q_min <= q_max", q_min=[-1, 1.0], q_max=[1, 0.5])
    assert e.key == "q_min[1]" and e.value == 1.0
    assert make(q_min=[0.3, -1.0], q_max=[0.3, 1.0]).q_min[0] == 0.3  # equal limits are allowed


@pytest.mark.parametrize("key", ["masses", "com", "inertia", "width", "q_min", "viscous"])
def test_arrays_of_different_lengths(key):
    e = raises(rf"{key}: expected 2 values \(one per link, as many as lengths\), got 3", **{key: [0.1, 0.2, 0.3]})
    assert e.key == key


@pytest.mark.parametrize(
    "changes, match",
    [
        ({"lengths": "abc"}, r"lengths: expected an array of numbers, got 'abc'"),
        ({"lengths": []}, r"lengths: expected at least one link, got 0"),
        ({"masses": ["a", "b"]}, r"masses: expected numbers, got \['a', 'b'\]"),
        ({"com": [None, 0.2]}, r"com\[0\]: expected a finite number, got nan"),
        ({"inertia": {"a": 1}}, r"inertia: expected"),
        ({"com": None}, r"com: is required"),
        ({"inertia": None}, r"inertia: is required"),
        ({"name": 3}, r"name: expected a string, got 3"),
    ],
    ids=["lengths-str", "no-links", "masses-str", "com-none-entry", "dict", "com-missing", "inertia-missing", "name"],
)
def test_wrong_types(changes, match):
    raises(match, **changes)


def test_masses_required():
    with pytest.raises(TypeError):
        PlanarArm(lengths=[1.0], com=[0.5], inertia=[0.1])  # type: ignore[call-arg]
    with pytest.raises(ConfigError, match="masses: is required"):
        PlanarArm(lengths=[1.0], masses=None, com=[0.5], inertia=[0.1])


@pytest.mark.parametrize(
    "g, match",
    [
        ([0.0, -9.81, 0.0], r"gravity: expected 2 finite numbers \(gx, gy\) in m/s\^2"),
        ([-9.81], r"gravity: expected 2 finite numbers"),
        ([0.0, float("nan")], r"gravity: expected 2 finite numbers"),
        ([float("inf"), 0.0], r"gravity: expected 2 finite numbers"),
        ("down", r"gravity: expected 2 numbers, got 'down'"),
    ],
)
def test_bad_gravity(g, match):
    e = raises(match, gravity=g)
    assert e.key == "gravity"


def test_gravity_values():
    assert make(gravity=(0.0, 0.0)).gravity.tolist() == [0.0, 0.0]
    assert make(gravity=np.array([1.0, -9.0])).gravity.tolist() == [1.0, -9.0]


def test_from_bars_length_mismatch():
    with pytest.raises(ConfigError, match="lengths has 2 values but masses has 3: expected one per link"):
        PlanarArm.from_bars([1.0, 1.0], [1.0, 1.0, 1.0])


def test_check_value_rules():
    assert check_value(1, "positive") is None
    assert check_value(np.float32(2.0), "positive") is None
    assert check_value(True, "positive") == "expected a positive finite number, got True (bool)"
    assert check_value("1", "finite") == "expected a finite number, got '1' (str)"
    assert check_value([1.0], "finite") == "expected a finite number, got [1.0] (list)"
    assert check_value(float("nan"), "nonnegative") == "expected a non-negative finite number, got nan"
    assert check_value(-math.inf, "angle_min") is None and check_value(math.inf, "angle_min") is not None
    assert check_value(math.inf, "positive_or_inf") is None and check_value(0, "positive_or_inf") is not None
    assert check_value(0.0, "nonnegative") is None and check_value(0.0, "positive") is not None


# -- value semantics --------------------------------------------------------------------------
def test_arrays_are_read_only_copies():
    lengths = np.array([0.5, 0.4])
    arm = make(lengths=lengths)
    lengths[0] = 9.0
    assert arm.lengths[0] == 0.5
    for key in LINK_FIELDS:
        with pytest.raises(ValueError):
            getattr(arm, key)[0] = 1.0
    with pytest.raises(ValueError):
        arm.gravity[0] = 1.0
    with pytest.raises(AttributeError):
        arm.lengths = np.ones(2)  # type: ignore[misc]


def test_equality_and_hash():
    assert make() == make()
    assert make() != make(name="other")
    assert make() != make(masses=[1.0, 2.000000001])
    assert make() != make(gravity=(0.0, -9.8))
    assert make() != PlanarArm.from_bars([0.5, 0.4], [1.0, 2.0])
    assert (make() == "arm") is False
    with pytest.raises(TypeError):
        hash(make())


def test_replace_validates_again():
    arm = make()
    assert arm.replace(masses=[3.0, 4.0]).masses.tolist() == [3.0, 4.0]
    with pytest.raises(ConfigError, match=r"masses\[1\]"):
        arm.replace(masses=[3.0, -4.0])
    with pytest.raises(ConfigError, match="masses: expected 2 values"):
        arm.replace(masses=[3.0])


def test_repr_names_every_field():
    text = repr(PlanarArm.default())
    for key in (*LINK_FIELDS, "gravity", "name='peintre-4r'", "n=4"):
        assert key in text


# -- with_payload -----------------------------------------------------------------------------
def test_with_payload_at_the_tip_hand_computation():
    arm = PlanarArm.default()
    new = arm.with_payload(0.5)
    # last link: m = 1, l = 0.2, c = 0.1, I = (0.04 + 0.0025) / 12; payload 0.5 kg at d = 0.2
    i_c = (0.04 + 0.0025) / 12
    c_new = (1.0 * 0.1 + 0.5 * 0.2) / 1.5  # 0.1333...
    i_new = i_c + 1.0 * (0.1 - c_new) ** 2 + 0.5 * (0.2 - c_new) ** 2  # parallel axis
    assert new.masses[-1] == 1.5
    assert new.com[-1] == pytest.approx(c_new, rel=1e-15)
    assert new.inertia[-1] == pytest.approx(i_new, rel=1e-14)
    assert new.inertia[-1] == pytest.approx(0.0035416666666666 + 0.0033333333333333, rel=1e-12)
    # inertia about the last joint is additive: I_c + m c^2 + m_p d^2 == I_new + (m + m_p) c_new^2
    assert new.inertia[-1] + 1.5 * new.com[-1] ** 2 == pytest.approx(i_c + 0.1**2 + 0.5 * 0.2**2, rel=1e-14)
    # other links and parameters unchanged
    assert np.array_equal(new.masses[:-1], arm.masses[:-1]) and np.array_equal(new.inertia[:-1], arm.inertia[:-1])
    assert np.array_equal(new.lengths, arm.lengths) and new.name == "peintre-4r+0.5kg"
    assert arm.masses[-1] == 1.0  # the original arm is untouched


def test_with_payload_at_an_offset_and_zero_payload():
    arm = make()
    new = arm.with_payload(2.0, offset=0.0)  # at the last joint
    c_new = (2.0 * 0.2 + 2.0 * 0.0) / 4.0
    assert new.com[-1] == pytest.approx(c_new, rel=1e-15)
    assert new.inertia[-1] == pytest.approx(0.03 + 2.0 * 0.1**2 + 2.0 * 0.1**2, rel=1e-14)
    same = arm.with_payload(0.0)
    assert np.array_equal(same.masses, arm.masses) and np.array_equal(same.inertia, arm.inertia)
    massless = PlanarArm.from_bars([1.0], [0.0])
    assert massless.with_payload(0.0) is massless


@pytest.mark.parametrize("bad", [-1.0, float("nan"), "1", True])
def test_with_payload_rejects_bad_mass(bad):
    with pytest.raises(ConfigError, match="payload: expected a non-negative finite number"):
        PlanarArm.default().with_payload(bad)
