"""The paper's circle (eq. 19) and its joint reference through the Scorbot-ER's closed-form IK.

A :class:`~assc_verify.kinematics.references.ReferenceSource`: phi_d(t) by the closed-form IK
(:func:`assc_verify.robots.scorbot.ik.closed_form_angles`) of a circle, differentiated in t by CasADi, exact.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from assc_verify.kinematics.ik import elbow_sign
from assc_verify.kinematics.paths import CirclePath
from assc_verify.robots.scorbot.angles import SCORBOT_ANGLE_MAP
from assc_verify.robots.scorbot.ik import CASADI_IK, closed_form_angles
from assc_verify.robots.scorbot.params import PaperParameters

Array = NDArray[np.float64]


def paper_circle() -> CirclePath:
    """Eq. (19) with time: centre (0.36, 0, 0.4) m, radius 0.05 m, period 50 s, starting at (0.36, 0.05, 0.4).

    x = 0.36 + 0.05 sin(0.04 pi t) and y = 0.05 cos(0.04 pi t): th = 0.04 pi t along u = e_y, w = e_x.
    """
    return CirclePath(np.array([0.36, 0.0, 0.4]), 0.05, 50.0, np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]))


# ---------------------------------------------------------------------------------------------------------------

_NP = len(PaperParameters.field_names())
_IDX = {n: i for i, n in enumerate(PaperParameters.field_names())}


def circle_vector(path: CirclePath) -> np.ndarray:
    """A circle as the 12 numbers (centre, radius, omega, u, w, phase) of :func:`circle_reference_function`."""
    return np.concatenate([path.centre, [path.radius, 2 * np.pi / path.period], path.u, path.w, [path.phase]])


def _circle_reference(t: Any, r: Any, p: Any, branch: Any, T: np.ndarray) -> tuple[Any, Any, Any]:
    c, R, om, u, w, ph = r[0:3], r[3], r[4], r[5:8], r[8:11], r[11]
    th = om * t + ph
    pos = c + R * (ca.cos(th) * u + ca.sin(th) * w)
    a1, ae, a2, a3 = p[_IDX["a1"]], p[_IDX["ae"]], p[_IDX["a2"]], p[_IDX["a3"]]
    q1, q2, q3 = closed_form_angles(pos[0], pos[1], pos[2], ae, a1, a2, a3, branch, CASADI_IK)
    phi = ca.mtimes(ca.DM(T), ca.vertcat(q1, q2, q3))
    dphi = ca.jacobian(phi, t)
    ddphi = ca.jacobian(dphi, t)
    return phi, dphi, ddphi


def circle_reference_function() -> ca.Function:
    """(t, r, p, elbow_sign) -> (phi_d, dphi_d, ddphi_d): closed-form IK of a circle, exact time derivatives.

    ``r`` is the 12-vector of :func:`circle_vector`, ``p`` the eq. (18) parameter vector (its geometry a1, ae,
    a2, a3 is what the IK uses), phi the paper's angles.
    """
    ts, r = ca.SX.sym("t"), ca.SX.sym("r", 12)
    p, e = ca.SX.sym("p", _NP), ca.SX.sym("elbow")
    return ca.Function("reference", [ts, r, p, e], list(_circle_reference(ts, r, p, e, SCORBOT_ANGLE_MAP.T)))


@dataclass(frozen=True)
class CircleIK:
    """A circle on the paper's robot through its closed-form IK (:func:`circle_reference_function`).

    Attributes:
        path: the circle.
        params: the eq. (18) table whose geometry (a1, ae, a2, a3) the IK uses.
        elbow: "up" or "down".
    """

    path: CirclePath
    params: PaperParameters
    elbow: str = "up"
    n: int = 3
    structure: tuple[Any, ...] = ("circle_ik",)

    def vector(self) -> Array:
        return np.concatenate([circle_vector(self.path), self.params.as_vector(), [elbow_sign(self.elbow)]])

    def function(self) -> ca.Function:
        f = circle_reference_function()
        t, r = ca.SX.sym("t"), ca.SX.sym("r", 12 + _NP + 1)
        return ca.Function("circle_ik", [t, r], list(f(t, r[:12], r[12 : 12 + _NP], r[12 + _NP])))
