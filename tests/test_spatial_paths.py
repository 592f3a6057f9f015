"""The 3-D paths (peintre.tasks.paths3d): derivatives against finite differences, the geometry of each path,
slerp's end points and constant angular speed (against scipy's Slerp), and the checks at the boundary."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from scipy.spatial.transform import Slerp as ScipySlerp

from fd import time_derivative_fd
from peintre import Circle3D, HeldOrientation, Line3D, PosePath, Slerp, Spline3D, TimingLaw
from peintre.errors import ArgumentTypeError, ConfigError, ShapeError, UnknownNameError
from peintre.tasks import so3_log

POINTS = [(0.3, 0.0, 0.5), (0.4, 0.2, 0.6), (0.5, 0.1, 0.4), (0.4, -0.2, 0.5), (0.3, 0.0, 0.5)]
PATHS = {
    "circle-normal": Circle3D((0.5, 0.0, 0.5), 0.1, 4.0, normal=(1.0, 0.0, 0.0)),
    "circle-tilted": Circle3D((0.2, 0.3, 0.4), 0.25, 3.0, normal=(1.0, -2.0, 0.5), phi0=0.3, turns=1.5,
                              timing="quintic"),
    "circle-axes": Circle3D((0.0, 0.0, 1.0), 0.2, 2.0, axes=((0, 0, 1), (1, 1, 0)), timing=TimingLaw("trapezoidal")),
    "line": Line3D((0.1, 0.2, 0.3), (0.4, -0.1, 0.9), 2.5),
    "spline-clamped": Spline3D(POINTS, 4.0),
    "spline-natural": Spline3D(POINTS, 4.0, times=[0.0, 0.5, 2.0, 3.0, 4.0], ends="natural"),
}
# times inside (0, T), away from the trapezoidal law's and the spline's kinks in the third derivative
TIMES = np.array([0.13, 0.77, 1.31, 1.66, 1.93])


@pytest.mark.parametrize("name", PATHS)
def test_derivatives_match_finite_differences(name):
    path = PATHS[name]
    r, rd, rdd = path.evaluate(TIMES)
    assert r.shape == rd.shape == rdd.shape == (TIMES.shape[0], 3)
    np.testing.assert_allclose(rd, time_derivative_fd(lambda t: path.evaluate(t)[0], TIMES), atol=1e-8)
    np.testing.assert_allclose(rdd, time_derivative_fd(lambda t: path.evaluate(t)[1], TIMES), atol=1e-7)


@pytest.mark.parametrize("name", PATHS)
def test_paths_hold_their_ends_at_rest_outside_the_run(name):
    path = PATHS[name]
    r, rd, rdd = path.evaluate(np.array([-1.0, path.duration + 1.0]))
    r_end, _, _ = path.evaluate(np.array([0.0, path.duration]))
    np.testing.assert_allclose(r, r_end, atol=1e-14)
    assert np.abs(rd).max() == 0.0 and np.abs(rdd).max() == 0.0


@pytest.mark.parametrize("name", ["circle-normal", "circle-tilted", "circle-axes"])
def test_a_circle_lies_in_its_plane_at_its_radius(name):
    c = PATHS[name]
    u, v, n = c.plane
    np.testing.assert_allclose([u @ u, v @ v, n @ n, u @ v, u @ n, v @ n], [1, 1, 1, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(np.cross(u, v), n, atol=1e-15)  # counter-clockwise about n
    r, rd, _ = c.evaluate(np.linspace(0.0, c.duration, 101))
    d = r - c.center
    np.testing.assert_allclose(d @ n, 0.0, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(d, axis=-1), c.radius, atol=1e-15)
    assert np.all(np.cross(d, rd) @ n >= -1e-15)


def test_a_circle_in_the_vertical_plane_starts_above_its_centre():
    c = PATHS["circle-normal"]  # normal x: u is the world z axis, v = x cross z = -y
    u, v, _ = c.plane
    np.testing.assert_allclose(u, [0.0, 0.0, 1.0]), np.testing.assert_allclose(v, [0.0, -1.0, 0.0])
    r, rd, _ = c.evaluate(0.0)
    np.testing.assert_allclose(r, [0.5, 0.0, 0.6], atol=1e-15)
    np.testing.assert_allclose(rd, [0.0, -0.1 * 2 * math.pi / 4.0, 0.0], atol=1e-15)


def test_a_line_runs_from_start_to_end():
    line = PATHS["line"]
    r, rd, _ = line.evaluate(np.array([0.0, line.duration]))
    np.testing.assert_allclose(r, [line.start, line.end], atol=1e-15)
    assert np.abs(rd).max() == 0.0  # quintic: rest to rest


def test_a_spline_passes_through_its_points_and_is_c2():
    for name in ("spline-clamped", "spline-natural"):
        s = PATHS[name]
        r, rd, rdd = s.evaluate(s.times)
        np.testing.assert_allclose(r, POINTS, atol=1e-14)
        eps = 1e-9
        inner = s.times[1:-1]
        for k in (0, 1, 2):  # position, velocity and acceleration continuous through the inner points
            left, right = s.evaluate(inner - eps)[k], s.evaluate(inner + eps)[k]
            assert np.abs(left - right).max() < 1e-6
    _, rd, _ = PATHS["spline-clamped"].evaluate(np.array([0.0, 4.0]))
    assert np.abs(rd).max() < 1e-14
    _, _, rdd = PATHS["spline-natural"].evaluate(np.array([0.0, 4.0]))
    assert np.abs(rdd).max() < 1e-12


# -- orientations -----------------------------------------------------------------------------------------
R0 = Rotation.from_rotvec([0.2, -0.4, 0.1]).as_matrix()
R1 = Rotation.from_rotvec([-1.0, 0.5, 1.2]).as_matrix()


@pytest.mark.parametrize("timing", ["linear", "cubic", "quintic"])
def test_slerp_ends_where_it_should_and_follows_scipy(timing):
    s = Slerp(R0, R1, 2.0, timing=timing)
    R, _, _ = s.evaluate(np.array([0.0, 2.0]))
    np.testing.assert_allclose(R, [R0, R1], atol=1e-14)
    t = np.linspace(0.0, 2.0, 9)
    ref = ScipySlerp([0.0, 1.0], Rotation.from_matrix([R0, R1]))(s.timing.evaluate(t / 2.0)[0]).as_matrix()
    np.testing.assert_allclose(s.evaluate(t)[0], ref, atol=1e-12)


def test_linear_slerp_turns_at_a_constant_angular_speed_about_one_axis():
    s = Slerp(R0, R1, 2.0, timing="linear")
    t = np.linspace(0.05, 1.95, 20)
    _, w, wd = s.evaluate(t)
    angle = np.linalg.norm(Rotation.from_matrix(R1 @ R0.T).as_rotvec())
    np.testing.assert_allclose(np.linalg.norm(w, axis=-1), angle / 2.0, atol=1e-14)
    np.testing.assert_allclose(w, np.broadcast_to(w[0], w.shape), atol=1e-15)
    assert np.abs(wd).max() == 0.0


@pytest.mark.parametrize("timing", ["linear", "quintic", "trapezoidal"])
def test_slerp_angular_velocity_and_acceleration_match_finite_differences(timing):
    s = Slerp(R0, R1, 2.0, timing=timing)
    t, h = TIMES[TIMES < 2.0], 1e-6
    R, w, wd = s.evaluate(t)
    Rp, Rm = s.evaluate(t + h)[0], s.evaluate(t - h)[0]
    # the world-axes angular velocity: Rdot R^T = [w]x, differenced on SO(3) (scipy's log)
    fd = Rotation.from_matrix(Rp @ np.swapaxes(Rm, -1, -2)).as_rotvec() / (2 * h)
    np.testing.assert_allclose(w, fd, atol=1e-8)
    np.testing.assert_allclose(wd, time_derivative_fd(lambda x: s.evaluate(x)[1], t), atol=1e-7)


def test_slerp_takes_the_short_way_even_near_a_half_turn():
    R1 = Rotation.from_rotvec((math.pi - 1e-6) * np.array([0.0, 0.6, 0.8])).as_matrix() @ R0
    s = Slerp(R0, R1, 1.0)
    assert np.linalg.norm(s.rotation_vector) == pytest.approx(math.pi - 1e-6, abs=1e-9)
    np.testing.assert_allclose(s.evaluate(1.0)[0], R1, atol=1e-9)


def test_held_orientation_and_pose_path():
    held = HeldOrientation(R1, duration=3.0)
    R, w, wd = held.evaluate(np.zeros((2, 2)))
    assert R.shape == (2, 2, 3, 3) and np.abs(w).max() == 0.0 and np.abs(wd).max() == 0.0
    path = PosePath(PATHS["line"], Slerp(R0, R1, 2.0))
    assert path.duration == 2.5  # the longer of the two
    T, twist, acc = path.evaluate(TIMES)
    assert T.shape == (5, 4, 4) and twist.shape == acc.shape == (5, 6)
    np.testing.assert_allclose(T[:, 3], np.broadcast_to([0, 0, 0, 1.0], (5, 4)), atol=0)
    np.testing.assert_allclose(T[:, :3, 3], PATHS["line"].evaluate(TIMES)[0], atol=0)
    np.testing.assert_allclose(so3_log(T[:, :3, :3]), so3_log(Slerp(R0, R1, 2.0).evaluate(TIMES)[0]), atol=0)


@pytest.mark.parametrize(("make", "error"), [
    (lambda: Circle3D((0, 0), 0.1, 1.0, normal=(0, 0, 1)), ShapeError),
    (lambda: Circle3D((0, 0, 0), 0.1, 1.0), ConfigError),  # neither normal nor axes
    (lambda: Circle3D((0, 0, 0), 0.1, 1.0, normal=(0, 0, 1), axes=((1, 0, 0), (0, 1, 0))), ConfigError),
    (lambda: Circle3D((0, 0, 0), 0.1, 1.0, normal=(0, 0, 0)), ConfigError),
    (lambda: Circle3D((0, 0, 0), 0.1, 1.0, axes=((1, 0, 0), (1, 1, 0))), ConfigError),  # not orthogonal
    (lambda: Circle3D((0, 0, 0), -0.1, 1.0, normal=(0, 0, 1)), ShapeError),
    (lambda: Line3D((0, 0, 0), (1, 0), 1.0), ShapeError),
    (lambda: Line3D((0, 0, 0), (1, 0, 0), 1.0, timing="sine"), UnknownNameError),
    (lambda: Spline3D([(0, 0, 0)], 1.0), ShapeError),
    (lambda: Spline3D(POINTS, 4.0, times=[0, 1, 1, 2, 4]), ConfigError),
    (lambda: Spline3D(POINTS, 4.0, ends="periodic"), UnknownNameError),
    (lambda: Slerp(np.eye(3), 2 * np.eye(3), 1.0), ConfigError),
    (lambda: HeldOrientation(np.eye(2)), ShapeError),
    (lambda: PosePath(PATHS["line"], R0), ConfigError),
    (lambda: Circle3D((0, 0, 0), 0.1, 1.0, normal=(0, 0, 1), phi0="0"), ArgumentTypeError),
])
def test_wrong_paths_are_refused_with_peintres_errors(make, error):
    with pytest.raises(error):
        make()


def test_non_finite_times_are_refused():
    with pytest.raises(ShapeError, match="non-finite"):
        PATHS["line"].evaluate([0.0, np.nan])
