"""Inverse kinematics of the wrist point: CasADi Newton along a path, and a closed form to check it.

:class:`PathIK` solves FK(q) = p(t) for every sample of a Cartesian path
with Newton's method on the CasADi forward kinematics of
:mod:`assc_verify.kinematics.fk`:

1. the first sample is solved from a small set of seeds, keeping the
   solution on the requested elbow branch;
2. a coarse subsample of the path is solved in order, each sample warm-started
   from the previous solution (so the branch is followed continuously);
3. every sample is then seeded by interpolating the coarse solutions in time,
   and Newton runs on all samples at once (one mapped CasADi call per
   iteration); samples that do not converge are redone in order from their
   neighbour.

Rates come from exact derivatives, never from differences of the IK:
dq = J^-1 dp and ddq = J^-1 (ddp - dJ/dt dq), with J and dJ/dt dq from
CasADi's automatic differentiation.

Elbow branch: with the library's URDF (elbow axis -y), a negative elbow angle
q3 puts the elbow above the line from the shoulder to the wrist: ``"up"``
means q3 < 0, i.e. phi3 < phi2 (docs/assumptions.md), ``"down"`` means q3 > 0.

:class:`ScorbotClosedFormIK` is the textbook two-link solution (base yaw from
atan2, elbow from the cosine rule), written independently of the CasADi route.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from assc_verify._check import as_samples
from assc_verify.compiled import compile_function
from assc_verify.errors import JointLimitError, OptionError, SingularityError, UnreachableError
from assc_verify.kinematics.fk import CasadiKinematics
from assc_verify.model.pinocchio_model import RigidBodyModel

Array = NDArray[np.float64]
ELBOWS = ("up", "down")
REACH_TOL = 1e-12
"""|cos q3| may exceed 1 by this much through rounding on the reach boundary (a singular, reachable pose)."""


@dataclass(frozen=True)
class IKOptions:
    """Settings of the inverse kinematics.

    Attributes:
        elbow: ``"up"`` (q3 < 0, default, docs/assumptions.md) or ``"down"``.
        tol: largest accepted position residual |FK(q) - p| [m].
        max_iter: Newton iterations per pass.
        sigma_tol: smallest accepted singular value of the Jacobian [m/rad];
            below it a sample counts as singular.
        warm_start_points: samples of the coarse, sequential warm-start pass.
        enforce_limits: raise :class:`JointLimitError` when a solution leaves
            the URDF's joint limits (else report it).
    """

    elbow: str = "up"
    tol: float = 1e-12
    max_iter: int = 30
    sigma_tol: float = 1e-3
    warm_start_points: int = 200
    enforce_limits: bool = True

    def __post_init__(self) -> None:
        if self.elbow not in ELBOWS:
            raise OptionError("elbow", self.elbow, f"must be one of {ELBOWS}")
        for name in ("tol", "sigma_tol"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise OptionError(name, v, "must be finite and > 0")
        for name in ("max_iter", "warm_start_points"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 2:
                raise OptionError(name, v, "must be an integer >= 2")

    @property
    def elbow_sign(self) -> float:
        """Sign of q3 on the branch: -1 for up, +1 for down (:func:`elbow_sign`)."""
        return elbow_sign(self.elbow)


@dataclass(frozen=True)
class IKSolution:
    """Joint-space samples of a Cartesian path (URDF joint angles q).

    Attributes:
        q, dq, ddq: (N, 3) [rad, rad/s, rad/s^2].
        residual: |FK(q) - p| per sample by the CasADi FK, (N,) [m].
        sigma_min: smallest singular value of J per sample, (N,) [m/rad].
        within_limits: every sample inside the joint limits.
        newton_iterations: iterations of the batch pass.
    """

    q: Array
    dq: Array
    ddq: Array
    residual: Array
    sigma_min: Array
    within_limits: bool
    newton_iterations: int


def hermite(t: Array, knots: Array, values: Array, slopes: Array) -> Array:
    """Cubic Hermite interpolation of (K, d) values with slopes at knots (K,), evaluated at t (N,)."""
    if knots.size == 1:
        return np.repeat(values, t.size, axis=0)
    k = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, knots.size - 2)
    h = (knots[k + 1] - knots[k])[:, None]
    s = ((t - knots[k])[:, None]) / h
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    return h00 * values[k] + h10 * h * slopes[k] + h01 * values[k + 1] + h11 * h * slopes[k + 1]


def smallest_singular_values(J: Array) -> Array:
    """Smallest singular value of each Jacobian in a stack (N, 3, n), via eig(J^T J) [m/rad]."""
    return np.sqrt(np.maximum(np.linalg.eigvalsh(np.einsum("nki,nkj->nij", J, J))[:, 0], 0.0))


def _wrap(q: Array) -> Array:
    return (q + np.pi) % (2.0 * np.pi) - np.pi


def elbow_sign(elbow: str) -> float:
    """The branch of the closed-form IK as a sign of q3: -1 for the elbow ``"up"`` (the paper's), +1 for
    ``"down"`` (the one place this convention is written; the compiled loops take the number)."""
    return -1.0 if elbow == "up" else 1.0


class PathIK:
    """Inverse kinematics of a frame's origin along a sampled path (see the module docstring).

    Args:
        model: the Pinocchio model (three revolute joints on the frame's chain).
        frame: the tracked frame.
        options: :class:`IKOptions`.
        reach: optional closed form that explains unreachable points (``reach_reason(p) -> str | None``, as
            :class:`assc_verify.robots.scorbot.ik.ScorbotClosedFormIK` has).
    """

    def __init__(
        self,
        model: RigidBodyModel,
        frame: str = "wrist",
        options: IKOptions | None = None,
        reach: Any = None,
    ) -> None:
        self.kin = CasadiKinematics(model, frame)
        self.step = self.kin.newton_step()
        self.refine = compile_function(self.kin.refine_function(newton_steps=2))
        self.opts = options or IKOptions()
        self.lower, self.upper = model.lower, model.upper
        self.names = self.kin.joint_names
        self.reach = reach

    def _refine(self, q0: Array, P: Array, V: Array, A: Array) -> tuple[Array, Array, Array, Array, Array]:
        """The fused compiled pass: (q, residual, J (N, 3, 3), dq, ddq) from seeds q0."""
        n = q0.shape[0]
        f = self.kin.sample_map(self.refine.function, n)
        with np.errstate(all="ignore"):
            q, res, J, dq, ddq = f(q0, P, V, A)
        J = J.reshape(n, 3, 3).transpose(0, 2, 1)  # rows of vec(J), which is column-major
        return q, np.where(np.isfinite(res), res, np.inf), J, dq, ddq

    # -------------------------------------------------------------- Newton
    def _newton(self, q0: Array, P: Array, iters: int) -> tuple[Array, Array, int]:
        """Batch Newton from q0 (N, 3) towards P (N, 3).

        A sample stops moving once its residual is below ``tol``; the residual
        returned is the one at the q returned (no extra FK evaluation).

        Returns:
            q (N, 3), residual |FK(q) - P| (N,) [m], iterations used.
        """
        n = P.shape[0]
        f = self.kin.sample_map(self.step, n)
        q = q0.copy()
        res = np.full(n, np.inf)
        used = 0
        for it in range(1, iters + 1):
            used = it
            with np.errstate(all="ignore"):
                q_next, res = f(q, P)
            done = res < self.opts.tol
            if done.all():
                break
            move = ~done & np.all(np.isfinite(q_next), axis=1)
            if not move.any():
                break
            q = np.where(move[:, None], q_next, q)
        return q, np.where(np.isfinite(res), res, np.inf), used

    def _on_branch(self, q: Array) -> NDArray[np.bool_]:
        return np.sign(q[:, -1]) == self.opts.elbow_sign

    def _sigma_min(self, q: Array) -> Array:
        """Smallest singular value of J at (N, 3) configurations [m/rad]."""
        return smallest_singular_values(self.kin.jacobian(q)[1])

    def _failure(self, t: float | None, p: Array, residual: float, near: Array) -> UnreachableError | SingularityError:
        """The error for a sample Newton could not solve from the configuration ``near``."""
        sigma = float(self._sigma_min(near[None])[0]) if np.all(np.isfinite(near)) else 0.0
        if sigma < 10 * self.opts.sigma_tol:
            return SingularityError(
                t, p, f"Newton fails next to a singular configuration (smallest singular value {sigma:.3g} m/rad)"
            )
        return self._unreachable(t, p, residual)

    def _unreachable(self, t: float | None, p: Array, residual: float) -> UnreachableError:
        reason = self.reach.reach_reason(p) if self.reach is not None else None
        if reason is None:
            reason = f"no solution on the elbow-{self.opts.elbow} branch (Newton residual {residual:.3g} m)"
        return UnreachableError(t, p, reason)

    def solve_point(self, p: ArrayLike, t: float | None = None) -> Array:
        """q (3,) for one point on the chosen branch, from a fixed set of seeds.

        Raises:
            UnreachableError: no seed converges on the branch.
        """
        P, _ = as_samples(p, "p")
        x, y, z = P[0]
        yaw = np.arctan2(y, x)
        s = self.opts.elbow_sign
        seeds = np.array(
            [[yaw + dy, e, s * b] for dy in (0.0, np.pi) for e in (-0.4, 0.4, 1.0, 1.6) for b in (0.6, 1.4, 2.2)]
        )
        q, res, _ = self._newton(seeds, np.repeat(P, len(seeds), axis=0), self.opts.max_iter)
        q = _wrap(q)
        ok = (res < self.opts.tol) & self._on_branch(q)
        if not ok.any():
            raise self._unreachable(t, P[0], float(np.nanmin(res)))
        inside = np.all((q >= self.lower) & (q <= self.upper), axis=1)
        pick = np.flatnonzero(ok & inside)
        if pick.size == 0:
            pick = np.flatnonzero(ok)
        mid = 0.5 * (self.lower + self.upper)
        k = pick[np.argmin(np.linalg.norm(q[pick] - mid, axis=1))]
        return q[k]

    # -------------------------------------------------------------- paths
    def solve_path(self, t: ArrayLike, p: ArrayLike, dp: ArrayLike, ddp: ArrayLike) -> IKSolution:
        """Joint positions, exact rates and accelerations along a sampled path.

        Args:
            t: times (N,) [s], increasing.
            p, dp, ddp: Cartesian position, velocity, acceleration, (N, 3) [m, m/s, m/s^2].

        Raises:
            UnreachableError, SingularityError, JointLimitError: naming the time and the point.
        """
        T = np.asarray(t, dtype=float).ravel()
        P, _ = as_samples(p, "p")
        V, _ = as_samples(dp, "dp")
        A, _ = as_samples(ddp, "ddp")
        n = T.size
        if not (P.shape[0] == V.shape[0] == A.shape[0] == n) or n == 0:
            raise OptionError("path", (T.shape, P.shape, V.shape, A.shape), "t, p, dp, ddp must have N samples each")
        if n > 1 and np.any(np.diff(T) <= 0):
            raise OptionError("t", T[:3].tolist(), "times must increase")
        if self.reach is not None:
            c3 = self.reach.cos_elbow(P)
            bad = np.flatnonzero(np.abs(c3) > 1.0 + REACH_TOL)
            if bad.size:
                k = int(bad[0])
                raise UnreachableError(float(T[k]), P[k], self.reach.reach_reason(P[k]) or "out of reach")
        opts = self.opts

        # coarse sequential pass with warm start
        m = min(n, opts.warm_start_points)
        idx = np.unique(np.round(np.linspace(0, n - 1, m)).astype(int))
        coarse = np.empty((idx.size, 3))
        coarse[0] = self.solve_point(P[idx[0]], float(T[idx[0]]))
        for i in range(1, idx.size):
            q, res, _ = self._newton(coarse[i - 1][None], P[idx[i]][None], opts.max_iter)
            if res[0] >= opts.tol:
                raise self._failure(float(T[idx[i]]), P[idx[i]], float(res[0]), coarse[i - 1])
            if not self._on_branch(q)[0]:
                raise SingularityError(
                    float(T[idx[i]]),
                    P[idx[i]],
                    f"the path leaves the elbow-{opts.elbow} branch (elbow angle "
                    f"{q[0, -1]:.4g} rad): it crosses the stretched or folded arm",
                )
            coarse[i] = q[0]

        # all samples at once: cubic Hermite seeds from the coarse solutions and
        # their exact rates, then two Newton steps, J, dq and ddq in one call
        _, Jc = self.kin.jacobian(coarse)
        dcoarse = np.linalg.solve(Jc, V[idx][..., None])[..., 0]
        seeds = hermite(T, T[idx], coarse, dcoarse)
        q, res, J, dq, ddq = self._refine(seeds, P, V, A)
        redo = np.flatnonzero((res >= opts.tol) | ~self._on_branch(q))
        for k in map(int, redo):  # rare: seed too far off; redo in order from the neighbour
            prev = q[k - 1] if k > 0 else seeds[k]
            qk, rk, _ = self._newton(prev[None], P[k][None], opts.max_iter)
            if rk[0] >= opts.tol:
                raise self._failure(float(T[k]), P[k], float(rk[0]), prev)
            if not self._on_branch(qk)[0]:
                raise SingularityError(float(T[k]), P[k], f"the path leaves the elbow-{opts.elbow} branch")
            q[k] = qk[0]
        if redo.size:
            sel = redo
            q[sel], res[sel], J[sel], dq[sel], ddq[sel] = self._refine(q[sel], P[sel], V[sel], A[sel])
        iters = 2 + int(redo.size > 0) * 2

        # a sample without a finite solution: Newton diverged next to a singularity (the base axis, say)
        nonfinite = ~(np.isfinite(q).all(axis=1) & np.isfinite(J).all(axis=(1, 2)))
        if nonfinite.any():
            k = int(np.argmax(nonfinite))
            raise SingularityError(
                float(T[k]), P[k], "the IK has no finite solution there (Newton diverged next to a singularity)"
            )
        # singularity margin (J from the fused pass)
        sigma = smallest_singular_values(J)
        k = int(np.argmin(sigma))
        if sigma[k] < opts.sigma_tol:
            raise SingularityError(
                float(T[k]),
                P[k],
                f"smallest singular value of the Jacobian {sigma[k]:.3g} m/rad is below "
                f"{opts.sigma_tol:g} (stretched or folded arm, or wrist on the base axis)",
            )

        outside = (q < self.lower) | (q > self.upper)
        within = not outside.any()
        if not within and opts.enforce_limits:
            k, j = (int(v) for v in np.argwhere(outside)[0])
            lim = self.lower[j] if q[k, j] < self.lower[j] else self.upper[j]
            raise JointLimitError(
                float(T[k]),
                P[k],
                f"joint {self.names[j]} = {q[k, j]:.6g} rad ({np.degrees(q[k, j]):.2f} deg) is beyond its limit "
                f"{lim:.6g} rad ({np.degrees(lim):.2f} deg) on the elbow-{opts.elbow} branch",
            )
        return IKSolution(q, dq, ddq, res, sigma, within, iters)
