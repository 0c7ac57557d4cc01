"""The emulated experiment: the digital controller sampling a motor-driven robot, compiled with CasADi.

The paper's rig (Sec. 3.2) is the default: its Scorbot-ER with a geared DC motor on each of the three
joints.  Any robot the compiled engine runs can take the rig's place: one motor of :class:`Hardware` per
joint, the robot's dynamics model as the rigid body and the law's nominal model, and its joint reference
(:func:`~assc_verify.kinematics.references.reference_source`) as the path the controller follows.

Plant (continuous; integrated by RK4 with ``DigitalLoop.substeps`` steps per control period):

* the robot's rigid body in its model's coordinates phi (on the paper's robot eq. (18) in the paper's
  angles, the model the cross-check validated); the motors add to it (they do not replace it);
* per URDF joint q_i (phi = T q, the robot's angle map): a DC motor turning at N dq_i,
  ``L di/dt = V - R i - k_e N dq``; it delivers ``eta N k_t i`` to the joint, and its rotor adds
  ``N^2 J_m`` to the joint's inertia and ``N^2 b_m`` to its damping.  In the model's coordinates:
  ``(M(phi) + N^2 J_m T^-T T^-1) ddphi = T^-T (eta N k_t i - N^2 b_m dq) - C dphi - G - F``;
* per joint the H-bridge's averaged output ``V = duty (V_s - V_drop)`` (20 kHz PWM ripple is far
  above the electrical pole R/L, so the average is what the motor sees);
* the energy flows of each motor (electrical input V i, resistive loss R i^2, mechanical output
  k_t i N dq) integrated with the state, for the energy-balance check.

Controller (once per period T, at t_k = k T), as a microcontroller runs it:

1. encoder counts ``floor(N q / (2 pi / counts))`` (edges at whole counts from the homed zero), so
   the measured joint angle is a multiple of 2 pi / (counts N);
2. velocity from the difference of two successive measurements over T, optionally smoothed by a
   first-order low-pass;
3. the control law (the same :meth:`Controller.law` the simulations use) on the measured phi and
   dphi and the reference at t_k; the weights advance by one explicit Euler step W + T dW;
4. the command tau_phi becomes joint torques T^T tau_phi, a voltage by the torque map, a duty
   clipped to [-1, 1] and rounded to the PWM resolution; it is applied for the next period (or
   one period later with ``delay``).

Everything numeric is an input of the compiled code; only the controller's structure, the robot's model
structure (its dynamics model's, its angle map and its reference's) and the number of RK4 steps per period
are compiled in.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from assc_verify.compiled import CompiledFunction, compile_function
from assc_verify.control.closed_loop import acceleration
from assc_verify.control.laws import Controller
from assc_verify.control.ops import CASADI
from assc_verify.errors import OptionError
from assc_verify.experiment.hardware import DigitalLoop, Effects, Hardware
from assc_verify.integrate import rk4_step
from assc_verify.kinematics.references import ReferenceSource, reference_source
from assc_verify.model.angle_map import AngleMap
from assc_verify.robot import Robot, require_robot
from assc_verify.simulation.blocks import BLOCK, channels, integrate_blocks
from assc_verify.simulation.compiled_engine import initial_angles, structure_key
from assc_verify.simulation.result import SimulationResult, assemble
from assc_verify.simulation.scenario import Scenario
from assc_verify.simulation.tables import initial_reference

Array = NDArray[np.float64]
N_HW = 20
"""Entries of the hardware input (:func:`hardware_vector`)."""
OBS = ("phi_meas", "dphi_meas", "phid", "dphid", "ddphid", "tau", "duty", "duty_raw", "s", "beta", "psi_hat")
"""Signals logged at each control instant (``duty`` is the duty applied over the following period); each has
one row per joint, ``beta`` one."""


def obs_layout(n: int) -> list[tuple[str, int]]:
    """(signal, rows) of the signals an n-joint experiment logs at each control instant, in order."""
    return [(k, 1 if k == "beta" else n) for k in OBS]


def plant_size(n: int) -> int:
    """Entries of the plant's state for n joints: phi, dphi and the currents (n each), then per motor the
    energies in, lost in R and delivered to the shaft."""
    return 6 * n


def control_size(n: int, n_weights: int) -> int:
    """Entries of the controller's state: the weights, q_prev, the filtered velocity, the pending duty and
    ideal torque (n each), and the period count k."""
    return n_weights + 4 * n + 1


def hardware_vector(hw: Hardware, loop: DigitalLoop, effects: Effects) -> Array:
    """The compiled code's hardware input: the numbers with the effects switched off applied."""
    return np.array(
        [
            hw.gear_ratio,
            hw.gear_efficiency if effects.gear_losses else 1.0,
            hw.resistance,
            hw.inductance,
            hw.torque_constant,
            hw.back_emf_constant if effects.back_emf else 0.0,
            hw.rotor_inertia if effects.rotor_inertia else 0.0,
            hw.rotor_friction,
            hw.supply_voltage,
            hw.bridge_drop,
            2.0**hw.pwm_bits if effects.pwm else 0.0,
            hw.joint_resolution if effects.encoder else 0.0,
            loop.filter_alpha,
            1.0 if loop.delay else 0.0,
            1.0 if loop.torque_map == "model" else 0.0,
            1.0 if effects.ideal else 0.0,
            1.0 if effects.inductance else 0.0,
            1.0 if effects.saturation else 0.0,
            0.0,
            0.0,
        ]
    )


def _armature(cur: Any, V: Any, omega_m: Any, a: Any) -> tuple[Any, Any]:
    """(di/dt, the current that makes torque) of an armature at motor speed omega_m under voltage V.

    With the inductance on, the current is a state: L di/dt = V - R i - k_e omega_m.  Off, it
    follows the voltage at once: i = (V - k_e omega_m) / R (and the state stays at zero).
    """
    R, L, ke, ind = a[2], a[3], a[5], a[16]
    i_static = (V - ke * omega_m) / R
    i_used = ca.if_else(ind > 0.5, cur, i_static)
    di = ca.if_else(ind > 0.5, (V - R * cur - ke * omega_m) / L, 0 * cur)
    return di, i_used


def _plant_rhs(x: Any, V: Any, tau_ideal: Any, p: Any, a: Any, model: Any, Tinv: Any) -> Any:
    """d/dt of the plant state under a held voltage (or, ideal, a held joint torque)."""
    n = model.n
    N, eta, R, kt, Jm, bm = a[0], a[1], a[2], a[4], a[6], a[7]
    ideal = a[15]
    phi, dphi, cur = x[0:n], x[n : 2 * n], x[2 * n : 3 * n]
    dq = ca.mtimes(Tinv, dphi)
    omega_m = N * dq
    di, i_used = _armature(cur, V, omega_m, a)
    real = 1.0 - ideal
    tau_q = ideal * tau_ideal + real * (eta * N * kt * i_used - N**2 * bm * dq)
    terms = model.casadi_terms(phi, dphi, p)
    rotors = real * N**2 * Jm * ca.mtimes(Tinv.T, Tinv)  # the motors' rotor inertia, reflected through the gears
    ddphi = acceleration(CASADI, tuple(terms), dphi, ca.mtimes(Tinv.T, tau_q), inertia=rotors)
    e_in = real * V * i_used
    e_r = real * R * i_used**2
    e_mech = real * kt * i_used * omega_m
    return ca.vertcat(dphi, ddphi, real * di, e_in, e_r, e_mech)


def motor_step_response(
    hardware: Hardware, voltage: float, duration: float, *, locked: bool, step: float = 1e-5
) -> tuple[Array, Array, Array]:
    """One motor on its own after a voltage step at t = 0 from rest: (t, current [A], rotor speed [rad/s]).

    The armature is :func:`_armature`, the one the emulated plant uses; the rotor is either locked
    (speed 0) or free (J_m domega/dt = k_t i - b_m omega, no load), integrated by RK4 at ``step``.
    """
    a = hardware_vector(hardware, DigitalLoop(), Effects())
    x, V = ca.SX.sym("x", 2), ca.SX.sym("V")
    di, i_used = _armature(x[0], V, x[1], ca.DM(a))
    dw = (
        0 * x[1]
        if locked
        else (hardware.torque_constant * i_used - hardware.rotor_friction * x[1]) / hardware.rotor_inertia
    )
    f = ca.Function("motor", [x, V], [ca.vertcat(di, dw)])
    h = float(step)
    rk = ca.Function("motor_rk4", [x, V], [rk4_step(f, x, h, V)])
    n = int(round(duration / h))
    traj = np.asarray(rk.mapaccum(n)(ca.DM.zeros(2), ca.DM.ones(1, n) * voltage)).T
    traj = np.vstack([np.zeros((1, 2)), traj])
    return np.arange(n + 1, dtype=float) * h, traj[:, 0], traj[:, 1]


def energy_residual(run: SimulationResult, hardware: Hardware, effects: Effects) -> float:
    """Largest |E_in - E_R - E_mech - (E_L(t) - E_L(0))| over the run and the motors, over the largest E_in [1].

    E_in = integral of V i, E_R of R i^2, E_mech of k_t i N dq (the shaft's power) and E_L = L i^2 / 2
    the energy in the inductance, with the run's hardware numbers.  Zero to integration accuracy for a
    consistent motor model; a motor model whose circuit and torque disagree leaves a residual.
    """
    E, cur = run.signals["energy"], run.signals["current"]
    n = cur.shape[1]
    e_in, e_r, e_mech = E[:, 0:n], E[:, n : 2 * n], E[:, 2 * n : 3 * n]
    L = hardware.inductance if effects.inductance else 0.0
    e_l = 0.5 * L * (cur**2 - cur[0] ** 2)
    res = np.abs(e_in - e_r - e_mech - e_l)
    return float(res.max() / max(np.abs(e_in).max(), 1e-300))


def _quantise(x: Any, step: Any) -> Any:
    """step * floor(x / step), or x itself for step 0."""
    return ca.if_else(step > 0, step * ca.floor(x / ca.fmax(step, 1e-300)), x)


def encoder_counts(phi_meas: Array, resolution: float, angle_map: AngleMap) -> Array:
    """The encoders' readings in counts, per joint, (N, n), from the measured angles phi_meas (N, n) [rad] in the
    model's coordinates, one count on the joint side [rad] (:attr:`Hardware.joint_resolution`) and the robot's
    angle map (the encoders read the URDF joints q = T^-1 phi)."""
    return np.rint(np.asarray(phi_meas, dtype=float) @ angle_map.T_inv.T / resolution)


def measured_angles(q: Array, resolution: float) -> Array:
    """The encoder's reading of joint angles q [rad]: resolution * floor(q / resolution) (q for 0)."""
    q = np.asarray(q, dtype=float)
    return q if resolution == 0 else resolution * np.floor(q / resolution)


def experiment_key(controller: Controller, substeps: int, robot: Robot, source: ReferenceSource) -> tuple[Any, ...]:
    """What a compiled experiment loop is built from: the controller's structure and the RK4 steps per period
    (:func:`~assc_verify.simulation.compiled_engine.structure_key`), the robot's dynamics-model structure, its
    angle map and its reference's structure.  Every number is an input and deliberately not part of it."""
    T = np.asarray(robot.angle_map.T, dtype=float)
    return (*structure_key(controller, substeps), robot.dynamics.structure, T.tobytes(), source.structure)


@dataclass(frozen=True)
class ExperimentEngine:
    """The compiled digital loop for one controller structure, one robot structure and one number of RK4 steps
    per period (:func:`experiment_key`)."""

    controller: Controller
    substeps: int
    n: int
    key: tuple[Any, ...]
    block: CompiledFunction
    period: ca.Function
    n_ctrl: int
    sample: ca.Function
    """(Xp, Xc, P) -> (Xc_next, V, tau_ideal): the controller's part of a period (SX)."""
    plant_step: ca.Function
    """(x, V, tau_ideal, P) -> x after one RK4 step of the plant (SX)."""
    observe: ca.Function
    """(Xp, Xc, P) -> the signals logged at a control instant (SX; for a run's last instant)."""

    @property
    def compile_time_s(self) -> float:
        return self.block.compile_time_s

    @property
    def n_plant(self) -> int:
        return plant_size(self.n)

    def run(
        self,
        controller: Controller,
        scenario: Scenario,
        *,
        hardware: Hardware,
        loop: DigitalLoop,
        effects: Effects,
        W0: Array | None = None,
        robot: Robot,
        path: Any = None,
    ) -> SimulationResult:
        """One emulated run of ``scenario`` (:func:`experiment_scenario`): the state (phi, dphi, weights) and
        the channels once per control period, the hardware's among the signals (``phi_meas``, ``dphi_meas``,
        ``duty``, ``duty_raw``, ``current`` [A], ``energy`` [J], and with the encoder on ``counts``).

        Args:
            controller: a controller of the structure this loop was compiled for (its gains are used).
            hardware, loop, effects: the rig's numbers, the digital loop and the effects switched on.
            W0: initial weights (default the law's own, zero).
            robot: the plant and the laws' nominal model; its dynamics model's
                nominal parameters are both.
            path: a periodic workspace path (default the robot's own task).

        Raises:
            OptionError: a controller, a loop or a robot of another structure than this loop was compiled for.
        """
        robot = require_robot(robot)
        source = reference_source(robot, path, scenario.elbow)
        if loop.substeps != self.substeps or experiment_key(controller, loop.substeps, robot, source) != self.key:
            raise OptionError(
                "controller",
                controller.name,
                f"this loop was compiled for {self.controller.name} with {self.substeps} RK4 steps per period on a "
                f"{self.n}-joint {self.key[4][0]} model; build one with experiment_engine() for {controller.name} "
                f"with {loop.substeps} on {robot.name}",
            )
        n, n_plant = self.n, self.n_plant
        nw = controller.weight_count(n)
        W_init = controller.initial_weights(n) if W0 is None else np.asarray(W0, dtype=float)
        a = hardware_vector(hardware, loop, effects)
        P = loop_parameters(controller, loop, a, robot, source)
        phi_init = initial_angles(robot, scenario, initial_reference(source)[:n])
        q0 = measured_angles(robot.angle_map.T_inv @ phi_init, a[11])
        Xp = np.concatenate([phi_init, np.zeros(n_plant - n)])
        Xc = np.concatenate([W_init, q0, np.zeros(3 * n), [0.0]])
        X = np.concatenate([Xp, Xc])
        layout = obs_layout(n)
        t0 = time.perf_counter()
        r = integrate_blocks(
            self.block.function,
            X,
            scenario.n_logs,
            lambda i: (P,),
            sum(m for _, m in layout),
            loop.period,
            slice(n, 2 * n),
            scenario.divergence_rate,
            finite=slice(0, n_plant),
            observe_last=lambda x: np.asarray(self.observe(x[:n_plant], x[n_plant:], P)).ravel(),
        )
        wall = time.perf_counter() - t0
        cols = channels(r.obs, layout)
        cols["current"], cols["energy"] = r.states[:, 2 * n : 3 * n], r.states[:, 3 * n : n_plant]
        if a[11] > 0:  # the encoder is on
            cols["counts"] = encoder_counts(cols["phi_meas"], a[11], robot.angle_map)
        return assemble(
            controller.name,
            "experiment",
            scenario,
            phi=r.states[:, 0:n],
            dphi=r.states[:, n : 2 * n],
            W=r.states[:, n_plant : n_plant + nw],
            tau_d=np.zeros((r.states.shape[0], n)),
            channels=cols,
            diverged_at=r.diverged_at,
            wall_time_s=wall,
            compile_time_s=self.compile_time_s,
            info={"robot": robot.name, "compiled": self.block.compiled, "library": self.block.library},
            robot=robot,
        )


_ENGINES: dict[tuple[Any, ...], ExperimentEngine] = {}


def _control(
    controller: Controller, model: Any, T: Any, reference: ca.Function, q_meas: Any, q_prev: Any, v_prev: Any,
    t: Any, W: Any, Tp: Any, g: Any, p_nom: Any, r: Any, a: Any,
) -> dict[str, Any]:  # fmt: skip
    """One control step as the microcontroller computes it, from the encoder's joint angles on.

    Velocity from the difference of two readings (low-passed by ``a[12]``), the law in the model's
    coordinates (phi = T q) with ``model`` as its nominal model, the weights advanced by one explicit Euler
    step over the period, the torque mapped to a duty (clipped, rounded to the PWM resolution).  The
    experiment's loop and the generated C of :mod:`assc_verify.embedded` are both built from this function.
    """
    N, eta, R, kt, ke = a[0], a[1], a[2], a[4], a[5]
    Vs, Vd, levels, alpha = a[8], a[9], a[10], a[12]
    model_map, sat = a[14], a[17]
    v_raw = (q_meas - q_prev) / Tp
    v_new = v_prev + alpha * (v_raw - v_prev)
    phi_meas, dphi_meas = ca.mtimes(T, q_meas), ca.mtimes(T, v_new)
    ref = tuple(reference(t, r))
    out = controller.law(CASADI.with_model(model), controller.gain_values(g), phi_meas, dphi_meas, ref, W, p_nom)
    tau, dW, extra = out
    tau_q = ca.mtimes(T.T, tau)
    V_cmd = R * tau_q / (eta * N * kt) + model_map * ke * N * v_new
    duty_raw = V_cmd / (Vs - Vd)
    duty = ca.if_else(sat > 0.5, ca.fmin(ca.fmax(duty_raw, -1.0), 1.0), duty_raw)
    duty = ca.if_else(levels > 0, ca.floor(duty * levels + 0.5) / ca.fmax(levels, 1.0), duty)
    W_next = W + Tp * dW if controller.adaptive else W
    return {
        "phi_meas": phi_meas, "dphi_meas": dphi_meas, "ref": ref, "tau": tau, "extra": extra, "tau_q": tau_q,
        "duty_raw": duty_raw, "duty": duty, "v": v_new, "W_next": W_next,
    }  # fmt: skip


STEP_INPUTS = ("q", "q_prev", "v_prev", "t", "W", "period", "gains", "model", "reference", "drive")
STEP_OUTPUTS = ("duty", "tau", "W_next", "v")


def controller_step_function(controller: Controller, robot: Robot) -> ca.Function:
    """The control step alone as a CasADi function with named inputs and outputs (see :data:`STEP_INPUTS`).

    Inputs: ``q`` the encoder's joint angles [rad] (n), ``q_prev`` the previous reading [rad] (n), ``v_prev``
    the previous (filtered) joint velocity [rad/s] (n), ``t`` the time [s], ``W`` the weights (column-major;
    empty for fixed laws), ``period`` [s], ``gains`` (the controller's gain fields in order), ``model`` (the
    robot's dynamics-model parameters, :attr:`~assc_verify.dynamics.DynamicsModel.parameter_names`),
    ``reference`` (the numbers of the robot's joint reference, :meth:`ReferenceSource.vector`), ``drive`` (the
    :func:`hardware_vector`).  Outputs: ``duty`` (n, in [-1, 1]), ``tau`` the law's torque in the model's
    coordinates [N m], ``W_next`` after one explicit Euler step, ``v`` the velocity estimate [rad/s].
    ``robot`` defaults to the paper's.
    """
    robot = require_robot(robot)
    model, n = robot.dynamics, robot.n
    source = reference_source(robot, None)
    nw = controller.weight_count(n)
    q, qp, vp = ca.SX.sym("q", n), ca.SX.sym("q_prev", n), ca.SX.sym("v_prev", n)
    t, W, Tp = ca.SX.sym("t"), ca.SX.sym("W", nw), ca.SX.sym("period")
    g = ca.SX.sym("gains", len(controller.gain_vector()))
    p = ca.SX.sym("model", len(model.nominal))
    r, a = ca.SX.sym("reference", source.vector().size), ca.SX.sym("drive", N_HW)
    T = ca.DM(robot.angle_map.T)
    c = _control(controller, model, T, source.function(), q, qp, vp, t, W, Tp, g, p, r, a)
    return ca.Function(
        f"{controller.name}_step",
        [q, qp, vp, t, W, Tp, g, p, r, a],
        [c["duty"], c["tau"], c["W_next"], c["v"]],
        list(STEP_INPUTS),
        list(STEP_OUTPUTS),
    )


def experiment_engine(controller: Controller, substeps: int, robot: Robot, path: Any = None) -> ExperimentEngine:
    """Build (or reuse) the compiled loop: one control period is a sample, a law and ``substeps`` RK4 steps, on
    ``robot`` along the reference of ``path`` (default the robot's own task)."""
    robot = require_robot(robot)
    source = reference_source(robot, path)
    key = experiment_key(controller, substeps, robot, source)
    if key in _ENGINES:
        return _ENGINES[key]
    model, n = robot.dynamics, robot.n
    nw = controller.weight_count(n)
    ng, nth, nr = len(controller.gain_vector()), len(model.nominal), source.vector().size
    n_plant, n_ctrl = plant_size(n), control_size(n, nw)
    Xp, Xc = ca.SX.sym("Xp", n_plant), ca.SX.sym("Xc", n_ctrl)
    Tp, h = ca.SX.sym("T"), ca.SX.sym("h")
    g = ca.SX.sym("g", ng)
    p_nom, p_pl = ca.SX.sym("p_nom", nth), ca.SX.sym("p_plant", nth)
    r = ca.SX.sym("r", nr)
    a = ca.SX.sym("a", N_HW)
    Vs, Vd, res = a[8], a[9], a[11]
    delay, ideal = a[13], a[15]
    T, Tinv = ca.DM(robot.angle_map.T), ca.DM(robot.angle_map.T_inv)

    W = Xc[0:nw]
    q_prev, v_f = Xc[nw : nw + n], Xc[nw + n : nw + 2 * n]
    pend_duty, pend_tau, k = Xc[nw + 2 * n : nw + 3 * n], Xc[nw + 3 * n : nw + 4 * n], Xc[nw + 4 * n]
    t_k = k * Tp
    q = ca.mtimes(Tinv, Xp[0:n])
    q_meas = ca.vertcat(*[_quantise(q[i], res) for i in range(n)])
    c = _control(controller, model, T, source.function(), q_meas, q_prev, v_f, t_k, W, Tp, g, p_nom, r, a)
    phi_meas, dphi_meas, ref, tau, extra = c["phi_meas"], c["dphi_meas"], c["ref"], c["tau"], c["extra"]
    tau_q, duty_raw, duty, v_new, W_next = c["tau_q"], c["duty_raw"], c["duty"], c["v"], c["W_next"]
    duty_app = delay * pend_duty + (1.0 - delay) * duty
    tau_app = delay * pend_tau + (1.0 - delay) * tau_q
    Xc_next = ca.vertcat(W_next, q_meas, v_new, duty, tau_q, k + 1)
    P = ca.vertcat(Tp, h, g, p_nom, p_pl, r, a)
    sample = ca.Function("sample", [Xp, Xc, P], [Xc_next, duty_app * (Vs - Vd), tau_app])
    zeros = ca.DM.zeros(n)
    obs = {
        "phi_meas": phi_meas,
        "dphi_meas": dphi_meas,
        "phid": ref[0],
        "dphid": ref[1],
        "ddphid": ref[2],
        "tau": tau,
        "duty": ideal * zeros + (1 - ideal) * duty_app,
        "duty_raw": duty_raw,
        "s": extra.get("s", zeros),
        "beta": extra.get("beta", ca.DM.zeros(1)),
        "psi_hat": extra.get("psi_hat", zeros),
    }
    observe = ca.Function("observe", [Xp, Xc, P], [ca.vertcat(*[ca.vec(ca.SX(obs[k_])) for k_ in OBS])])
    xs, Vsym, ts = ca.SX.sym("x", n_plant), ca.SX.sym("V", n), ca.SX.sym("ti", n)
    p_plant, a_in = P[2 + ng + nth : 2 + ng + 2 * nth], P[-N_HW:]
    x1 = rk4_step(_plant_rhs, xs, P[1], Vsym, ts, p_plant, a_in, model, Tinv)
    step = ca.Function("plant", [xs, Vsym, ts, P], [x1])

    Xpm, Xcm, Pm = ca.MX.sym("Xp", n_plant), ca.MX.sym("Xc", n_ctrl), ca.MX.sym("P", P.shape[0])
    Xc1, Vm, taum = sample(Xpm, Xcm, Pm)
    folded = step.fold(substeps)
    Xp1 = folded(Xpm, ca.repmat(Vm, 1, substeps), ca.repmat(taum, 1, substeps), ca.repmat(Pm, 1, substeps))
    name = f"{controller.name}_experiment_{n}dof_{model.structure[0].replace(' ', '_')}_{substeps}"
    per = ca.Function(name, [ca.vertcat(Xpm, Xcm), Pm], [ca.vertcat(Xp1, Xc1), observe(Xpm, Xcm, Pm)])
    X = ca.MX.sym("X", n_plant + n_ctrl)
    acc = per.mapaccum(BLOCK)
    Xs, Os = acc(X, ca.repmat(Pm, 1, BLOCK))
    block_fn = ca.Function(f"{name}_block", [X, Pm], [Xs, Os])
    eng = ExperimentEngine(controller, substeps, n, key, compile_function(block_fn), per, n_ctrl, sample, step, observe)
    _ENGINES[key] = eng
    return eng


def loop_parameters(
    controller: Controller, loop: DigitalLoop, drive: Array, robot: Robot, source: ReferenceSource
) -> Array:
    """The compiled loop's parameter input: period, plant step, gains, nominal and plant model (the robot's
    dynamics-model parameters, both), the reference's numbers and the drive."""
    theta = np.asarray(robot.dynamics.nominal, dtype=float)
    return np.concatenate([[loop.period, loop.step], controller.gain_vector(), theta, theta, source.vector(), drive])


def experiment_scenario(
    duration: float,
    loop: DigitalLoop,
    *,
    phi0: tuple[float, ...] = (0.01, 0.01, 0.01),
    convergence_time: float = 10.0,
    seed: int = 0,
    divergence_rate: float = 1e3,
) -> Scenario:
    """The scenario an emulated experiment runs: logged once per control period, the plant's RK4 step, no
    disturbance and no load change (the rig's plant is the nominal model), a whole number of periods.

    ``phi0`` is where a robot with a task of its own starts (the paper's start on the paper's robot); another
    robot starts near its reference (:func:`~assc_verify.simulation.compiled_engine.initial_angles`).

    Raises:
        OptionError: ``duration`` shorter than one control period.
    """
    periods = int(math.floor(duration / loop.period + 1e-9))
    if periods < 1:
        raise OptionError("duration", duration, f"is shorter than one control period ({loop.period:g} s)")
    return Scenario(
        duration=periods * loop.period,
        step=loop.step,
        log_interval=loop.period,
        disturbance="none",
        load_factor=1.0,
        convergence_time=convergence_time,
        seed=seed,
        control_period=loop.period,
        divergence_rate=divergence_rate,
        phi0=phi0,
    )
