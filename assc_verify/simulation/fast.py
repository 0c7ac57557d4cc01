"""The fast engine: the whole closed loop compiled to C with CasADi.

One RK4 step of plant, control law and weight update is a CasADi SX
function; a logging interval chains its steps, ``mapaccum`` repeats the
interval over a block of intervals, and
:func:`assc_verify.compiled.compile_function` turns the block into a cached
shared library.  Every number is an input of the
compiled code, none is baked in: gains, the nominal and the plant's kappas
before and after the load change, its time, the step size, the path's
parameters, the elbow branch, the torque limit and the disturbance sequence.
Only the structure is compiled: the controller, the number of RK4 steps per
logging interval and the block length.

Differences from the reference engine, which the cross-check measures:

* plant: eq. (18) in the paper's angles (shown equal to the URDF's rigid-body
  dynamics to ~1e-16 by ``assc-verify crosscheck``) instead of Pinocchio's ABA,
  its cosines and sines of 2 phi2, 2 phi3 and phi3 - phi2 from those of phi2
  and phi3 (:func:`assc_verify.model.closed_form.identity_angles`, equal to
  the printed ones to rounding);
* reference: the closed-form IK of the circle, differentiated in time by
  CasADi, instead of the Newton IK.  It does not depend on the state, so it
  is not computed inside the loop: :class:`ReferenceTables` computes it at
  every RK4 stage time of the run, by the loop's own time recursion, on a
  second thread one block ahead of the loop, and keeps the tables of recent
  scenarios for the runs that share them (other seeds, laws, loads);
* the fuzzy gain as the same lookup table; RK4 in generated C.

Supported paths: circles (:class:`assc_verify.trajectory.CirclePath`, the
paper's included).  Sampled-data control and encoder quantisation run on
the reference engine.
"""

from __future__ import annotations

import functools
import threading
import time
from collections import OrderedDict
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from assc_verify.compiled import CompiledFunction, SampleMap, compile_function
from assc_verify.control.laws import Controller
from assc_verify.control.ops import CASADI_FAST
from assc_verify.errors import OptionError
from assc_verify.integrate import rk4_step
from assc_verify.kinematics.ik import CASADI_IK, closed_form_angles, elbow_sign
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


def _reference(t: Any, r: Any, p: Any, branch: Any) -> tuple[Any, Any, Any]:
    """phi_d, dphi_d, ddphi_d of a circle by the closed-form IK, differentiated in t by CasADi."""
    c, R, om, u, w, ph = r[0:3], r[3], r[4], r[5:8], r[8:11], r[11]
    th = om * t + ph
    pos = c + R * (ca.cos(th) * u + ca.sin(th) * w)
    a1, ae, a2, a3 = p[_IDX["a1"]], p[_IDX["ae"]], p[_IDX["a2"]], p[_IDX["a3"]]
    q1, q2, q3 = closed_form_angles(pos[0], pos[1], pos[2], ae, a1, a2, a3, branch, CASADI_IK)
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


def reference_step_function() -> ca.Function:
    """(t, h, r, p, elbow) -> (t + h, [phi_d; dphi_d; ddphi_d at t + h/2; the same at t + h]) (18,).

    The reference one RK4 step of the loop needs besides the one at t (which the loop carries from the
    step before): its stages are at t, t + h/2 (twice) and t + h, and these are the loop's own
    expressions for those times, so a table built by repeating this step holds the reference at exactly
    the times the loop reaches.
    """
    t, h, r = ca.SX.sym("t"), ca.SX.sym("h"), ca.SX.sym("r", 12)
    p, e = ca.SX.sym("p", _NP), ca.SX.sym("elbow")
    ref = circle_reference_function()
    mid, end = ref(t + 0.5 * h, r, p, e), ref(t + h, r, p, e)
    return ca.Function("reference_step", [t, h, r, p, e], [t + h, ca.vertcat(*mid, *end)])


@functools.lru_cache(maxsize=8)
def _table_function(steps: int) -> CompiledFunction:
    """(t0, h, r, p, elbow) -> (t after the steps, the (18, steps) table): ``steps`` reference steps."""
    one = reference_step_function()
    acc = one.mapaccum(steps)
    t0, h, r = ca.MX.sym("t0"), ca.MX.sym("h"), ca.MX.sym("r", 12)
    p, e = ca.MX.sym("p", _NP), ca.MX.sym("elbow")
    ts, table = acc(t0, ca.repmat(h, 1, steps), ca.repmat(r, 1, steps), ca.repmat(p, 1, steps), ca.repmat(e, 1, steps))
    return compile_function(ca.Function(f"reference_table_{steps}", [t0, h, r, p, e], [ts[-1], table]))


class ReferenceTables:
    """The reference at every RK4 stage time of a run, block by block (the compiled loop's input).

    Block b holds, for each of its ``steps_per_log * BLOCK`` steps, the reference at t + h/2 and at
    t + h (:func:`reference_step_function`), column by column, from the time the block before ended at
    (block 0 from t = 0, where the run starts).  Asking for block b hands back block b and starts block
    b + 1 on a second thread, so that it is ready when the loop gets there: the reference is about a
    third of a step's work, and the loop's critical path is left with the rest.

    Tables are kept for the runs after this one (:data:`TABLE_BUDGET_BYTES` in all, the least recently
    used scenario dropped first): the reference depends only on the step, the path, the nominal
    geometry and the elbow branch, so runs of other seeds, laws or loads use the same blocks.

    Args:
        h: the RK4 step [s].
        steps_per_log: RK4 steps per logging interval.
        path: the circle's 12-vector (:func:`circle_vector`).
        p_nom: the nominal parameters' vector (the geometry a1, ae, a2, a3 is what the IK uses).
        elbow: -1 (up) or 1 (down).
        n_blocks: blocks the run needs (the last may be partly used).
    """

    def __init__(
        self, h: float, steps_per_log: int, path: np.ndarray, p_nom: np.ndarray, elbow: float, n_blocks: int
    ) -> None:
        self._args = (float(h), np.asarray(path, dtype=float), np.asarray(p_nom, dtype=float), float(elbow))
        self._steps = steps_per_log * BLOCK
        self._map = SampleMap(_table_function(self._steps).function, 1)
        self.n_blocks = n_blocks
        key = (self._args[0], steps_per_log, self._args[1].tobytes(), self._args[2].tobytes(), self._args[3])
        with _TABLES_LOCK:
            self._blocks = _TABLES.pop(key, [])  # [(table (18, steps), t at its end)], the blocks computed so far
            _TABLES[key] = self._blocks  # most recently used last
        self.reused = len(self._blocks)
        self._pending: tuple[int, Future[tuple[np.ndarray, float]]] | None = None  # (block index, its future)
        self._pool: ThreadPoolExecutor | None = None

    def _compute(self, t0: float) -> tuple[np.ndarray, float]:
        h, path, p, elbow = self._args
        t_end, table = self._map(t0, h, path, p, elbow)
        return table[0], float(t_end[0])

    def _add(self, index: int, block: tuple[np.ndarray, float]) -> None:
        with _TABLES_LOCK:  # a run on another thread may have added the same block meanwhile
            if len(self._blocks) == index:
                self._blocks.append(block)

    def block(self, b: int) -> np.ndarray:
        """The (18, steps_per_log * BLOCK) table of block b (blocks are asked for in order)."""
        while len(self._blocks) <= b:
            nxt = len(self._blocks)
            if self._pending is not None:
                (index, done), self._pending = self._pending, None
                self._add(index, done.result())
            else:
                self._add(nxt, self._compute(0.0 if nxt == 0 else self._blocks[-1][1]))
        if b + 1 < self.n_blocks and len(self._blocks) == b + 1 and self._pending is None:
            if self._pool is None:
                self._pool = ThreadPoolExecutor(1, thread_name_prefix="reference-table")
            self._pending = (b + 1, self._pool.submit(self._compute, self._blocks[-1][1]))
        return self._blocks[b][0]

    def intervals(self, i: int, k: int) -> np.ndarray:
        """The table of logging intervals i .. i + k - 1 (within one block): (18, k * steps_per_log), or
        (18,) for one step."""
        b, off = divmod(i, BLOCK)
        per = self._steps // BLOCK
        tab = self.block(b)
        part = tab if (off, k) == (0, BLOCK) else tab[:, off * per : (off + k) * per]
        return part[:, 0] if part.shape[1] == 1 else part  # one step: the (18,) vector of a column input

    def close(self) -> None:
        """Wait for a block being computed (kept for the next run), stop the thread, apply the budget."""
        if self._pending is not None:
            (index, done), self._pending = self._pending, None
            self._add(index, done.result())
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
        with _TABLES_LOCK:
            size = sum(tab.nbytes for blocks in _TABLES.values() for tab, _ in blocks)
            while size > TABLE_BUDGET_BYTES and _TABLES:
                _, dropped = _TABLES.popitem(last=False)
                size -= sum(tab.nbytes for tab, _ in dropped)


TABLE_BUDGET_BYTES = 128 * 2**20
"""Bytes of reference tables kept between runs (a 50 s run at the paper's step needs 36 MB)."""
_TABLES: OrderedDict[tuple[Any, ...], list[tuple[np.ndarray, float]]] = OrderedDict()
_TABLES_LOCK = threading.Lock()


def initial_inputs(
    controller: Controller, scenario: Scenario, params: PaperParameters | None = None, path: CirclePath | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(X(0), P): the compiled loop's state at t = 0 (phi, dphi, weights, t, the reference at t) and its
    parameter vector (step, gains, nominal, plant before and after the load change, load time, circle,
    elbow, torque limit)."""
    sc = scenario
    p_nom = PaperParameters() if params is None else params
    circ = paper_circle() if path is None else path
    elbow = elbow_sign(sc.elbow)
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
        tables = ReferenceTables(
            sc.step,
            sc.steps_per_log,
            _circle_vector(paper_circle() if path is None else path),
            (PaperParameters() if params is None else params).as_vector(),
            elbow_sign(sc.elbow),
            -(-dist.shape[0] // BLOCK),
        )
        try:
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
                tables.intervals,
            )
        finally:
            tables.close()
        res = self._result(sc, r.states, r.obs, r.dist, time.perf_counter() - t0, r.diverged_at, tables.reused)
        if r.diverged_at is not None and r.bad_state is not None:
            raise DivergenceError(r.diverged_at, r.bad_state[: 6 + self.controller.n_weights], res)  # no t, reference
        return res

    def _result(
        self,
        sc: Scenario,
        states: np.ndarray,
        obs: np.ndarray,
        dist: np.ndarray,
        wall: float,
        div: float | None,
        reused: int,
    ) -> SimulationResult:
        nw = self.controller.n_weights
        cols, a = {}, 0
        for key in OBS:
            n = _OBS_SIZE.get(key, 3)
            cols[key] = obs[:, a : a + n] if n > 1 else obs[:, a]
            a += n
        signals = {k: cols[k] for k in self.controller.signals}
        n = states.shape[0]
        return SimulationResult(
            controller=self.controller.name,
            engine="fast",
            scenario=sc,
            t=np.arange(n, dtype=float) * sc.log_interval,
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
            info={
                "compiled": self.block.compiled,
                "cached": self.block.cached,
                "library": self.block.library,
                "reference_blocks_reused": reused,
            },
        )


_ENGINES: dict[tuple[Any, ...], FastEngine] = {}


def structure_key(controller: Controller, steps_per_log: int) -> tuple[Any, ...]:
    """What the compiled code depends on: the law (class), the fuzzy shapes and the steps per log interval.

    Every number (gains, weights, parameters, path, seed) is an input of the compiled code and
    deliberately not part of the key.
    """
    return (type(controller), type(controller.gains), repr(controller.fuzzy), steps_per_log)


def step_functions(controller: Controller) -> tuple[ca.Function, ca.Function, Any, Any]:
    """The symbolic pieces of the fast engine for one law: (one RK4 step (X, d, P, R) -> X', the observed
    signals (X, P) -> obs, the parameter vector P, the state X); :func:`fast_engine` folds and compiles
    them, ``benchmarks/bench_engines.py`` counts their operations.  R is the reference the step needs
    besides the one X carries (:func:`reference_step_function`)."""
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
    gm = controller.gain_values(g)

    R = ca.SX.sym("R", 18)  # the reference at t + h/2 and at t + h (reference_step_function)

    n_x = 6 + nw
    x, t = X[:n_x], X[n_x]
    carried = (X[n_x + 1 : n_x + 4], X[n_x + 4 : n_x + 7], X[n_x + 7 : n_x + 10])
    # The reference at the stage times: at t it is carried in the state from the previous step (its
    # t + h); at t + h/2 (RK4's second and third stages) and at t + h it is the table's, computed by the
    # same expressions of t and h outside the loop.
    known = [(t, carried), (t + 0.5 * h, (R[0:3], R[3:6], R[6:9])), (t + h, (R[9:12], R[12:15], R[15:18]))]

    def reference(t: Any) -> tuple[Any, Any, Any]:
        for tt, val in known:
            if ca.is_equal(tt, t, 4):
                return val
        raise AssertionError(f"no reference for the stage time {t}")  # rk4_step's stages are the three

    def control(x: Any, t: Any) -> tuple[Any, Any, dict[str, Any], tuple[Any, Any, Any]]:
        ref = reference(t)
        tau, dW, extra = controller.law(CASADI_FAST, gm, x[0:3], x[3:6], ref, x[6 : 6 + nw], p_nom)
        tau = ca.fmin(ca.fmax(tau, -tau_max), tau_max)
        return tau, dW, extra, ref

    def rhs(x: Any, t: Any) -> Any:
        tau, dW, _, _ = control(x, t)
        p = ca.if_else(t >= t_load, p_a, p_b)
        M, C, G, F = CASADI_FAST.model(x[0:3], x[3:6], p)
        ddphi = ca.solve(M, tau - d - ca.mtimes(C, x[3:6]) - G - F)
        return ca.vertcat(x[3:6], ddphi, dW) if nw else ca.vertcat(x[3:6], ddphi)

    x_next = rk4_step(rhs, x, h, t=t)
    P = ca.vertcat(h, g, p_nom, p_b, p_a, t_load, r, elbow, tau_max)
    step = ca.Function("rk4_step", [X, d, P, R], [ca.vertcat(x_next, t + h, *reference(t + h))])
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
    # one logging interval: the signals at its start, then steps_per_log RK4 steps
    Xm, dm, Pm = ca.MX.sym("X", X.shape[0]), ca.MX.sym("d", 3), ca.MX.sym("P", P.shape[0])
    Rm = ca.MX.sym("R", 18, steps_per_log)
    # the steps one after the other, each given the same d and P: a fold would copy them steps_per_log times
    # per interval (CasADi's fold takes its inputs column by column)
    Xf = Xm
    for k in range(steps_per_log):
        Xf = step(Xf, dm, Pm, Rm[:, k])
    interval = ca.Function(f"{controller.name}_interval_{steps_per_log}", [Xm, dm, Pm, Rm], [Xf, observe(Xm, Pm)])
    acc = interval.mapaccum(BLOCK)
    Dm, RBm = ca.MX.sym("D", 3, BLOCK), ca.MX.sym("R", 18, steps_per_log * BLOCK)
    Xs, Os = acc(Xm, Dm, ca.repmat(Pm, 1, BLOCK), RBm)
    block_fn = ca.Function(f"{controller.name}_block_{steps_per_log}", [Xm, Dm, Pm, RBm], [Xs, Os])
    eng = FastEngine(controller, steps_per_log, compile_function(block_fn), compile_function(interval))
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
