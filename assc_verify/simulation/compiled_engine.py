"""The compiled engine: the closed loop of any controller on any robot with a CasADi model, compiled to C.

One RK4 step of plant, control law and weight update is a CasADi SX function; a logging interval chains its
steps, ``mapaccum`` repeats the interval over a block of intervals, and
:func:`assc_verify.compiled.compile_function` turns the block into a cached shared library.  Every number is
an input of the compiled code, none is baked in: gains, the nominal parameter vector and the plant's before and
after the load change, its time, the step size, the torque limit, the disturbance sequence and the reference.
Only the structure is compiled: the controller, the dynamics model's structure
(:attr:`~assc_verify.dynamics.DynamicsModel.structure`) and the RK4 steps per logging interval.

What runs:

* **plant**: the robot's dynamics model with the parameter vector theta: M ddphi = tau - tau_d - C dphi - G
  - F, and from the scenario's load time on the loaded theta (``dynamics.loaded``: on the paper's robot the
  kappas, eq. 18, on a URDF every body's mass and inertia, times the scenario's factor);
* **reference**: a :class:`~assc_verify.kinematics.references.ReferenceSource`, tabulated at every RK4 stage
  time ahead of the loop (:class:`~assc_verify.simulation.tables.ReferenceTables`): the robot's closed-form
  IK where it has one for the path (the paper's circle on the paper's robot), else the Fourier series of its
  Newton IK;
* **law**: the controller's :meth:`~assc_verify.control.Controller.law` for n joints, with the robot's own
  dynamics model as the nominal model of the model-based laws; the torque saturated at the scenario's limit;
* **divergence** is a status of the result (``diverged``, ``diverged_at``; the first state past the divergence
  rate in ``info["divergent_state"]``), never an exception.

The independent second engine is the reference engine (:mod:`assc_verify.simulation.reference`: Pinocchio's
ABA, the Newton IK, the NumPy law); the cross-check measures their difference.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from assc_verify.compiled import CompiledFunction, compile_function
from assc_verify.control.closed_loop import acceleration, closed_loop
from assc_verify.control.laws import Controller
from assc_verify.control.ops import CASADI
from assc_verify.errors import OptionError
from assc_verify.integrate import rk4_step
from assc_verify.kinematics.references import ReferenceSource, reference_source
from assc_verify.robot import Robot, require_robot
from assc_verify.simulation.blocks import BLOCK, channels, integrate_blocks
from assc_verify.simulation.result import SimulationResult, assemble
from assc_verify.simulation.scenario import Scenario
from assc_verify.simulation.tables import ReferenceTables, initial_reference

Array = NDArray[np.float64]

OBS = ("tau", "s", "beta", "psi_hat", "z", "dz", "phid", "dphid", "ddphid")
"""The logged signals, in their order in the compiled loop's output (each n rows, ``beta`` one)."""

Q0_OFFSET = 0.05
"""How far from its reference a robot without a task of its own starts, on every joint [rad] (assumed)."""


def obs_layout(n: int) -> list[tuple[str, int]]:
    """(signal, rows) of the logged signals of an n-joint loop, in order."""
    return [(k, 1 if k == "beta" else n) for k in OBS]


def structure_key(controller: Controller, steps_per_log: int) -> tuple[Any, ...]:
    """What compiled code depends on of a controller: the law (class), the fuzzy shapes and the steps per log.

    Every number (gains, weights, parameters, path, seed) is an input of the compiled code and
    deliberately not part of the key.
    """
    return (type(controller), type(controller.gains), repr(controller.fuzzy), steps_per_log)


def held_size(n: int, n_weights: int) -> int:
    """Entries the sampled-data mode adds to the loop's state: the held torque (n), the weights of the next
    sampling instant, the law's logged signals at the last instant (:data:`OBS` but ``tau`` and the reference),
    and the step count."""
    return n + n_weights + sum(size for key, size in obs_layout(n) if key in SIGNALS) + 1


SIGNALS = ("s", "beta", "psi_hat", "z", "dz")
"""The law's own signals among :data:`OBS` (held between sampling instants in the sampled-data mode)."""


def step_functions(
    controller: Controller, model: Any, *, hold: bool = False
) -> tuple[ca.Function, ca.Function, Any, Any]:
    """The symbolic pieces of the loop for one law on one dynamics model: (one RK4 step (X, d, P, R) -> X', the
    observed signals (X, P) -> obs, the parameter vector P, the state X).

    X is (phi, dphi, W, t, the reference at t), P is (h, gains, theta_nominal, theta_before, theta_after,
    t_load, tau_max) and R the reference at t + h/2 and t + h (:func:`~assc_verify.simulation.tables.
    reference_step_function`).  :func:`compiled_engine` folds and compiles them; ``benchmarks/bench_engines.py``
    counts their operations.

    With ``hold`` the law is sampled, as the reference engine's sampled-data mode runs it: P ends with the
    steps per control period H, and X with :func:`held_size` entries (the held torque, the next weights, the
    held signals, the step count k).  At a step with k a multiple of H the law is evaluated at the step's start
    (its torque limited and held, its weights' next value W + H h dW kept); every RK4 stage of the plant sees
    the held torque; the weights jump to the kept value at the end of the period's last step.
    """
    n = model.n
    nw = controller.weight_count(n)
    nth = len(model.nominal)
    n_held = held_size(n, nw) if hold else 0
    X = ca.SX.sym("X", 2 * n + nw + 1 + 3 * n + n_held)
    d, h = ca.SX.sym("d", n), ca.SX.sym("h")
    g = ca.SX.sym("g", len(controller.gain_vector()))
    th_nom, th_b, th_a = ca.SX.sym("th_nom", nth), ca.SX.sym("th_b", nth), ca.SX.sym("th_a", nth)
    t_load, tau_max = ca.SX.sym("t_load"), ca.SX.sym("tau_max")
    R = ca.SX.sym("R", 6 * n)
    gm = controller.gain_values(g)
    ops = CASADI.with_model(model)

    n_x = 2 * n + nw
    x, t = X[:n_x], X[n_x]

    def part(v: Any, k: int) -> Any:
        return v[k * n : (k + 1) * n]

    carried = tuple(part(X[n_x + 1 : n_x + 1 + 3 * n], k) for k in range(3))
    # The reference at the stage times: at t it is carried in the state from the previous step (its t + h);
    # at t + h/2 (RK4's second and third stages) and at t + h it is the table's, computed by the same
    # expressions of t and h outside the loop.
    known = [
        (t, carried),
        (t + 0.5 * h, tuple(part(R, k) for k in range(3))),
        (t + h, tuple(part(R, k) for k in (3, 4, 5))),
    ]

    def reference(t: Any) -> tuple[Any, Any, Any]:
        for tt, val in known:
            if ca.is_equal(tt, t, 4):
                return val
        raise AssertionError(f"no reference for the stage time {t}")  # rk4_step's stages are the three

    def plant_theta(t: Any) -> Any:
        """The plant's parameters at a stage time: before or after the load change."""
        return ca.if_else(t >= t_load, th_a, th_b)

    def loop(x: Any, t: Any) -> Any:
        return closed_loop(
            controller, ops, gm, x[0:n], x[n : 2 * n], reference(t), x[2 * n : n_x], th_nom,
            plant=plant_theta(t), disturbance=d, limit=tau_max,
        )  # fmt: skip

    now = loop(x, t)
    ref = reference(t)
    signals = {key: ca.vec(ca.SX(now.law.signals.get(key, ca.DM.zeros(size)))) for key, size in obs_layout(n)}
    tau, sig = now.command, ca.vertcat(*[signals[key] for key in SIGNALS])
    P = ca.vertcat(h, g, th_nom, th_b, th_a, t_load, tau_max)
    if not hold:

        def rhs(x: Any, t: Any) -> Any:
            return loop(x, t).rate

        x_next = ca.vertcat(rk4_step(rhs, x, h, t=t), t + h, *reference(t + h))
    else:
        H = ca.SX.sym("H")
        P = ca.vertcat(P, H)
        held = X[n_x + 1 + 3 * n :]
        tau_h, W_h, k = held[0:n], held[n : n + nw], held[-1]
        sig_h = held[n + nw : -1]
        sample = ca.fmod(k, H) == 0
        weights = x[2 * n : n_x]
        dW = ca.vec(now.law.weight_rate)[:nw] if nw else ca.SX(0, 1)
        tau = ca.if_else(sample, tau, tau_h)
        W_kept = ca.if_else(sample, weights + H * h * dW, W_h) if nw else W_h
        sig = ca.if_else(sample, sig, sig_h)

        def plant(xp: Any, t: Any) -> Any:
            terms = tuple(ops.model(xp[0:n], xp[n:], plant_theta(t)))
            return ca.vertcat(xp[n:], acceleration(ops, terms, xp[n:], tau, d))  # type: ignore[arg-type]

        W_next = ca.if_else(ca.fmod(k + 1, H) == 0, W_kept, weights) if nw else weights
        x_next = ca.vertcat(
            rk4_step(plant, x[0 : 2 * n], h, t=t), W_next, t + h, *reference(t + h), tau, W_kept, sig, k + 1
        )
    step = ca.Function("rk4_step", [X, d, P, R], [x_next])
    parts = {**signals, "tau": tau, "phid": ref[0], "dphid": ref[1], "ddphid": ref[2]}
    if hold:
        a = 0
        for key, size in obs_layout(n):
            if key in SIGNALS:
                parts[key] = sig[a : a + size]
                a += size
    observe = ca.Function("observe", [X, P], [ca.vertcat(*[ca.vec(ca.SX(parts[k])) for k in OBS])])
    return step, observe, P, X


@dataclass(frozen=True)
class CompiledEngine:
    """The compiled closed loop of one controller structure on one dynamics-model structure.

    Build with :func:`compiled_engine` (cached per process).  The compiled code is shared by every controller
    of the same structure and every model of the same structure: :meth:`run` takes the numbers (gains, initial
    weights, theta) from the controller and the model it is given.
    """

    controller: Controller
    n: int
    steps_per_log: int
    block: CompiledFunction
    key: tuple[Any, ...]
    observe: ca.Function
    """(X, P) -> the logged signals at a state (evaluated by CasADi, for a run's last sample)."""
    hold: bool = False
    """Whether the law is sampled (the scenario's ``control_period``; :func:`step_functions`)."""

    def inputs(
        self, controller: Controller, scenario: Scenario, model: Any, reference: ReferenceSource, phi0: Array
    ) -> tuple[Array, Array]:
        """(X(0), P): the loop's state at t = 0 (phi, dphi, weights, t, the reference at t) and its parameter
        vector (step, gains, nominal theta, the plant's before and after the load change, load time, torque
        limit, and in the sampled-data mode the steps per control period); see :func:`step_functions`."""
        sc = scenario
        th_b = np.asarray(model.nominal, dtype=float)
        P = np.concatenate(
            [
                [sc.step],
                controller.gain_vector(),
                th_b,
                th_b,
                model.loaded(th_b, sc.load_factor),
                [sc.load_time],
                [np.inf if sc.torque_limit is None else sc.torque_limit],
            ]
        )
        n = self.n
        X = np.concatenate([phi0, np.zeros(n), controller.initial_weights(n), [0.0], initial_reference(reference)])
        if self.hold:  # the held part: overwritten at the first step, a sampling instant
            P = np.append(P, round(float(sc.control_period or 0.0) / sc.step))
            X = np.concatenate([X, np.zeros(held_size(n, controller.weight_count(n)))])
        return X, P

    def run(
        self,
        controller: Controller,
        scenario: Scenario,
        robot: Robot,
        reference: ReferenceSource,
        phi0: Array,
        *,
        engine: str = "fast",
    ) -> SimulationResult:
        """Simulate ``scenario`` on ``robot`` (its dynamics model) from rest at ``phi0`` [rad] (the model's
        coordinates) along ``reference``.

        Raises:
            OptionError: a controller or a model of another structure than the engine was compiled for.
        """
        sc, n = scenario, self.n
        model = require_robot(robot).dynamics
        if engine_key(controller, model, sc.steps_per_log, hold=self.hold) != self.key:
            raise OptionError(
                "controller",
                controller.name,
                f"this engine was compiled for {self.controller.name} on a {self.n}-joint {self.key[-2][0]} model "
                f"with {self.steps_per_log} steps per log interval; build one with compiled_engine() for "
                f"{controller.name} on {model.name}",
            )
        if (sc.control_period is not None) != self.hold:
            raise OptionError(
                "control_period",
                sc.control_period,
                "this engine was compiled for " + ("sampled-data" if self.hold else "continuous") + " control; "
                "build one with compiled_engine(..., hold=scenario.control_period is not None)",
            )
        nw = controller.weight_count(n)
        t0 = time.perf_counter()
        dist = sc.disturbance_table(n)
        X, P = self.inputs(controller, sc, model, reference, phi0)
        tables = ReferenceTables(reference, sc.step, sc.steps_per_log, -(-dist.shape[0] // BLOCK))
        try:
            padded = np.vstack([dist, np.zeros((-dist.shape[0] % BLOCK, n))])  # the last block's tail

            def inputs(i: int) -> tuple[Any, ...]:
                return (padded[i : i + BLOCK].T, P, tables.block(i // BLOCK))

            r = integrate_blocks(
                self.block.function,
                X,
                dist.shape[0],
                inputs,
                sum(size for _, size in obs_layout(n)),
                sc.log_interval,
                slice(n, 2 * n),
                sc.divergence_rate,
                observe_last=lambda x: np.asarray(self.observe(x, P)).ravel(),
            )
        finally:
            tables.close()
        cols = channels(r.obs, obs_layout(n))
        info: dict[str, Any] = {
            "robot": robot.name,
            "compiled": self.block.compiled,
            "cached": self.block.cached,
            "library": self.block.library,
            "note": self.block.note,
            "reference_blocks_reused": tables.reused,
        }
        if r.bad_state is not None:  # the first logged state past the divergence rate: phi, dphi, W
            info["divergent_state"] = r.bad_state[: 2 * n + nw]
        task_error = getattr(reference, "task_error", None)
        if task_error is not None:
            info["task_error_m"] = task_error
        return assemble(
            controller.name,
            engine,
            sc,
            phi=r.states[:, 0:n],
            dphi=r.states[:, n : 2 * n],
            W=r.states[:, 2 * n : 2 * n + nw],
            tau_d=dist,
            channels=cols,
            signals=controller.signals,
            diverged_at=r.diverged_at,
            wall_time_s=time.perf_counter() - t0,
            compile_time_s=self.block.compile_time_s,
            info=info,
            robot=robot,
        )


_ENGINES: dict[tuple[Any, ...], CompiledEngine] = {}


def engine_key(controller: Controller, model: Any, steps_per_log: int, *, hold: bool = False) -> tuple[Any, ...]:
    """What a compiled loop is built from: the controller's structure (:func:`structure_key`), the model's, and
    whether the law is sampled."""
    return (*structure_key(controller, steps_per_log), model.structure, hold)


def compiled_engine(controller: Controller, model: Any, steps_per_log: int, *, hold: bool = False) -> CompiledEngine:
    """Build (or reuse) the compiled closed loop of a controller structure on a dynamics model's structure, with
    the law sampled (``hold``, the sampled-data mode) or continuous."""
    key = engine_key(controller, model, steps_per_log, hold=hold)
    if key in _ENGINES:
        return _ENGINES[key]
    n = model.n
    step, observe, P, X = step_functions(controller, model, hold=hold)
    # one logging interval: the signals at its start, then steps_per_log RK4 steps
    Xm, dm, Pm = ca.MX.sym("X", X.shape[0]), ca.MX.sym("d", n), ca.MX.sym("P", P.shape[0])
    Rm = ca.MX.sym("R", 6 * n, steps_per_log)
    # the steps one after the other, each given the same d and P: a fold would copy them steps_per_log times
    # per interval (CasADi's fold takes its inputs column by column)
    Xf = Xm
    for k in range(steps_per_log):
        Xf = step(Xf, dm, Pm, Rm[:, k])
    name = f"{controller.name}_{n}dof_{model.structure[0].replace(' ', '_')}" + ("_held" if hold else "")
    interval = ca.Function(f"{name}_interval_{steps_per_log}", [Xm, dm, Pm, Rm], [Xf, observe(Xm, Pm)])
    acc = interval.mapaccum(BLOCK)
    Dm, RBm = ca.MX.sym("D", n, BLOCK), ca.MX.sym("R", 6 * n, steps_per_log * BLOCK)
    Xs, Os = acc(Xm, Dm, ca.repmat(Pm, 1, BLOCK), RBm)
    block_fn = ca.Function(f"{name}_block_{steps_per_log}", [Xm, Dm, Pm, RBm], [Xs, Os])
    eng = CompiledEngine(controller, n, steps_per_log, compile_function(block_fn), key, observe, hold)
    _ENGINES[key] = eng
    return eng


def initial_angles(robot: Robot, scenario: Scenario, phid0: Array, q0: Any = None) -> Array:
    """phi(0) [rad] of a run: from ``q0`` [rad] if given; the scenario's phi(0) on a robot with a task of its own
    (the paper's start, far from the reference); else the reference's start ``phid0`` [rad] plus
    :data:`Q0_OFFSET` on every joint.  Both engines start their runs here."""
    amap = robot.angle_map
    if q0 is not None:
        return amap.phi_from_q(np.asarray(q0, dtype=float))
    if robot.task is not None:
        phi0 = np.asarray(scenario.phi0, dtype=float)
        if phi0.shape != (robot.n,):
            raise OptionError("phi0", scenario.phi0, f"must be {robot.n} angles for {robot.name}")
        return phi0
    return amap.phi_from_q(amap.q_from_phi(np.asarray(phid0, dtype=float)) + Q0_OFFSET)


def run_compiled(
    controller: Controller,
    scenario: Scenario,
    robot: Robot,
    path: Any = None,
    *,
    reference: str = "auto",
    q0: Any = None,
    engine: str = "fast",
) -> SimulationResult:
    """One closed-loop run of ``controller`` on ``robot`` along ``path`` in the compiled engine.

    Args:
        controller: its gains and initial weights are used.
        scenario: the run (continuous control, or sampled data with its ``control_period``: the law evaluated
            at the sampling instants and its torque held; quantisation runs on the reference engine).
        robot: a :class:`~assc_verify.robot.Robot` with a CasADi dynamics model.
        path: a periodic workspace path (default the robot's own,
            :func:`~assc_verify.kinematics.references.default_path`).
        reference: a kind of :data:`~assc_verify.kinematics.references.REFERENCES`.
        q0: the initial joint angles [rad] (default: :func:`initial_angles`).
        engine: the name the result carries.

    Raises:
        OptionError: options only the reference engine supports.
    """
    sc, robot = scenario, require_robot(robot)
    if sc.quantization is not None:
        raise OptionError("quantization", sc.quantization, "encoder quantisation runs on the reference engine")
    source = reference_source(robot, path, sc.elbow, reference)
    eng = compiled_engine(controller, robot.dynamics, sc.steps_per_log, hold=sc.control_period is not None)
    phi0 = initial_angles(robot, sc, initial_reference(source)[: robot.n], q0)
    return eng.run(controller, sc, robot, source, phi0, engine=engine)
