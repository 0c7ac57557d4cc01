"""The closed-form inverse kinematics of the Scorbot-ER's wrist point, in NumPy and in CasADi.

The textbook two-link solution (base yaw from atan2, the elbow by the cosine rule): the independent check of
the Newton IK (:class:`assc_verify.kinematics.ik.PathIK`) and the expressions the compiled loop differentiates
in time (:mod:`assc_verify.robots.scorbot.reference`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from assc_verify._check import as_samples
from assc_verify.errors import OptionError, UnreachableError
from assc_verify.kinematics.ik import ELBOWS, REACH_TOL, elbow_sign
from assc_verify.robots.scorbot.params import PaperParameters

Array = NDArray[np.float64]


@dataclass(frozen=True)
class _IKOps:
    """The operations of the closed-form IK in one backend (NumPy or CasADi)."""

    hypot: Any
    atan2: Any
    acos: Any
    cos: Any
    sin: Any


NUMPY_IK = _IKOps(np.hypot, np.arctan2, lambda c: np.arccos(np.clip(c, -1.0, 1.0)), np.cos, np.sin)
"""NumPy: the cosine is clipped into [-1, 1] (a reachable point on the reach boundary rounds past it)."""
CASADI_IK = _IKOps(lambda x, y: ca.sqrt(x**2 + y**2), ca.atan2, ca.acos, ca.cos, ca.sin)
"""CasADi: the expressions the compiled loops differentiate in time (no clip: its derivative is zero)."""


def cos_elbow_rule(r: Any, h: Any, a2: Any, a3: Any) -> Any:
    """cos q3 by the cosine rule from the wrist point's distance r from the base axis beyond the shoulder
    offset and its height h above the shoulder [m]; outside [-1, 1] out of reach."""
    return (r**2 + h**2 - a2**2 - a3**2) / (2.0 * a2 * a3)


def closed_form_angles(
    x: Any, y: Any, z: Any, ae: Any, a1: Any, a2: Any, a3: Any, branch: Any, ops: _IKOps
) -> tuple[Any, Any, Any]:
    """(q1, q2, q3) of the Scorbot-ER's wrist point, the textbook two-link solution in either backend.

    q1 = atan2(y, x); with r = sqrt(x^2 + y^2) - ae and h = z - a1 measured from the shoulder,
    q3 = branch * acos(cos q3) (branch -1 for the elbow up, :func:`elbow_sign`), and
    q2 = atan2(h, r) - atan2(a3 sin q3, a2 + a3 cos q3).
    """
    r = ops.hypot(x, y) - ae
    h = z - a1
    q3 = branch * ops.acos(cos_elbow_rule(r, h, a2, a3))
    q2 = ops.atan2(h, r) - ops.atan2(a3 * ops.sin(q3), a2 + a3 * ops.cos(q3))
    q1 = ops.atan2(y, x)
    return q1, q2, q3


class ScorbotClosedFormIK:
    """Closed-form IK of the Scorbot-ER wrist point (independent check of :class:`PathIK`).

    q1 = atan2(y, x); with r = sqrt(x^2 + y^2) - ae and h = z - a1 measured
    from the shoulder, cos q3 = (r^2 + h^2 - a2^2 - a3^2) / (2 a2 a3),
    q3 = -/+ acos(.) for elbow up/down, and
    q2 = atan2(h, r) - atan2(a3 sin q3, a2 + a3 cos q3).
    Valid for points in front of the base axis (r > -ae).
    """

    def __init__(self, params: PaperParameters | None = None) -> None:
        self.p = params or PaperParameters()

    def cos_elbow(self, p: ArrayLike) -> Array:
        """cos q3 from the cosine rule; outside [-1, 1] means out of reach. (N,)"""
        P, _ = as_samples(p, "p")
        g = self.p
        r = np.hypot(P[:, 0], P[:, 1]) - g.ae
        return cos_elbow_rule(r, P[:, 2] - g.a1, g.a2, g.a3)  # type: ignore[no-any-return]

    def reach_reason(self, p: ArrayLike) -> str | None:
        """Why a point is out of reach, or None if it is within reach."""
        P, _ = as_samples(p, "p")
        g = self.p
        d = float(np.hypot(np.hypot(P[0, 0], P[0, 1]) - g.ae, P[0, 2] - g.a1))
        if d > g.a2 + g.a3:
            return f"distance {d:.6g} m from the shoulder exceeds the reach a2 + a3 = {g.a2 + g.a3:.6g} m"
        if d < abs(g.a2 - g.a3):
            return f"distance {d:.6g} m from the shoulder is below |a2 - a3| = {abs(g.a2 - g.a3):.6g} m"
        return None

    def solve(self, p: ArrayLike, elbow: str = "up") -> Array:
        """q for points p, (3,) or (N, 3) [m] -> same shape [rad].

        Raises:
            UnreachableError: a point outside the reach, naming it.
        """
        if elbow not in ELBOWS:
            raise OptionError("elbow", elbow, f"must be one of {ELBOWS}")
        P, single = as_samples(p, "p")
        g = self.p
        c3 = self.cos_elbow(P)
        bad = np.flatnonzero(np.abs(c3) > 1.0 + REACH_TOL)
        if bad.size:
            k = int(bad[0])
            raise UnreachableError(None, P[k], self.reach_reason(P[k]) or "out of reach")
        q1, q2, q3 = closed_form_angles(P[:, 0], P[:, 1], P[:, 2], g.ae, g.a1, g.a2, g.a3, elbow_sign(elbow), NUMPY_IK)
        out = np.column_stack([q1, q2, q3])
        return out[0] if single else out
