"""Is a closed-form table a rigid-body model of the URDF's kinematic structure?  Which combinations are identifiable?

Pinocchio's joint-torque regressor Y(q, dq, ddq) gives tau = Y theta for the
10 inertial parameters theta of each link (mass, first moments, six inertias
about the joint frame).  Stacking Y at seeded random states and fitting theta
to the torques of the paper's closed form (through the angle map, friction
left out) answers the first question: a residual at rounding level means the
closed form is exactly a rigid-body model of this structure.  The numerical
rank of the stacked regressor (SVD) is the number of identifiable base
parameters; a QR decomposition with column pivoting picks an independent set
of columns, and the base parameters are those columns' coefficients once the
dependent columns are folded in.  The kappas enter the closed form linearly,
so the base parameters are a linear map A of kappa1..kappa7, solved from the
same stacked data.

A table can fit the structure exactly and still be physically impossible;
that is a separate question (pseudo-inertias, :mod:`assc_verify.model.audit`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np
import pinocchio as pin
import scipy.linalg
from numpy.typing import NDArray

from assc_verify.errors import OptionError
from assc_verify.model.angle_map import AngleMap
from assc_verify.model.crosscheck import sample_box
from assc_verify.model.pinocchio_model import RigidBodyModel
from assc_verify.robots.scorbot.angles import SCORBOT_ANGLE_MAP
from assc_verify.robots.scorbot.closed_form import eq18_entries
from assc_verify.robots.scorbot.params import JointLimits, PaperParameters

Array = NDArray[np.float64]
_PARAM_NAMES = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


def closed_form_torque(phi: Array, dphi: Array, ddphi: Array, params: Any, gravity_params: Any = None) -> Array:
    """M ddphi + C dphi + G of eq. (18) at N states, (N, 3) [N m], friction left out.

    ``gravity_params`` (default ``params``) lets G use other kappas than M and C: a closed form that no
    rigid body can produce, for showing that the fit objects.
    """
    e = eq18_entries(phi.T, dphi.T, params, np.cos, np.sin, np.sign)
    eg = e if gravity_params is None else eq18_entries(phi.T, dphi.T, gravity_params, np.cos, np.sin, np.sign)
    M = np.moveaxis(np.array(e["M"], dtype=float), -1, 0)
    C = np.moveaxis(np.array(e["C"], dtype=float), -1, 0)
    G = np.array(eg["G"], dtype=float).T
    return np.einsum("nij,nj->ni", M, ddphi) + np.einsum("nij,nj->ni", C, dphi) + G


@dataclass(frozen=True)
class RegressorFit:
    """The fit of the URDF structure's inertial parameters to a closed form.

    Attributes:
        residual: ||Y theta - tau|| / ||tau|| over the stacked samples.
        rank: numerical rank of the stacked regressor (number of base parameters).
        n_parameters: columns of the regressor (10 per link).
        singular_values: of the stacked regressor, largest first.
        base_columns: names of the pivoted independent columns ("link.param").
        base_parameters: their values from the fit (identifiable combinations).
        kappa_map: A with base_parameters = A kappa1..7, (rank, 7).
        kappa_map_residual: relative residual of solving for A.
    """

    residual: float
    rank: int
    n_parameters: int
    singular_values: list[float]
    base_columns: list[str]
    base_parameters: list[float]
    kappa_map: list[list[float]]
    kappa_map_residual: float
    samples: int
    seed: int

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def regressor_fit(
    urdf: RigidBodyModel,
    params: PaperParameters | None = None,
    *,
    samples: int = 200,
    seed: int = 0,
    gravity_params: PaperParameters | None = None,
    angle_map: AngleMap = SCORBOT_ANGLE_MAP,
) -> RegressorFit:
    """Fit the URDF structure's inertial parameters to the paper's closed form (see the module docstring)."""
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 4:
        raise OptionError("samples", samples, "must be an integer >= 4")
    urdf.require_paper_structure()
    p = params or PaperParameters()
    rng = np.random.default_rng(seed)
    lim = JointLimits()  # the manual's ranges where the URDF declares none
    lo, hi, v = sample_box(urdf, (lim.lower, lim.upper, lim.velocity))
    q = rng.uniform(lo, hi, (samples, 3))
    dq = rng.uniform(-v, v, (samples, 3))
    ddq = rng.uniform(-10 * v, 10 * v, (samples, 3))
    phi, dphi, ddphi = (angle_map.phi_from_q(x) for x in (q, dq, ddq))
    tau = angle_map.tau_q_from_phi(closed_form_torque(phi, dphi, ddphi, p, gravity_params))
    m = urdf.model
    d = m.createData()
    Y = np.vstack([pin.computeJointTorqueRegressor(m, d, q[k], dq[k], ddq[k]) for k in range(samples)])
    t = tau.reshape(-1)
    theta, *_ = np.linalg.lstsq(Y, t, rcond=None)
    residual = float(np.linalg.norm(Y @ theta - t) / max(float(np.linalg.norm(t)), 1e-300))
    sv = np.linalg.svd(Y, compute_uv=False)
    tol = max(Y.shape) * np.finfo(float).eps * sv[0]
    rank = int(np.sum(sv > tol))
    _, R, piv = scipy.linalg.qr(Y, mode="economic", pivoting=True)
    base = piv[:rank]
    # fold the dependent columns into the independent ones: Y[:, rest] = Y[:, base] K
    K = scipy.linalg.solve_triangular(R[:rank, :rank], R[:rank, rank:])
    P = np.zeros((rank, Y.shape[1]))
    P[:, base] = np.eye(rank)
    P[:, piv[rank:]] = K
    beta = P @ theta
    # base parameters as a linear map of the kappas: tau is linear in kappa1..kappa7 (G scaled by g)
    Yk = np.empty((t.size, 7))
    base_fields = dataclasses.asdict(p)
    for i in range(7):
        # one kappa at 1, the other six at 0: a table no parameter bundle would accept, hence a namespace
        unit = SimpleNamespace(**{**base_fields, **{f"kappa{j}": float(j == i + 1) for j in range(1, 8)}})
        Yk[:, i] = angle_map.tau_q_from_phi(closed_form_torque(phi, dphi, ddphi, unit)).reshape(-1)
    A, *_ = np.linalg.lstsq(Y[:, base], Yk, rcond=None)
    map_res = float(np.linalg.norm(Y[:, base] @ A - Yk) / np.linalg.norm(Yk))
    names = [f"{m.names[1 + j // 10]}.{_PARAM_NAMES[j % 10]}" for j in range(Y.shape[1])]
    return RegressorFit(
        residual=residual,
        rank=rank,
        n_parameters=int(Y.shape[1]),
        singular_values=sv.tolist(),
        base_columns=[names[j] for j in base],
        base_parameters=beta.tolist(),
        kappa_map=A.tolist(),
        kappa_map_residual=map_res,
        samples=samples,
        seed=seed,
    )
