"""Property 1's constants certified: m_min, m_max, c_C and b_G over a joint box as [found, certified] brackets.

For any robot with a CasADi dynamics model (eq. (18) on the paper's robot), over a box of URDF joint angles q
(phi = T q, the robot's angle map):

* **m_min, m_max**: the extreme eigenvalues of M over the box.  On each box of the branch and bound the entries
  of M are enclosed (:mod:`assc_verify.certify.interval`), giving a symmetric interval matrix with midpoint M_c
  and radius D.  Two bounds hold for every matrix in it, and the better is kept: Weyl's inequality,
  lambda_min >= lambda_min(M_c) - ||D||_2 and lambda_max <= lambda_max(M_c) + ||D||_2 with ||D||_2 <= ||D||_F
  (the eigenvalue of M_c itself certified: mu is a lower bound of lambda_min(M_c) when M_c - mu I has a
  Cholesky factor in arb arithmetic, every pivot's ball positive); and the same matrix turned into M_c's
  eigenbasis and bounded there block by block (:func:`~assc_verify.certify.linalg.preconditioned_eigen_bounds`),
  which charges a small eigenvalue with its own eigenvector's radius rather than the whole matrix's, and its
  coupling to the others at second order (beta^2 over the gap between the blocks' spectra);
* **b_G**: the largest ||G(phi)||_2, the branch and bound of :func:`~assc_verify.certify.bnb.maximise` on the
  scalar ||G||^2.

* **The expressions enclosed.**  How a function is written decides how wide its interval enclosure is.  A
  URDF's rigid body gives M, C and G by a recursive Newton-Euler pass, whose rotations run down the chain and
  back up again: the enclosure cannot cancel them (on the UR5 over its joint box, M's widest entry encloses 27
  times its sampled range and ||G||^2 about 170 times).  Where the model also gives its terms written for
  enclosures (``casadi_enclosure_terms``:
  :attr:`~assc_verify.dynamics.rigid_body.CasadiRigidBody.enclosure_terms`: M by the composite-rigid-body
  algorithm with each rotation's congruence in the double angle, C its Christoffel symbols, G the gradient of
  the potential energy), those are enclosed instead (on the UR5, 8 and 1.8 times).  They are one set of
  functions with the model's own; they are checked to agree at :data:`TERMS_POINTS` points of the box to
  :data:`TERMS_RTOL` first, else the model's own are used (:attr:`CertifiedProperty1.terms` says which);
* **c_C**: the largest ||C(phi, u)||_2 over the joint box and the unit sphere of rates u (C is linear in the
  rate, so ||C(phi, dphi)|| <= c_C ||dphi||).  Two searches, each box's bound Weyl's on an interval matrix,
  sigma_max(A_c) + ||D||_2, both certified through the symmetric embedding [[0, A], [A^T, 0]] (D is
  nonnegative):

  - over the joints and the sphere, the rate u(a) of n - 1 hyperspherical angles in [0, pi]
    (:func:`rate_sphere`).  Its points give ``found``; its bound closes slowly (the box is 2n - 1 dimensional
    and the bound first order: on the paper's robot about 34 % wide after 5,000 boxes);
  - over the joints alone, without the sphere's angles (:func:`coriolis_unfolding`): for unit u and x,
    C(phi, u) x = sum_k u_k C(phi, e_k) x = U(phi) (u kron x) with U = [C(phi, e_1) ... C(phi, e_n)] (n x n^2)
    and ||u kron x|| = 1, so ||C(phi, u)||_2 <= ||U(phi)||_2.  The bound of max ||U||_2 over the joints is
    certified in an n-dimensional search (on the paper's robot to 0.2 % in about 1,200 boxes); it is an upper
    bound of c_C, not its value (||U||_2 exceeds c_C where no unit u kron x is U's top singular vector).

  c_C's certified bound is the smaller of the two.  The second needs C linear in the rate, which is checked on
  the model's expression (:func:`linear_in_rate`); a model whose C is not keeps the first alone.

Joints a function does not depend on (CasADi's structural dependency; eq. (18) has no phi1) are held at the
middle of their range, so that the search splits only the others; of those, each box is split along the joint
of the largest smear over the entries (|dM_ij/dq_k| bounded over the box times the side's width,
:func:`~assc_verify.certify.bnb.side_smear`), so that a joint the entries hardly move with is seldom split.

``found`` is the best value at a point the search evaluated (eigenvalues by LAPACK in double precision), so
each bracket says: the constant is at least ``found`` in the direction that matters, and certainly no worse
than ``certified``.  A grid-and-optimiser value (the report's) must lie inside.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from assc_verify.certify.bnb import BoundResult, branch_and_bound, maximise, side_smear
from assc_verify.certify.interval import IntervalFunction, describe_operations, merge_operations
from assc_verify.certify.linalg import (
    certified_lambda_max,
    certified_lambda_min,
    certified_sigma_max,
    preconditioned_eigen_bounds,
)
from assc_verify.errors import OptionError

if TYPE_CHECKING:
    from assc_verify.robot import Robot

Array = NDArray[np.float64]


@dataclass(frozen=True)
class CertifiedProperty1:
    """Property 1's constants over a joint box, each a bracket (:class:`~assc_verify.certify.bnb.BoundResult`:
    ``found`` at a point, ``certified`` bound ``bound``).

    Attributes:
        m_min: the smallest eigenvalue of M [kg m^2] (``bound`` <= every eigenvalue over the box).
        m_max: the largest eigenvalue of M [kg m^2] (``bound`` >= every eigenvalue).
        b_G: the largest ||G|| [N m] (``bound`` >= ||G|| everywhere).
        q_lower, q_upper: the joint box [rad].
        wall_time_s: [s].
        c_C: the largest ||C|| per unit ||dphi|| [kg m^2] (``bound`` >= it everywhere), or None if not asked.
        assumed: what the box check assumed (a side wider than one turn cut to one, :func:`one_turn_box`).
    """

    m_min: BoundResult
    m_max: BoundResult
    b_G: BoundResult
    q_lower: list[float]
    q_upper: list[float]
    wall_time_s: float
    c_C: BoundResult | None = None
    assumed: tuple[str, ...] = ()
    c_C_sphere: BoundResult | None = None
    """c_C's search over the joints and the unit sphere of rates (module docstring), which gives its found value;
    None where c_C was not asked for."""
    c_C_unfolded: BoundResult | None = None
    """The search of max ||U(phi)||_2 over the joints alone (module docstring), whose bound bounds c_C; None
    where c_C was not asked for."""
    terms: str = "the model's own M, C and G"
    """Which expressions of M, C and G were enclosed (module docstring)."""

    def bounds(self) -> list[BoundResult]:
        """Every bracket of the certificate (c_C's two searches where it was asked for)."""
        extra = [r for r in (self.c_C_sphere, self.c_C_unfolded) if r is not None]
        return [self.m_min, self.m_max, self.b_G, *extra]

    @property
    def assumptions(self) -> str:
        """The operations met in M, G and C and how each was enclosed, in one sentence."""
        return describe_operations(merge_operations([r.operations for r in self.bounds()]))

    def to_dict(self) -> dict[str, Any]:
        return {
            "assumptions": self.assumptions,
            "m_min": self.m_min.to_dict(),
            "m_max": self.m_max.to_dict(),
            "b_G": self.b_G.to_dict(),
            "c_C": None if self.c_C is None else self.c_C.to_dict(),
            "c_C_sphere": None if self.c_C_sphere is None else self.c_C_sphere.to_dict(),
            "c_C_unfolded": None if self.c_C_unfolded is None else self.c_C_unfolded.to_dict(),
            "q_lower": self.q_lower,
            "q_upper": self.q_upper,
            "assumed": list(self.assumed),
            "terms": self.terms,
            "wall_time_s": self.wall_time_s,
        }


TERMS_POINTS = 64
"""Points of the box at which a model's enclosure terms are checked against its own M, C and G."""
TERMS_RTOL = 1e-9
"""The largest difference allowed there, relative to max(1, the term's largest entry)."""

Terms = Callable[[Any, Any, Any], Any]
"""(phi, dphi, theta) -> (M, C, G, F) as CasADi expressions."""


def enclosure_terms(robot: Robot, lo: Array, hi: Array) -> tuple[Terms, str]:
    """The model's M, C and G to enclose over the joint box [lo, hi] (module docstring), and which they are: its
    ``casadi_enclosure_terms`` where it has them and they agree with its ``casadi_terms`` at
    :data:`TERMS_POINTS` points of the box (random rates for C), else its ``casadi_terms``."""
    model, n = robot.dynamics, robot.n
    own: Terms = model.casadi_terms
    alt: Terms | None = getattr(model, "casadi_enclosure_terms", None)
    if alt is None:
        return own, "the model's own M, C and G"
    q, v = ca.SX.sym("q", n), ca.SX.sym("v", n)
    phi = ca.mtimes(ca.DM(robot.angle_map.T), q)
    theta = ca.DM(np.asarray(model.nominal, dtype=float))
    a, b = own(phi, v, theta), alt(phi, v, theta)
    pairs = ca.Function("terms_both", [q, v], [a.M, a.C, a.G, b.M, b.C, b.G]).map(TERMS_POINTS)
    rng = np.random.default_rng(0)
    pts = lo[:, None] + (hi - lo)[:, None] * rng.random((n, TERMS_POINTS))
    out = [np.asarray(x) for x in pairs(pts, rng.standard_normal((n, TERMS_POINTS)))]
    errs = [float(np.max(np.abs(out[k + 3] - out[k]))) / max(1.0, float(np.max(np.abs(out[k])))) for k in range(3)]
    worst = max(errs)
    if worst <= TERMS_RTOL:
        return alt, (
            "M by the composite-rigid-body algorithm, C its Christoffel symbols and G the potential energy's gradient "
            f"(the model's own to {worst:.1e} relative at {TERMS_POINTS} points of the box)"
        )
    return own, f"the model's own M, C and G (its enclosure terms are {worst:.1e} away from them, so not used)"


def _functions(robot: Robot, terms: Terms) -> tuple[ca.Function, ca.Function]:
    """M(q) (entries, column-major) and ||G(q)||^2 as SX functions of the URDF joint angles."""
    model, n = robot.dynamics, robot.n
    q = ca.SX.sym("q", n)
    phi = ca.mtimes(ca.DM(robot.angle_map.T), q)
    theta = ca.DM(np.asarray(model.nominal, dtype=float))
    M, _, G, _ = terms(phi, ca.SX.zeros(n), theta)
    return ca.Function("M", [q], [ca.vec(M)]), ca.Function("G2", [q], [ca.sumsqr(G)])


def held(f: ca.Function, lo: Array, hi: Array) -> tuple[Array, Array]:
    """The box with every input entry ``f`` does not depend on held at the middle of its range."""
    x = ca.SX.sym("x", f.nnz_in(0))
    y = f(x)
    lo, hi = lo.copy(), hi.copy()
    for i in range(lo.size):
        if not ca.depends_on(y, x[i]):
            lo[i] = hi[i] = 0.5 * (lo[i] + hi[i])
    return lo, hi


def interval_matrix(
    F: IntervalFunction, a: Array, b: Array, shape: tuple[int, int], symmetric: bool = False
) -> tuple[Array, Array, Any]:
    """(A_c, D, smear): the interval matrix [A_c - D, A_c + D] that encloses the matrix function F (first output,
    column-major) over the box [a, b].  By Weyl's inequality every eigenvalue (singular value) of a matrix in it
    is within ||D||_2 of A_c's (||dA||_2 <= ||D||_2 for |dA| <= D entry by entry, and ||D||_2 <= ||D||_F).
    ``symmetric``: A is symmetric, so that each entry's two enclosures (ij and ji) are intersected.  D is
    infinite where an enclosure is.  ``smear``: a function giving each side's largest smear over the entries
    (:func:`~assc_verify.certify.bnb.side_smear`), for the side to split."""
    e = F.enclose([(a, b)])
    smear = side_smear(e, a, b)
    lo_m, hi_m = e.lower[0].reshape(shape, order="F"), e.upper[0].reshape(shape, order="F")
    if symmetric:
        lo_m, hi_m = np.maximum(lo_m, lo_m.T), np.minimum(hi_m, hi_m.T)
    Ac = 0.5 * (lo_m + hi_m)
    return Ac, np.maximum(hi_m - Ac, Ac - lo_m), smear


def _frobenius_up(D: Array) -> float:
    """An upper bound of ||D||_F (inf for an infinite D)."""
    if not np.all(np.isfinite(D)):
        return math.inf
    return float(np.sqrt(np.sum(D * D))) * (1 + 8 * np.finfo(float).eps) + 1e-300


def rate_sphere(n: int, angles: Any) -> Any:
    """A unit n-vector from n - 1 hyperspherical angles (SX): u_1 = cos a_1, u_2 = sin a_1 cos a_2, ...,
    u_n = sin a_1 ... sin a_(n-1).  With every angle in [0, pi] it covers the half sphere u_n >= 0, which is
    enough for a quantity even in u (||C(phi, -u)|| = ||C(phi, u)||, C linear in the rate)."""
    parts, prod = [], ca.SX(1)
    for k in range(n - 1):
        parts.append(prod * ca.cos(angles[k]))
        prod = prod * ca.sin(angles[k])
    parts.append(prod)
    return ca.vertcat(*parts)


def coriolis_function(robot: Robot, terms: Terms | None = None) -> ca.Function:
    """C(phi(q), u(angles)) (entries, column-major) as an SX function of (q, the rate's n - 1 angles), from
    ``terms`` (default the model's ``casadi_terms``)."""
    model, n = robot.dynamics, robot.n
    terms = model.casadi_terms if terms is None else terms
    y = ca.SX.sym("y", 2 * n - 1)
    phi = ca.mtimes(ca.DM(robot.angle_map.T), y[:n])
    u = rate_sphere(n, y[n:]) if n > 1 else ca.SX(1)
    C = terms(phi, u, ca.DM(np.asarray(model.nominal, dtype=float))).C
    return ca.Function("C_unit_rate", [y], [ca.vec(C)])


def coriolis_unfolding(robot: Robot, terms: Terms | None = None) -> ca.Function:
    """U(q) = [C(phi(q), e_1) ... C(phi(q), e_n)], the n x n^2 unfolding of C's tensor (entries, column-major),
    as an SX function of the joint angles: ||C(phi, u)||_2 <= ||U||_2 for every unit rate u (module
    docstring); from ``terms`` (default the model's ``casadi_terms``)."""
    model, n = robot.dynamics, robot.n
    terms = model.casadi_terms if terms is None else terms
    q = ca.SX.sym("q", n)
    phi = ca.mtimes(ca.DM(robot.angle_map.T), q)
    theta = ca.DM(np.asarray(model.nominal, dtype=float))
    U = ca.horzcat(*[terms(phi, ca.DM(np.eye(n)[:, k]), theta).C for k in range(n)])
    return ca.Function("C_unfolded", [q], [ca.vec(U)])


def linear_in_rate(C: ca.Function) -> bool:
    """Whether C(phi, v) (an SX function of the angles and the rate) is linear in the rate, structurally: C(phi, 0)
    is structurally zero and dC/dv does not depend on v (CasADi's dependency).  The unfolding bound
    (:func:`coriolis_unfolding`) holds only then; a model whose C fails this keeps the sphere's search alone."""
    phi, v = ca.SX.sym("phi", C.nnz_in(0)), ca.SX.sym("v", C.nnz_in(1))
    out = ca.vec(C(phi, v))
    at_rest = ca.substitute(out, v, ca.SX.zeros(v.shape[0]))
    zero = all(ca.SX(at_rest[k]).is_zero() for k in range(at_rest.shape[0]))
    return bool(zero and not ca.depends_on(ca.jacobian(out, v), v))


def _sigma_search(
    f: ca.Function,
    lo: Array,
    hi: Array,
    shape: tuple[int, int],
    *,
    rtol: float,
    budget: int,
    progress: bool,
    label: str,
    affine: bool = False,
) -> BoundResult:
    """The bracket of the largest singular value of the matrix function f (entries, column-major) over [lo, hi]:
    each box bounded by Weyl's inequality on its interval matrix, each point by LAPACK's SVD."""  # fmt: skip
    Fi = IntervalFunction(f, affine=affine)

    def sigma_bound(a: Array, b: Array) -> tuple[float, None, Any]:
        Ac, D, smear = interval_matrix(Fi, a, b, shape)
        if not np.all(np.isfinite(D)):
            return math.inf, None, None
        return math.nextafter(certified_sigma_max(Ac) + certified_sigma_max(D), math.inf), None, smear

    def sigma(x: Array) -> float:
        return float(np.linalg.svd(np.asarray(f(x)).reshape(shape, order="F"), compute_uv=False)[0])

    return branch_and_bound(
        sigma_bound, sigma, lo, hi, rtol=rtol, max_boxes=budget, progress=progress, label=label, functions=[Fi]
    )


TURN = 2 * math.pi


def one_turn_box(robot: Robot, q_lower: Any, q_upper: Any) -> tuple[Array, Array, tuple[str, ...]]:
    """The joint box a certificate searches, checked: n finite bounds per side, lower <= upper, and no side wider
    than one turn (2 pi) needs.  The URDF's rigid-body terms are 2 pi-periodic in each revolute joint's angle, so a
    wider side of such a model is cut to one turn from its lower bound (and said so); another model's terms need
    not be periodic, and a wider side is refused.  A joint without limits (an infinite bound, or a robot's
    ``lower`` of a continuous joint) is refused by name: give it one turn (``robot.joint_box()``).

    Returns:
        (lower, upper, what was assumed).

    Raises:
        OptionError: a bad box.
    """
    from assc_verify._check import require_type
    from assc_verify.dynamics.urdf import UrdfDynamics
    from assc_verify.robot import Robot

    require_type("robot", robot, Robot, "a Robot (a name is resolved at the edge: load_robot, scorbot())")
    n = robot.n
    lo = np.atleast_1d(np.asarray(q_lower, dtype=float)).copy()
    hi = np.atleast_1d(np.asarray(q_upper, dtype=float)).copy()
    if lo.shape != (n,) or hi.shape != (n,):
        raise OptionError("joint box", (q_lower, q_upper), f"needs {n} lower and upper bounds")
    names = list(getattr(robot, "joint_names", [f"joint {k + 1}" for k in range(n)]))
    free = [names[k] for k in range(n) if not (np.isfinite(lo[k]) and np.isfinite(hi[k]))]
    if free:
        raise OptionError(
            "joint box", (q_lower, q_upper), f"no finite limits on {', '.join(free)}: give each one turn, e.g. "
            "robot.joint_box() ([-pi, pi] for a joint without limits)"
        )  # fmt: skip
    if np.any(hi < lo):
        raise OptionError("joint box", (q_lower, q_upper), "needs lower <= upper on every joint")
    wide = [k for k in range(n) if hi[k] - lo[k] > TURN]
    assumed: list[str] = []
    if wide and isinstance(robot.dynamics, UrdfDynamics) and robot.angle_map.is_identity:
        for k in wide:
            assumed.append(
                f"{names[k]}: its side of {hi[k] - lo[k]:.4g} rad cut to one turn [{lo[k]:.4g}, {lo[k] + TURN:.4g}] "
                "(the rigid-body terms are 2 pi-periodic in a revolute joint's angle)"
            )
            hi[k] = lo[k] + TURN
    elif wide:
        raise OptionError(
            "joint box", (q_lower, q_upper), f"{', '.join(names[k] for k in wide)}: a side wider than one turn "
            f"(2 pi rad); {robot.dynamics.name}'s terms need not be periodic, give at most one turn"
        )  # fmt: skip
    return lo, hi, tuple(assumed)


def _gravity_bound(
    f_G2: ca.Function, lo: Array, hi: Array, *, rtol: float, max_boxes: int, progress: bool, affine: bool
) -> BoundResult:
    """b_G's bracket: the branch and bound of ||G||^2 over the box, and its square root."""
    g2 = maximise(
        IntervalFunction(f_G2, affine=affine), *held(f_G2, lo, hi), rtol=rtol, max_boxes=max_boxes, progress=progress
    )
    # ||G|| from ||G||^2: the square root of the found value, and of the bound rounded up once more
    up = 1 + 4 * np.finfo(float).eps
    found, bound = math.sqrt(max(g2.found, 0.0)), math.sqrt(max(g2.bound, 0.0)) * up
    trace = tuple((k, s, math.sqrt(max(f, 0.0)), math.sqrt(max(b, 0.0)) * up) for k, s, f, b in g2.trace)
    return dataclasses.replace(g2, found=found, bound=bound, gap=abs(bound - found) / max(bound, 1e-300), trace=trace)


def certify_gravity(
    robot: Robot, q_lower: Any, q_upper: Any, *, rtol: float = 0.01, max_boxes: int = 20_000, affine: bool = False
) -> BoundResult:
    """b_G alone, as :func:`certify_property1` brackets it (the same box, expressions and search), for a budget of
    its own."""
    lo, hi, _ = one_turn_box(robot, q_lower, q_upper)
    terms, _ = enclosure_terms(robot, lo, hi)
    _, f_G2 = _functions(robot, terms)
    return _gravity_bound(f_G2, lo, hi, rtol=rtol, max_boxes=max_boxes, progress=False, affine=affine)


def certify_property1(
    robot: Robot,
    q_lower: Any,
    q_upper: Any,
    *,
    rtol: float = 0.01,
    max_boxes: int = 20_000,
    progress: bool = False,
    coriolis_boxes: int | None = None,
    affine: bool = False,
) -> CertifiedProperty1:
    """m_min, m_max, c_C and b_G of ``robot``'s dynamics model over the joint box, bracketed to ``rtol``.

    Args:
        robot: a :class:`~assc_verify.robot.Robot` with a CasADi dynamics model (its nominal parameters are used).
        q_lower, q_upper: the box of URDF joint angles [rad], one bound per joint.
        rtol: the relative gap at which each search stops (default 1 %).
        max_boxes: the box budget of each search.
        progress: progress bars on stderr.
        coriolis_boxes: the box budget of c_C's search (default ``max_boxes``; 0 leaves c_C out). Its box has
            the joints and the n - 1 angles of the unit rate, and its bracket closes slowly (module docstring).
        affine: intersect the affine form into every box's enclosure (:mod:`assc_verify.certify.affine`):
            narrower boxes at about four times the cost of one on M (off by default: on the UR5 it has not paid
            for itself at equal time; ``benchmarks/bench_certify_robots.py --affine`` measures it).

    Raises:
        OptionError: a box of the wrong size, not finite, or empty.
    """
    lo, hi, assumed = one_turn_box(robot, q_lower, q_upper)
    n = robot.n
    t0 = time.perf_counter()
    terms, which = enclosure_terms(robot, lo, hi)
    f_M, f_G2 = _functions(robot, terms)
    F = IntervalFunction(f_M, affine=affine)
    lo_M, hi_M = held(f_M, lo, hi)

    def matrix(x: Array) -> Array:
        return np.asarray(f_M(x)).reshape(n, n, order="F")

    def eigen_bound(a: Array, b: Array, lower: bool) -> tuple[float, None, Any]:
        """A lower bound of lambda_min (``lower``) or an upper bound of lambda_max of M over the box, the better of
        Weyl's and the preconditioned bound; and the sides' smear."""
        Mc, D, smear = interval_matrix(F, a, b, (n, n), symmetric=True)
        r = _frobenius_up(D)
        low, high = preconditioned_eigen_bounds(Mc, D)
        if not math.isfinite(r):
            return (low if lower else high), None, smear
        if lower:
            return max(low, certified_lambda_min(Mc) - r), None, smear
        return min(high, certified_lambda_max(Mc) + r), None, smear

    def low_bound(a: Array, b: Array) -> tuple[float, None, Any]:
        return eigen_bound(a, b, True)

    def high_bound(a: Array, b: Array) -> tuple[float, None, Any]:
        return eigen_bound(a, b, False)

    m_min = branch_and_bound(
        low_bound, lambda x: float(np.linalg.eigvalsh(matrix(x))[0]), lo_M, hi_M, rtol=rtol, max_boxes=max_boxes,
        progress=progress, sense="min", label="m_min", functions=[F],
    )  # fmt: skip
    m_max = branch_and_bound(
        high_bound, lambda x: float(np.linalg.eigvalsh(matrix(x))[-1]), lo_M, hi_M, rtol=rtol, max_boxes=max_boxes,
        progress=progress, sense="max", label="m_max", functions=[F],
    )  # fmt: skip
    b_G = _gravity_bound(f_G2, lo, hi, rtol=rtol, max_boxes=max_boxes, progress=progress, affine=affine)
    c_C = sphere = unfolded = None
    budget = max_boxes if coriolis_boxes is None else coriolis_boxes
    if budget > 0:
        f_C = coriolis_function(robot, terms)
        lo_C, hi_C = held(f_C, np.concatenate([lo, np.zeros(n - 1)]), np.concatenate([hi, np.full(n - 1, math.pi)]))
        sphere = _sigma_search(
            f_C, lo_C, hi_C, (n, n), rtol=rtol, budget=budget, progress=progress, label="c_C", affine=affine
        )
        c_C = sphere
        phi, v = ca.SX.sym("phi", n), ca.SX.sym("v", n)
        theta = ca.DM(np.asarray(robot.dynamics.nominal, dtype=float))
        if linear_in_rate(ca.Function("C", [phi, v], [terms(phi, v, theta).C])):
            f_U = coriolis_unfolding(robot, terms)
            unfolded = _sigma_search(
                f_U, *held(f_U, lo, hi), (n, n * n), rtol=rtol, budget=budget, progress=progress,
                label="c_C (unfolded)", affine=affine,
            )  # fmt: skip
        if unfolded is not None and unfolded.bound < sphere.bound:  # the bracket: the sphere's found, the better bound
            gap = abs(unfolded.bound - sphere.found) / max(abs(sphere.found), abs(unfolded.bound), 1e-300)
            last = (sphere.boxes + unfolded.boxes, sphere.wall_time_s + unfolded.wall_time_s)
            c_C = dataclasses.replace(
                sphere, bound=unfolded.bound, gap=gap, converged=gap <= rtol, boxes=last[0], wall_time_s=last[1],
                open_boxes=sphere.open_boxes + unfolded.open_boxes, trace=(*sphere.trace, (*last, sphere.found,
                unfolded.bound)), operations=merge_operations([sphere.operations, unfolded.operations]),
            )  # fmt: skip
    wall = time.perf_counter() - t0
    return CertifiedProperty1(m_min, m_max, b_G, lo.tolist(), hi.tolist(), wall, c_C, assumed, sphere, unfolded, which)
