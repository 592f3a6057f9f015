"""Robot descriptions and their formats, in one place: peintre's TOML robot files, URDF and MJCF, and the
robots peintre ships (``description/robots/*.toml``), all read into and written from a
:class:`~peintre.model.PlanarArm`.

peintre's own robot file is a :class:`~peintre.model.PlanarArm` written as TOML, validated at load time.

A robot file holds a ``name``, an optional ``gravity`` and one ``[[link]]`` table per link, base
first::

    name = "peintre-4r"
    gravity = [0.0, -9.81]   # m/s^2, optional (default: a vertical plane, g along -y)
    base = [0.0, 0.0]        # m, optional: position of the first joint in the plane
    base_angle = 0.0         # rad, optional: angle of the base frame's x axis

    [[link]]
    length = 0.8             # m, required
    mass = 4.0               # kg, required
    width = 0.05             # m, optional (default 0.05)
    com = 0.4                # m from the joint along the link, optional (default length / 2)
    inertia = 0.2141666      # kg m^2 about the CoM, optional (default mass (length^2 + width^2) / 12)
    q_min = -3.0             # rad, optional; or q_min_deg = -170 (never both)
    q_max = 3.0              # rad, optional; or q_max_deg
    qd_max = 2.0             # rad/s, optional; or qd_max_deg (deg/s)
    tau_max = 50.0           # N m, optional
    viscous = 0.1            # N m s/rad, optional (default 0)
    coulomb = 0.05           # N m, optional (default 0)
    offset = 0.0             # rad, optional: joint zero offset (or offset_deg); default 0
    com_across = 0.0         # m, optional: CoM across the link (left of it); default 0
    rotor_inertia = 0.0      # kg m^2, optional: reflected motor inertia added to M_ii; default 0
    axis_sign = 1            # optional: -1 if the joint turns about -z (link i by -q_i); default 1

Link i points at ``base_angle + sum_{j <= i} (axis_sign_j q_j + offset_j)``. Omitted limits mean "no limit" (``inf``
is accepted too). Every error is a
:class:`~peintre.errors.ConfigError` naming the file, the key path (``link[2].mass``, links
counted from 0), the bad value and what was expected; a suspicious value (a CoM outside the link,
a gravity that is neither 0 nor Earth's) gives a :class:`RobotFileWarning`.

The package, by job: :mod:`~peintre.description.files` finds and loads a robot file of any kind (TOML, URDF,
MJCF, or a shipped robot by name); :mod:`~peintre.description.toml_read` reads peintre's TOML text (with
messages that name the line) and :mod:`~peintre.description.toml_write` writes it;
:mod:`peintre.description.urdf` exports and imports URDF, :mod:`~peintre.description.mjcf` imports MJCF
(through MuJoCo's compiler), and :mod:`~peintre.description.chain3d` reduces a chain described in 3-D (by
either importer) to the plane.
"""

from __future__ import annotations

from .files import REFERENCE_ROBOT, ROBOTS_DIR, load_robot, shipped_robots
from .files import robot_file_kind as robot_file_kind  # which kind of robot file a text is
from .toml_read import RobotFileWarning, robot_from_toml
from .toml_write import robot_to_toml, save_robot

__all__ = [
    "RobotFileWarning",
    "REFERENCE_ROBOT",
    "ROBOTS_DIR",
    "shipped_robots",
    "load_robot",
    "save_robot",
    "robot_to_toml",
    "robot_from_toml",
]
