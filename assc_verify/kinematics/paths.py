"""Workspace paths: anything with ``evaluate(t) -> (p, dp, ddp)``, each (N, 3) in metres, m/s and m/s^2 for
times t (N,) in seconds.

* :class:`CirclePath` — any circle: centre, radius, plane (two orthonormal in-plane vectors), period and phase (a
  robot plug-in gives its task as one: the paper's robot its eq. (19));
* :class:`LinePath` — a straight segment with a minimum-jerk time law;
* :class:`CallablePath` — any user function returning (p, dp, ddp).

:func:`assc_verify.trajectory.sample_trajectory` samples a path and solves a robot's IK along it;
:mod:`assc_verify.kinematics.references` turns a path into a compiled loop's joint reference.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from assc_verify._check import float_array, positive_number, real_number
from assc_verify.errors import OptionError

Array = NDArray[np.float64]


class CartesianPath(Protocol):
    """A Cartesian reference: positions, velocities and accelerations at given times."""

    def evaluate(self, t: Array) -> tuple[Array, Array, Array]:
        """(p, dp, ddp), each (N, 3), for times t (N,) [s]."""
        ...


def _vec3(x: ArrayLike, name: str) -> Array:
    a = float_array(name, x, "a 3-vector of numbers [m]")
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise OptionError(name, x, "must be a finite 3-vector [m]")
    return a


@dataclass(frozen=True)
class CirclePath:
    """p(t) = centre + radius (cos th u + sin th w), th = 2 pi t / period + phase.

    Attributes:
        centre: (3,) [m].
        radius: [m] > 0.
        period: [s] > 0.
        u, w: orthonormal in-plane directions (th = 0 points along u).
        phase: [rad].
    """

    centre: Array
    radius: float
    period: float
    u: Array = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    w: Array = field(default_factory=lambda: np.array([0.0, 1.0, 0.0]))
    phase: float = 0.0

    def __post_init__(self) -> None:
        c, u, w = _vec3(self.centre, "centre"), _vec3(self.u, "u"), _vec3(self.w, "w")
        for name in ("radius", "period"):
            object.__setattr__(self, name, positive_number(name, getattr(self, name)))
        object.__setattr__(self, "phase", real_number("phase", self.phase))
        if abs(np.linalg.norm(u) - 1) > 1e-9 or abs(np.linalg.norm(w) - 1) > 1e-9 or abs(u @ w) > 1e-9:
            raise OptionError("u, w", (u.tolist(), w.tolist()), "must be orthonormal")
        object.__setattr__(self, "centre", c)
        object.__setattr__(self, "u", u)
        object.__setattr__(self, "w", w)

    @classmethod
    def in_plane(
        cls, centre: ArrayLike, radius: float, period: float, normal: ArrayLike, phase: float = 0.0
    ) -> CirclePath:
        """A circle in the plane with the given normal (u chosen perpendicular to it)."""
        nrm = _vec3(normal, "normal")
        if np.linalg.norm(nrm) == 0:
            raise OptionError("normal", normal, "must be non-zero")
        nrm = nrm / np.linalg.norm(nrm)
        helper = np.array([1.0, 0.0, 0.0]) if abs(nrm[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        u = np.cross(nrm, helper)
        u /= np.linalg.norm(u)
        return cls(np.asarray(centre, dtype=float), radius, period, u, np.cross(nrm, u), phase)

    def evaluate(self, t: Array) -> tuple[Array, Array, Array]:
        om = 2.0 * np.pi / self.period
        th = om * np.asarray(t, dtype=float) + self.phase
        c, s = np.cos(th)[:, None], np.sin(th)[:, None]
        R = self.radius
        p = self.centre + R * (c * self.u + s * self.w)
        dp = R * om * (-s * self.u + c * self.w)
        ddp = -R * om**2 * (c * self.u + s * self.w)
        return p, dp, ddp


@dataclass(frozen=True)
class LinePath:
    """A straight segment from ``start`` to ``end`` in ``duration`` seconds, minimum-jerk law.

    s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = t / duration, held at the ends
    outside [0, duration]; velocity and acceleration are zero at both ends.
    """

    start: Array
    end: Array
    duration: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _vec3(self.start, "start"))
        object.__setattr__(self, "end", _vec3(self.end, "end"))
        if not (np.isfinite(self.duration) and self.duration > 0):
            raise OptionError("duration", self.duration, "must be finite and > 0")

    def evaluate(self, t: Array) -> tuple[Array, Array, Array]:
        D = self.duration
        tau = np.clip(np.asarray(t, dtype=float) / D, 0.0, 1.0)
        inside = ((np.asarray(t) > 0) & (np.asarray(t) < D)).astype(float)
        s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
        ds = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / D * inside
        dds = (60 * tau - 180 * tau**2 + 120 * tau**3) / D**2 * inside
        d = self.end - self.start
        return self.start + s[:, None] * d, ds[:, None] * d, dds[:, None] * d


@dataclass(frozen=True)
class CallablePath:
    """Wraps ``fn(t) -> (p, dp, ddp)``; the shapes are checked on every call."""

    fn: Callable[[Array], tuple[ArrayLike, ArrayLike, ArrayLike]]

    def evaluate(self, t: Array) -> tuple[Array, Array, Array]:
        out = self.fn(np.asarray(t, dtype=float))
        if not isinstance(out, tuple) or len(out) != 3:
            raise OptionError("path", type(out).__name__, "the callable must return (p, dp, ddp)")
        arrays = []
        for name, a in zip(("p", "dp", "ddp"), out, strict=True):
            arr = np.asarray(a, dtype=float)
            if arr.shape != (len(t), 3) or not np.all(np.isfinite(arr)):
                raise OptionError(name, arr.shape, f"must be finite with shape ({len(t)}, 3)")
            arrays.append(arr)
        return arrays[0], arrays[1], arrays[2]


__all__ = ["CartesianPath", "CirclePath", "LinePath", "CallablePath"]
