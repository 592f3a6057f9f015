"""The 3-D replay of spatial runs (issue 23, point 5): its data, its hosts and its animation.

The data of ``peintre.viz.player3d`` are exact samples of the run (never interpolated) whose joint origins
and tip are the arm's ``frame_pose`` at that sample; ``replay`` and the report pick the 3-D player for a
spatial run; ``animate`` writes a 3-D GIF of ``round(duration * fps) + 1`` frames.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

import peintre
from peintre import PlanarArm, Result
from peintre.io import save_result
from peintre.model_spatial import SpatialArm
from peintre.viz import player, player3d, replay

ROBOTS = Path(__file__).parent / "robots"
Q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])


@pytest.fixture(scope="module")
def arm() -> SpatialArm:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the fingers, off the chain, are locked (a UrdfWarning)
        return peintre.load_robot(ROBOTS / "arm7_hand.urdf", tip="arm7_hand_tcp")


def spatial_run(arm: SpatialArm, amplitude: float = 0.4, k: int = 1001, *, with_arm: bool = True,
                meta: dict | None = None) -> Result:
    """A smooth joint trajectory of ``arm`` (K samples over 4 s), its tip and a desired tip 1 cm off."""
    t = np.linspace(0.0, 4.0, k)
    q = Q0 + amplitude * np.sin(np.outer(t, np.linspace(0.5, 1.5, arm.n)))
    tip = peintre.frame_pose(arm, q)[:, :3, 3]
    return Result(t=t, q=q, qd=np.gradient(q, t, axis=0), arm=arm if with_arm else None,
                  series={"r": tip, "r_d": tip + 0.01, "task_error": np.full(k, 0.01 * np.sqrt(3))},
                  meta={"experiment": f"swing {amplitude}", **(meta or {})})


def test_the_payload_is_exact_samples_with_the_frame_poses_of_the_arm(arm):
    res = spatial_run(arm)
    p = player3d.run_payload("a", res, "kinematic", max_frames=200)
    idx = player.decimate_indices(res.n_samples, 200)
    n = arm.n
    assert len(p["t"]) == len(idx) <= 200 and p["n_joints"] == n
    assert np.array_equal(p["t"], np.round(res.t[idx], 6))  # every frame is a sample of the run
    assert np.array_equal(p["q"], np.round(res.q[idx], 4))
    pts = np.asarray(p["pts"]).reshape(len(idx), n + 2, 3)
    axes = np.asarray(p["axes"]).reshape(len(idx), n, 3)
    q = res.q[idx]
    np.testing.assert_allclose(pts[:, -1], peintre.frame_pose(arm, q)[:, :3, 3], atol=5.1e-5)  # the tip
    np.testing.assert_allclose(pts[:, 0], np.broadcast_to(arm.base[:3, 3], (len(idx), 3)), atol=5.1e-5)
    for i, name in enumerate(arm.link_names):  # joint i's origin: its body's frame
        T = peintre.frame_pose(arm, q, name)
        np.testing.assert_allclose(pts[:, i + 1], T[:, :3, 3], atol=5.1e-5)
        np.testing.assert_allclose(axes[:, i], T[:, :3, :3] @ arm.axes[i], atol=5.1e-3)
    np.testing.assert_allclose(np.linalg.norm(axes, axis=-1), 1.0, atol=2e-2)
    np.testing.assert_allclose(p["desired"], np.asarray(res["r_d"])[idx], atol=5.1e-5)
    assert p["log"] and p["plot_label"].startswith("tip error")


def test_a_short_run_keeps_every_sample_and_the_payload_is_json(arm):
    res = spatial_run(arm, k=50)
    p = player3d.run_payload("a", res, "")
    assert len(p["t"]) == 50
    assert json.loads(player.to_json(p))["id"] == "a"


def test_the_key_series_of_a_spatial_tip_without_an_error_is_its_height(arm):
    res = spatial_run(arm, k=20)
    res = Result(t=res.t, q=res.q, qd=res.qd, series={"r": res["r"]}, arm=arm)
    s = player.key_series(res, "")
    assert s.label == "tip height z" and np.array_equal(s.values, res["r"][:, 2])
    planar = Result(t=[0.0, 1.0], q=[[0.0], [0.1]], qd=[[0.0], [0.0]], series={"r": [[1.0, 0.0], [1.0, 0.1]]})
    assert player.key_series(planar, "").label == "tip height y"


def test_the_chain_round_trips_through_json(arm):
    back = player3d.chain_from_dict(json.loads(json.dumps(player3d.chain_dict(arm))))
    q = spatial_run(arm, k=30).q
    for name in (*arm.link_names, arm.tip):
        np.testing.assert_allclose(peintre.frame_pose(back, q, name), peintre.frame_pose(arm, q, name), atol=1e-14)
    assert back.tip == arm.tip and back.joint_names == arm.joint_names


def test_the_default_view_fits_every_frame_of_every_run(arm):
    runs = [player3d.run_payload(str(a), spatial_run(arm, a), "") for a in (0.2, 0.7)]
    data = player3d.part_payload("p", "t", runs)
    assert data["dim"] == 3 and [r["color"] for r in data["runs"]] == list(player.PALETTE[:2])
    V, P = player3d.camera_matrices(data["view"])
    for r in runs:
        px = player3d.project(np.asarray(r["pts"]).reshape(-1, 3), V, P)
        assert px[:, 0].min() > 0 and px[:, 0].max() < player3d.WIDTH
        assert px[:, 1].min() > 0 and px[:, 1].max() < player3d.HEIGHT
    # the picture is not a speck either: the runs span at least a third of the canvas's height
    allpx = player3d.project(np.vstack([np.asarray(r["pts"]).reshape(-1, 3) for r in runs]), V, P)
    assert np.ptp(allpx[:, 1]) > player3d.HEIGHT / 3


def test_replay_picks_the_3d_player_for_a_spatial_run(arm):
    r3 = replay({"slow": spatial_run(arm, 0.2), "fast": spatial_run(arm, 0.6)}, max_frames=100)
    assert r3.runs == ("slow", "fast")
    assert r3.html.count("class='peintre-player3d-data'") == 1 and "class='peintre-player-data'" not in r3.html
    assert r3.html.index("peintrePlayerKit") < r3.html.index("peintrePlayers3d")  # player.js runs first
    assert "</" not in player3d.player_script()  # inlined as is
    planar = Result(t=[0.0, 1.0], q=[[0.0] * 4, [0.3] * 4], qd=np.zeros((2, 4)), arm=PlanarArm.default())
    r2 = replay(planar)
    assert "class='peintre-player-data'" in r2.html and "peintre-player3d-data" not in r2.html
    mixed = replay({"planar": planar, "spatial": spatial_run(arm, 0.2, k=20)})  # the planar one in z = 0
    data = json.loads(mixed.html.split("data-target=")[1].split(">", 1)[1].split("</script>")[0])
    assert data["dim"] == 3 and len(data["runs"][0]["pts"][0]) == 3 * (4 + 2)


def _report(reps, folder, **kw):
    from peintre.study.report import render_report

    return render_report(reps, folder, **kw)


def _rep(id_: str, data: str):
    from peintre.study.runner import ExperimentReport

    return ExperimentReport(id=id_, name=id_, part="tracking", title="", equation="", params={}, status="ok",
                            data=data)


def test_the_report_gives_a_spatial_part_the_3d_player(arm, tmp_path):
    chain = {"chain": player3d.chain_dict(arm)}  # what a spatial run can save with it
    reps = []
    for i, a in enumerate((0.2, 0.6)):
        (tmp_path / f"r{i}").mkdir()
        save_result(spatial_run(arm, a, k=300, with_arm=False, meta=chain), tmp_path / f"r{i}" / "data.npz")
        reps.append(_rep(f"r{i}", f"r{i}/data.npz"))
    page = _report(reps, tmp_path)
    assert page.count("class='peintre-player3d-data'") == 1 and "peintrePlayers3d" in page
    planar_only = _report([], tmp_path)
    assert "peintrePlayers3d" not in planar_only  # the 3-D script only where a part needs it


def test_the_report_draws_runs_without_an_arm_with_the_studys_spatial_arm(arm, tmp_path):
    from peintre.study.report.assets import _player

    (tmp_path / "r0").mkdir()
    save_result(spatial_run(arm, 0.3, k=100, with_arm=False), tmp_path / "r0" / "data.npz")
    reps = [_rep("r0", "r0/data.npz")]
    assert _player("tracking", "T", reps, tmp_path) == ""  # no arm at all: no replay
    block = _player("tracking", "T", reps, tmp_path, arm)
    data = json.loads(block.split("data-target='player-tracking'>")[1].removesuffix("</script>"))
    assert data["dim"] == 3 and data["runs"][0]["n_joints"] == arm.n


def test_a_payload_per_run_is_small(arm):
    """About 150 kB per run of the 7-joint arm at 400 frames: the default study's page stays far below 20 MB."""
    size = len(player.to_json(player3d.run_payload("run", spatial_run(arm), "tracking")))
    assert size < 200_000


def test_animate_writes_a_3d_gif_of_the_right_frame_count(arm, tmp_path):
    from PIL import Image

    from peintre.viz import animate
    from peintre.viz.animation3d import ArmAnimator3D

    res = spatial_run(arm, 0.5, k=201)
    path = animate(res, tmp_path / "a.gif", fps=4, dpi=30)  # handed over to animate3d: a spatial arm
    with Image.open(path) as im:
        assert im.n_frames == round(4.0 * 4) + 1
    assert path.stat().st_size > 1000
    anim = ArmAnimator3D(res, fps=2, dpi=20)
    assert anim.points.shape == (9, arm.n + 2, 3)
    np.testing.assert_allclose(anim.points[-1, -1], peintre.frame_pose(arm, res.q[-1])[:3, 3], atol=1e-12)
    assert (anim.render(0) != anim.render(8)).any()


def test_animate_writes_a_3d_mp4(arm, tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    from peintre.viz import animate3d

    path = animate3d(spatial_run(arm, 0.5, k=41), tmp_path / "a.mp4", fps=2, dpi=20)
    assert path.stat().st_size > 500
