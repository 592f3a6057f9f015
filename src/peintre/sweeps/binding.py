"""How a control experiment's parameters become the per-point arrays of one compiled sweep batch.

The joint-space control experiments (regulation ``reg-*``, tracking ``track-*``) run one simulation of a
plant (the arm with ``payload`` and ``tau_max``) under one built-in controller whose model is the nominal
arm. :func:`batch_arrays` builds, for a list of points, exactly what :func:`peintre.simulate` would hand the
compiled loop for each of them (the same helpers as :mod:`peintre.experiments.control`), sharing what points
have in common: one reference table per distinct reference, one packed plant per distinct payload.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._kernels import packed
from .._kernels.codes import Integrator
from .._kernels.kinds import loop_model, stack_plants
from .._validate import positive_scalar
from ..control import PD, PID, ComputedTorque, JointController, PDFeedforward, PDGravity
from ..errors import ConfigError
from ..experiments import control as ctl
from ..experiments.free_motion import joint_vector
from ..experiments.parameters import Parameters
from ..experiments.registry import adapt_defaults
from ..experiments.registry import get as get_experiment
from ..metrics.control import energy_ref
from ..model import PlanarArm
from ..model_spatial import SpatialArm
from ..simulation.closed_loop import _noise, check_start, compiled_controller, grid
from ..simulation.guard import ENERGY_RATIO, MAX_ABS
from ..simulation.integrators import ADAPTIVE, check_integrator
from ..trajectory import JointSpline

__all__ = ["SWEEPABLE", "PART_METRICS", "EXTRA_METRICS", "STRUCTURAL", "Binding", "binding", "batch_arrays",
           "start_in_range", "Batch", "time_grid"]

#: The experiments a sweep runs in one compiled batch: name -> (controller class, part).
SWEEPABLE: dict[str, tuple[type[JointController], str]] = {
    "reg-pd": (PD, "regulation"),
    "reg-pid": (PID, "regulation"),
    "reg-pd-gravity": (PDGravity, "regulation"),
    "track-pd-gravity": (PDGravity, "tracking"),
    "track-pd-ffw": (PDFeedforward, "tracking"),
    "track-computed-torque": (ComputedTorque, "tracking"),
    "track-computed-torque-payload": (ComputedTorque, "tracking"),
}
#: The metrics of each part, as the experiments report them (:mod:`peintre.metrics.control`).
PART_METRICS = {
    "regulation": ("steady_state_error", "settling_time", "overshoot", "torque_peak", "torque_rms"),
    "tracking": ("joint_error_max", "joint_error_rms", "task_error_max", "torque_peak", "torque_rms"),
}
#: Metrics every sweep offers besides the experiment's: the divergence flag and time, torque saturation.
EXTRA_METRICS = ("diverged", "diverged_at", "saturated_fraction")
#: Parameters that give the gains (see :func:`frequency_gains`).
GAIN_PARAMS = ("gains", "omega", "zeta", "kp", "kd", "ki")
#: Parameters that fix the time grid and integrator: points differing in them run in separate batch calls.
STRUCTURAL = ("duration", "dt", "control_dt", "integrator")
#: Parameters that give a point its own noise table, or its own reference table.
NOISE_PARAMS = ("sensor_noise", "sensor_noise_qd")
REFERENCE_PARAMS = ("q0", "q_d", "q_start", "q_end", "spline_duration", "profile", "duration", "dt", "control_dt")


@dataclass(frozen=True)
class Binding:
    """A sweepable experiment on an arm: its controller class, part and full defaults (adapted to N)."""

    name: str
    cls: type[JointController]
    part: str
    arm: PlanarArm
    defaults: Mapping[str, Any]
    types: Mapping[str, Any]
    params: type[Parameters]

    def point(self, values: Mapping[str, Any]) -> Any:
        """The experiment's parameters (its :class:`~peintre.experiments.parameters.Parameters`) of one point of
        a sweep: ``values`` are the defaults, the spec's fixed values and a design row, already checked by type
        when the spec was read (:func:`peintre.sweeps.spec.check_value`)."""
        return self.params(**values)


def binding(name: str, arm: PlanarArm) -> Binding:
    """The :class:`Binding` of experiment ``name``, or a ConfigError naming it when it cannot be swept.

    Examples
    --------
    >>> b = binding("track-computed-torque", PlanarArm.default())
    >>> b.part, b.defaults["omega"]
    ('tracking', 20.0)
    """
    exp = get_experiment(name)
    if name not in SWEEPABLE:
        raise ConfigError(
            f"experiment {name!r} cannot be swept in a compiled batch (sweepable: {', '.join(SWEEPABLE)}); "
            "the task-space experiments generate their start by IK and are left to `peintre run`",
            key="experiment", value=name)
    cls, part = SWEEPABLE[name]
    defaults = {**exp.defaults, **adapt_defaults(exp.defaults, arm.n, limits=(arm.q_min, arm.q_max))}
    return Binding(name, cls, part, arm, defaults, exp.types, exp.params)


@dataclass
class Batch:
    """The arrays of one :func:`peintre._kernels.sweep.sweep_batch` call (B points, N joints, K ticks)."""

    kind: int
    Pm: np.ndarray
    tref: np.ndarray
    fpar: np.ndarray
    tau_c: np.ndarray
    flags: np.ndarray
    Ps: np.ndarray        # (B, 8, C) packed plants
    G: np.ndarray         # (B, 3, N) kp, kd, ki
    TL: np.ndarray        # (B, N) applied-torque limits (N m)
    Q0: np.ndarray        # (B, N)
    QD0: np.ndarray       # (B, N)
    jrefs: np.ndarray     # (U, Kj, 3, N)
    jidx: np.ndarray      # (B,) int64
    noises: np.ndarray    # (V, K, 2N)
    nidx: np.ndarray      # (B,) int64, -1: no noise
    elims: np.ndarray     # (B,) J
    n_ticks: int
    nsub: int
    dt: float
    h: float
    integ: int
    max_abs: float


def time_grid(duration: Any, dt: Any, control_dt: Any) -> tuple[float, int, int]:
    """(control period h, substeps per period, control periods) of a point's ``duration``, ``dt`` and
    ``control_dt`` (s), each checked a positive finite number first (a ConfigError naming it)."""
    grid_values = {"duration": duration, "dt": dt, "control_dt": control_dt}
    for k, v in grid_values.items():
        positive_scalar(v, k)
    return grid(float(duration), float(dt), float(control_dt))


def _structure(p: Any) -> tuple[float, int, int, float, str]:
    integrator = check_integrator(p.integrator)
    if integrator in ADAPTIVE:
        raise ConfigError(f"a sweep needs a fixed-step integrator, got {integrator!r}", key="integrator",
                          value=integrator)
    h, nsub, n_ticks = time_grid(p.duration, p.dt, p.control_dt)
    return h, nsub, n_ticks, float(p.dt), integrator


def _reference(b: Binding, p: Any) -> tuple[Any, np.ndarray, np.ndarray]:
    """(reference, start q0, configuration where the gains take the inertia) of point ``p``."""
    if b.part == "regulation":
        q0 = joint_vector(b.arm, p.q0, "q0")
        target = joint_vector(b.arm, p.q_d, "q_d")
        return target, q0, target
    qs = joint_vector(b.arm, p.q_start, "q_start")
    qe = joint_vector(b.arm, p.q_end, "q_end")
    return JointSpline(qs, qe, float(p.spline_duration), str(p.profile)), qs, qs


class _Cache(dict):
    def get_or(self, key: Any, make: Any) -> Any:
        if key not in self:
            self[key] = make()
        return self[key]


def batch_arrays(b: Binding, points: Sequence[Any]) -> Batch:
    """The arrays of one compiled batch for ``points`` (the experiment's parameters, :meth:`Binding.point`, of
    points sharing the STRUCTURAL values).

    Each point gets what :func:`peintre.experiments.control` would simulate: the plant
    ``arm.with_payload(payload)`` with torques limited to ``tau_max``, gains from ``gains`` / ``omega`` /
    ``zeta`` on the nominal model, the reference and start of the experiment, and the noise table of
    :func:`peintre.simulate` for ``(sensor_noise, sensor_noise_qd)`` and ``seed``. The per-point work is a
    few cache look-ups and array writes (see :func:`plant_column` and :func:`frequency_gains`).
    """
    h, nsub, n_ticks, dt, integrator = _structure(points[0])
    times = np.arange(n_ticks + 1) * h
    n = b.arm.n
    P0 = packed(b.arm)
    plants, gains, refs = _Cache(), _Cache(), _Cache()
    jrefs: list[np.ndarray] = []
    noises: list[np.ndarray] = []
    B = len(points)
    spatial = isinstance(b.arm, SpatialArm)
    Ps: Any = [None] * B if spatial else np.empty((B, *P0.shape))
    G = np.empty((B, 3, n))
    TL = np.empty((B, n))
    Q0 = np.empty((B, n))
    jidx = np.empty(B, dtype=np.int64)
    nidx = np.full(B, -1, dtype=np.int64)
    elims = np.empty(B)
    specs = []
    for j, p in enumerate(points):
        rkey = _ref_key(b, p)
        if rkey not in refs:
            reference, q0, q_ref = _reference(b, p)
            ctrl, _ = compiled_controller(b.cls(reference, gains=_experiment_gains(b, p, q_ref), model=b.arm), b.arm,
                                          f"a sweep of {b.name}")  # the engine rule: its compiled form runs
            specs.append(ctrl.compiled_form(b.arm, times, q0, np.zeros(n)))
            refs[rkey] = (len(jrefs), q0, q_ref, unit_inertia(b, q_ref))
            jrefs.append(specs[-1].jref)
        row, q0, q_ref, m = refs[rkey]
        Ps[j], TL[j], elims[j] = plants.get_or((float(p.payload), float(p.tau_max)), lambda p=p: _plant(b, P0, p))
        G[j] = gains.get_or((repr([getattr(p, k) for k in GAIN_PARAMS]), rkey),
                            lambda p=p, q_ref=q_ref, m=m: frequency_gains(b, p, q_ref, m))
        Q0[j], jidx[j] = q0, row
        sigma = (float(p.sensor_noise), float(p.sensor_noise_qd))
        if sigma != (0.0, 0.0):  # simulate's table is empty then
            table = _noise(sigma, int(p.seed), n_ticks + 1, n)
            nidx[j] = len(noises)
            noises.append(table)
    spec = specs[0]
    Ps = stack_plants(Ps) if spatial else Ps  # a spatial arm's plants, stacked for the kernel's model_at
    return Batch(
        kind=int(spec.kind), Pm=spec.Pm, tref=spec.tref, fpar=spec.fpar, tau_c=spec.tau_c, flags=spec.flags,
        Ps=Ps, G=G, TL=TL, Q0=Q0, QD0=np.zeros((B, n)), jrefs=_stack(jrefs, (1, 3, n)), jidx=jidx,
        noises=_stack(noises, (n_ticks + 1, 2 * n)), nidx=nidx, elims=elims, n_ticks=n_ticks, nsub=nsub, dt=dt,
        h=h, integ=int(Integrator.from_label(integrator)), max_abs=MAX_ABS)


def start_in_range(b: Binding, p: Any) -> None:
    """The checks of :func:`peintre.simulate` on the start of point ``p`` (its plant with the payload, its
    start, its noise levels against the divergence guard): the same numbers are refused as in a run."""
    _, q0, _ = _reference(b, p)
    plant = b.arm.with_payload(float(p.payload)) if p.payload else b.arm
    check_start(plant, q0, np.zeros(b.arm.n), (float(p.sensor_noise), float(p.sensor_noise_qd)), MAX_ABS)


def _ref_key(b: Binding, p: Any) -> tuple:
    """The values that fix a point's reference and start (before any validation)."""
    if b.part == "regulation":
        return (tuple(p.q0), tuple(p.q_d))
    return (tuple(p.q_start), tuple(p.q_end), p.spline_duration, p.profile)


def frequency_gains(b: Binding, p: Any, q_ref: np.ndarray, m: np.ndarray) -> np.ndarray:
    """``(kp, kd, ki)`` (3, N) of the experiment's gains: ``kp``/``kd``/``ki`` or a preset as the experiment
    takes them, or
    :meth:`~peintre.control.Gains.from_frequency` with the joint inertia ``m`` taken once per reference
    configuration (:func:`unit_inertia`): ``kp = m omega^2``, ``kd = 2 zeta omega m``,
    ``ki = 0.1 omega kp`` (the same operations, so the same bits; the tests compare with the experiment's
    own gains).
    """
    if any(v is not None for v in (p.kp, p.kd, p.ki, p.gains)):
        g = _experiment_gains(b, p, q_ref)
        return np.stack([g.kp, g.kd, g.ki])
    w, z = float(p.omega), float(p.zeta)
    kp = m * w**2
    return np.broadcast_to(np.stack([kp, 2.0 * z * w * m, 0.1 * w * kp]), (3, b.arm.n))


def unit_inertia(b: Binding, q_ref: np.ndarray) -> np.ndarray:
    """The ``m`` of :meth:`Gains.from_frequency` for the experiment (``omega = zeta = 1`` gives ``kp = m``
    exactly), taken at the reference configuration ``q_ref``."""
    unit = b.cls is ComputedTorque
    return _experiment_gains(b, ctl.JointGains(omega=1.0, zeta=1.0), q_ref).kp[: 1 if unit else None]


def _experiment_gains(b: Binding, p: Any, q_ref: np.ndarray) -> Any:
    """The experiment's own gains for the parameters ``p`` (``kp``/``kd``/``ki``, a preset, or omega/zeta)."""
    return ctl._gains(b.arm, p, lambda: q_ref, unit=b.cls is ComputedTorque)


def plant_column(arm: PlanarArm, P: np.ndarray, payload: float) -> np.ndarray:
    """The packed plant ``packed(arm.with_payload(payload))``: the last link's mass, CoM and inertia
    (:meth:`PlanarArm.with_payload`'s formulas, in the same order), on a copy of the packed nominal ``P``."""
    out = P.copy()
    k = arm.n - 1
    if payload:
        m, c, i_c, d = float(arm.masses[-1]), float(arm.com[-1]), float(arm.inertia[-1]), float(arm.lengths[-1])
        mt = m + payload
        c_new = (m * c + payload * d) / mt
        out[1, k], out[2, k], out[3, k] = mt, c_new, i_c + m * (c - c_new) ** 2 + payload * (d - c_new) ** 2
    return out


def _stack(tables: list[np.ndarray], shape: tuple[int, ...]) -> np.ndarray:
    """Tables of one shape stacked (C-contiguous); a single zero table when there is none."""
    if not tables:
        return np.zeros((1, *shape))
    return np.ascontiguousarray(np.stack(tables))


def _plant(b: Binding, P0: np.ndarray, p: Any) -> tuple[np.ndarray, np.ndarray, float]:
    """(packed plant, applied-torque limits, energy-guard limit) of ``payload`` and ``tau_max``."""
    payload, lim = float(p.payload), float(p.tau_max)
    if payload < 0 or not lim > 0:  # the experiment's own check names the parameter
        ctl._plant(b.arm, payload, lim)
    if isinstance(b.arm, SpatialArm):  # the spatial kind: its plant with the payload (the loop takes TL apart)
        arm = b.arm.with_payload(payload) if payload else b.arm
        tl = np.minimum(arm.tau_max, lim) if math.isfinite(lim) else np.array(arm.tau_max, dtype=float)
        return loop_model(arm), tl, ENERGY_RATIO * (energy_ref(arm) or 1.0)
    P = plant_column(b.arm, P0, payload)
    tl = np.minimum(b.arm.tau_max, lim) if math.isfinite(lim) else np.array(b.arm.tau_max, dtype=float)
    P[6, : b.arm.n] = tl
    e_ref = float(np.sum(P[1, : b.arm.n]) * np.linalg.norm(b.arm.gravity) * np.sum(b.arm.lengths))
    return P, tl, ENERGY_RATIO * (e_ref if e_ref > 0 else 1.0)


def own_tables(b: Binding, names: Iterable[str], fixed: Mapping[str, Any]) -> tuple[bool, bool]:
    """``(noisy, own_reference)``: whether each point of a sweep over ``names`` (with ``fixed`` values) has its
    own sensor-noise table (2N per tick) and its own reference table (3N per tick), which size its chunks.

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> own_tables(binding("track-computed-torque", PlanarArm.default()), ["omega"], {"sensor_noise": 1e-3})
    (True, False)
    """
    p = b.point({**b.defaults, **fixed})
    names = set(names)
    noisy = bool(names & set(NOISE_PARAMS)) or bool(p.sensor_noise or p.sensor_noise_qd)
    return noisy, bool(names & set(REFERENCE_PARAMS))
