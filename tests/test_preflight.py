"""The preflight plan and feasibility checks, each against something independent of them."""

from __future__ import annotations

import math
import tracemalloc

import numpy as np
import pytest

import peintre
from peintre.errors import ConfigError
from peintre.ik import solve_ik
from peintre.simulation import plan as P
from peintre.tasks import EndEffectorTask

ARM = peintre.PlanarArm.default()


def test_parse_size_and_format() -> None:
    assert P.parse_size("2G") == 2 * 2**30 and P.parse_size("1.5 GiB") == int(1.5 * 2**30)
    assert P.parse_size("4e9") == 4_000_000_000 and P.parse_size("512k") == 512 * 1024
    for bad in ("", "lots", "-1G", "0", "nanG", "inf"):
        with pytest.raises(ConfigError, match="expected a positive size"):
            P.parse_size(bad)
    assert P.format_bytes(2**40) == "1.00 TiB"


def test_default_memory_limit_is_the_lower_of_2_gib_and_half_the_available(tmp_path, monkeypatch) -> None:
    info = tmp_path / "meminfo"
    info.write_text("MemTotal:  8000000 kB\nMemAvailable:  3000000 kB\n")
    assert P.mem_available(str(info)) == 3000000 * 1024
    assert P.mem_available(str(tmp_path / "none")) is None
    monkeypatch.delenv(P.ENV_MEMORY, raising=False)
    monkeypatch.setattr(P.budget, "_available_now", lambda: 3000000 * 1024)
    assert P.Limits.current().max_memory == 3000000 * 1024 // 2 < 2 * 2**30
    monkeypatch.setattr(P.budget, "_available_now", lambda: 64 * 2**30)
    assert P.Limits.current().max_memory == 2 * 2**30
    monkeypatch.setattr(P.budget, "_available_now", lambda: None)
    lim = P.Limits.current()
    assert lim.max_memory == 2 * 2**30 and lim.max_steps == 10**9


def test_limits_context_restores_the_environment(monkeypatch) -> None:
    monkeypatch.delenv(P.ENV_MEMORY, raising=False)
    with P.limits(max_memory="1M", max_steps=100) as lim:
        assert lim.max_memory == 2**20 and P.Limits.current().max_steps == 100
    assert P.ENV_MEMORY not in __import__("os").environ


def _peak(fn) -> int:  # noqa: ANN001
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize("every", [1, 10, 100])
def test_dynamic_plan_bounds_what_the_run_really_allocates(every: int) -> None:
    """The estimate against the peak traced by tracemalloc (an independent count of the allocations)."""
    ctrl = peintre.PDGravity([0.5, -0.5, 0.5, 0.5])
    peintre.simulate(ARM, [0.0] * 4, None, 0.01, controller=ctrl)  # compile outside the measure
    peak = _peak(lambda: peintre.simulate(ARM, [0.0] * 4, None, 5.0, controller=ctrl, record_every=every))
    est = P.plan_dynamic(ARM, 5.0, 1e-3, 1e-3, 1, 5000, record_every=every).bytes
    assert 0.7 * peak < est < 1.5 * peak


@pytest.mark.parametrize("every", [1, 10, 100])
def test_kinematic_plan_bounds_what_the_run_really_allocates(every: int) -> None:
    c = peintre.Circle((0.5, 0.5), 0.5, 5.0)
    q0 = solve_ik(ARM, c.evaluate(0.0)[0], [0.5] * 4).q
    peintre.simulate_kinematic(ARM, EndEffectorTask(c), q0, dt=1e-2)
    peak = _peak(lambda: peintre.simulate_kinematic(ARM, EndEffectorTask(c), q0, dt=1e-3, record_every=every))
    est = P.plan_kinematic(ARM, 1, 5000, 1e-3, record_every=every).bytes
    assert 0.7 * peak < est < 1.5 * peak


def test_batch_plan_is_the_recorded_logs_plus_the_grid() -> None:
    p = P.plan_dynamic(ARM, 1.0, 1e-3, 1e-3, 1, 1000, what="simulate_batch", n_robots=7, record_every=10)
    assert p.steps == 7000 and dict(p.series)["q, qd, tau (7 x 101 x 4 each)"] == 3 * 7 * 101 * 4 * 8


def test_reach_fraction_against_the_closed_form() -> None:
    """Circle of radius 1 centred 1.5 m from the base: out of the 2 m reach where 3.25 + 3 cos(theta) > 4."""
    f = P.reach_findings(ARM, peintre.Circle((1.5, 0.0), 1.0, 10.0), 10.0)
    share = 2 * math.acos(0.25) / (2 * math.pi)
    got = float(f[0].message.split(" on ")[1].split(" %")[0]) / 100
    assert f[0].severity is P.Severity.FAILED and abs(got - share) <= 2 / (P.PATH_SAMPLES - 1)  # sampling


def test_reach_inner_disc_and_the_wrist_annulus() -> None:
    arm = peintre.PlanarArm.from_bars([1.0, 0.3], [1.0, 1.0])  # annulus 0.7 <= |r| <= 1.3
    line = peintre.Line((1.0, 0.0), (-1.0, 0.0), 2.0)
    f = P.reach_findings(arm, line, 2.0)
    assert f and "inside the unreachable disc of radius 0.7" in f[0].message
    inside = peintre.Circle((0.0, 0.0), 1.0, 1.0)
    assert P.reach_findings(arm, inside, 1.0) == []
    # with the tip angle fixed the wrist (tip - l_n (cos phi, sin phi)) must lie within reach of link 1 alone
    f = P.reach_findings(arm, inside, 1.0, orientation=0.0)
    assert f and "the wrist" in f[0].message


@pytest.mark.parametrize(("a", "b"), [(1e-4, 0.02), (0.05, 1.0), (0.5, 0.2), (0.01, 2.2), (3.0, 1.9), (0.0, 0.0)])
def test_loop_growth_matches_the_sampled_double_integrator(a: float, b: float) -> None:
    """The spectral radius against iterating the exact zero-order-hold recurrence (h = m = 1)."""
    x, v = 1.0, 0.0
    for _ in range(2000):
        u = -a * x - b * v
        x, v = x + v + u / 2, v + u
    rho = P.loop_growth(a, b)
    assert (rho < 1) == (a / 2 < b < 2) or math.isclose(rho, 1.0)
    if rho > 1.01:
        assert math.log(math.hypot(x, v)) / 2000 == pytest.approx(math.log(rho), rel=0.02)


def test_the_report_gains_are_refused_at_1khz_and_accepted_at_10khz() -> None:
    g = peintre.Gains.preset("report")
    f1 = P.gain_findings(ARM, g.kp, g.kd, 1e-3, 2000, [0.0] * 4)
    assert [f.severity for f in f1] == [P.Severity.FAILED] and "joint 4" in f1[0].message
    assert P.gain_findings(ARM, g.kp, g.kd, 1e-4, 20000, [0.0] * 4) == []


def test_torque_findings_use_the_gravity_torque() -> None:
    q = np.array([0.3, -0.2, 0.1, 0.0])
    g = np.abs(peintre.gravity_vector(ARM, q))
    assert P.torque_findings(ARM, g * 1.01, q, q) == []
    found = P.torque_findings(ARM, g * 0.99, q, q)
    assert [f.severity for f in found] == [P.Severity.WARNING, P.Severity.FAILED]
    assert f"{g[0]:.4g} N m" in found[1].message or f"{g[1]:.4g} N m" in found[1].message


def test_allow_demotes_only_the_named_checks() -> None:
    bad = [P.Finding("reach", P.Severity.FAILED, "far"), P.Finding("gains", P.Severity.FAILED, "stiff")]
    with P.allow("reach"), pytest.raises(peintre.errors.Infeasible, match="stiff") as info:
        P.decide(bad)
    assert "far" not in str(info.value).split("cannot succeed:")[1].split(". To run")[0]
    with P.allow("all"):
        assert P.decide(bad) == ["far (allowed on purpose: run anyway)", "stiff (allowed on purpose: run anyway)"]
    with pytest.raises(ConfigError, match="expected checks among"):
        with P.allow("everything"):
            pass


def test_observers_see_the_runs_that_start_only() -> None:
    seen: list = []
    with P.observe(seen.append):
        peintre.simulate(ARM, [0.0] * 4, None, 0.01)
        with pytest.raises(peintre.errors.RunTooLarge):
            peintre.simulate(ARM, [0.0] * 4, None, 1e7)
        with pytest.raises(peintre.errors.Infeasible):
            peintre.simulate_kinematic(ARM, EndEffectorTask(peintre.Circle((0.5, 0.5), 5.0, 1.0)), [0.5] * 4)
    assert len(seen) == 1 and seen[0].steps == 10 and seen[0].what == "simulate"


def test_long_runs_are_announced_with_the_estimate(capsys) -> None:
    from dataclasses import replace

    from peintre import cli

    short = P.plan_dynamic(ARM, 1.0, 1e-3, 1e-3, 1, 1000)
    cli._announce(short)
    assert capsys.readouterr().err == ""
    cli._announce(replace(short, steps=int(60 * P.RATES["compiled-dynamic"])))
    err = capsys.readouterr().err
    assert "a long run: simulate" in err and "about 1 min" in err


@pytest.mark.parametrize(("kp", "kd", "diverges"), [(1e7, 10.0, True), (1e5, 3000.0, True), (1e5, 600.0, False),
                                                    (100.0, 20.0, False)])
def test_task_space_stiffness_rule_agrees_with_the_simulation(kp: float, kd: float, diverges: bool) -> None:
    """The verdict of the rule (refused or not) against what the simulated closed loop does, allowed to run."""
    c = peintre.Circle((0.5, 0.5), 0.5, 1.0)
    q0 = solve_ik(ARM, c.evaluate(0.0)[0], [0.5] * 4).q
    ctrl = peintre.TaskSpaceOneLayer(c, kp=kp, kd=kd)
    refused = P.axis_finding("law", kp, kd, 1.0, 1e-3, 1000)
    assert (refused is not None and refused.severity is P.Severity.FAILED) == diverges
    with P.allow("gains"):
        res = peintre.simulate(ARM, q0, None, 1.0, controller=ctrl, ignore_errors=True)
    assert res.meta["success"] is not diverges
