"""The reference engine: NumPy control laws, Pinocchio forward dynamics (ABA), classic RK4.

The plant is the URDF model: ddq = ABA(q, dq, tau_q) with
tau_q = T^T (tau_phi - tau_d) - T^T F(T dq) (friction from the URDF's
<dynamics> tags, on the absolute rates).  At the load-change time the engine
switches to a copy of the model whose moving links have their mass and
inertia scaled (the same change as kappa1..kappa7 times the factor).  The
reference phi_d, dphi_d, ddphi_d comes from the CasADi IK at every RK4 stage
time (half steps).  The weights W_hat are states of the closed loop.

Sampled-data mode (``control_period``): the law is evaluated at the sampling
instants only; the torque is held (zero-order hold) and the weights are
updated there by a forward-Euler step of eq. (11).

Slow (Python per step) but direct: it is the ground truth the fast engine is
checked against.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from assc_verify._memo import KeptValues
from assc_verify.control.laws import Controller
from assc_verify.control.ops import NUMPY
from assc_verify.control.user import command_problem, users_law
from assc_verify.robot import Robot, require_robot
from assc_verify.simulation.result import DivergenceError, SimulationResult, assemble
from assc_verify.simulation.scenario import Scenario
from assc_verify.trajectory import JointTrajectory, sample_trajectory

Progress = Callable[[str], None]


def loaded_model(model: pin.Model, factor: float) -> pin.Model:
    """A copy of ``model`` whose moving links have mass and rotational inertia times ``factor``."""
    out = pin.Model(model)
    for i in range(1, out.njoints):
        I = out.inertias[i]
        try:
            out.inertias[i] = pin.Inertia(factor * I.mass, I.lever, factor * I.inertia)
        except RuntimeError:  # a link no rigid body can have (used as given): Pinocchio's constructor refuses it,
            # its dynamic parameters (m, m c, I at the joint) times the factor are the same scaling, unchecked
            out.inertias[i] = pin.Inertia.FromDynamicParameters(factor * I.toDynamicParameters())
    return out


def _users_law(controller: Any, ops: Any, g: Any, phi: Any, dphi: Any, ref: Any, W: Any, p: Any, t: float) -> Any:
    """A user's law at one state: whatever it raises (but a real signal) is theirs, said with the time and
    state; a command of text or complex numbers is refused (NumPy would read or cut it)."""
    from assc_verify.dynamics.user import user_failure
    from assc_verify.errors import UserModelError

    try:
        out = controller.law(ops, g, phi, dphi, ref, W, p)
    except BaseException as exc:  # noqa: BLE001 - the user's code, sys.exit and KeyboardInterrupt included
        at = f"at t = {t:.6g} s, phi = {np.round(phi, 4).tolist()}"
        raise user_failure(controller.name, f"the law {at}", exc, "controller") from exc
    why = command_problem(out[0]) if isinstance(out, tuple) and len(out) == 3 else "no LawOutput"
    if why is not None:
        raise UserModelError(
            controller.name, f"the command at t = {t:.6g} s is not {phi.size} real torques: {why}", "controller"
        )
    return out


def _quantize(x: np.ndarray, step: float | None) -> np.ndarray:
    return x if step is None else np.round(x / step) * step


_TRAJECTORIES = KeptValues(4)


def _reference_samples(duration: float, rate: float, elbow: str, robot: Robot) -> JointTrajectory:
    """The reference at every half step, solved once per (duration, rate, elbow, robot) and kept:
    the sampled-data bisection runs the same 1.5 s at 40 kHz some twenty times (0.75 s of IK each)."""
    key = (duration, rate, elbow, id(robot))
    traj = _TRAJECTORIES.get(key)
    if traj is None:
        traj = sample_trajectory(duration=duration, rate=rate, elbow=elbow, robot=robot)
        _TRAJECTORIES.put(key, traj, keep=robot)
    return traj


def _joint_reference(robot: Robot, sc: Scenario, path: Any) -> Any:
    """phi_d, dphi_d, ddphi_d at every half step of the run (attributes ``phi``, ``dphi``, ``ddphi``).

    On a robot with a closed-form IK of its own (the paper's), the Newton IK of the path with exact rates
    (:func:`assc_verify.trajectory.sample_trajectory`, independent of the closed form the compiled engine
    tabulates); on any other robot, the Fourier series of its Newton IK
    (:func:`~assc_verify.kinematics.references.fourier_reference`), evaluated in NumPy.
    """
    if robot.reference is not None:
        if path is None:
            return _reference_samples(sc.duration, 2.0 / sc.step, sc.elbow, robot)
        return sample_trajectory(path, duration=sc.duration, rate=2.0 / sc.step, elbow=sc.elbow, robot=robot)
    from types import SimpleNamespace

    from assc_verify.kinematics.references import default_path, fourier_reference

    ref = fourier_reference(robot, default_path(robot) if path is None else path)
    t = np.arange(2 * (sc.n_logs - 1) * sc.steps_per_log + 1, dtype=float) * (0.5 * sc.step)
    amap = robot.angle_map
    q, dq, ddq = ref.numpy(t)
    return SimpleNamespace(
        phi=amap.phi_from_q(q), dphi=amap.phi_from_q(dq), ddphi=amap.phi_from_q(ddq), n_samples=t.size, source=ref
    )


def run_reference(
    controller: Controller,
    scenario: Scenario | None = None,
    *,
    robot: Robot,
    path: Any = None,
    progress: Progress | None = None,
) -> SimulationResult:
    """Simulate one run with the reference engine.

    Args:
        controller: the law (see :data:`assc_verify.control.CONTROLLERS`).
        scenario: the run (default: the paper's).
        robot: the plant: its URDF model and angle map; any fixed-base serial robot (the model-based laws take its
            dynamics model as their nominal model).
        path: a periodic workspace path (default the robot's own,
            :func:`~assc_verify.kinematics.references.default_path`).
        progress: called now and then with a line of progress.

    Raises:
        DivergenceError: with the time, the state and the logged part of the run.
    """
    from assc_verify.simulation.compiled_engine import initial_angles

    sc = scenario or Scenario()
    robot = require_robot(robot)
    n = robot.n
    # the nominal vector itself (not a copy): a model may keep what it derives from it (eq. (18)'s namespace)
    ops, p_nom = NUMPY.with_model(robot.dynamics), robot.dynamics.nominal
    rb = robot.rigid_body
    T = robot.angle_map.T
    Tinv = robot.angle_map.T_inv
    h = sc.step
    t_start = time.perf_counter()
    traj = _joint_reference(robot, sc, path)
    m0 = rb.model
    m1 = loaded_model(m0, sc.load_factor)
    d0, d1 = m0.createData(), m1.createData()
    damping, coulomb = rb.damping, rb.friction
    dist = sc.disturbance_table(n)
    g = controller.gain_values(controller.gain_vector())
    n_logs, spl = sc.n_logs, sc.steps_per_log
    n_steps = (n_logs - 1) * spl
    hold_steps = None if sc.control_period is None else int(round(sc.control_period / h))
    lim = sc.torque_limit

    # the reference table read-only for the law: a law that writes into ref would change the reference itself
    table = []
    for a in (traj.phi, traj.dphi, traj.ddphi):
        view = a.view()
        view.flags.writeable = False
        table.append(view)
    users = users_law(controller)

    def law(k_half: int, q: np.ndarray, dq: np.ndarray, W: np.ndarray):  # type: ignore[no-untyped-def]
        phi = _quantize(T @ q, sc.quantization)
        ref = (table[0][k_half], table[1][k_half], table[2][k_half])
        if users:
            tau, dW, extra = _users_law(controller, ops, g, phi, T @ dq, ref, W, p_nom, 0.5 * k_half * h)
        else:
            tau, dW, extra = controller.law(ops, g, phi, T @ dq, ref, W, p_nom)
        if lim is not None:
            tau = np.clip(tau, -lim, lim)
        return np.asarray(tau, dtype=float), np.asarray(dW, dtype=float), extra

    def accel(k_half: int, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
        t = 0.5 * k_half * h
        i_log = min(int((t + 1e-12) / sc.log_interval), n_logs - 1)
        dphi = T @ dq
        friction = damping * dphi + coulomb * np.sign(dphi)
        tau_q = T.T @ (tau - dist[i_log] - friction)
        if t >= sc.load_time:
            return pin.aba(m1, d1, q, dq, tau_q)
        return pin.aba(m0, d0, q, dq, tau_q)

    nw = controller.weight_count(n)
    q = Tinv @ initial_angles(robot, sc, traj.phi[0])
    dq = np.zeros(n)
    W = controller.initial_weights(n)
    logs = {k: np.full((n_logs, n), np.nan) for k in ("phi", "dphi", "tau")}
    W_log = np.full((n_logs, nw), np.nan)
    sig: dict[str, np.ndarray] = {}
    held = None

    def record(i: int, q: np.ndarray, dq: np.ndarray, W: np.ndarray, tau: np.ndarray, extra: dict) -> None:
        logs["phi"][i], logs["dphi"][i], logs["tau"][i] = T @ q, T @ dq, tau
        W_log[i] = W
        for key, val in extra.items():
            arr = np.atleast_1d(np.asarray(val, dtype=float))
            if key not in sig:
                sig[key] = np.full((n_logs, arr.size), np.nan)
            sig[key][i] = arr

    def result(upto: int, diverged_at: float | None) -> SimulationResult:
        idx = slice(0, upto)
        k = np.arange(upto) * 2 * spl
        sigs = {key: (v[idx, 0] if v.shape[1] == 1 else v[idx]) for key, v in sig.items()}
        ref = {"phid": traj.phi[k], "dphid": traj.dphi[k], "ddphid": traj.ddphi[k], "tau": logs["tau"][idx]}
        return assemble(
            controller.name,
            "reference",
            sc,
            phi=logs["phi"][idx],
            dphi=logs["dphi"][idx],
            W=W_log[idx],
            tau_d=dist,
            channels={**ref, **sigs},
            diverged_at=diverged_at,
            wall_time_s=time.perf_counter() - t_start,
            info={"steps": n_steps, "reference_samples": traj.n_samples, "robot": robot.name},
            robot=robot,
        )

    report_every = max(1, int(round(5.0 / h)))
    for step in range(n_steps + 1):
        k2 = 2 * step
        if hold_steps is not None and step % hold_steps == 0:
            tau_h, dW_h, extra_h = law(k2, q, dq, W)
            held = tau_h
            W_next = W + sc.control_period * dW_h
        if step % spl == 0:
            i = step // spl
            if hold_steps is None:
                tau_i, _, extra_i = law(k2, q, dq, W)
            else:
                tau_i, extra_i = held, extra_h
            record(i, q, dq, W, tau_i, extra_i)
        if step == n_steps:
            break
        if progress is not None and step % report_every == 0 and step > 0:
            progress(f"  reference engine: t = {step * h:.1f} / {sc.duration:g} s")
        if hold_steps is None:
            # RK4 on (q, dq, W)
            def f(k_half: int, q_: np.ndarray, dq_: np.ndarray, W_: np.ndarray):  # type: ignore[no-untyped-def]
                tau, dW, _ = law(k_half, q_, dq_, W_)
                return dq_, accel(k_half, q_, dq_, tau), dW

            a1 = f(k2, q, dq, W)
            a2 = f(k2 + 1, q + 0.5 * h * a1[0], dq + 0.5 * h * a1[1], W + 0.5 * h * a1[2])
            a3 = f(k2 + 1, q + 0.5 * h * a2[0], dq + 0.5 * h * a2[1], W + 0.5 * h * a2[2])
            a4 = f(k2 + 2, q + h * a3[0], dq + h * a3[1], W + h * a3[2])
            q = q + h / 6 * (a1[0] + 2 * a2[0] + 2 * a3[0] + a4[0])
            dq = dq + h / 6 * (a1[1] + 2 * a2[1] + 2 * a3[1] + a4[1])
            W = W + h / 6 * (a1[2] + 2 * a2[2] + 2 * a3[2] + a4[2])
        else:
            # torque held: RK4 on (q, dq) only; weights jump at the sampling instants
            def fp(k_half: int, q_: np.ndarray, dq_: np.ndarray, tau_: Any = held):  # type: ignore[no-untyped-def]
                return dq_, accel(k_half, q_, dq_, tau_)

            a1 = fp(k2, q, dq)
            a2 = fp(k2 + 1, q + 0.5 * h * a1[0], dq + 0.5 * h * a1[1])
            a3 = fp(k2 + 1, q + 0.5 * h * a2[0], dq + 0.5 * h * a2[1])
            a4 = fp(k2 + 2, q + h * a3[0], dq + h * a3[1])
            q = q + h / 6 * (a1[0] + 2 * a2[0] + 2 * a3[0] + a4[0])
            dq = dq + h / 6 * (a1[1] + 2 * a2[1] + 2 * a3[1] + a4[1])
            if (step + 1) % hold_steps == 0:
                W = W_next
        if (
            not (np.isfinite(q).all() and np.isfinite(dq).all() and np.isfinite(W).all())
            or np.abs(dq).max() > sc.divergence_rate
        ):
            t_bad = (step + 1) * h
            partial = result((step // spl) + 1, t_bad)
            raise DivergenceError(t_bad, np.concatenate([T @ q, T @ dq, W]), partial)
    return result(n_logs, None)
