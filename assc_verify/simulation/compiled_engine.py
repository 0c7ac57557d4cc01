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
from assc_verify.control.closed_loop import closed_loop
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


def step_functions(controller: Controller, model: Any) -> tuple[ca.Function, ca.Function, Any, Any]:
    """The symbolic pieces of the loop for one law on one dynamics model: (one RK4 step (X, d, P, R) -> X', the
    observed signals (X, P) -> obs, the parameter vector P, the state X).

    X is (phi, dphi, W, t, the reference at t), P is (h, gains, theta_nominal, theta_before, theta_after,
    t_load, tau_max) and R the reference at t + h/2 and t + h (:func:`~assc_verify.simulation.tables.
    reference_step_function`).  :func:`compiled_engine` folds and compiles them; ``benchmarks/bench_engines.py``
    counts their operations.
    """
    n = model.n
    nw = controller.weight_count(n)
    nth = len(model.nominal)
    X = ca.SX.sym("X", 2 * n + nw + 1 + 3 * n)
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

    carried = tuple(part(X[n_x + 1 :], k) for k in range(3))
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

    def loop(x: Any, t: Any) -> Any:
        plant = ca.if_else(t >= t_load, th_a, th_b)
        return closed_loop(
            controller, ops, gm, x[0:n], x[n : 2 * n], reference(t), x[2 * n : n_x], th_nom,
            plant=plant, disturbance=d, limit=tau_max,
        )  # fmt: skip

    def rhs(x: Any, t: Any) -> Any:
        return loop(x, t).rate

    x_next = rk4_step(rhs, x, h, t=t)
    P = ca.vertcat(h, g, th_nom, th_b, th_a, t_load, tau_max)
    step = ca.Function("rk4_step", [X, d, P, R], [ca.vertcat(x_next, t + h, *reference(t + h))])
    now = loop(x, t)
    tau, extra, ref = now.command, now.law.signals, reference(t)
    parts = {"tau": tau, "phid": ref[0], "dphid": ref[1], "ddphid": ref[2]}
    for key, size in obs_layout(n):
        if key not in parts:
            parts[key] = extra.get(key, ca.DM.zeros(size))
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

    def inputs(
        self, controller: Controller, scenario: Scenario, model: Any, reference: ReferenceSource, phi0: Array
    ) -> tuple[Array, Array]:
        """(X(0), P): the loop's state at t = 0 (phi, dphi, weights, t, the reference at t) and its parameter
        vector (step, gains, nominal theta, the plant's before and after the load change, load time, torque
        limit); see :func:`step_functions`."""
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
        if engine_key(controller, model, sc.steps_per_log) != self.key:
            raise OptionError(
                "controller",
                controller.name,
                f"this engine was compiled for {self.controller.name} on a {self.n}-joint {self.key[-1][0]} model "
                f"with {self.steps_per_log} steps per log interval; build one with compiled_engine() for "
                f"{controller.name} on {model.name}",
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


def engine_key(controller: Controller, model: Any, steps_per_log: int) -> tuple[Any, ...]:
    """What a compiled loop is built from: the controller's structure (:func:`structure_key`) and the model's."""
    return (*structure_key(controller, steps_per_log), model.structure)


def compiled_engine(controller: Controller, model: Any, steps_per_log: int) -> CompiledEngine:
    """Build (or reuse) the compiled closed loop of a controller structure on a dynamics model's structure."""
    key = engine_key(controller, model, steps_per_log)
    if key in _ENGINES:
        return _ENGINES[key]
    n = model.n
    step, observe, P, X = step_functions(controller, model)
    # one logging interval: the signals at its start, then steps_per_log RK4 steps
    Xm, dm, Pm = ca.MX.sym("X", X.shape[0]), ca.MX.sym("d", n), ca.MX.sym("P", P.shape[0])
    Rm = ca.MX.sym("R", 6 * n, steps_per_log)
    # the steps one after the other, each given the same d and P: a fold would copy them steps_per_log times
    # per interval (CasADi's fold takes its inputs column by column)
    Xf = Xm
    for k in range(steps_per_log):
        Xf = step(Xf, dm, Pm, Rm[:, k])
    name = f"{controller.name}_{n}dof_{model.structure[0].replace(' ', '_')}"
    interval = ca.Function(f"{name}_interval_{steps_per_log}", [Xm, dm, Pm, Rm], [Xf, observe(Xm, Pm)])
    acc = interval.mapaccum(BLOCK)
    Dm, RBm = ca.MX.sym("D", n, BLOCK), ca.MX.sym("R", 6 * n, steps_per_log * BLOCK)
    Xs, Os = acc(Xm, Dm, ca.repmat(Pm, 1, BLOCK), RBm)
    block_fn = ca.Function(f"{name}_block_{steps_per_log}", [Xm, Dm, Pm, RBm], [Xs, Os])
    eng = CompiledEngine(controller, n, steps_per_log, compile_function(block_fn), key, observe)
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
        scenario: the run (continuous control: sampled data and quantisation run on the reference engine).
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
    if sc.control_period is not None:
        raise OptionError("control_period", sc.control_period, "sampled-data control runs on the reference engine")
    if sc.quantization is not None:
        raise OptionError("quantization", sc.quantization, "encoder quantisation runs on the reference engine")
    source = reference_source(robot, path, sc.elbow, reference)
    eng = compiled_engine(controller, robot.dynamics, sc.steps_per_log)
    phi0 = initial_angles(robot, sc, initial_reference(source)[: robot.n], q0)
    return eng.run(controller, sc, robot, source, phi0, engine=engine)
