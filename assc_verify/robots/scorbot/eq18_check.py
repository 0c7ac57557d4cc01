"""Eq. (18) as the closed-form side of the cross-check, and Property 2 along a path.

:class:`Eq18Model` is the paper's model in the form :func:`assc_verify.model.crosscheck.crosscheck` checks
every closed form in: the terms of eq. (18) in the paper's angles, their exact derivatives by CasADi's
automatic differentiation (:class:`~assc_verify.robots.scorbot.closed_form.SymbolicPaperModel`), Property 1's
constants by a grid refined by IPOPT (:func:`assc_verify.robots.scorbot.bounds.property1_bounds`), the Scorbot-ER
manual's joint ranges where a URDF declares none, and the angle map phi = T q.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assc_verify._check import require_type
from assc_verify.errors import OptionError
from assc_verify.model.angle_map import AngleMap
from assc_verify.model.crosscheck import sample_box
from assc_verify.model.pinocchio_model import RigidBodyModel
from assc_verify.model.property1 import Property1Result
from assc_verify.robots.scorbot.angles import SCORBOT_ANGLE_MAP
from assc_verify.robots.scorbot.bounds import property1_bounds
from assc_verify.robots.scorbot.closed_form import SymbolicPaperModel, coriolis_matrix, friction, gravity, mass_matrix
from assc_verify.robots.scorbot.params import JointLimits, PaperParameters

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Eq18Model:
    """Eq. (18) with a parameter table, as a :class:`~assc_verify.model.crosscheck.ClosedForm`.

    Attributes:
        params: the parameter table (default: as printed).
        angle_map: phi = T q (default the Scorbot's).
        property1_grid: grid points per axis of Property 1's search.
    """

    params: PaperParameters = field(default_factory=PaperParameters)
    angle_map: AngleMap = SCORBOT_ANGLE_MAP
    property1_grid: int = 121
    name: str = "eq. (18)"
    n: int = 3
    exact_derivatives: bool = True
    derivatives: str = "exact (CasADi automatic differentiation of eq. (18))"
    symbolic: SymbolicPaperModel = field(default_factory=SymbolicPaperModel, repr=False, compare=False)

    def __post_init__(self) -> None:
        require_type("params", self.params, PaperParameters)
        require_type("angle_map", self.angle_map, AngleMap)

    @property
    def limits(self) -> tuple[Any, Any, Any]:
        """The manual's joint ranges and rate limits (:class:`JointLimits`)."""
        lim = JointLimits()
        return lim.lower, lim.upper, lim.velocity

    def require(self, urdf: RigidBodyModel) -> None:
        urdf.require_paper_structure()

    def terms(self, phi: Array, dphi: Array) -> tuple[Array, Array, Array, Array]:
        p = self.params
        return mass_matrix(phi, p), coriolis_matrix(phi, dphi, p), gravity(phi, p), friction(dphi, p)

    def mass_matrix(self, phi: Array) -> Array:
        return mass_matrix(phi, self.params)

    def gravity(self, phi: Array) -> Array:
        return gravity(phi, self.params)

    def mass_matrix_dot(self, phi: Array, dphi: Array) -> Array:
        return self.symbolic.batch("dMdt", phi, dphi, self.params)

    def christoffel(self, phi: Array, dphi: Array) -> Array:
        return self.symbolic.batch("christoffel_C", phi, dphi, self.params)

    def gravity_jacobian(self, phi: Array) -> Array:
        return self.symbolic.batch("dGdphi", phi, None, self.params)

    def property1(
        self, phi: Array, dphi: Array, M: Array, C: Array, G: Array, box: tuple[Array, Array, Array]
    ) -> tuple[Property1Result, str]:
        lo, hi, vlim = box
        p1 = property1_bounds(
            self.params, lo, hi, vlim, grid=self.property1_grid, angle_map=self.angle_map, symbolic=self.symbolic
        )
        g = self.property1_grid
        return p1, f"{g} x {g} grid over (q2, q3) refined by IPOPT"


@dataclass(frozen=True)
class SkewPath:
    """Skew-symmetry residual max |N + N^T|, N = dM/dt - 2C, along a joint path.

    Attributes:
        t: times (K,) [s].
        q: joint angles (K, 3) [rad].
        dq: their time derivatives (K, 3) [rad/s].
        paper: residual of eq. (18)'s C.
        urdf: residual of Pinocchio's C.
        alternative: residual of a C with the same C dphi that is not the
            Christoffel one (:attr:`SymbolicPaperModel.alternative_C`).
        quadratic_paper: |x^T N x| for eq. (18), x a fixed unit vector.
    """

    t: Array
    q: Array
    dq: Array
    paper: Array
    urdf: Array
    alternative: Array
    quadratic_paper: Array


def skew_along_path(
    urdf: RigidBodyModel,
    params: PaperParameters | None = None,
    *,
    duration: float = 10.0,
    points: int = 501,
    angle_map: AngleMap = SCORBOT_ANGLE_MAP,
) -> SkewPath:
    """Property 2 along a smooth path that sweeps 80 % of each joint's range.

    q_i(t) = mid_i + 0.4 range_i sin(w_i t + i), with w = (0.7, 1.1, 1.7) rad/s.
    """
    if not (np.isfinite(duration) and duration > 0):
        raise OptionError("duration", duration, "must be finite and > 0")
    if points < 2:
        raise OptionError("points", points, "must be >= 2")
    p = params or PaperParameters()
    model = Eq18Model(p, angle_map)
    lo, hi, _ = sample_box(urdf, model.limits)
    mid, amp = 0.5 * (lo + hi), 0.4 * (hi - lo)
    w = np.array([0.7, 1.1, 1.7])
    off = np.arange(3.0)
    t = np.linspace(0.0, duration, points)
    q = mid + amp * np.sin(np.outer(t, w) + off)
    dq = amp * w * np.cos(np.outer(t, w) + off)
    phi, dphi = angle_map.phi_from_q(q), angle_map.phi_from_q(dq)
    sym = model.symbolic
    Md_p = model.mass_matrix_dot(phi, dphi)

    def resid(Mdot: Array, C: Array) -> Array:
        N = Mdot - 2.0 * C
        return np.abs(N + np.swapaxes(N, 1, 2)).reshape(points, -1).max(axis=1)

    N_p = Md_p - 2.0 * coriolis_matrix(phi, dphi, p)
    x = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    return SkewPath(
        t=t,
        q=q,
        dq=dq,
        paper=resid(Md_p, coriolis_matrix(phi, dphi, p)),
        urdf=resid(urdf.mass_matrix_dot(q, dq), urdf.coriolis_matrix(q, dq)),
        alternative=resid(Md_p, sym.batch("alternative_C", phi, dphi, p)),
        quadratic_paper=np.abs(np.einsum("i,nij,j->n", x, N_p, x)),
    )


def paper_crosscheck_inputs(urdf: Any = None) -> tuple[RigidBodyModel, Eq18Model]:
    """The two sides of the paper's cross-check: the Scorbot-ER's URDF (default the library's; checked to be three
    revolute joints in series) and eq. (18) as printed with the Scorbot's angle map.

    Raises:
        UrdfError, StructureError: a URDF that cannot be read, or not the paper's structure.
    """
    from assc_verify.robots.scorbot.urdf import load_scorbot

    return load_scorbot(urdf), Eq18Model()
