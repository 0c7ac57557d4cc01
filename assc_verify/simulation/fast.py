"""The fast engine: the whole closed loop compiled to C with CasADi.

One RK4 step of plant, reference, control law and weight update is a CasADi
SX function; ``fold`` repeats it over a logging interval, ``mapaccum`` over a
block of intervals, and :func:`assc_verify.compiled.compile_function` turns
the block into a cached shared library.  Every number is an input of the
compiled code, none is baked in: gains, the nominal and the plant's kappas
before and after the load change, its time, the step size, the path's
parameters, the elbow branch, the torque limit and the disturbance sequence.
Only the structure is compiled: the controller, the number of RK4 steps per
logging interval and the block length.

Differences from the reference engine, which the cross-check measures:

* plant: eq. (18) in the paper's angles (shown equal to the URDF's rigid-body
  dynamics to ~1e-16 by ``assc-verify crosscheck``) instead of Pinocchio's ABA;
* reference: the closed-form IK of the circle, differentiated in time by
  CasADi, instead of the Newton IK;
* the fuzzy gain as the same lookup table; RK4 in generated C.

Supported paths: circles (:class:`assc_verify.trajectory.CirclePath`, the
paper's included).  Sampled-data control and encoder quantisation run on
the reference engine.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from assc_verify.compiled import CompiledFunction, compile_function
from assc_verify.control.laws import Controller
from assc_verify.control.ops import CASADI
from assc_verify.errors import OptionError
from assc_verify.integrate import rk4_step
from assc_verify.model.angle_map import SCORBOT_ANGLE_MAP
from assc_verify.params import PaperParameters
from assc_verify.simulation.blocks import BLOCK, integrate_blocks
from assc_verify.simulation.result import DivergenceError, SimulationResult
from assc_verify.simulation.scenario import Scenario, loaded
from assc_verify.trajectory import CirclePath, paper_circle

OBS = ("tau", "s", "beta", "psi_hat", "z", "dz", "phid", "dphid", "ddphid")
_OBS_SIZE = {"beta": 1}
_NP = len(PaperParameters.field_names())
_IDX = {n: i for i, n in enumerate(PaperParameters.field_names())}


def _circle_vector(path: CirclePath) -> np.ndarray:
    return np.concatenate([path.centre, [path.radius, 2 * np.pi / path.period], path.u, path.w, [path.phase]])


def _reference(t: Any, r: Any, p: Any, elbow_sign: Any) -> tuple[Any, Any, Any]:
    """phi_d, dphi_d, ddphi_d of a circle by the closed-form IK, differentiated in t by CasADi."""
    c, R, om, u, w, ph = r[0:3], r[3], r[4], r[5:8], r[8:11], r[11]
    th = om * t + ph
    pos = c + R * (ca.cos(th) * u + ca.sin(th) * w)
    a1, ae, a2, a3 = p[_IDX["a1"]], p[_IDX["ae"]], p[_IDX["a2"]], p[_IDX["a3"]]
    rr = ca.sqrt(pos[0] ** 2 + pos[1] ** 2) - ae
    hh = pos[2] - a1
    c3 = (rr**2 + hh**2 - a2**2 - a3**2) / (2 * a2 * a3)
    q3 = elbow_sign * ca.acos(c3)
    q2 = ca.atan2(hh, rr) - ca.atan2(a3 * ca.sin(q3), a2 + a3 * ca.cos(q3))
    q1 = ca.atan2(pos[1], pos[0])
    phi = ca.mtimes(ca.DM(SCORBOT_ANGLE_MAP.T), ca.vertcat(q1, q2, q3))
    dphi = ca.jacobian(phi, t)
    ddphi = ca.jacobian(dphi, t)
    return phi, dphi, ddphi


def circle_reference_function() -> ca.Function:
    """(t, r, p, elbow_sign) -> (phi_d, dphi_d, ddphi_d): closed-form IK of a circle, exact time derivatives.

    ``r`` is the 12-vector (centre, radius, omega, u, w, phase) of :func:`circle_vector`.
    """
    ts, r = ca.SX.sym("t"), ca.SX.sym("r", 12)
    p, e = ca.SX.sym("p", _NP), ca.SX.sym("elbow")
    return ca.Function("reference", [ts, r, p, e], list(_reference(ts, r, p, e)))


circle_vector = _circle_vector


@functools.lru_cache(maxsize=1)
def _initial_reference() -> ca.Function:
    """The reference at t = 0, compiled like the loop that carries it on (the loop computes it at every
    later step itself)."""
    return compile_function(circle_reference_function()).function


def initial_inputs(
    controller: Controller, scenario: Scenario, params: PaperParameters | None = None, path: CirclePath | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(X(0), P): the compiled loop's state at t = 0 (phi, dphi, weights, t, the reference at t) and its
    parameter vector (step, gains, nominal, plant before and after the load change, load time, circle,
    elbow, torque limit)."""
    sc = scenario
    p_nom = PaperParameters() if params is None else params
    circ = paper_circle() if path is None else path
    elbow = -1.0 if sc.elbow == "up" else 1.0
    pvals = np.concatenate(
        [
            [sc.step],
            controller.gain_vector(),
            p_nom.as_vector(),
            p_nom.as_vector(),
            loaded(p_nom, sc.load_factor).as_vector(),
            [sc.load_time],
            _circle_vector(circ),
            [elbow],
            [np.inf if sc.torque_limit is None else sc.torque_limit],
        ]
    )
    ref0 = _initial_reference()(0.0, _circle_vector(circ), p_nom.as_vector(), elbow)  # carried from here on
    X = np.concatenate([sc.phi0, np.zeros(3), controller.initial_weights(), [0.0], *(v.full().ravel() for v in ref0)])
    return X, pvals


@dataclass(frozen=True)
class FastEngine:
    """A compiled closed loop for one controller structure and one number of steps per log interval.

    Build with :func:`fast_engine` (cached per process); :meth:`run` simulates a scenario.  The
    compiled code is shared by every controller of the same structure (class and fuzzy shapes):
    ``controller`` here is only the one it was built from, and :meth:`run` takes the numbers
    (gains, initial weights) from the controller it is given.
    """

    controller: Controller
    steps_per_log: int
    block: CompiledFunction
    single: CompiledFunction
    n_gains: int

    def run(
        self,
        scenario: Scenario,
        *,
        controller: Controller | None = None,
        params: PaperParameters | None = None,
        path: CirclePath | None = None,
    ) -> SimulationResult:
        """Simulate; see :func:`run_fast`.

        Args:
            scenario: the run.
            controller: whose gains and initial weights to use (default the one the engine was built
                from); it must have the engine's structure (see :func:`structure_key`).
            params: nominal eq. (18) parameters (default the paper's).
            path: the reference circle (default eq. (19)).
        """
        sc = scenario
        ctrl = self.controller if controller is None else controller
        if structure_key(ctrl, sc.steps_per_log) != structure_key(self.controller, self.steps_per_log):
            raise OptionError(
                "controller",
                ctrl.name,
                f"this engine was compiled for {self.controller.name} with {self.steps_per_log} steps per log "
                "interval and its fuzzy shapes; build one with fast_engine() for this controller",
            )
        t0 = time.perf_counter()
        dist = sc.disturbance_table()
        X, pvals = initial_inputs(ctrl, sc, params, path)
        obs_rows = sum(_OBS_SIZE.get(k, 3) for k in OBS)
        r = integrate_blocks(
            self.block.function,
            self.single.function,
            X,
            dist,
            pvals,
            obs_rows,
            sc.log_interval,
            slice(3, 6),
            sc.divergence_rate,
        )
        res = self._result(sc, r.states, r.obs, r.dist, time.perf_counter() - t0, r.diverged_at)
        if r.diverged_at is not None:
            raise DivergenceError(r.diverged_at, r.bad_state[: 6 + self.controller.n_weights], res)  # no t, reference
        return res

    def _result(
        self, sc: Scenario, states: np.ndarray, obs: np.ndarray, dist: np.ndarray, wall: float, div: float | None
    ) -> SimulationResult:
        nw = self.controller.n_weights
        cols, a = {}, 0
        for key in OBS:
            n = _OBS_SIZE.get(key, 3)
            cols[key] = obs[:, a : a + n] if n > 1 else obs[:, a]
            a += n
        signals = {k: cols[k] for k in ("s", "beta", "psi_hat", "z", "dz")} if nw else {}
        if self.controller.name == "smc":
            signals = {"s": cols["s"]}
        n = states.shape[0]
        return SimulationResult(
            controller=self.controller.name,
            engine="fast",
            scenario=sc,
            t=np.arange(n) * sc.log_interval,
            phi=states[:, 0:3],
            dphi=states[:, 3:6],
            phid=cols["phid"],
            dphid=cols["dphid"],
            ddphid=cols["ddphid"],
            tau=cols["tau"],
            tau_d=dist,
            W=states[:, 6 : 6 + nw],
            signals=signals,
            diverged=div is not None,
            diverged_at=div,
            wall_time_s=wall,
            compile_time_s=self.block.compile_time_s + self.single.compile_time_s,
            info={"compiled": self.block.compiled, "cached": self.block.cached, "library": self.block.library},
        )


_ENGINES: dict[tuple[Any, ...], FastEngine] = {}


def structure_key(controller: Controller, steps_per_log: int) -> tuple[Any, ...]:
    """What the compiled code depends on: the law (class), the fuzzy shapes and the steps per log interval.

    Every number (gains, weights, parameters, path, seed) is an input of the compiled code and
    deliberately not part of the key.
    """
    return (type(controller), type(controller.gains), repr(controller.fuzzy), steps_per_log)


def step_functions(controller: Controller) -> tuple[ca.Function, ca.Function, Any, Any]:
    """The symbolic pieces of the fast engine for one law: (one RK4 step (X, d, P) -> X', the observed
    signals (X, P) -> obs, the parameter vector P, the state X); :func:`fast_engine` folds and compiles
    them, ``benchmarks/bench_engines.py`` counts their operations."""
    nw = controller.n_weights
    ng = len(controller.gain_vector())
    X = ca.SX.sym("X", 6 + nw + 1 + 9)  # phi, dphi, W, t, and the reference at t (phid, dphid, ddphid)
    d = ca.SX.sym("d", 3)
    h = ca.SX.sym("h")
    g = ca.SX.sym("g", ng)
    p_nom, p_b, p_a = ca.SX.sym("p_nom", _NP), ca.SX.sym("p_b", _NP), ca.SX.sym("p_a", _NP)
    t_load = ca.SX.sym("t_load")
    r = ca.SX.sym("r", 12)
    elbow = ca.SX.sym("elbow")
    tau_max = ca.SX.sym("tau_max")
    gm = controller.gain_map(g)

    ref_fun = circle_reference_function()  # the same function X(0)'s reference comes from

    n_x = 6 + nw
    x, t = X[:n_x], X[n_x]
    carried = (X[n_x + 1 : n_x + 4], X[n_x + 4 : n_x + 7], X[n_x + 7 : n_x + 10])
    seen: list[tuple[Any, tuple[Any, Any, Any]]] = [(t, carried)]

    def reference(t: Any) -> tuple[Any, Any, Any]:
        # The reference at a time the step already has: at t it is carried in the state from the previous
        # step (which computed it at its t + h, the same operations on the same numbers); RK4's second and
        # third stages are both at t + h/2, and one evaluation serves both.
        for tt, val in seen:
            if ca.is_equal(tt, t, 4):
                return val
        val = tuple(ref_fun(t, r, p_nom, elbow))
        seen.append((t, val))
        return val

    def control(x: Any, t: Any) -> tuple[Any, Any, dict[str, Any], tuple[Any, Any, Any]]:
        ref = reference(t)
        tau, dW, extra = controller.law(CASADI, gm, x[0:3], x[3:6], ref, x[6 : 6 + nw], p_nom)
        tau = ca.fmin(ca.fmax(tau, -tau_max), tau_max)
        return tau, dW, extra, ref

    def rhs(x: Any, t: Any) -> Any:
        tau, dW, _, _ = control(x, t)
        p = ca.if_else(t >= t_load, p_a, p_b)
        M, C, G, F = CASADI.model(x[0:3], x[3:6], p)
        ddphi = ca.solve(M, tau - d - ca.mtimes(C, x[3:6]) - G - F)
        return ca.vertcat(x[3:6], ddphi, dW) if nw else ca.vertcat(x[3:6], ddphi)

    x_next = rk4_step(rhs, x, h, t=t)
    P = ca.vertcat(h, g, p_nom, p_b, p_a, t_load, r, elbow, tau_max)
    step = ca.Function("rk4_step", [X, d, P], [ca.vertcat(x_next, t + h, *reference(t + h))])
    tau, _, extra, ref = control(x, t)
    parts = {
        "tau": tau,
        **{k: extra.get(k, ca.DM.zeros(_OBS_SIZE.get(k, 3))) for k in ("s", "beta", "psi_hat", "z", "dz")},
    }
    parts.update(phid=ref[0], dphid=ref[1], ddphid=ref[2])
    observe = ca.Function("observe", [X, P], [ca.vertcat(*[ca.vec(ca.SX(parts[k])) for k in OBS])])
    return step, observe, P, X


def fast_engine(controller: Controller, steps_per_log: int) -> FastEngine:
    """Build (or reuse) the compiled closed loop for a controller's structure and a number of RK4 steps per log.

    The engine is shared by controllers of the same structure; pass the controller to
    :meth:`FastEngine.run` so that its own gains are used.
    """
    key = structure_key(controller, steps_per_log)
    if key in _ENGINES:
        return _ENGINES[key]
    step, observe, P, X = step_functions(controller)
    ng = len(controller.gain_vector())
    # one logging interval: the signals at its start, then steps_per_log RK4 steps
    Xm, dm, Pm = ca.MX.sym("X", X.shape[0]), ca.MX.sym("d", 3), ca.MX.sym("P", P.shape[0])
    folded = step.fold(steps_per_log)
    Xf = folded(Xm, ca.repmat(dm, 1, steps_per_log), ca.repmat(Pm, 1, steps_per_log))
    interval = ca.Function(f"{controller.name}_interval_{steps_per_log}", [Xm, dm, Pm], [Xf, observe(Xm, Pm)])
    acc = interval.mapaccum(BLOCK)
    Dm = ca.MX.sym("D", 3, BLOCK)
    Xs, Os = acc(Xm, Dm, ca.repmat(Pm, 1, BLOCK))
    block_fn = ca.Function(f"{controller.name}_block_{steps_per_log}", [Xm, Dm, Pm], [Xs, Os])
    eng = FastEngine(controller, steps_per_log, compile_function(block_fn), compile_function(interval), ng)
    _ENGINES[key] = eng
    return eng


def run_fast(
    controller: Controller,
    scenario: Scenario | None = None,
    *,
    params: PaperParameters | None = None,
    path: CirclePath | None = None,
) -> SimulationResult:
    """Simulate one run with the fast engine (compiling on first use; cached on disk).

    Raises:
        OptionError: options only the reference engine supports.
        DivergenceError: with the time (to the logging interval), the state and the logged part.
    """
    sc = scenario or Scenario()
    if sc.control_period is not None:
        raise OptionError("control_period", sc.control_period, "sampled-data control runs on the reference engine")
    if sc.quantization is not None:
        raise OptionError("quantization", sc.quantization, "encoder quantisation runs on the reference engine")
    eng = fast_engine(controller, sc.steps_per_log)
    return eng.run(sc, controller=controller, params=params, path=path)
