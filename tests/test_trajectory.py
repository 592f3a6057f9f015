"""Trajectories: analytic derivatives against central differences, boundary values, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fd import max_abs_diff, time_derivative_fd
from peintre.errors import ConfigError, ShapeError
from peintre.trajectory import TIMING_LAWS, Circle, JointSpline, Line, Polyline, TimingLaw

REST_TO_REST = ("cubic", "quintic", "trapezoidal")


def interior_times(T: float, n: int = 97, avoid: tuple[float, ...] = ()) -> np.ndarray:
    """Times strictly inside (0, T), at least 1e-4 T away from the switching instants ``avoid``."""
    t = np.linspace(0.0, T, n + 2)[1:-1]
    for a in avoid:
        t = t[np.abs(t - a) > 1e-4 * T]
    return t


def switch_times(law: TimingLaw, T: float) -> tuple[float, ...]:
    return (law.blend * T, (1 - law.blend) * T) if law.kind == "trapezoidal" else ()


def assert_derivatives(evaluate, t: np.ndarray, tol_v: float, tol_a: float) -> None:
    """velocity = d/dt position and acceleration = d/dt velocity, by central differences (h = 1e-6)."""
    _, v, a = evaluate(t)
    v_fd = time_derivative_fd(lambda s: evaluate(s)[0], t)
    a_fd = time_derivative_fd(lambda s: evaluate(s)[1], t)
    assert max_abs_diff(v, v_fd) <= tol_v
    assert max_abs_diff(a, a_fd) <= tol_a


# -- timing laws ------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", TIMING_LAWS)
def test_timing_law_end_values(kind):
    s, sd, sdd = TimingLaw(kind).evaluate(np.array([0.0, 1.0]))
    assert s.tolist() == [0.0, 1.0]
    if kind in REST_TO_REST:
        assert np.all(sd == 0.0)
    else:
        assert sd.tolist() == [1.0, 1.0]
    if kind == "quintic":
        assert np.all(sdd == 0.0)


@pytest.mark.parametrize("kind", TIMING_LAWS)
@pytest.mark.parametrize("blend", [0.1, 0.25, 0.5])
def test_timing_law_derivatives_match_finite_differences(kind, blend):
    law = TimingLaw(kind, blend=blend)
    tau = interior_times(1.0, avoid=switch_times(law, 1.0))
    assert_derivatives(law.evaluate, tau, 1e-8, 1e-7)


@pytest.mark.parametrize("kind", REST_TO_REST)
def test_rest_to_rest_laws_are_monotone_and_bounded(kind):
    s, sd, _ = TimingLaw(kind).evaluate(np.linspace(0, 1, 1001))
    assert np.all(np.diff(s) >= 0) and np.all(sd >= 0)
    assert s.min() == 0.0 and s.max() == 1.0


def test_timing_laws_hold_at_rest_outside_the_interval():
    for kind in TIMING_LAWS:
        s, sd, sdd = TimingLaw(kind).evaluate(np.array([-1.0, -1e-9, 1 + 1e-9, 3.0]))
        assert s.tolist() == [0.0, 0.0, 1.0, 1.0]
        assert np.all(sd == 0.0) and np.all(sdd == 0.0)


def test_known_values_of_the_polynomial_laws():
    s, sd, sdd = TimingLaw("cubic").evaluate(np.array([0.5]))
    assert (s[0], sd[0], sdd[0]) == (0.5, 1.5, 0.0)
    s, sd, sdd = TimingLaw("quintic").evaluate(np.array([0.5]))
    assert (s[0], sd[0], sdd[0]) == (0.5, 1.875, 0.0)
    # quintic peak acceleration 10 / sqrt(3) at tau = (3 - sqrt 3) / 6
    tau = (3 - math.sqrt(3)) / 6
    assert TimingLaw("quintic").evaluate(np.array([tau]))[2][0] == pytest.approx(10 / math.sqrt(3), rel=1e-12)


@pytest.mark.parametrize("blend", [0.05, 0.2, 0.25, 1 / 3, 0.5])
def test_trapezoidal_profile_is_continuous_with_the_right_cruise_speed(blend):
    law = TimingLaw("trapezoidal", blend=blend)
    s, sd, sdd = law.evaluate(np.array([blend / 2, 0.5, 1 - blend / 2]))
    assert sd[1] == pytest.approx(1 / (1 - blend), rel=1e-12)  # cruise speed
    assert sdd[0] == pytest.approx(1 / (blend * (1 - blend)), rel=1e-12)
    assert sdd[2] == pytest.approx(-1 / (blend * (1 - blend)), rel=1e-12)
    for b in (blend, 1 - blend):  # s and sd are continuous at the switches
        left, right = law.evaluate(np.array([b - 1e-12, b + 1e-12]))[:2]
        assert abs(left[1] - left[0]) <= 1e-9 and abs(right[1] - right[0]) <= 1e-9
    assert law.evaluate(np.array([0.5]))[0][0] == pytest.approx(0.5, abs=1e-15)


@pytest.mark.parametrize("bad", [0.0, -0.1, 0.51, 1.0])
def test_bad_blend(bad):
    with pytest.raises(ConfigError, match=r"blend: expected 0 < blend <= 0.5"):
        TimingLaw("trapezoidal", blend=bad)


def test_bad_timing_kind():
    with pytest.raises(ConfigError, match=r"timing: expected one of linear, cubic, quintic, trapezoidal, got 'sine'"):
        TimingLaw("sine")


# -- circle -----------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", TIMING_LAWS)
@pytest.mark.parametrize("direction", [1, -1])
def test_circle_derivatives_match_finite_differences(kind, direction):
    c = Circle((0.5, 0.5), 0.5, 10.0, timing=kind, direction=direction)
    t = interior_times(10.0, avoid=switch_times(c.timing, 10.0))
    assert_derivatives(c.evaluate, t, 1e-8, 1e-8)


@pytest.mark.parametrize("kind", TIMING_LAWS)
def test_circle_stays_on_the_circle_and_closes_after_one_turn(kind):
    c = Circle((0.5, 0.5), 0.5, 10.0, timing=kind)
    r, rd, _ = c.evaluate(np.linspace(0.0, 10.0, 501))
    assert max_abs_diff(np.linalg.norm(r - c.center, axis=-1), 0.5) <= 1e-15
    assert c.closed
    assert max_abs_diff(r[-1], r[0]) <= 1e-15
    assert max_abs_diff(r[0], [0.5, 0.0]) <= 1e-15  # phi0 = -pi/2: the bottom of the circle
    # velocity is tangent to the circle
    assert max_abs_diff(np.sum(rd * (r - c.center), -1), 0.0) <= 1e-14
    if kind in REST_TO_REST:
        assert np.all(rd[[0, -1]] == 0.0)


def test_circle_study_default_speed_and_centripetal_acceleration():
    c = Circle((0.5, 0.5), 0.5, 10.0)  # linear timing: constant speed 2 pi R / T
    _, rd, rdd = c.evaluate(np.linspace(0.0, 10.0, 11))
    speed = 2 * math.pi * 0.5 / 10.0
    assert max_abs_diff(np.linalg.norm(rd, axis=-1), speed) <= 1e-15
    assert max_abs_diff(np.linalg.norm(rdd, axis=-1), speed**2 / 0.5) <= 1e-15


def test_circle_direction_turns_and_phi0():
    ccw = Circle((0.0, 0.0), 1.0, 4.0, phi0=0.0)
    cw = Circle((0.0, 0.0), 1.0, 4.0, phi0=0.0, direction=-1)
    r_ccw, v_ccw, _ = ccw.evaluate(np.array([1.0]))
    r_cw, v_cw, _ = cw.evaluate(np.array([1.0]))
    assert max_abs_diff(r_ccw, [[0.0, 1.0]]) <= 1e-15 and max_abs_diff(r_cw, [[0.0, -1.0]]) <= 1e-15
    # at the top (ccw) and at the bottom (cw) both move towards -x
    assert v_ccw[0, 0] < 0 and v_cw[0, 0] < 0
    assert ccw.evaluate(np.array([0.0]))[1][0, 1] > 0 > cw.evaluate(np.array([0.0]))[1][0, 1]
    half = Circle((0.0, 0.0), 1.0, 4.0, phi0=0.0, turns=0.5)
    assert not half.closed
    assert max_abs_diff(half.evaluate(np.array([4.0]))[0], [[-1.0, 0.0]]) <= 1e-15
    two = Circle((0.0, 0.0), 1.0, 4.0, phi0=0.0, turns=2)
    assert two.closed and max_abs_diff(two.evaluate(np.array([2.0]))[0], [[1.0, 0.0]]) <= 1e-15


def test_circle_holds_its_end_points_outside_the_interval():
    c = Circle((0.5, 0.5), 0.5, 10.0, timing="quintic")
    r, rd, rdd = c.evaluate(np.array([-1.0, 11.0]))
    assert max_abs_diff(r, c.evaluate(np.array([0.0, 10.0]))[0]) <= 1e-15
    assert np.all(rd == 0.0) and np.all(rdd == 0.0)


def test_trajectories_keep_the_shape_of_t():
    c = Circle()
    for t, shape in ((0.5, (2,)), (np.zeros((3, 4)), (3, 4, 2))):
        for out in c.evaluate(t):
            assert out.shape == shape


@pytest.mark.parametrize(
    "kwargs, err, words",
    [
        ({"radius": 0.0}, ShapeError, "radius"),
        ({"radius": -1.0}, ShapeError, "radius"),
        ({"radius": float("nan")}, ShapeError, "radius"),
        ({"duration": 0.0}, ShapeError, "duration"),
        ({"duration": float("inf")}, ShapeError, "duration"),
        ({"center": (0.5, 0.5, 0.5)}, ShapeError, "center: expected shape (2,)"),
        ({"center": (0.5, float("nan"))}, ShapeError, "center"),
        ({"center": "ab"}, ShapeError, "center"),
        ({"direction": 2}, ConfigError, "direction: expected 1 or -1"),
        ({"timing": "fast"}, ConfigError, "timing: expected one of"),
    ],
)
def test_circle_validation(kwargs, err, words):
    with pytest.raises(err) as exc:
        Circle(**kwargs)
    assert words in str(exc.value)


# -- line and polyline ------------------------------------------------------------------------
@pytest.mark.parametrize("kind", TIMING_LAWS)
def test_line_derivatives_and_end_points(kind):
    line = Line((1.0, 0.0), (0.2, 1.3), 4.0, timing=kind)
    t = interior_times(4.0, avoid=switch_times(line.timing, 4.0))
    assert_derivatives(line.evaluate, t, 1e-8, 1e-8)
    r, rd, _ = line.evaluate(np.array([0.0, 4.0]))
    assert np.array_equal(r[0], [1.0, 0.0]) and max_abs_diff(r[1], [0.2, 1.3]) <= 1e-15
    if kind in REST_TO_REST:
        assert np.all(rd == 0.0)
    # every point lies on the segment
    p = line.evaluate(np.linspace(0, 4, 101))[0]
    d = np.array([0.2 - 1.0, 1.3 - 0.0])
    cross = d[0] * (p[:, 1] - 0.0) - d[1] * (p[:, 0] - 1.0)
    assert max_abs_diff(cross, 0.0) <= 1e-15
    assert not line.closed


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"start": (1.0,)}, "start: expected shape (2,)"),
        ({"end": (1.0, float("inf"))}, "end"),
        ({"duration": -2.0}, "duration"),
    ],
)
def test_line_validation(kwargs, words):
    with pytest.raises(ShapeError, match=words.replace("(", r"\(").replace(")", r"\)")):
        Line(**kwargs)


@pytest.mark.parametrize("kind", TIMING_LAWS)
def test_polyline_passes_the_waypoints_and_derivatives_match(kind):
    pts = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 2.0), (0.0, 2.0)])
    poly = Polyline(pts, 5.0, timing=kind)
    # segment times proportional to lengths 1, 2, 1 of the total 4
    times = np.array([0.0, 1.25, 3.75, 5.0])
    r, rd, _ = poly.evaluate(times)
    assert max_abs_diff(r, pts) <= 1e-15
    if kind in REST_TO_REST:
        assert np.all(rd == 0.0)  # rest at every waypoint
    avoid = tuple(times)
    for t0, seg in poly._segments:  # the switching instants of each segment
        avoid += tuple(t0 + s for s in switch_times(seg.timing, seg.duration))
    t = interior_times(5.0, n=301, avoid=avoid)
    assert_derivatives(poly.evaluate, t, 1e-8, 1e-8)
    assert not poly.closed
    assert Polyline([(0, 0), (1, 0), (0, 1), (0, 0)], 3.0).closed


@pytest.mark.parametrize(
    "points, words",
    [
        ([(0.0, 0.0)], "expected at least 2 finite (x, y) points"),
        ([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0)], "expected at least 2 finite (x, y) points"),
        ([(0.0, 0.0), (float("nan"), 1.0)], "expected at least 2 finite (x, y) points"),
        ([(0.0, 0.0), (0.0, 0.0)], "two consecutive waypoints coincide"),
    ],
)
def test_polyline_validation(points, words):
    with pytest.raises(ConfigError) as exc:
        Polyline(points, 2.0)
    assert words in str(exc.value) and "points" in str(exc.value)


# -- joint splines ----------------------------------------------------------------------------
@pytest.mark.parametrize("profile", ["cubic", "quintic", "trapezoidal"])
def test_joint_spline_boundaries_and_derivatives(profile):
    q0, q1 = np.array([0.1, -0.4, 1.2, 0.0]), np.array([-0.7, 0.9, 0.3, 2.0])
    sp = JointSpline(q0, q1, 3.0, profile)
    q, qd, qdd = sp.evaluate(np.array([0.0, 3.0]))
    assert np.array_equal(q[0], q0) and max_abs_diff(q[1], q1) <= 1e-15
    assert np.all(qd == 0.0)
    if profile == "quintic":
        assert np.all(qdd == 0.0)
    t = interior_times(3.0, avoid=(0.75, 2.25) if profile == "trapezoidal" else ())
    assert_derivatives(sp.evaluate, t, 1e-8, 1e-8)
    assert sp.evaluate(np.array([1.5]))[0].shape == (1, 4)


def test_joint_spline_closed_forms():
    # cubic from 0 to 1 in T = 2: q = 3 (t/2)^2 - 2 (t/2)^3, peak speed 3/(2T) at T/2
    sp = JointSpline([0.0], [1.0], 2.0, "cubic")
    q, qd, qdd = sp.evaluate(np.array([0.5, 1.0]))
    assert q[0, 0] == pytest.approx(3 * 0.25**2 - 2 * 0.25**3, abs=1e-15)
    assert qd[1, 0] == pytest.approx(0.75, abs=1e-15)
    # trapezoid with blend 0.25: cruise speed (q1 - q0) / (T (1 - blend))
    sp = JointSpline([0.0, 0.0], [1.0, -2.0], 4.0, "trapezoidal")
    assert max_abs_diff(sp.evaluate(np.array([2.0]))[1], [[1 / 3, -2 / 3]]) <= 1e-15


@pytest.mark.parametrize(
    "kwargs, err, words",
    [
        ({"q0": [0.0, 0.0], "q1": [1.0]}, ShapeError, "q1: expected shape (2,)"),
        ({"q0": [0.0, float("nan")], "q1": [1.0, 1.0]}, ShapeError, "q0"),
        ({"q0": 0.0, "q1": 1.0}, ShapeError, "q0: expected shape (k,)"),
        ({"q0": [0.0], "q1": [1.0], "duration": 0.0}, ShapeError, "duration"),
        ({"q0": [0.0], "q1": [1.0], "profile": "linear"}, ConfigError, "profile: expected one of cubic"),
        ({"q0": [0.0], "q1": [1.0], "profile": "trapezoidal", "blend": 0.7}, ConfigError, "blend"),
    ],
)
def test_joint_spline_validation(kwargs, err, words):
    with pytest.raises(err) as exc:
        JointSpline(**kwargs)
    assert words in str(exc.value)


@settings(max_examples=40, deadline=None)
@given(
    st.sampled_from(["cubic", "quintic", "trapezoidal"]),
    st.floats(0.5, 20.0),
    st.floats(0.05, 0.5),
    st.lists(st.floats(-3.0, 3.0), min_size=2, max_size=2),
)
def test_property_joint_spline_derivatives(profile, T, blend, q1):
    sp = JointSpline([0.0, 0.0], q1, T, profile, blend=blend)
    t = interior_times(T, n=41, avoid=(blend * T, (1 - blend) * T) if profile == "trapezoidal" else ())
    # velocities ~ |q1| / T, accelerations ~ |q1| / (b (1-b) T^2) up to 6e2
    assert_derivatives(sp.evaluate, t, 1e-7, 1e-6)
    assert max_abs_diff(sp.evaluate(np.array([T]))[0], [q1]) <= 1e-14
