"""The :class:`Result` of a run: frozen time series plus metadata. Plotting takes a Result."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from . import _display
from .errors import ShapeError, UnknownNameError
from .model import PlanarArm

__all__ = ["Result", "RunFinding", "record_findings", "handed_over"]


@dataclass(frozen=True)
class RunFinding:
    """Something a run showed that its reader must know, with the numbers behind it.

    A Result carries its findings in ``meta["findings"]`` (as :meth:`to_json` dicts) beside their messages in
    ``meta["warnings"]``; the report reads the findings, never the text of a message.

    Parameters
    ----------
    kind : str
        What was found: ``"unreliable-integration"``, ``"singular"``, ``"algorithmic-singularity"``,
        ``"joint-limit"``, ``"speed-limit"``, ``"saturation"``, or a pre-flight check (``"preflight"``).
    message : str
        The sentence shown to the reader.
    time : float, optional
        When it first happened (s).
    joint : int, optional
        The joint concerned (0-based).
    value, threshold : float, optional
        The value measured and the threshold it crossed (in the unit the message gives).

    Examples
    --------
    >>> f = RunFinding("singular", "sigma_min fell to 1e-05", time=2.5, value=1e-5, threshold=1e-3)
    >>> RunFinding.from_json(f.to_json()) == f, f.to_json()["time"]
    (True, 2.5)
    """

    kind: str
    message: str
    time: float | None = None
    joint: int | None = None
    value: float | None = None
    threshold: float | None = None

    def to_json(self) -> dict[str, Any]:
        """A plain dict (JSON-ready; None where unknown)."""
        return {"kind": self.kind, "message": self.message, "time": self.time, "joint": self.joint,
                "value": self.value, "threshold": self.threshold}

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> RunFinding:
        """The finding of a :meth:`to_json` dict."""
        return cls(str(d["kind"]), str(d["message"]), d.get("time"), d.get("joint"), d.get("value"),
                   d.get("threshold"))


def record_findings(meta: Mapping[str, Any], findings: list[RunFinding]) -> None:
    """Append ``findings`` to the lists ``meta["findings"]`` (dicts) and ``meta["warnings"]`` (their messages);
    ``meta`` may be a Result's (read-only) metadata, whose two lists its loop created."""
    meta["findings"].extend(f.to_json() for f in findings)
    meta["warnings"].extend(f.message for f in findings)


def _frozen(a: Any) -> np.ndarray | None:
    """``a`` as a read-only float array: a read-only float64 array is taken as it is (nothing can write it
    through the Result), anything else is copied."""
    if a is None:
        return None
    if isinstance(a, np.ndarray) and a.dtype == np.float64 and not a.flags.writeable:
        return a
    arr = np.array(a, dtype=float)
    arr.setflags(write=False)
    return arr


def handed_over(*arrays: np.ndarray | None) -> tuple[np.ndarray | None, ...]:
    """Mark arrays the caller made and will not touch again read-only, so that a :class:`Result` takes them
    without a copy (the loops hand over their recorded rows this way).

    Examples
    --------
    >>> q = np.zeros((3, 2))
    >>> (q2,) = handed_over(q)
    >>> q2 is q, q.flags.writeable
    (True, False)
    """
    for a in arrays:
        if a is not None:
            a.setflags(write=False)
    return arrays


@dataclass(frozen=True, eq=False)
class Result:
    """Time series of a simulation (kinematic or dynamic), sampled on one time grid.

    Parameters
    ----------
    t : ndarray, shape (K,)
        Sample times (s).
    q, qd : ndarray, shape (K, N)
        Joint angles (rad) and velocities (rad/s).
    qdd : ndarray, shape (K, N), optional
        Joint accelerations (rad/s^2).
    tau : ndarray, shape (K, N), optional
        Applied joint torques (N m), as held over each control period.
    series : mapping of str to ndarray, optional
        Further series with first axis K: ``r`` and ``r_d`` (K, 2) tip and desired tip (m),
        ``task_error`` (K,) (m), ``q_d`` (K, N), lower-task errors, ``sigma_min``, ``energy`` ...
    meta : mapping, optional
        Integrator, step (s), control period (s), wall time (s), success, message, warnings,
        numerical health (energy drift, smallest singular value met).
    arm : PlanarArm, optional
        The simulated arm.

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0], q=[[0.0], [1.0]], qd=[[1.0], [1.0]])
    >>> r.n_samples, r.n_joints
    (2, 1)
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray | None = None
    tau: np.ndarray | None = None
    series: Mapping[str, np.ndarray] = field(default_factory=dict)
    meta: Mapping[str, Any] = field(default_factory=dict)
    arm: PlanarArm | None = None

    def __post_init__(self) -> None:
        for key in ("t", "q", "qd", "qdd", "tau"):
            object.__setattr__(self, key, _frozen(getattr(self, key)))
        k = self.t.shape[0]
        for key in ("q", "qd", "qdd", "tau"):
            a = getattr(self, key)
            if a is not None and (a.ndim != 2 or a.shape[0] != k):
                raise ShapeError(f"Result.{key}: expected shape ({k}, N), got {a.shape}")
        ser = {}
        for key, a in dict(self.series).items():
            arr = _frozen(a)
            if arr.shape[:1] != (k,):
                raise ShapeError(f"Result.series[{key!r}]: expected first axis {k}, got {arr.shape}")
            ser[key] = arr
        object.__setattr__(self, "series", MappingProxyType(ser))
        object.__setattr__(self, "meta", MappingProxyType(dict(self.meta)))

    @property
    def n_samples(self) -> int:
        """Number of samples K."""
        return int(self.t.shape[0])

    @property
    def n_joints(self) -> int:
        """Number of joints N."""
        return int(self.q.shape[1])

    def __getitem__(self, key: str) -> np.ndarray:
        """A time series by name: ``t``, ``q``, ``qd``, ``qdd``, ``tau`` or any of ``series``."""
        if key in ("t", "q", "qd", "qdd", "tau"):
            v = getattr(self, key)
            if v is None:
                raise UnknownNameError(f"this Result has no {key!r}", key=key)
            return v
        try:
            return self.series[key]
        except KeyError:
            known = ", ".join(["t", "q", "qd"] + sorted(self.series))
            raise UnknownNameError(f"no series {key!r} in this Result; it has: {known}", value=key) from None

    def __contains__(self, key: object) -> bool:
        if key in ("t", "q", "qd"):
            return True
        if key in ("qdd", "tau"):
            return getattr(self, str(key)) is not None
        return key in self.series

    def _repr_html_(self) -> str | None:
        """The Result in a notebook: status, a summary with units, warnings (:func:`peintre.display.result_html`)."""
        return _display.html(self)

    def head(self, k: int) -> Result:
        """The first ``k`` samples (a partial result, e.g. up to a divergence)."""
        cut = slice(0, k)
        return Result(
            t=self.t[cut],
            q=self.q[cut],
            qd=self.qd[cut],
            qdd=None if self.qdd is None else self.qdd[cut],
            tau=None if self.tau is None else self.tau[cut],
            series={key: v[cut] for key, v in self.series.items()},
            meta=dict(self.meta),
            arm=self.arm,
        )

    def with_meta(self, **meta: Any) -> Result:
        """A copy with more metadata."""
        return Result(
            t=self.t, q=self.q, qd=self.qd, qdd=self.qdd, tau=self.tau,
            series=self.series, meta={**self.meta, **meta}, arm=self.arm,
        )

    def with_series(self, **series: Any) -> Result:
        """A copy with more time series."""
        return Result(
            t=self.t, q=self.q, qd=self.qd, qdd=self.qdd, tau=self.tau,
            series={**self.series, **series}, meta=self.meta, arm=self.arm,
        )
