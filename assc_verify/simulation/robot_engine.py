"""The closed loop for any robot: its dynamics model in CasADi, a workspace circle, any controller, n joints.

What runs (one RK4 step of plant, reference, law and weights as one CasADi
function, folded over a logging interval and mapped over blocks, like the
paper's fast engine, :mod:`assc_verify.simulation.fast`):

* **plant**: the robot's dynamics model with the parameter vector theta
  (:class:`~assc_verify.dynamics.DynamicsModel`): M ddphi = tau - tau_d - C dphi - G - F, and from
  the scenario's load time on the loaded theta (``dynamics.loaded``, every
  body's mass and inertia times the scenario's factor, as the paper's
  kappas);
* **reference**: :class:`FourierReference`, the CasADi inverse kinematics
  of a periodic workspace path solved at ``samples`` points of one period
  and represented by its Fourier series, so that q_d, dq_d and ddq_d are exact
  derivatives of one smooth periodic function; the fit is checked by the
  forward kinematics between the samples (``task_error``);
* **law**: the controller's :meth:`~assc_verify.control.Controller.law` for n joints, with the
  robot's own dynamics model as the nominal model of the model-based laws;
* **divergence** is a status of the result (``diverged``, ``diverged_at``), never an exception.

Redundant arms (the UR5's six and the Panda's seven joints for a 3-D
position) take, at each point of the path, the solution closest to the
robot's home pose: the iteration q <- q + J^+ (p - FK(q)) + (I - J^+ J)(q_home - q)
stops where FK(q) = p and q - q_home is orthogonal to the self-motion
directions, the first-order conditions of min ||q - q_home||^2 subject to
FK(q) = p.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from assc_verify.compiled import compile_function
from assc_verify.control.laws import Controller
from assc_verify.control.ops import CASADI
from assc_verify.errors import KinematicsError, OptionError, SingularityError, StructureError
from assc_verify.integrate import rk4_step
from assc_verify.kinematics.fk import CasadiKinematics
from assc_verify.kinematics.ik import IKOptions
from assc_verify.simulation.blocks import BLOCK, integrate_blocks
from assc_verify.simulation.result import SimulationResult
from assc_verify.simulation.scenario import Scenario
from assc_verify.trajectory import CirclePath

Array = NDArray[np.float64]
HARMONICS = 24
"""Fourier harmonics of the joint reference kept (the IK of a smooth circle decays far faster)."""


@dataclass(frozen=True)
class FourierReference:
    """q_d(t) = a0 + sum_k a_k cos(k th) + b_k sin(k th), th = 2 pi t / period + phase, for n joints.

    Attributes:
        period: [s].
        phase: [rad].
        a0: (n,) [rad].
        a, b: (K, n) [rad].
        task_error: largest |FK(q_d) - p| at points between the IK samples [m].
        path: the workspace path it follows.
    """

    period: float
    phase: float
    a0: Array
    a: Array
    b: Array
    task_error: float
    path: Any = field(repr=False, default=None)

    @property
    def n(self) -> int:
        return int(self.a0.size)

    def vector(self) -> Array:
        """The numbers as one input of the compiled loop: (omega, phase, a0, a (column-major), b)."""
        return np.concatenate([[2 * np.pi / self.period, self.phase], self.a0, self.a.ravel("F"), self.b.ravel("F")])

    def numpy(self, t: Array) -> tuple[Array, Array, Array]:
        """(q_d, dq_d, ddq_d) at times t, (N, n) each."""
        om = 2 * np.pi / self.period
        k = np.arange(1, self.a.shape[0] + 1)
        th = om * np.asarray(t, dtype=float)[:, None] + self.phase
        c, s = np.cos(th * k), np.sin(th * k)
        q = self.a0 + c @ self.a + s @ self.b
        dq = (s * -(k * om)) @ self.a + (c * (k * om)) @ self.b
        ddq = -(c * (k * om) ** 2) @ self.a - (s * (k * om) ** 2) @ self.b
        return q, dq, ddq


def casadi_reference(t: Any, r: Any, n: int, harmonics: int) -> tuple[Any, Any, Any]:
    """(q_d, dq_d, ddq_d) as CasADi expressions of t and the vector of :meth:`FourierReference.vector`."""
    om, ph = r[0], r[1]
    a0 = r[2 : 2 + n]
    A = ca.reshape(r[2 + n : 2 + n + harmonics * n], harmonics, n)
    B = ca.reshape(r[2 + n + harmonics * n : 2 + n + 2 * harmonics * n], harmonics, n)
    k = ca.DM(np.arange(1, harmonics + 1))
    th = om * t + ph
    c, s = ca.cos(k * th), ca.sin(k * th)
    q = a0 + ca.mtimes(A.T, c) + ca.mtimes(B.T, s)
    dq = ca.mtimes(A.T, -(k * om) * s) + ca.mtimes(B.T, (k * om) * c)
    ddq = -ca.mtimes(A.T, (k * om) ** 2 * c) - ca.mtimes(B.T, (k * om) ** 2 * s)
    return q, dq, ddq


def default_path(robot: Any) -> CirclePath:
    """The path a robot follows by default: its own task (:attr:`Robot.task`, the paper's circle on the paper's
    robot), else :func:`workspace_circle`."""
    task = getattr(robot, "task", None)
    return task if task is not None else workspace_circle(robot)


def workspace_circle(robot: Any, radius: float = 0.05, period: float = 50.0, normal: Any = None) -> CirclePath:
    """The paper's circle (radius 0.05 m, period 50 s) moved to the robot: centred on its tool at the home pose.

    The plane's normal is, by default, the direction in which the tool moves least at the home pose
    (the eigenvector of J J^T with the smallest eigenvalue, J the position Jacobian), so the circle
    lies where the arm is most mobile (in the plane of a planar arm).
    """
    centre = robot.tool_position(robot.home)
    if robot.n < 2:
        raise StructureError(
            robot.source,
            f"{robot.name} has {robot.n} moving joint; a circle needs at least 2 (its tool moves on an arc)",
        )
    kin = CasadiKinematics(robot.rigid_body, robot.tool_frame)
    _, J = kin.jacobian(np.asarray(robot.home, dtype=float)[None])
    w, V = np.linalg.eigh(J[0] @ J[0].T)
    sv = np.sqrt(np.clip(w, 0.0, None))
    threshold = IKOptions().sigma_tol  # the singularity threshold of the paper's trajectory
    if sv[-2] < threshold:  # the circle's plane needs two directions of motion
        raise SingularityError(
            None,
            centre,
            f"{robot.name} is singular at its home pose (the tool's position Jacobian has singular values "
            f"{', '.join(f'{x:.3g}' for x in sv[::-1])} m/rad; the circle needs two above {threshold:g})",
        )
    if normal is None:
        normal = V[:, 0]
    return CirclePath.in_plane(centre, radius, period, normal)


def _ik_step(kin: CasadiKinematics, n: int) -> ca.Function:
    q, p, qh = ca.SX.sym("q", n), ca.SX.sym("p", 3), ca.SX.sym("qh", n)
    pk, J = kin.fk_jac(q)
    if n >= 3:  # right inverse; for n = 3 it is J^-1
        Jp = ca.mtimes(J.T, ca.inv(ca.mtimes(J, J.T)))
    else:  # a planar arm: least squares in its plane (the path lies in it)
        Jp = ca.mtimes(ca.inv(ca.mtimes(J.T, J)), J.T)
    N = ca.DM.eye(n) - ca.mtimes(Jp, J)
    q_next = q + ca.mtimes(Jp, p - pk) + (ca.mtimes(N, qh - q) if n > 3 else 0)
    return ca.Function("ik_step", [q, p, qh], [q_next, ca.norm_2(p - pk)])


def fourier_reference(
    robot: Any, path: CirclePath, *, samples: int = 256, harmonics: int = HARMONICS, tol: float = 1e-12
) -> FourierReference:
    """Solve the IK of one period of ``path`` at ``samples`` points and fit its Fourier series.

    Raises:
        KinematicsError: a point is not reached to ``tol`` metres, or the solution does not
            return to itself after one period (the path crosses a branch).
    """
    n = robot.n
    kin = CasadiKinematics(robot.rigid_body, robot.tool_frame)
    step = _ik_step(kin, n)
    ts = np.arange(samples) / samples * path.period
    P, _, _ = path.evaluate(ts)
    q = np.array(robot.home, dtype=float)
    Q = np.empty((samples, n))
    for i in range(samples + 1):
        target = P[i % samples]
        for _ in range(100):
            q_next, res = step(q, target, robot.home)
            q = np.asarray(q_next).ravel()
            if float(res) < tol * 1e-2:
                break
        if not np.all(np.isfinite(q)):
            raise SingularityError(
                float(ts[i % samples]), target, f"the IK diverged on {robot.name}: the path meets a singularity"
            )
        if not float(res) <= tol:
            raise KinematicsError(float(ts[i % samples]), target, f"IK residual {float(res):.3g} m on {robot.name}")
        if i < samples:
            Q[i] = q
        elif np.abs(q - Q[0]).max() > 1e-8:
            raise KinematicsError(0.0, target, "the IK does not return to its start after one period")
    C = np.fft.rfft(Q, axis=0) / samples
    if harmonics >= samples // 2:
        raise OptionError("harmonics", harmonics, f"must be < samples/2 = {samples // 2}")
    a0 = C[0].real
    a = 2 * C[1 : harmonics + 1].real
    b = -2 * C[1 : harmonics + 1].imag
    ref = FourierReference(path.period, 0.0, a0, a, b, 0.0, path)
    tm = (np.arange(samples) + 0.5) / samples * path.period
    qm, _, _ = ref.numpy(tm)
    err = float(np.abs(kin.position(qm) - path.evaluate(tm)[0]).max())
    return FourierReference(path.period, 0.0, a0, a, b, err, path)


@dataclass
class RobotEngine:
    """The compiled closed loop of one controller structure on one robot (see the module docstring)."""

    controller: Controller
    robot: Any
    steps_per_log: int
    block: ca.Function
    single: ca.Function
    build_time_s: float
    nw: int
    compiled: dict[str, Any] = field(default_factory=dict)

    def run(
        self, controller: Controller, scenario: Scenario, reference: FourierReference, q0: Array
    ) -> SimulationResult:
        sc, n, nw = scenario, self.robot.n, self.nw
        model = self.robot.dynamics
        th_b = np.asarray(model.nominal, dtype=float)
        th_a = model.loaded(th_b, sc.load_factor)
        dist = sc.disturbance_table(n)
        P = np.concatenate([[sc.step], controller.gain_vector(), th_b, th_b, th_a, [sc.load_time], reference.vector()])
        amap = self.robot.angle_map
        X = np.concatenate([amap.phi_from_q(q0), np.zeros(n), controller.initial_weights(n), [0.0]])
        n_obs = self.single.size1_out(1)
        t0 = time.perf_counter()
        r = integrate_blocks(
            self.block, self.single, X, dist, P, n_obs, sc.log_interval, slice(n, 2 * n), sc.divergence_rate
        )
        states, obs, dist, div = r.states, r.obs, r.dist, r.diverged_at
        N = states.shape[0]
        wall = time.perf_counter() - t0
        cols, a = {}, 0
        for key, size in _obs_layout(n):
            cols[key] = obs[:, a : a + size] if size > 1 else obs[:, a]
            a += size
        signals = {k: cols[k] for k in controller.signals}
        return SimulationResult(
            controller=controller.name,
            engine="robot",
            scenario=sc,
            t=np.arange(N, dtype=float) * sc.log_interval,
            phi=states[:, 0:n],
            dphi=states[:, n : 2 * n],
            phid=cols["phid"],
            dphid=cols["dphid"],
            ddphid=cols["ddphid"],
            tau=cols["tau"],
            tau_d=dist,
            W=states[:, 2 * n : 2 * n + nw],
            signals=signals,
            diverged=div is not None,
            diverged_at=div,
            wall_time_s=wall,
            compile_time_s=self.build_time_s,
            info={"robot": self.robot.name, "task_error_m": reference.task_error, **self.compiled},
        )


def _obs_layout(n: int) -> list[tuple[str, int]]:
    return [
        ("tau", n),
        ("s", n),
        ("beta", 1),
        ("psi_hat", n),
        ("z", n),
        ("dz", n),
        ("phid", n),
        ("dphid", n),
        ("ddphid", n),
    ]


_ENGINES: dict[tuple[Any, ...], RobotEngine] = {}


def robot_engine(controller: Controller, robot: Any, steps_per_log: int, harmonics: int = HARMONICS) -> RobotEngine:
    """Build (or reuse) the closed loop of a controller structure on a robot (gains, theta, path are inputs)."""
    from assc_verify.simulation.fast import structure_key

    # the numbers (gains, theta, path) are inputs; the structure is the law, the robot's model and its map
    key = (
        *structure_key(controller, steps_per_log),
        robot.source,
        tuple(robot.joint_names),
        tuple(robot.locked.items()),
        type(robot.dynamics),
        robot.dynamics.name,
        robot.angle_map.T.tobytes(),
        tuple(robot.rigid_body.model.gravity.linear),
        harmonics,
    )
    if key in _ENGINES:
        return _ENGINES[key]
    t_build = time.perf_counter()
    n = robot.n
    model = robot.dynamics
    nth = len(model.nominal)
    nw = controller.weight_count(n)
    ng = len(controller.gain_vector())
    X = ca.SX.sym("X", 2 * n + nw + 1)
    d = ca.SX.sym("d", n)
    h, g = ca.SX.sym("h"), ca.SX.sym("g", ng)
    th_nom, th_b, th_a = ca.SX.sym("th_nom", nth), ca.SX.sym("th_b", nth), ca.SX.sym("th_a", nth)
    t_load = ca.SX.sym("t_load")
    r = ca.SX.sym("r", 2 + n + 2 * harmonics * n)
    gm = controller.gain_values(g)
    ops = CASADI.with_model(model)
    T = ca.DM(robot.angle_map.T)

    def reference(t: Any) -> tuple[Any, Any, Any]:
        q, dq, ddq = casadi_reference(t, r, n, harmonics)
        return ca.mtimes(T, q), ca.mtimes(T, dq), ca.mtimes(T, ddq)

    def control(x: Any, t: Any) -> tuple[Any, Any, dict[str, Any], tuple[Any, Any, Any]]:
        ref = reference(t)
        out = controller.law(ops, gm, x[0:n], x[n : 2 * n], ref, x[2 * n : 2 * n + nw], th_nom)
        return out.command, out.weight_rate, out.signals, ref

    def rhs(x: Any, t: Any) -> Any:
        tau, dW, _, _ = control(x, t)
        th = ca.if_else(t >= t_load, th_a, th_b)
        M, C, G, F = model.casadi_terms(x[0:n], x[n : 2 * n], th)
        ddphi = ca.solve(M, tau - d - ca.mtimes(C, x[n : 2 * n]) - G - F)
        return ca.vertcat(x[n : 2 * n], ddphi, dW) if nw else ca.vertcat(x[n : 2 * n], ddphi)

    x, t = X[:-1], X[-1]
    x_next = rk4_step(rhs, x, h, t=t)
    Pv = ca.vertcat(h, g, th_nom, th_b, th_a, t_load, r)
    step = ca.Function("robot_rk4", [X, d, Pv], [ca.vertcat(x_next, t + h)])
    tau, _, extra, ref = control(x, t)
    parts = {"tau": tau, "phid": ref[0], "dphid": ref[1], "ddphid": ref[2]}
    for key_, size in _obs_layout(n):
        if key_ not in parts:
            parts[key_] = extra.get(key_, ca.DM.zeros(size))
    observe = ca.Function("observe", [X, Pv], [ca.vertcat(*[ca.vec(ca.SX(parts[k])) for k, _ in _obs_layout(n)])])
    Xm, dm, Pm = ca.MX.sym("X", X.shape[0]), ca.MX.sym("d", n), ca.MX.sym("P", Pv.shape[0])
    folded = step.fold(steps_per_log)
    Xf = folded(Xm, ca.repmat(dm, 1, steps_per_log), ca.repmat(Pm, 1, steps_per_log))
    interval = ca.Function(f"{controller.name}_{n}dof_interval", [Xm, dm, Pm], [Xf, observe(Xm, Pm)])
    acc = interval.mapaccum(BLOCK)
    Dm = ca.MX.sym("D", n, BLOCK)
    Xs, Os = acc(Xm, Dm, ca.repmat(Pm, 1, BLOCK))
    block = ca.Function(f"{controller.name}_{n}dof_block", [Xm, Dm, Pm], [Xs, Os])
    cb, ci = compile_function(block), compile_function(interval)
    eng = RobotEngine(
        controller,
        robot,
        steps_per_log,
        cb.function,
        ci.function,
        time.perf_counter() - t_build,
        nw,
        {"compiled": cb.compiled, "cached": cb.cached, "library": cb.library, "note": cb.note},
    )
    _ENGINES[key] = eng
    return eng


def run_robot(
    controller: Controller,
    scenario: Scenario,
    robot: Any,
    path: CirclePath | None = None,
    *,
    q0_offset: float = 0.05,
    q0: Any = None,
) -> SimulationResult:
    """One closed-loop run of ``controller`` on ``robot`` along ``path`` (default :func:`workspace_circle`).

    The run starts at rest at ``q0`` [rad] if given, else at q_d(0) + ``q0_offset`` on every joint
    (the paper starts the Scorbot 0.01 rad from zero, far from its reference; a generic arm starts
    near its path).
    """
    if scenario.control_period is not None or scenario.quantization is not None:
        raise OptionError("scenario", "sampled-data/quantised", "the robot engine runs continuous control only")
    ref = fourier_reference(robot, path or default_path(robot))
    eng = robot_engine(controller, robot, scenario.steps_per_log)
    start = ref.numpy(np.zeros(1))[0][0] + q0_offset if q0 is None else np.asarray(q0, dtype=float)
    return eng.run(controller, scenario, ref, start)
