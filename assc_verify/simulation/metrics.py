"""Metrics of a logged run (on the uniform logging grid).

Tracking: e = phi_d - phi per joint and overall (the norm over joints), RMS
and max, over the whole run and after ``convergence_time``.  Synchronisation
error ebar = (e1 - e2, e2 - e3, e3 - e1).  Cartesian error of the wrist point
|p_d - FK(phi)| (Pinocchio FK).  Chattering: total variation of tau per
second, sum |tau[k+1] - tau[k]| / T, and the energy of tau above
``chattering_cutoff`` (FFT of each joint's torque after convergence, mean
removed, per second).  Control energy integral of |tau|^2 dt, peak |tau|,
final ||W_hat||_F, and the approximation error ||psi - psi_hat|| of eq. (8)
with psi = M (ddphi_d + L2 dz) + C (dphi_d + L2 z) + G + F of eq. (4),
evaluated with the plant's true parameters at each logged state.  Around the load change: the peak ||e|| in
the :data:`LOAD_BEFORE` s before it and in the :data:`LOAD_AFTER` s after it (Fig. 12).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assc_verify.control.laws import psi
from assc_verify.robot import Robot
from assc_verify.simulation.result import SimulationResult
from assc_verify.trajectory import pinocchio_fk_residual

Array = NDArray[np.float64]


AFTER_CONVERGENCE = (
    "rms_error_after_convergence",
    "max_error_after_convergence",
    "max_error_after_convergence_joint",
    "rms_sync_error_after_convergence",
    "max_sync_error_after_convergence",
    "max_cartesian_error_after_convergence",
    "rms_cartesian_error_after_convergence",
    "chattering_hf_energy",
)
"""Metrics of the window after ``convergence_time``: not available for a run that ends before it."""
LOAD_BEFORE, LOAD_AFTER = 10.0, 20.0
"""The windows of the load change's peaks [s]: the 10 s before the change and the 20 s after it."""
LOAD = ("load_peak_before", "load_peak_after")
"""Metrics of the windows around the load change: not available for a run that does not cover both."""
CHATTERING = ("chattering_tv", "chattering_tv_joint")
"""Metrics of differences between samples: not available for a run with fewer than two logged samples."""


@dataclass(frozen=True)
class Metrics:
    """Numbers of one run; per-joint lists are in joint order [rad, N m, ...].

    A metric that a run is too short to have is None, and ``unavailable`` maps its name to the
    reason (the after-convergence window of a run that ends before ``convergence_time``, the
    chattering of a run with a single logged sample).  No number stands in for a missing one.
    """

    rms_error: float
    rms_error_joint: list[float]
    max_error: float
    rms_error_after_convergence: float | None
    max_error_after_convergence: float | None
    max_error_after_convergence_joint: list[float] | None
    max_sync_error: float
    rms_sync_error_after_convergence: float | None
    max_sync_error_after_convergence: float | None
    max_cartesian_error_after_convergence: float | None
    rms_cartesian_error_after_convergence: float | None
    chattering_tv: float | None
    chattering_tv_joint: list[float] | None
    chattering_hf_energy: float | None
    control_energy: float
    peak_torque: float
    final_weight_norm: float
    approximation_error_final: float | None
    approximation_error_min: float | None
    convergence_time: float
    chattering_cutoff: float
    load_peak_before: float | None = None
    load_peak_after: float | None = None
    unavailable: dict[str, str] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The metrics as results.json writes them (every field)."""
        return asdict(self)


def _batched_mv(A: Array, x: Array) -> Array:
    return np.einsum("nij,nj->ni", A, x)


def psi_true(res: SimulationResult, L2: float = 5.0, *, robot: Robot) -> Array | None:
    """psi of eq. (4) at the logged states with the plant's parameters (load change included), (N, n).

    The dynamics model of the robot that ran (checked: :meth:`SimulationResult.require_robot`) evaluated at once
    over the samples before and after the load change (:meth:`~assc_verify.dynamics.DynamicsModel.batch_terms`),
    with its nominal parameter vector before and its loaded one after (``dynamics.loaded``, the scenario's
    factor).  None for a run that logs no z, dz (a law without a sliding surface).
    """
    if "z" not in res.signals or "dz" not in res.signals:
        return None
    model = res.require_robot(robot).dynamics
    sc = res.scenario
    th_b = np.asarray(model.nominal, dtype=float)
    z, dz = res.signals["z"], res.signals["dz"]
    out = np.empty_like(res.phi)
    for mask, th in ((res.t < sc.load_time, th_b), (res.t >= sc.load_time, model.loaded(th_b, sc.load_factor))):
        if not mask.any():
            continue
        M, C, G, F = model.batch_terms(res.phi[mask], res.dphi[mask], th)
        out[mask] = psi(_batched_mv, M, C, G, F, res.dphid[mask], res.ddphid[mask], z[mask], dz[mask], L2)
    return out


def compute_metrics(res: SimulationResult, *, L2: float | None = 5.0, robot: Robot) -> Metrics:
    """All metrics of a run (see the module docstring).

    Args:
        res: the run.
        L2: the gain Lambda_2 of eq. (4) [1/s]: the law's own (:attr:`~assc_verify.control.laws.Controller.
            surface_gain`, as :func:`~assc_verify.simulation.run.simulate` passes it), default the paper's 5;
            None for a law without a sliding surface, which has no psi.
        robot: the robot that ran (checked against the run's: :meth:`SimulationResult.require_robot`): its
            kinematics for the Cartesian errors and its dynamics model (its nominal parameters, loaded after the
            load change) for psi.

    Raises:
        OptionError: ``robot`` is not the robot the run ran on.
    """
    robot = res.require_robot(robot)
    sc = res.scenario
    t, e = res.t, res.e
    after = t >= sc.convergence_time
    unavailable: dict[str, str] = {}
    if not after.any():
        why = f"the run ends at {float(t[-1]):g} s, before the convergence time {sc.convergence_time:g} s"
        unavailable.update({k: why for k in AFTER_CONVERGENCE})
    if t.size < 2:
        unavailable.update({k: "a single logged sample has no differences" for k in CHATTERING})
    en = np.linalg.norm(e, axis=1)
    load_before = (t >= sc.load_time - LOAD_BEFORE) & (t < sc.load_time)
    load_after = (t >= sc.load_time) & (t <= sc.load_time + LOAD_AFTER)
    if not (load_before.any() and load_after.any()):
        why = f"the run (to {float(t[-1]):g} s) does not cover both sides of the load change at {sc.load_time:g} s"
        unavailable.update({k: why for k in LOAD})
    ebar = e - np.roll(e, -1, axis=1)
    ebn = np.linalg.norm(ebar, axis=1)
    from assc_verify.kinematics.fk import CasadiKinematics

    rb, amap, frame = robot.rigid_body, robot.angle_map, robot.tool_frame
    kin = CasadiKinematics(rb, frame)
    p_d = kin.position(amap.q_from_phi(res.phid))
    cart = pinocchio_fk_residual(rb, amap.q_from_phi(res.phi), p_d, frame)
    T = max(float(t[-1] - t[0]), sc.log_interval)
    dtau = np.abs(np.diff(res.tau, axis=0))
    tv_joint = dtau.sum(axis=0) / T
    hf = None
    if after.any():
        tau_a = res.tau[after] - res.tau[after].mean(axis=0)
        spec = np.fft.rfft(tau_a, axis=0)
        freq = np.fft.rfftfreq(tau_a.shape[0], sc.log_interval)
        n_a = max(tau_a.shape[0], 1)
        # Parseval: sum over bins of |X|^2 / N^2 (x2 for one-sided) approximates the mean power
        hf = float((2.0 * np.abs(spec[freq > sc.chattering_cutoff]) ** 2).sum() / n_a**2)
    psi = psi_true(res, L2, robot=robot) if L2 is not None else None
    approx = None
    if psi is not None and "psi_hat" in res.signals:
        approx = np.linalg.norm(psi - res.signals["psi_hat"], axis=1)
    values: dict[str, Any] = {}
    if after.any():
        values.update(
            rms_error_after_convergence=float(np.sqrt(np.mean(en[after] ** 2))),
            max_error_after_convergence=float(en[after].max()),
            max_error_after_convergence_joint=np.abs(e[after]).max(axis=0).tolist(),
            rms_sync_error_after_convergence=float(np.sqrt(np.mean(ebn[after] ** 2))),
            max_sync_error_after_convergence=float(ebn[after].max()),
            max_cartesian_error_after_convergence=float(cart[after].max()),
            rms_cartesian_error_after_convergence=float(np.sqrt(np.mean(cart[after] ** 2))),
            chattering_hf_energy=hf,
        )
    if t.size >= 2:
        values.update(chattering_tv=float(tv_joint.sum()), chattering_tv_joint=tv_joint.tolist())
    if load_before.any() and load_after.any():
        values.update(load_peak_before=float(en[load_before].max()), load_peak_after=float(en[load_after].max()))
    values.update({k: None for k in unavailable})
    return Metrics(
        rms_error=float(np.sqrt(np.mean(en**2))),
        rms_error_joint=np.sqrt(np.mean(e**2, axis=0)).tolist(),
        max_error=float(en.max()),
        max_sync_error=float(ebn.max()),
        **values,
        control_energy=float(np.sum(np.sum(res.tau**2, axis=1)) * sc.log_interval),
        peak_torque=float(np.abs(res.tau).max()),
        final_weight_norm=float(np.linalg.norm(res.W[-1])) if res.W.shape[1] else 0.0,
        approximation_error_final=None if approx is None else float(approx[-1]),
        approximation_error_min=None if approx is None else float(approx.min()),
        convergence_time=sc.convergence_time,
        chattering_cutoff=sc.chattering_cutoff,
        unavailable=unavailable,
    )


def wrist_paths(res: SimulationResult, robot: Robot) -> tuple[Array, Array]:
    """Tool point of the plant and of the reference along a run, (N, 3) each [m] (CasADi FK).

    ``robot``: the robot that ran (checked against the run's; the paper's robot's tool is its wrist).
    """
    from assc_verify.kinematics.fk import CasadiKinematics

    robot = res.require_robot(robot)
    kin = CasadiKinematics(robot.rigid_body, robot.tool_frame)
    amap = robot.angle_map
    return kin.position(amap.q_from_phi(res.phi)), kin.position(amap.q_from_phi(res.phid))


def approximation_error(res: SimulationResult, L2: float = 5.0, *, robot: Robot) -> Array | None:
    """||psi - psi_hat|| along a run, (N,) [N m], or None for laws without an estimate (robot: as :func:`psi_true`)."""
    psi = psi_true(res, L2, robot=robot)
    if psi is None or "psi_hat" not in res.signals:
        return None
    return np.linalg.norm(psi - res.signals["psi_hat"], axis=1)


def settling_time(t: Array, x: Array, threshold: float) -> float:
    """First time after which x stays at or below threshold (inf if it never settles)."""
    above = np.flatnonzero(x > threshold)
    if above.size == 0:
        return float(t[0])
    if above[-1] == t.size - 1:
        return float("inf")
    return float(t[above[-1] + 1])
