"""Robot files: the shipped robots, exact round trips, and every validation error and warning."""

from __future__ import annotations

import math
import tomllib
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from peintre.description import (
    REFERENCE_ROBOT,
    ROBOTS_DIR,
    RobotFileWarning,
    load_robot,
    robot_from_toml,
    robot_to_toml,
    save_robot,
    shipped_robots,
)
from peintre.errors import ArgumentTypeError, ConfigError
from peintre.model import PlanarArm

ONE_LINK = "[[link]]\nlength = 1.0\nmass = 2.0\n"


def load_text(tmp_path, text: str, name: str = "robot.toml") -> PlanarArm:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return load_robot(path)


def load_error(tmp_path, text: str) -> ConfigError:
    with pytest.raises(ConfigError) as exc:
        load_text(tmp_path, text)
    e = exc.value
    assert isinstance(e, ValueError)
    assert e.source == str(tmp_path / "robot.toml")
    assert str(e).startswith(str(tmp_path / "robot.toml") + ": ")  # every message names the file
    return e


# -- shipped robots ---------------------------------------------------------------------------
def test_reference_robot_is_exactly_the_default_arm():
    assert REFERENCE_ROBOT.is_file() and REFERENCE_ROBOT.parent == ROBOTS_DIR
    arm = load_robot(REFERENCE_ROBOT)
    default = PlanarArm.default()
    assert arm == default  # bitwise, every field
    for key in ("com", "inertia"):
        assert getattr(arm, key).tobytes() == getattr(default, key).tobytes()
    text = REFERENCE_ROBOT.read_text()
    assert "\ncom" not in text and "\ninertia" not in text  # derived, as in PlanarArm.from_bars


def test_shipped_robots_load_by_name_without_warnings():
    robots = shipped_robots()
    assert {"reference", "planar-7r", "pendulum"} <= set(robots)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name, path in robots.items():
            assert load_robot(name) == load_robot(path) == load_robot(str(path))
    assert load_robot("reference") == PlanarArm.default()


def test_planar_7r_converts_degrees():
    arm = load_robot("planar-7r")
    assert arm.n == 7 and arm.name == "planar-7r"
    assert arm.q_min[0] == math.radians(-170.0) and arm.q_max[1] == math.radians(150.0)
    assert arm.qd_max[0] == math.radians(180.0) == math.pi
    assert arm.tau_max[0] == 120.0 and arm.viscous[0] == 0.2 and arm.coulomb[-1] == 0.01
    assert arm.com[2] == arm.lengths[2] / 2


def test_pendulum():
    arm = load_robot("pendulum")
    assert arm.n == 1 and arm.inertia[0] == pytest.approx((1 + 0.05**2) / 12, rel=1e-15)


def test_missing_file_lists_the_shipped_names(tmp_path):
    with pytest.raises(ConfigError, match=r"no such file; expected a TOML robot file or a shipped robot name") as e:
        load_robot(tmp_path / "nope.toml")
    assert "reference" in str(e.value) and str(tmp_path / "nope.toml") in str(e.value)
    with pytest.raises(ConfigError, match="no such file"):
        load_robot("no-such-robot")
    with pytest.raises(ConfigError, match="is a directory"):
        load_robot(tmp_path)


def test_not_utf8(tmp_path):
    p = tmp_path / "robot.toml"
    p.write_bytes(b'name = "\xff"\n')
    with pytest.raises(ConfigError, match="not UTF-8"):
        load_robot(p)


def test_a_file_takes_precedence_over_a_shipped_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "reference").write_text('name = "mine"\n' + ONE_LINK)
    assert load_robot("reference").name == "mine"


# -- defaults ---------------------------------------------------------------------------------
def test_defaults_match_from_bars_bitwise(tmp_path):
    arm = load_text(tmp_path, "[[link]]\nlength = 0.7\nmass = 3.3\n[[link]]\nlength = 0.3\nmass = 0\nwidth = 0.02\n")
    ref = PlanarArm.from_bars([0.7, 0.3], [3.3, 0.0], width=[0.05, 0.02], name="robot")
    assert arm == ref
    assert arm.inertia[1] == 1e-12  # massless link, as from_bars
    assert arm.name == "robot"  # the file stem when there is no name
    assert arm.gravity.tolist() == [0.0, -9.81]


def test_integers_are_numbers(tmp_path):
    arm = load_text(tmp_path, "gravity = [0, 0]\n[[link]]\nlength = 1\nmass = 2\ntau_max = 5\n")
    assert arm.lengths.tolist() == [1.0] and arm.tau_max.tolist() == [5.0] and arm.gravity.tolist() == [0.0, 0.0]


def test_inf_means_no_limit(tmp_path):
    arm = load_text(tmp_path, ONE_LINK + "q_min = -inf\nq_max = inf\nqd_max = inf\ntau_max = inf\n")
    assert arm == load_text(tmp_path, ONE_LINK)


# -- round trips ------------------------------------------------------------------------------
def custom_arm() -> PlanarArm:
    return PlanarArm(
        lengths=[0.7, 0.45, 0.1 + 0.2],
        masses=[3.1, 0.0, 1.3],
        com=[0.31, -0.05, 0.3],
        inertia=[0.11, 1e-7, 0.02],
        width=[0.05, 0.031, 0.2],
        q_min=[-2.0, -np.inf, -1.0],
        q_max=[2.0, 1.5, np.inf],
        qd_max=[3.0, np.inf, 1e-3],
        tau_max=[np.inf, 10.0, 2.5],
        viscous=[0.0, 0.1, 1 / 3],
        coulomb=[0.05, 0.0, 0.0],
        gravity=[0.3, -9.7],
        name='odd "name" \\ with\ttab and é',
    )


@pytest.mark.parametrize(
    "arm",
    [
        PlanarArm.default(),
        custom_arm(),
        PlanarArm.from_bars([1.0], [1.0], name="one"),
        PlanarArm.from_bars(np.linspace(0.01, 0.1, 50), np.linspace(0.1, 1.0, 50), name="fifty"),
    ],
    ids=["default", "custom", "N=1", "N=50"],
)
def test_round_trip_is_bitwise(tmp_path, arm):
    path = save_robot(arm, tmp_path / "sub" / "arm.toml")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)  # the custom arm has a CoM off its link
        assert load_robot(path) == arm
        assert robot_from_toml(robot_to_toml(arm)) == arm
    assert [p.name for p in (tmp_path / "sub").iterdir()] == ["arm.toml"]  # no temporary file left
    assert tomllib.loads(path.read_text(encoding="utf-8"))["name"] == arm.name


def test_saved_default_arm_omits_derived_values():
    text = robot_to_toml(PlanarArm.default())
    data = tomllib.loads(text)
    assert set(data) == {"name", "gravity", "link"}
    assert set(data["link"][0]) == {"length", "mass", "width"}
    assert "# com = 0.4" in text  # shown as a comment
    custom = tomllib.loads(robot_to_toml(custom_arm()))
    assert custom["link"][1]["com"] == -0.05 and custom["link"][0]["q_min"] == -2.0
    assert "q_min" not in custom["link"][1] and custom["link"][2]["viscous"] == 1 / 3


def test_robot_to_toml_refuses_a_non_arm():
    with pytest.raises(ArgumentTypeError, match="expected a PlanarArm, got dict"):
        robot_to_toml({})  # type: ignore[arg-type]


finite = lambda lo, hi: st.floats(lo, hi, allow_nan=False, allow_infinity=False)  # noqa: E731


@st.composite
def random_arms(draw):
    n = draw(st.integers(1, 8))
    per = lambda s: draw(st.lists(s, min_size=n, max_size=n))  # noqa: E731
    lengths = per(finite(1e-3, 5.0))
    q_lo = per(st.one_of(st.just(-math.inf), finite(-10.0, 0.0)))
    q_hi = per(st.one_of(st.just(math.inf), finite(0.0, 10.0)))
    return PlanarArm(
        lengths=lengths,
        masses=per(finite(0.0, 50.0)),
        com=[draw(finite(0.0, 1.0)) * l for l in lengths],
        inertia=per(finite(1e-9, 10.0)),
        width=per(finite(1e-3, 0.5)),
        q_min=q_lo,
        q_max=q_hi,
        qd_max=per(st.one_of(st.just(math.inf), finite(1e-6, 100.0))),
        tau_max=per(st.one_of(st.just(math.inf), finite(1e-6, 1e4))),
        viscous=per(finite(0.0, 10.0)),
        coulomb=per(finite(0.0, 10.0)),
        gravity=draw(st.sampled_from([(0.0, -9.81), (0.0, 0.0), (9.81, 0.0), (-0.5, -9.79)])),
        name=draw(st.text(max_size=12)),
    )


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_arms())
def test_property_toml_round_trip(arm):
    if not np.any(arm.masses > 0):  # no robot file of a massless arm: refused on the way out, by name
        with pytest.raises(ConfigError, match="masses: every link has zero mass: expected at least one positive"):
            robot_to_toml(arm)
        return
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # random arms have CoM on the link and Earth gravity or none
        assert robot_from_toml(robot_to_toml(arm)) == arm


# -- errors -----------------------------------------------------------------------------------
def test_malformed_toml_reports_line_and_column(tmp_path):
    e = load_error(tmp_path, 'name = "x"\n[[link]]\nlength = 1.0\nmass = abc\n')
    assert "malformed TOML: Invalid value (at line 4, column 8)" in str(e)
    assert "4 | mass = abc" in str(e)  # the offending line is shown
    e = load_error(tmp_path, "[[link]]\nlength = 1.0\nlength = 2.0\n")
    assert "malformed TOML" in str(e) and "line 3" in str(e)


@pytest.mark.parametrize(
    "text, key, hint",
    [
        ('nmae = "x"\n' + ONE_LINK, "nmae", "did you mean 'name'?"),
        ("gravit = [0.0, -9.81]\n" + ONE_LINK, "gravit", "did you mean 'gravity'?"),
        ("links = 1\n", "links", "did you mean 'link'?"),
        ("[[link]]\nlenght = 1.0\nmass = 1.0\n", "link[0].lenght", "did you mean 'length'?"),
        (ONE_LINK + "masses = 1.0\n", "link[0].masses", "did you mean 'mass'?"),
        (ONE_LINK + "qmin_deg = 1.0\n", "link[0].qmin_deg", "did you mean 'q_min_deg'?"),
        (ONE_LINK + "q_min_rad = 1.0\n", "link[0].q_min_rad", "did you mean 'q_min'? (radians are the default unit)"),
        (ONE_LINK + "colour = 1.0\n", "link[0].colour", "Expected one of: length, mass"),
        ("[robot]\nx = 1\n" + ONE_LINK, "robot", "Expected one of: name, gravity, base, base_angle, link"),
    ],
)
def test_unknown_keys_with_did_you_mean(tmp_path, text, key, hint):
    e = load_error(tmp_path, text)
    assert e.key == key
    assert f"unknown key {key.split('.')[-1]!r}" in str(e) and hint in str(e)


def test_unknown_key_message_has_the_line(tmp_path):
    e = load_error(tmp_path, ONE_LINK + "[[link]]\nlength = 1.0\nmass = 1.0\ncom_ = 0.3\n")
    assert e.key == "link[1].com_" and "(line 7)" in str(e) and "did you mean 'com'?" in str(e)


@pytest.mark.parametrize("missing", ["length", "mass"])
def test_missing_required_keys(tmp_path, missing):
    lines = {"length": "length = 1.0", "mass": "mass = 1.0"}
    text = ONE_LINK + "[[link]]\n" + "\n".join(v for k, v in lines.items() if k != missing) + "\n"
    e = load_error(tmp_path, text)
    assert e.key == f"link[1].{missing}"
    assert f"missing required key {missing!r}" in str(e) and "(in the [[link]] table at line 4)" in str(e)


@pytest.mark.parametrize(
    "line, key, got",
    [
        ('length = "1.0"', "link[0].length", "got '1.0' (str)"),
        ("length = true", "link[0].length", "got True (bool)"),
        ("length = [1.0]", "link[0].length", "got [1.0] (list)"),
        ("length = {a = 1}", "link[0].length", "got {'a': 1} (dict)"),
        ("length = 1979-05-27", "link[0].length", "(date)"),
        ("length = nan", "link[0].length", "got nan"),
        ("length = inf", "link[0].length", "got inf"),
        ("length = 0.0", "link[0].length", "got 0.0"),
        ("length = -1", "link[0].length", "got -1"),
    ],
)
def test_bad_length_values(tmp_path, line, key, got):
    e = load_error(tmp_path, f"[[link]]\n{line}\nmass = 1.0\n[[link]]\nlength = 1.0\nmass = 1.0\n")
    assert e.key == key
    assert "expected a positive finite number" in str(e) and got in str(e) and "unit m" in str(e)
    assert "(line 2)" in str(e)


def test_the_last_link_may_have_zero_length(tmp_path):
    """The tip at the last joint (a file whose last link carries no tool point); a negative length is refused."""
    path = tmp_path / "robot.toml"
    path.write_text("[[link]]\nlength = 1.0\nmass = 1.0\n[[link]]\nlength = 0.0\nmass = 0.5\ncom = 0.0\n")
    assert robot_from_toml(path.read_text()).lengths.tolist() == [1.0, 0.0]
    e = load_error(tmp_path, "[[link]]\nlength = 1.0\nmass = 1.0\n[[link]]\nlength = -0.1\nmass = 0.5\n")
    assert e.key == "link[1].length" and "expected a non-negative finite number" in str(e)


@pytest.mark.parametrize(
    "line, key, expected",
    [
        ("mass = -0.1", "link[0].mass", "expected a non-negative finite number, got -0.1; unit kg"),
        ("mass = nan", "link[0].mass", "got nan"),
        ("mass = 'heavy'", "link[0].mass", "got 'heavy' (str)"),
        ("inertia = 0.0", "link[0].inertia", "expected a positive finite number, got 0.0; unit kg m^2"),
        ("inertia = -1e-3", "link[0].inertia", "got -0.001"),
        ("width = 0", "link[0].width", "expected a positive finite number, got 0; unit m"),
        ("com = nan", "link[0].com", "expected a finite number, got nan"),
        ("com = inf", "link[0].com", "expected a finite number, got inf"),
        ("q_min = inf", "link[0].q_min", "expected a finite angle in radians (or -inf for no limit), got inf"),
        ("q_max = nan", "link[0].q_max", "got nan"),
        ("q_max_deg = false", "link[0].q_max_deg", "got False (bool); unit deg"),
        ("qd_max = 0", "link[0].qd_max", "expected a positive number (or inf for no limit), got 0; unit rad/s"),
        ("qd_max_deg = -10", "link[0].qd_max_deg", "got -10; unit deg/s"),
        ("tau_max = -5", "link[0].tau_max", "got -5; unit N m"),
        ("viscous = -1", "link[0].viscous", "expected a non-negative finite number, got -1; unit N m s/rad"),
        ("coulomb = nan", "link[0].coulomb", "got nan; unit N m"),
    ],
)
def test_bad_values(tmp_path, line, key, expected):
    text = "[[link]]\nlength = 1.0\n" + (line + "\n" if line.startswith("mass") else "mass = 1.0\n" + line + "\n")
    e = load_error(tmp_path, text)
    line_no = 3 if line.startswith("mass") else 4
    assert e.key == key and expected in str(e) and f"(line {line_no})" in str(e)


def test_the_bad_value_is_attached(tmp_path):
    assert load_error(tmp_path, "[[link]]\nlength = -2.5\nmass = 1.0\n").value == -2.5
    assert load_error(tmp_path, "[[link]]\nlength = 1.0\nmass = 'x'\n").value == "x"


@pytest.mark.parametrize(
    "text, key, words",
    [
        ('name = "x"\n', "link", "no links: expected at least one [[link]] table"),
        ("link = []\n", "link", "no links"),
        ("[link]\nlength = 1.0\nmass = 1.0\n", "link", "expected an array of tables, written [[link]]"),
        ("link = 3\n", "link", "expected an array of [[link]] tables, got 3"),
        ("link = [1, 2]\n", "link[0]", "expected a table of link parameters, got 1"),
    ],
)
def test_no_links(tmp_path, text, key, words):
    e = load_error(tmp_path, text)
    assert e.key == key and words in str(e)


@pytest.mark.parametrize(
    "limits, key",
    [
        ("q_min = 1.0\nq_max = 0.5", "link[0].q_min"),
        ("q_min_deg = 30\nq_max_deg = 10", "link[0].q_min_deg"),
        ("q_min = 0.5\nq_max_deg = 10", "link[0].q_min"),
    ],
)
def test_q_min_greater_than_q_max(tmp_path, limits, key):
    e = load_error(tmp_path, ONE_LINK + limits + "\n")
    assert e.key == key and "expected q_min <= q_max" in str(e) and " > q_max = " in str(e)


@pytest.mark.parametrize("key", ["q_min", "q_max", "qd_max"])
def test_radians_and_degrees_together_are_rejected(tmp_path, key):
    e = load_error(tmp_path, ONE_LINK + f"{key} = 1.0\n{key}_deg = 50\n")
    assert e.key == f"link[0].{key}_deg"
    assert f"both {key} (rad) and {key}_deg (degrees) are given: units are explicit" in str(e)


def test_degrees_are_converted(tmp_path):
    arm = load_text(tmp_path, ONE_LINK + "q_min_deg = -90\nq_max_deg = 45.5\nqd_max_deg = 360\n")
    assert arm.q_min[0] == -math.pi / 2 and arm.q_max[0] == math.radians(45.5) and arm.qd_max[0] == 2 * math.pi


@pytest.mark.parametrize(
    "g, key, words",
    [
        ("[0.0]", "gravity", "expected 2 numbers [gx, gy] in m/s^2, got [0.0]"),
        ("[0.0, -9.81, 0.0]", "gravity", "expected 2 numbers"),
        ('"down"', "gravity", "got 'down'"),
        ("-9.81", "gravity", "got -9.81"),
        ("[0.0, nan]", "gravity[1]", "expected a finite number, got nan; unit m/s^2"),
        ('[0.0, "g"]', "gravity[1]", "got 'g' (str)"),
        ("[inf, 0.0]", "gravity[0]", "got inf"),
    ],
)
def test_bad_gravity(tmp_path, g, key, words):
    e = load_error(tmp_path, f"gravity = {g}\n" + ONE_LINK)
    assert e.key == key and words in str(e) and "(line 1)" in str(e)


@pytest.mark.parametrize("name", ["3", "true", "['a']"])
def test_name_must_be_a_string(tmp_path, name):
    e = load_error(tmp_path, f"name = {name}\n" + ONE_LINK)
    assert e.key == "name" and "expected a string" in str(e)


# -- warnings ---------------------------------------------------------------------------------
@pytest.mark.parametrize("com", ["-0.1", "1.5"])
def test_com_outside_the_link_warns(tmp_path, com):
    with pytest.warns(RobotFileWarning) as rec:
        arm = load_text(tmp_path, ONE_LINK + f"com = {com}\n")
    assert arm.com[0] == float(com)
    msg = str(rec[0].message)
    assert str(tmp_path / "robot.toml") in msg and "link[0].com" in msg and com in msg
    assert "expected 0 <= com <= length = 1.0 m" in msg and "(line 4)" in msg
    assert rec[0].filename == __file__  # points at the caller, not at peintre


@pytest.mark.parametrize("g", ["[0.0, -1.0]", "[0.0, -98.1]", "[9.95, 0.0]", "[0.0, -9.69]"])
def test_odd_gravity_warns(tmp_path, g):
    with pytest.warns(RobotFileWarning, match=r"gravity: \|g\| = .* m/s\^2 is neither 0 nor Earth's"):
        load_text(tmp_path, f"gravity = {g}\n" + ONE_LINK)


@pytest.mark.parametrize("g", ["[0.0, 0.0]", "[0.0, -9.81]", "[0.0, -9.7]", "[6.93, -6.93]", "[0, 9.9]"])
def test_plausible_gravity_does_not_warn(tmp_path, g):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_text(tmp_path, f"gravity = {g}\n" + ONE_LINK + "com = 0.0\n[[link]]\nlength = 1\nmass = 1\ncom = 1\n")


def test_robot_from_toml_source_and_name():
    arm = robot_from_toml(ONE_LINK, name="given")
    assert arm.name == "given"
    with pytest.raises(ConfigError, match=r"^<string>: link\[0\]\.mass"):
        robot_from_toml("[[link]]\nlength = 1.0\nmass = -1\n")
    with pytest.raises(ConfigError, match=r"^here\.toml: "):
        robot_from_toml("x", source="here.toml")
