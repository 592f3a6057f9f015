"""The progress bar of a long run: driven by the loop's own counter, drawn only on a terminal."""

from __future__ import annotations

import io
import re
import time

import numpy as np
import pytest

import peintre
from peintre.ik import solve_ik
from peintre.simulation import progress
from peintre.tasks import EndEffectorTask

ARM = peintre.PlanarArm.default()
HORIZONTAL = [0.0, 0.0, 0.0, 0.0]
RATE = re.compile(r"(\d+(\.\d+)?(e[+-]\d+)?) ticks/s")


class FakeTerminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def _frames(stream: io.StringIO) -> list[str]:
    return [f.replace("\033[K", "").rstrip("\n") for f in stream.getvalue().split("\r") if f.strip()]


def _eager(stream: io.StringIO):  # noqa: ANN202
    """A reporter that draws at once and often (the defaults wait 1 s and want 2 s left)."""
    return progress.reporting(stream, interval=0.005, delay=0.0, min_left=0.0)


def test_render_names_share_rate_and_time_left() -> None:
    line = progress.render("simulate", 300, 1200, 3.0)
    assert "25 %" in line and "300/1200 ticks" in line and "100 ticks/s" in line and "9.0 s left" in line
    assert progress.render("simulate", 1200, 1200, 3.0).endswith("done in 3.0 s")
    assert "3 min 20 s left" in progress.render("x", 1, 201, 1.0, "steps")


def test_the_compiled_loop_is_read_while_it_runs() -> None:
    peintre.simulate(ARM, HORIZONTAL, None, 0.01, dt=1e-5)  # compiled (or loaded) before the timing
    out = FakeTerminal()
    with _eager(out):
        res = peintre.simulate(ARM, HORIZONTAL, None, 1.0, dt=1e-5)  # 1000 ticks of 100 RK4 steps, ~0.1 s
    frames = _frames(out)
    done = [float(re.search(r"% (\S+)/\S+ ticks", f).group(1)) for f in frames]
    assert res.meta["success"] and res.meta["engine"] == "compiled"
    # intermediate frames: the counter moved while the (GIL-free) loop ran, and it ends at n_ticks
    assert any("ticks/s" in f and " left" in f for f in frames[:-1])
    assert frames[-1].startswith("simulate [" + "#" * progress.WIDTH) and "1000/1000 ticks" in frames[-1]
    assert "done in" in frames[-1] and out.getvalue().endswith("\n")
    assert len(frames) >= 3 and done == sorted(done)


def test_a_python_controller_is_read_too_and_the_rate_is_the_loops() -> None:
    def slow(t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        time.sleep(2e-4)
        return np.zeros(4)

    out = FakeTerminal()
    t0 = time.perf_counter()
    with _eager(out):
        peintre.simulate(ARM, HORIZONTAL, None, 0.2, controller=slow)
    wall = time.perf_counter() - t0
    frames = _frames(out)
    mid = [f for f in frames if "100 %" not in f]
    assert mid and all(" left" in f for f in mid)
    rate = float(RATE.search(frames[-1]).group(1))
    assert 200 / wall * 0.5 < rate < 200 / wall * 2  # the measured rate, not an estimate
    assert "200/200 ticks" in frames[-1]


@pytest.mark.parametrize(("engine", "duration"), [("compiled", 10.0), ("python", 0.5)])
def test_the_kinematic_loop_counts_its_steps(engine: str, duration: float) -> None:
    circle = peintre.Circle((0.5, 0.5), 0.5, duration)
    q0 = solve_ik(ARM, circle.evaluate(0.0)[0], [0.5] * 4).q
    peintre.simulate_kinematic(ARM, EndEffectorTask(circle, gain=10.0), q0, dt=0.1)  # compiled before the run
    out = FakeTerminal()
    with progress.reporting(out, tty=True, interval=1e-3, delay=0.0, min_left=0.0):
        res = peintre.simulate_kinematic(ARM, EndEffectorTask(circle, gain=10.0), q0, dt=1e-3, engine=engine,
                                         record_every=10)
    frames = _frames(out)
    n = int(round(duration / 1e-3))
    assert res.meta["success"] and res.meta["engine"] == engine and len(frames) >= 2
    assert f"{n}/{n} steps" in frames[-1] and "steps/s" in frames[-1]
    assert any(f"/{n} steps" in f and " left" in f for f in frames[:-1])  # read while the loop ran


def test_nothing_is_drawn_on_a_stream_that_is_not_a_terminal(capsys) -> None:
    plain = io.StringIO()
    with progress.reporting(plain, interval=0.005, delay=0.0, min_left=0.0) as rep:
        peintre.simulate(ARM, HORIZONTAL, None, 1.0, dt=1e-5)
    assert not rep.draw and plain.getvalue() == ""
    peintre.simulate(ARM, HORIZONTAL, None, 1.0, dt=1e-5)  # no reporting block at all (the API)
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""


def test_short_runs_are_not_drawn_with_the_default_thresholds() -> None:
    out = FakeTerminal()
    with progress.reporting(out, interval=0.005):  # the default delay (1 s) and time left (2 s)
        peintre.simulate(ARM, HORIZONTAL, None, 1.0, dt=1e-5)
    assert out.getvalue() == ""


def test_a_failing_run_stops_the_bar_and_keeps_the_error() -> None:
    def broken(t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        time.sleep(1e-4)
        if t > 0.05:
            raise RuntimeError("sensor lost")
        return np.zeros(4)

    out = FakeTerminal()
    with _eager(out), pytest.raises(peintre.simulation.guard.ControllerFailed, match="sensor lost"):
        peintre.simulate(ARM, HORIZONTAL, None, 0.2, controller=broken)
    frames = _frames(out)
    assert frames and "200 ticks" in frames[-1] and "100 %" not in frames[-1]
    assert not progress.active() or not progress.active().busy
