"""Static figures of a Result: joints, torques, task error, path in the plane, manipulability, energy.

Every function takes a :class:`peintre.results.Result`, plots what it holds and returns a new
``matplotlib.figure.Figure`` (no pyplot state, never a window). :func:`figures_for` picks the
figures that make sense for a result and :func:`save_figures` writes them as PNG files.

Series read (each optional): ``r``, ``r_d`` (K, 2) m; ``task_error`` (K,) m; ``q_d``, ``qd_d`` (K, N);
``level2_error``, ``level3_error``, ... (K,) lower-task errors; ``manipulability``, ``sigma_min``,
``cond`` (K,); ``energy``, ``kinetic``, ``potential`` (K,) J. Metadata read: ``experiment`` (title),
``band_deg`` and ``band_joints`` (the band drawn on joint angles), ``level_labels`` (names of the lower
tasks, level 2 first) and ``level_unit`` (their unit, default ``"rad"``).
"""

from __future__ import annotations

from typing import Any

import matplotlib
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle as CirclePatch

from ..errors import ConfigError
from ..kinematics import joint_positions, manipulability, singular_values
from ..model import PlanarArm
from ..results import Result
from .draw import (
    band_of,
    decimate,
    draw_arm,
    interpolate_rows,
    lower_task_keys,
    lower_task_label,
    task_error_series,
    tip_path,
    view_limits,
)
from .frame import finish_figure, new_figure, plot_series, uses_log_scale
from .style import COLORS, RC, experiment_name, joint_color, joint_label

__all__ = [
    "plot_joints",
    "plot_torques",
    "plot_task_error",
    "plot_path",
    "plot_manipulability",
    "plot_energy",
    "plot_band_comparison",
]


def _plot_error(ax: Any, t: np.ndarray, e: np.ndarray, log: bool, **kw: Any) -> None:
    """Plot ``e``; on a log axis, ``|e|`` with zeros lifted to the smallest positive value."""
    if log:
        a = np.abs(e)
        pos = a[np.isfinite(a) & (a > 0)]
        floor = pos.min() if pos.size else 1.0
        plot_series(ax, t, np.where(a > 0, a, floor), **kw)
    else:
        plot_series(ax, t, e, **kw)


def plot_joints(result: Result) -> Figure:
    """Joint angles (with the desired ones dashed and the +-band), joint velocities, joint errors.

    Parameters
    ----------
    result : Result
        Uses ``q``, ``qd``, and when present ``series["q_d"]``, ``series["qd_d"]`` and the band metadata.

    Returns
    -------
    Figure
        Panels: angles (rad, with a degree axis on the right), velocities (rad/s), and when ``q_d`` is
        present the tracking error ``q_d - q`` (rad).

    Examples
    --------
    >>> res = Result(t=[0.0, 1.0], q=[[0.0, 0.1], [0.2, 0.3]], qd=[[0.2, 0.2], [0.2, 0.2]])
    >>> fig = plot_joints(res)
    >>> fig.axes[0].get_ylabel(), fig.axes[1].get_ylabel()
    ('joint angle (rad)', 'joint velocity (rad/s)')
    """
    t, q, qd = result.t, result.q, result.qd
    ser = result.series
    has_qd_ref = "q_d" in ser and ser["q_d"].shape == q.shape
    fig, axes = new_figure(3 if has_qd_ref else 2)
    with matplotlib.rc_context(RC):
        ax = axes[0]
        band = band_of(result)
        if band is not None:
            half, joints = band
            names = ", ".join(joint_label(j) for j in joints)
            ax.axhspan(-half, half, color=COLORS["band_fill"], alpha=0.12, lw=0,
                       label=f"±{np.degrees(half):g}° band ({names})")
        for j in range(result.n_joints):
            emph = band is not None and j in band[1]
            plot_series(ax, t, q[:, j], color=joint_color(j), lw=2.0 if emph else 1.4, label=joint_label(j))
            if has_qd_ref:
                plot_series(ax, t, ser["q_d"][:, j], color=joint_color(j), ls="--", lw=1.0)
        if has_qd_ref:
            ax.plot([], [], color=COLORS["desired"], ls="--", lw=1.0, label="desired")
        ax.set_ylabel("joint angle (rad)")
        sec = ax.secondary_yaxis("right", functions=(np.degrees, np.radians))
        sec.set_ylabel("(deg)")
        ax.set_title("joint angles")

        ax = axes[1]
        for j in range(result.n_joints):
            plot_series(ax, t, qd[:, j], color=joint_color(j), label=joint_label(j))
            if "qd_d" in ser and ser["qd_d"].shape == q.shape:
                plot_series(ax, t, ser["qd_d"][:, j], color=joint_color(j), ls="--", lw=1.0)
        ax.set_ylabel("joint velocity (rad/s)")
        ax.set_title("joint velocities")

        if has_qd_ref:
            ax = axes[2]
            err = ser["q_d"] - q
            for j in range(result.n_joints):
                plot_series(ax, t, err[:, j], color=joint_color(j), label=joint_label(j))
            ax.set_ylabel("q_d − q (rad)")
            ax.set_title("joint tracking error")
    return finish_figure(fig, result, "joints", axes)


# Alike on purpose: every plot_* has the same numpydoc frame (the Result and the series it needs, the
# Figure) and a doctest; the drawing differs.
def plot_torques(result: Result) -> Figure:
    """Joint torques over time (held over each control period), with the torque limits when finite.

    Parameters
    ----------
    result : Result
        Must hold ``tau`` (K, N) in N m.

    Returns
    -------
    Figure
        One panel; each legend entry gives the joint's peak ``max |tau|``. The arm's finite torque limits
        are dotted when within 1.5 times the largest torque.

    Examples
    --------
    >>> res = Result(t=[0.0, 1.0], q=[[0.0], [0.1]], qd=[[0.1], [0.1]], tau=[[1.0], [2.0]])
    >>> plot_torques(res).axes[0].get_ylabel()
    'joint torque (N m)'
    """
    if result.tau is None:
        raise ConfigError("this Result has no joint torques (tau is None): nothing to plot", key="tau")
    fig, axes = new_figure(1, row_height=3.0)
    ax = axes[0]
    with matplotlib.rc_context(RC):
        overall = float(np.max(np.abs(result.tau))) if result.tau.size else 0.0
        for j in range(result.n_joints):
            tau = result.tau[:, j]
            peak = float(np.max(np.abs(tau))) if tau.size else 0.0
            plot_series(ax, result.t, tau, color=joint_color(j), drawstyle="steps-post",
                    label=f"τ{j + 1} (peak {peak:.3g} N m)")
        ylim = ax.get_ylim()
        arm = result.arm
        if arm is not None and arm.n == result.n_joints:
            # torque limits, drawn when they are near the data (otherwise they would flatten it)
            for j in range(result.n_joints):
                lim = float(arm.tau_max[j])
                if np.isfinite(lim) and lim <= 1.5 * overall:
                    ax.axhline(lim, color=joint_color(j), ls=":", lw=0.9)
                    ax.axhline(-lim, color=joint_color(j), ls=":", lw=0.9)
                    ylim = (min(ylim[0], -1.05 * lim), max(ylim[1], 1.05 * lim))
            ax.set_ylim(*ylim)
        ax.set_ylabel("joint torque (N m)")
        ax.set_title("applied joint torques")
    return finish_figure(fig, result, "torques", axes)


def plot_task_error(result: Result) -> Figure:
    """The task error ``||r_d - r||`` and, on a second panel, the errors of the lower tasks.

    Parameters
    ----------
    result : Result
        Uses ``series["task_error"]`` (or ``r`` and ``r_d``) and ``series["level<k>_error"]``.

    Returns
    -------
    Figure
        Each panel is on a log scale when its values span two decades or more
        (:func:`uses_log_scale`); then the absolute value is plotted.

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 11)
    >>> res = Result(t=t, q=np.zeros((11, 1)), qd=np.zeros((11, 1)), series={"task_error": np.exp(-10 * t)})
    >>> plot_task_error(res).axes[0].get_yscale()
    'log'
    """
    e = task_error_series(result)
    levels = lower_task_keys(result)
    if e is None and not levels:
        raise ConfigError(
            "this Result has no task error: expected series 'task_error', 'r' with 'r_d', or 'level<k>_error'",
            key="series",
        )
    nrows = (e is not None) + bool(levels)
    fig, axes = new_figure(nrows)
    with matplotlib.rc_context(RC):
        i = 0
        if e is not None:
            ax = axes[i]
            log = uses_log_scale(e)
            _plot_error(ax, result.t, e, log, color=COLORS["tip"], label="‖r_d − r‖")
            if log:
                ax.set_yscale("log")
            ax.set_ylabel("task error (m)")
            ax.set_title("main task: tip position error")
            i += 1
        if levels:
            ax = axes[i]
            unit = str(result.meta.get("level_unit", "rad"))
            vals = np.concatenate([result.series[k].reshape(-1) for k in levels])
            log = uses_log_scale(vals)
            for n, k in enumerate(levels):
                e2 = result.series[k].reshape(result.n_samples, -1)
                e2 = np.linalg.norm(e2, axis=1) if e2.shape[1] > 1 else e2[:, 0]
                _plot_error(ax, result.t, e2, log, color=joint_color(n + 4), label=lower_task_label(result, k))
            if log:
                ax.set_yscale("log")
            ax.set_ylabel(f"{'|error|' if log else 'error'} ({unit})")
            ax.set_title("lower-priority tasks")
    return finish_figure(fig, result, "task error", axes)


def plot_path(result: Result, *, arm: PlanarArm | None = None, n_poses: int = 5) -> Figure:
    """The tip path in the plane against the desired path, the arm at a few instants, the workspace.

    Parameters
    ----------
    result : Result
        Uses ``series["r"]`` (else ``f(q)``) and ``series["r_d"]``.
    arm : PlanarArm, optional
        Default ``result.arm``; without an arm, only the paths are drawn.
    n_poses : int, optional
        Number of arm poses drawn, evenly spaced in time (first and last included). Default 5.

    Returns
    -------
    Figure
        Equal-aspect x-y axes in m; the circle of radius ``sum l_i`` is the workspace boundary.

    Examples
    --------
    >>> from peintre.model import PlanarArm
    >>> arm = PlanarArm.default()
    >>> res = Result(t=[0.0, 1.0], q=[[0.0] * 4, [0.4] * 4], qd=np.zeros((2, 4)), arm=arm)
    >>> ax = plot_path(res).axes[0]
    >>> ax.get_xlabel(), ax.get_ylabel()
    ('x (m)', 'y (m)')
    """
    a = arm if arm is not None else result.arm
    if a is not None and a.n != result.n_joints:
        a = None
    tip = tip_path(result, a)
    rd = result.series.get("r_d")
    if tip is None and rd is None:
        raise ConfigError("nothing to draw: the Result has neither series 'r' / 'r_d' nor an arm", key="arm")
    with matplotlib.rc_context(RC):
        fig = Figure(figsize=(6.0, 6.0))
        fig.subplots_adjust(left=0.13, right=0.97, bottom=0.09, top=0.92)
        ax = fig.add_subplot()
        poses = None
        if a is not None:
            times = np.linspace(result.t[0], result.t[-1], max(int(n_poses), 1))
            q_at = interpolate_rows(result.t, result.q, times)
            poses = joint_positions(a, q_at)
        xlim, ylim = view_limits(tip, None if rd is None else rd[:, :2],
                                 None if poses is None else poses.reshape(-1, 2))
        if a is not None:
            base = tuple(float(v) for v in a.base_position)
            ax.add_patch(CirclePatch(base, a.reach, fill=False, ls=":", lw=1.0,
                                     ec=COLORS["workspace"], label=f"workspace (r = {a.reach:g} m)"))
            inner = float(a.lengths[0] - a.lengths[1:].sum())
            if inner > 0:
                ax.add_patch(CirclePatch(base, inner, fill=False, ls=":", lw=1.0, ec=COLORS["workspace"]))
        if rd is not None:
            idx = decimate(len(rd), 4000)
            ax.plot(rd[idx, 0], rd[idx, 1], color=COLORS["desired"], ls="--", lw=1.3, label="desired path", zorder=5)
        if tip is not None:
            idx = decimate(len(tip), 4000)
            ax.plot(tip[idx, 0], tip[idx, 1], color=COLORS["tip"], lw=2.0, label="tip path", zorder=4)
            ax.plot(*tip[0], "o", color=COLORS["tip"], ms=5, zorder=6, label="start")
            ax.plot(*tip[-1], "s", color=COLORS["tip"], ms=5, zorder=6, label="end")
        if poses is not None:
            k = len(times)
            for n in range(k):
                alpha = 0.25 + 0.75 * (n / (k - 1) if k > 1 else 1.0)
                lbl = f"arm at t = {times[0]:.3g} … {times[-1]:.3g} s" if n == k - 1 else None
                draw_arm(ax, a, q_at[n], alpha=alpha, linewidth=3.0, label=lbl, zorder=2.0)
            ax.plot(0.0, 0.0, marker="^", ms=9, color=COLORS["base"], ls="none", zorder=6)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(loc="upper left", fontsize=7)
        fig.suptitle(f"{experiment_name(result)}: path in the plane", fontsize=RC["axes.titlesize"] + 1)
    return fig


def plot_manipulability(result: Result, *, arm: PlanarArm | None = None) -> Figure:
    """Manipulability, smallest singular value and condition number of the Jacobian over time.

    Parameters
    ----------
    result : Result
        Uses ``series["manipulability"]``, ``["sigma_min"]``, ``["cond"]`` (a simulation's ``sigma_min`` and
        ``cond`` are those of the matrix it inverted); when none is present, ``w`` and ``sigma_min`` of the
        tip Jacobian are computed from ``q`` with the arm (``result.arm`` or ``arm``).
    arm : PlanarArm, optional

    Returns
    -------
    Figure
        One panel per quantity; the condition number is on a log scale when it spans decades.

    Notes
    -----
    ``w = sqrt(det(J J^T))`` (m^2 for the 2-D tip task), ``sigma_min`` (m), ``cond = sigma_max / sigma_min``.

    Examples
    --------
    >>> res = Result(t=[0.0, 1.0], q=[[0.0], [0.1]], qd=[[0.1], [0.1]], series={"manipulability": [1.0, 0.9]})
    >>> plot_manipulability(res).axes[0].get_ylabel()
    'manipulability w (m²)'
    """
    ser = dict(result.series)
    keys = [k for k in ("manipulability", "sigma_min", "cond") if k in ser]
    computed = not keys
    if computed:
        a = arm if arm is not None else result.arm
        if a is None or a.n != result.n_joints:
            raise ConfigError("no 'manipulability', 'sigma_min' or 'cond' series, and no arm to compute them",
                              key="series")
        ser["manipulability"] = manipulability(a, result.q)
        ser["sigma_min"] = singular_values(a, result.q)[..., -1]
        keys = ["manipulability", "sigma_min"]
    # a simulation's sigma_min / cond are those of the matrix it inverted (J, J_A, J_k P_k-1, ...)
    which = "of J" if computed else "of the inverted matrix"
    labels = {"manipulability": ("manipulability w (m²)", "w = √det(J Jᵀ)"),
              "sigma_min": ("σ_min (m)" if computed else "σ_min (task units)", f"smallest singular value {which}"),
              "cond": ("condition number (–)", f"σ_max / σ_min {which}")}
    fig, axes = new_figure(len(keys), row_height=2.0)
    with matplotlib.rc_context(RC):
        for ax, k in zip(axes, keys, strict=True):
            v = np.asarray(ser[k], dtype=float).reshape(result.n_samples, -1)[:, 0]
            plot_series(ax, result.t, v, color=COLORS["link"])
            if k == "cond" and uses_log_scale(v):
                ax.set_yscale("log")
            ax.set_ylabel(labels[k][0])
            ax.set_title(labels[k][1])
    return finish_figure(fig, result, "manipulability", axes)


def plot_energy(result: Result) -> Figure:
    """Kinetic, potential and total energy, and the drift of the total energy ``E(t) - E(0)``.

    Parameters
    ----------
    result : Result
        Uses ``series["kinetic"]``, ``["potential"]``, ``["energy"]`` (J); the total is
        ``kinetic + potential`` when ``energy`` is absent.

    Returns
    -------
    Figure
        The energies (J) when ``kinetic`` or ``potential`` exists; the drift of the total (J) when a total
        exists.

    Examples
    --------
    >>> res = Result(t=[0.0, 1.0], q=[[0.0], [0.1]], qd=[[0.1], [0.1]],
    ...              series={"kinetic": [0.0, 1.0], "potential": [1.0, 0.0]})
    >>> [ax.get_ylabel() for ax in plot_energy(res).axes]
    ['energy (J)', 'E(t) − E(0) (J)']
    """
    ser = result.series
    total = ser.get("energy")
    if total is None and "kinetic" in ser and "potential" in ser:
        total = ser["kinetic"] + ser["potential"]
    if total is None and not any(k in ser for k in ("kinetic", "potential")):
        raise ConfigError("this Result has no 'energy', 'kinetic' or 'potential' series", key="series")
    parts = any(k in ser for k in ("kinetic", "potential"))
    fig, axes = new_figure(int(parts) + int(total is not None))
    with matplotlib.rc_context(RC):
        if parts:
            ax = axes[0]
            for k, lbl in (("kinetic", "kinetic T"), ("potential", "potential U")):
                if k in ser:
                    plot_series(ax, result.t, ser[k], color=COLORS[k], label=lbl)
            if total is not None:
                plot_series(ax, result.t, total, color=COLORS["total"], lw=1.8, label="total E = T + U")
            ax.set_ylabel("energy (J)")
            ax.set_title("energy")
        if total is not None:
            ax = axes[-1]
            drift = total - total[0]
            plot_series(ax, result.t, drift, color=COLORS["total"],
                  label=f"E(0) = {float(total[0]):.6g} J, max |drift| = {float(np.max(np.abs(drift))):.3g} J")
            ax.set_ylabel("E(t) − E(0) (J)")
            ax.set_title("total energy drift")
    return finish_figure(fig, result, "energy", axes)



def plot_band_comparison(result: Result) -> Figure:
    """The band joints of a hard-band run (``q``) and of the null-space run (series ``q_nullspace``), in deg.

    One panel per band joint (``meta["band_joints"]``, default q1 and q4) with the band
    ``+-meta["band_deg"]`` (default 10 deg) shaded.

    Examples
    --------
    >>> res = Result(t=[0.0, 1.0], q=[[0.3, 0.0], [0.1, 0.0]], qd=[[0.0, 0.0], [0.0, 0.0]],
    ...              series={"q_nullspace": [[0.3, 0.0], [0.2, 0.0]]}, meta={"band_joints": [0, 1]})
    >>> [ax.get_ylabel() for ax in plot_band_comparison(res).axes]
    ['q1 (deg)', 'q2 (deg)']
    """
    if "q_nullspace" not in result.series:
        raise ConfigError("this Result has no 'q_nullspace' series to compare with", key="series")
    joints = [int(j) for j in result.meta.get("band_joints", [0, 3])]
    band = float(result.meta.get("band_deg", 10.0))
    ref = np.asarray(result["q_nullspace"], dtype=float)
    fig, axes = new_figure(len(joints))
    with matplotlib.rc_context(RC):
        for ax, j in zip(axes, joints, strict=True):
            ax.axhspan(-band, band, color=COLORS.get("band", "#cfe8cf"), alpha=0.35, lw=0,
                       label=f"band +-{band:g} deg")
            plot_series(ax, result.t, np.degrees(ref[:, j]), color="#888888", lw=1.2, ls="--",
                  label="null-space gradient (ik-nullspace)")
            plot_series(ax, result.t, np.degrees(result.q[:, j]), color=joint_color(j), lw=1.6,
                  label="hard inequality (HQP)")
            ax.set_ylabel(f"q{j + 1} (deg)")
            lim = max(band * 1.5, float(np.max(np.abs(np.degrees(result.q[:, j])))), 1.0)
            ax.set_ylim(-min(lim, 4 * band + 30), min(lim, 4 * band + 30))
        axes[0].set_title("band joints: hard inequality vs null-space gradient")
    return finish_figure(fig, result, "band", axes)
