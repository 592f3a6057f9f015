"""Plots and animations (peintre.viz): what each figure holds, PNG files, GIF/MP4 frame counts and poses.

docs/testing.md I 39: an animation has duration x fps (+-1) frames in a valid multi-frame file, and its first
and last frames show the arm at f(q(0)) and f(q(T)) — checked on the decoded pixels against
peintre.kinematics.joint_positions, independently of the renderer's own pose arrays. Headless (Agg).
"""

from __future__ import annotations

import io
import os
import subprocess
import sys
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest
from matplotlib.colors import to_rgb
from matplotlib.patches import Circle as CirclePatch
from PIL import Image, ImageSequence

import peintre.viz as viz
from peintre.errors import ConfigError, ShapeError
from peintre.kinematics import forward_kinematics, joint_positions, manipulability
from peintre.model import PlanarArm
from peintre.results import Result
from peintre.viz.animation import ArmAnimator
from peintre.viz.encode import gif_palette, quantize, write_gif
from peintre.viz.style import COLORS

ARM = PlanarArm.default()
BAND_DEG = 10.0
LINK_RGB = np.array(to_rgb(COLORS["link"])) * 255


def kinematic_result(T: float = 10.0, k: int = 1001) -> Result:
    """A smooth joint motion, its tip path, a desired path the tip converges to (error 1 m -> 1e-6 m)."""
    t = np.linspace(0.0, T, k)
    s = t / T
    q0 = np.array([0.9, -0.4, 0.3, 0.5])
    q1 = np.array([-0.1, 1.6, -0.6, -0.1])
    q = q0 + (q1 - q0) * (3 * s**2 - 2 * s**3)[:, None]
    qd = (q1 - q0) * (6 * s - 6 * s**2)[:, None] / T
    r = forward_kinematics(ARM, q)
    err = np.exp(-np.log(1e6) * s)  # 1 m down to 1e-6 m: six decades
    r_d = r + err[:, None] * np.array([0.6, 0.8])
    return Result(
        t=t, q=q, qd=qd, arm=ARM,
        series={"r": r, "r_d": r_d, "task_error": np.linalg.norm(r_d - r, axis=1), "q_d": q + 0.01,
                "level2_error": np.pi / 2 - q[:, 3], "level3_error": -q[:, 0],
                "manipulability": manipulability(ARM, q)},
        meta={"experiment": "synthetic-kinematic", "band_deg": BAND_DEG, "band_joints": [0, 3],
              "level_labels": ["q4 = pi/2", "q1 = 0"]},
    )


def dynamic_result() -> Result:
    """Torques and energies (kinetic + potential = constant, with a small known drift)."""
    t = np.linspace(0.0, 3.0, 301)
    q = np.stack([-np.pi / 4 + 0.3 * np.sin(2 * t + j) for j in range(4)], axis=1)
    qd = np.stack([0.6 * np.cos(2 * t + j) for j in range(4)], axis=1)
    tau = np.stack([(40.0 / (j + 1)) * np.cos(t + j) for j in range(4)], axis=1)
    kin = 5 * np.sin(t) ** 2
    pot = 5 * np.cos(t) ** 2 + 1e-3 * t
    return Result(t=t, q=q, qd=qd, tau=tau, arm=ARM,
                  series={"kinetic": kin, "potential": pot, "energy": kin + pot},
                  meta={"experiment": "synthetic-dynamic"})


def _decoded_frames(data: bytes) -> list[np.ndarray]:
    im = Image.open(io.BytesIO(data))
    return [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(im)]


def _link_midpoints(q: np.ndarray) -> np.ndarray:
    p = joint_positions(ARM, q)
    return (p[:-1] + p[1:]) / 2


def _colour_at(img: np.ndarray, px: np.ndarray) -> np.ndarray:
    c, r = np.round(px).astype(int)
    return img[r - 1:r + 2, c - 1:c + 2].reshape(-1, 3).astype(float)


def _is_link(img: np.ndarray, px: np.ndarray, tol: float = 40.0) -> bool:
    """Whether the 3x3 patch around pixel ``px`` is mostly link-coloured."""
    d = np.linalg.norm(_colour_at(img, px) - LINK_RGB, axis=1)
    return bool(np.mean(d < tol) >= 5 / 9)


# -- headless, layering ----------------------------------------------------------------------------
def test_import_peintre_does_not_load_matplotlib_and_viz_is_headless() -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("MPLBACKEND", "DISPLAY", "WAYLAND_DISPLAY")}
    code = (
        "import sys, peintre; assert 'matplotlib' not in sys.modules, 'import peintre loaded matplotlib'\n"
        "import peintre.viz, matplotlib; print(matplotlib.get_backend().lower())\n"
        "assert 'matplotlib.pyplot' not in sys.modules, 'viz imported pyplot'\n"
    )
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "agg"


# -- plots -----------------------------------------------------------------------------------------
def test_plot_joints_lines_band_and_labels() -> None:
    res = kinematic_result()
    fig = viz.plot_joints(res)
    ang, vel, err = fig.axes[:3]
    assert ang.get_ylabel() == "joint angle (rad)" and vel.get_ylabel() == "joint velocity (rad/s)"
    assert "rad" in err.get_ylabel() and err.get_xlabel() == "time (s)"
    assert "synthetic-kinematic" in fig.get_suptitle()
    solid = [ln for ln in ang.get_lines() if ln.get_linestyle() == "-" and len(ln.get_xdata()) == res.n_samples]
    dashed = [ln for ln in ang.get_lines() if ln.get_linestyle() == "--" and len(ln.get_xdata()) == res.n_samples]
    assert len(solid) == 4 and len(dashed) == 4
    for j in range(4):
        np.testing.assert_array_equal(solid[j].get_ydata(), res.q[:, j])
        np.testing.assert_array_equal(dashed[j].get_ydata(), res.series["q_d"][:, j])
    # the +-10 deg band: a horizontal span from -0.1745 to +0.1745 rad
    spans = [p for p in ang.patches if p.get_label().startswith("±")]
    assert len(spans) == 1 and "q1, q4" in spans[0].get_label()
    y0, h = spans[0].get_y(), spans[0].get_height()
    np.testing.assert_allclose([y0, y0 + h], [-np.radians(BAND_DEG), np.radians(BAND_DEG)], rtol=1e-12)
    labels = ang.get_legend_handles_labels()[1]
    assert {"q1", "q2", "q3", "q4", "desired"} <= set(labels)
    # without q_d: two panels, no dashed lines
    plain = Result(t=res.t, q=res.q, qd=res.qd)
    fig2 = viz.plot_joints(plain)
    assert [ax.get_ylabel() for ax in fig2.axes if ax.get_ylabel() in ("joint angle (rad)",
            "joint velocity (rad/s)")] == ["joint angle (rad)", "joint velocity (rad/s)"]
    assert not [ln for ln in fig2.axes[0].get_lines() if ln.get_linestyle() == "--"]


def test_plot_torques_data_and_missing_tau() -> None:
    res = dynamic_result()
    fig = viz.plot_torques(res)
    ax = fig.axes[0]
    assert ax.get_ylabel() == "joint torque (N m)" and ax.get_xlabel() == "time (s)"
    lines = ax.get_lines()[:4]
    for j in range(4):
        np.testing.assert_array_equal(lines[j].get_ydata(), res.tau[:, j])
    assert "peak 40 N m" in ax.get_legend_handles_labels()[1][0]
    with pytest.raises(ConfigError, match="tau"):
        viz.plot_torques(kinematic_result())


def test_uses_log_scale_rule() -> None:
    assert viz.uses_log_scale([1.0, 1e-2])
    assert not viz.uses_log_scale([1.0, 0.011])
    assert not viz.uses_log_scale([0.0, 0.0, 1.0])  # zeros ignored, one positive value
    assert viz.uses_log_scale([0.0, 1e-9, 1.0, np.nan])
    assert not viz.uses_log_scale([])


def test_plot_task_error_log_when_spanning_decades_and_lower_tasks() -> None:
    res = kinematic_result()
    fig = viz.plot_task_error(res)
    main, lower = fig.axes
    assert main.get_yscale() == "log" and main.get_ylabel() == "task error (m)"
    np.testing.assert_allclose(main.get_lines()[0].get_ydata(), res.series["task_error"])
    assert len(lower.get_lines()) == 2
    assert lower.get_legend_handles_labels()[1] == ["level 2: q4 = pi/2", "level 3: q1 = 0"]
    assert "rad" in lower.get_ylabel()
    # an error within one decade stays linear, and is computed from r and r_d when task_error is absent
    t = res.t
    flat = Result(t=t, q=res.q, qd=res.qd,
                  series={"r": res.series["r"], "r_d": res.series["r"] + 0.01 + 0.005 * np.sin(t)[:, None]})
    f2 = viz.plot_task_error(flat)
    assert len(f2.axes) == 1 and f2.axes[0].get_yscale() == "linear"
    np.testing.assert_allclose(f2.axes[0].get_lines()[0].get_ydata(),
                               np.sqrt(2) * (0.01 + 0.005 * np.sin(t)), rtol=1e-12)
    with pytest.raises(ConfigError, match="task error"):
        viz.plot_task_error(Result(t=t, q=res.q, qd=res.qd))


def test_plot_path_paths_workspace_and_arm_poses() -> None:
    res = kinematic_result()
    fig = viz.plot_path(res, n_poses=3)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "x (m)" and ax.get_ylabel() == "y (m)"
    assert "path in the plane" in fig.get_suptitle()
    by_label = {ln.get_label(): ln for ln in ax.get_lines()}
    np.testing.assert_array_equal(by_label["desired path"].get_xydata(), res.series["r_d"])
    np.testing.assert_array_equal(by_label["tip path"].get_xydata(), res.series["r"])
    circles = [p for p in ax.patches if isinstance(p, CirclePatch)]
    assert any(abs(c.get_radius() - ARM.reach) < 1e-12 for c in circles)
    # the arm drawn at t = 0, T/2, T: link polylines through the FK joint positions
    arms = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == ARM.n + 1 and ln.get_linestyle() == "-"]
    assert len(arms) == 3
    np.testing.assert_allclose(arms[0].get_xydata(), joint_positions(ARM, res.q[0]), atol=1e-12)
    np.testing.assert_allclose(arms[-1].get_xydata(), joint_positions(ARM, res.q[-1]), atol=1e-12)
    # without the series r, the tip path is f(q)
    bare = Result(t=res.t, q=res.q, qd=res.qd, arm=ARM)
    tip = {ln.get_label(): ln for ln in viz.plot_path(bare).axes[0].get_lines()}["tip path"]
    np.testing.assert_allclose(tip.get_xydata(), forward_kinematics(ARM, res.q), atol=1e-12)
    with pytest.raises(ConfigError, match="arm"):
        viz.plot_path(Result(t=res.t, q=res.q, qd=res.qd))


def test_plot_manipulability_and_energy() -> None:
    res = kinematic_result()
    fig = viz.plot_manipulability(res)
    assert fig.axes[0].get_ylabel().startswith("manipulability")
    np.testing.assert_array_equal(fig.axes[0].get_lines()[0].get_ydata(), res.series["manipulability"])
    # computed from the arm when no series is present: w = sqrt(det(J J^T)), sigma_min
    bare = Result(t=res.t, q=res.q, qd=res.qd, arm=ARM)
    f2 = viz.plot_manipulability(bare)
    w = f2.axes[0].get_lines()[0].get_ydata()
    from peintre.kinematics import jacobian

    J = jacobian(ARM, res.q[::100])
    np.testing.assert_allclose(w[::100], np.sqrt(np.linalg.det(J @ np.swapaxes(J, -1, -2))), rtol=1e-10)
    assert f2.axes[1].get_ylabel() == "σ_min (m)"
    dyn = dynamic_result()
    fe = viz.plot_energy(dyn)
    assert [ax.get_ylabel() for ax in fe.axes] == ["energy (J)", "E(t) − E(0) (J)"]
    drift = fe.axes[1].get_lines()[0].get_ydata()
    np.testing.assert_allclose(drift, 1e-3 * dyn.t, atol=1e-12)
    assert len(fe.axes[0].get_lines()) == 3


def test_figures_for_chooses_from_contents_and_every_axis_is_labelled() -> None:
    kin = viz.figures_for(kinematic_result())
    assert list(kin) == ["joints", "task_error", "path", "manipulability"]
    dyn = viz.figures_for(dynamic_result())
    assert list(dyn) == ["joints", "torques", "path", "energy"]
    bare = viz.figures_for(Result(t=[0.0, 1.0], q=[[0.0], [1.0]], qd=[[1.0], [1.0]]))
    assert list(bare) == ["joints"]
    for name, fig in {**kin, **{f"d-{k}": v for k, v in dyn.items()}}.items():
        assert "synthetic" in fig.get_suptitle(), name
        for ax in fig.axes:
            if not ax.get_visible() or not ax.get_lines():
                continue
            assert ax.get_ylabel(), (name, ax.get_title())
            assert "(" in ax.get_ylabel(), f"{name}: y label without a unit: {ax.get_ylabel()!r}"
        assert fig.axes[-1].get_xlabel() or fig.axes[0].get_xlabel()


def test_save_figures_writes_valid_pngs(tmp_path: Path) -> None:
    res = dynamic_result()
    paths = viz.save_figures(res, tmp_path / "out", dpi=50)
    assert [p.name for p in paths] == ["joints.png", "torques.png", "path.png", "energy.png"]
    for p in paths:
        with Image.open(p) as im:
            im.verify()
        with Image.open(p) as im:
            assert im.format == "PNG" and im.width > 200 and im.height > 100
    assert sorted(os.listdir(tmp_path / "out")) == sorted(p.name for p in paths)  # no temporary files left
    only = viz.save_figures(res, tmp_path / "one", dpi=40, names=["torques"])
    assert [p.name for p in only] == ["torques.png"]
    with pytest.raises(ConfigError, match="unknown figure"):
        viz.save_figures(res, tmp_path / "x", names=["torque"])


# -- frame sampling ---------------------------------------------------------------------------------
def test_frame_times_count_and_poses_interpolate_q() -> None:
    res = kinematic_result()
    times = viz.frame_times(res, fps=25)
    assert times.shape == (251,) and times[0] == res.t[0] and times[-1] == res.t[-1]
    assert viz.frame_times(res, fps=10, duration=3.0).shape == (31,)
    poses = viz.frame_poses(res, times)
    assert poses.shape == (251, 5, 2)
    np.testing.assert_allclose(poses[0], joint_positions(ARM, res.q[0]), atol=1e-15)
    np.testing.assert_allclose(poses[-1], joint_positions(ARM, res.q[-1]), atol=1e-15)
    # between samples: q interpolated linearly, joint by joint
    s = 3.337
    k = np.searchsorted(res.t, s) - 1
    w = (s - res.t[k]) / (res.t[k + 1] - res.t[k])
    q_s = (1 - w) * res.q[k] + w * res.q[k + 1]
    np.testing.assert_allclose(viz.frame_poses(res, [s])[0], joint_positions(ARM, q_s), atol=1e-12)
    with pytest.raises(ShapeError, match="within the run"):
        viz.frame_poses(res, [11.0])
    with pytest.raises(ConfigError, match="arm"):
        viz.frame_poses(Result(t=res.t, q=res.q, qd=res.qd), [0.0])


# -- animations -------------------------------------------------------------------------------------
def test_gif_frame_count_and_first_last_poses_match_fk(tmp_path: Path) -> None:
    res = kinematic_result()
    path = viz.animate(res, tmp_path / "anim.gif", fps=25)
    assert path == tmp_path / "anim.gif"
    data = path.read_bytes()
    with Image.open(io.BytesIO(data)) as im:
        assert im.format == "GIF" and im.is_animated and im.n_frames == 251  # 10 s x 25 fps + 1
        assert im.info["duration"] == 40 and im.size == (480, 480)
    assert len(data) < 3_000_000
    frames = _decoded_frames(data)
    first, last = frames[0], frames[-1]
    assert np.mean(np.any(first != last, axis=-1)) > 0.005  # the pictures differ
    anim = ArmAnimator(res)  # same layout: only used for the data -> pixel mapping
    x0, y0, x1, y1 = anim.readout_box
    for img, q in ((first, res.q[0]), (last, res.q[-1])):
        for px in anim.to_pixels(_link_midpoints(q)):
            if x0 - 3 <= px[0] <= x1 + 3 and y0 - 3 <= px[1] <= y1 + 3:
                continue
            assert _is_link(img, px), f"no link drawn at pixel {px} (f(q) midpoint)"
    # and the check can fail: the last pose is not drawn in the first frame
    misses = [not _is_link(first, px) for px in anim.to_pixels(_link_midpoints(res.q[-1]))]
    assert sum(misses) >= 3


def test_band_markers_coloured_inside_and_outside() -> None:
    res = kinematic_result(T=2.0, k=201)
    anim = ArmAnimator(res, fps=5, dpi=60)
    base_px = anim.to_pixels([0.0, 0.0])
    green, red = (np.array(to_rgb(COLORS[k])) * 255 for k in ("in_band", "out_band"))
    for i in range(anim.n_frames):
        img = anim.render(i)
        inside = abs(anim.q[i, 0]) <= np.radians(BAND_DEG)
        want = green if inside else red
        patch = _colour_at(img, base_px)
        assert np.min(np.linalg.norm(patch - want, axis=1)) < 30, (i, anim.q[i, 0])
    assert any(abs(anim.q[:, 0]) > np.radians(BAND_DEG)) and any(abs(anim.q[:, 0]) <= np.radians(BAND_DEG))


def test_mp4_frame_count_by_ffmpeg_and_first_frame_pose(tmp_path: Path) -> None:
    res = kinematic_result(T=2.0, k=201)
    path = viz.animate(res, tmp_path / "a.mp4", fps=5, dpi=60)
    assert path.stat().st_size > 0
    n, secs = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert n == 11 and abs(secs - 11 / 5) < 0.25  # 2 s x 5 fps + 1
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    w, h = meta["size"]
    first = np.frombuffer(next(reader), dtype=np.uint8).reshape(h, w, 3)
    reader.close()
    anim = ArmAnimator(res, fps=5, dpi=60)
    hits = [_is_link(first, px, tol=60) for px in anim.to_pixels(_link_midpoints(res.q[0]))]
    assert sum(hits) >= 3
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_animation_of_a_static_or_single_sample_run() -> None:
    q = np.tile([0.3, 0.2, 0.1, 0.0], (3, 1))
    still = Result(t=[0.0, 0.5, 1.0], q=q, qd=np.zeros_like(q), arm=ARM)
    frames = list(ArmAnimator(still, fps=10, dpi=30).frames())
    gif = write_gif(frames, 10)
    with Image.open(io.BytesIO(gif)) as im:
        assert im.n_frames == 11  # time stamps differ: no frame merged
    one = Result(t=[0.0], q=q[:1], qd=q[:1] * 0, arm=ARM)
    assert ArmAnimator(one, fps=25, dpi=30).n_frames == 1


def test_write_gif_keeps_identical_frames_and_decodes_exactly() -> None:
    rng = np.random.default_rng(3)
    pal = np.array(gif_palette().getpalette(), dtype=np.uint8).reshape(-1, 3)
    a = pal[rng.integers(0, len(pal), size=(12, 16))]
    b = a.copy()
    b[3:6, 4:9] = pal[0]
    frames = [a, a, b, b, b, a]
    decoded = _decoded_frames(write_gif(frames, 20))
    assert len(decoded) == len(frames)
    for got, want in zip(decoded, frames, strict=True):
        np.testing.assert_array_equal(got, want)


def test_quantize_maps_the_style_colours_to_themselves() -> None:
    pal = np.array(gif_palette().getpalette(), dtype=np.uint8).reshape(-1, 3)
    for name in ("link", "tip", "desired", "in_band", "out_band", "background", "text"):
        rgb = np.round(np.array(to_rgb(COLORS[name])) * 255).astype(np.uint8)
        got = pal[quantize(rgb[None, None, :])[0, 0]]
        np.testing.assert_array_equal(got, rgb, err_msg=name)


def test_animate_refuses_bad_inputs(tmp_path: Path) -> None:
    res = kinematic_result(T=1.0, k=11)
    with pytest.raises(ConfigError, match="gif"):
        viz.animate(res, tmp_path / "a.avi")
    with pytest.raises(ConfigError, match="arm"):
        viz.animate(Result(t=res.t, q=res.q, qd=res.qd), tmp_path / "a.gif")
    with pytest.raises(ConfigError, match="frame rate"):
        viz.animate(res, tmp_path / "a.gif", fps=0)
    with pytest.raises(ConfigError, match="joints"):
        viz.animate(res, tmp_path / "a.gif", arm=PlanarArm.from_bars([1.0, 1.0], [1.0, 1.0]))


def test_duration_maps_the_whole_run_and_trail_can_be_off() -> None:
    res = kinematic_result()
    short = ArmAnimator(res, fps=25, duration=2.0, dpi=40)
    assert short.n_frames == 51 and short.times[0] == 0.0 and short.times[-1] == 10.0
    tip = np.array(to_rgb(COLORS["tip"])) * 255

    def tip_pixels(anim: ArmAnimator) -> int:
        img = anim.render(anim.n_frames - 1).astype(float)
        return int(np.sum(np.linalg.norm(img - tip, axis=-1) < 40))

    with_trail = tip_pixels(ArmAnimator(res, fps=2, dpi=40))
    without = tip_pixels(ArmAnimator(res, fps=2, dpi=40, trail=False))
    assert with_trail > 3 * max(without, 1)


def test_plot_energy_with_only_the_total_shows_the_drift() -> None:
    t = np.linspace(0.0, 1.0, 11)
    res = Result(t=t, q=np.zeros((11, 1)), qd=np.zeros((11, 1)), series={"energy": -27.0 + 1e-4 * t})
    fig = viz.plot_energy(res)
    assert [ax.get_ylabel() for ax in fig.axes] == ["E(t) − E(0) (J)"]
    np.testing.assert_allclose(fig.axes[0].get_lines()[0].get_ydata(), 1e-4 * t, atol=1e-12)
    with pytest.raises(ConfigError, match="energy"):
        viz.plot_energy(Result(t=t, q=np.zeros((11, 1)), qd=np.zeros((11, 1))))
