"""Is the experiment's digital loop stable, and what would make it so?

Two independent computations decide whether a control period is stable:

* **linearised**: the spectral radius of the Jacobian of one control period (sample, law, torque map
  and the RK4 steps of the motor-driven plant, differentiated by CasADi) at points along the
  reference.  The limits that only bound an instability (duty saturation, encoder and PWM rounding)
  are switched off, the switching term sgn(s) has derivative zero, and the weights are held
  (at zero tracking error their own update has eigenvalues at exactly 1, which say nothing about
  the sampling).  The loop is stable when the radius is below 1;
* **simulated**: the same loop, unsaturated and unquantised, run for a few seconds: stable when it
  does not diverge and its error shrinks.

With saturation, an unstable loop does not diverge: the duty hits its limits and the joints
oscillate in a limit cycle.  That is why stability is judged without the limits.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from assc_verify.compiled import SampleMap, compile_function
from assc_verify.control.laws import Controller
from assc_verify.errors import OptionError
from assc_verify.experiment.emulate import run_experiment, warm_start_weights
from assc_verify.experiment.hardware import PAPER_BOUNDS, DigitalLoop, Effects, ExperimentSetup, Hardware
from assc_verify.experiment.loop import (
    ExperimentEngine,
    experiment_engine,
    experiment_scenario,
    hardware_vector,
    loop_parameters,
)
from assc_verify.kinematics.references import default_path, reference_source
from assc_verify.robot import Robot, require_robot

Array = NDArray[np.float64]
Progress = Callable[[str], None]
LINEAR_EFFECTS = ("saturation", "encoder", "pwm")
"""The limits switched off for a stability judgement (they bound an instability, they do not remove it)."""
OFFSET = 1e-3
"""Tracking error [rad] of the linearisation points: at exactly zero error ||s|| has no derivative."""

_JAC: dict[tuple[Any, ...], tuple[SampleMap, SampleMap]] = {}


def _jacobians(eng: ExperimentEngine) -> tuple[SampleMap, SampleMap]:
    """Compiled Jacobians of the controller's sample and of one plant RK4 step of a compiled loop.

    One period's Jacobian is their chain-rule product over the ``substeps`` steps, evaluated
    numerically: differentiating the whole unrolled period symbolically gives C that takes minutes
    to compile.
    """
    key, substeps, name = eng.key, eng.substeps, eng.controller.name
    if key not in _JAC:
        sm, st = eng.sample, eng.plant_step
        n_plant, n_j = eng.n_plant, eng.n
        Xp, Xc = ca.SX.sym("Xp", n_plant), ca.SX.sym("Xc", eng.n_ctrl)
        P = ca.SX.sym("P", sm.size1_in(2))
        Xc1, V, tau = sm(Xp, Xc, P)
        X = ca.vertcat(Xp, Xc)
        u = ca.vertcat(V, tau)
        sj = ca.Function(f"{name}_sample_jacobian", [Xp, Xc, P], [u, ca.jacobian(ca.vertcat(Xc1, u), X)])
        # one RK4 step carrying the sensitivity A = dx/dX0 along: A <- F_x A + F_u du/dX0
        n = n_plant + eng.n_ctrl
        x, uu = ca.SX.sym("x", n_plant), ca.SX.sym("u", 2 * n_j)
        A, dU = ca.SX.sym("A", n_plant, n), ca.SX.sym("dU", 2 * n_j, n)
        x1 = st(x, uu[0:n_j], uu[n_j : 2 * n_j], P)
        A1 = ca.mtimes(ca.jacobian(x1, x), A) + ca.mtimes(ca.jacobian(x1, uu), dU)
        one = ca.Function("sensitivity_step", [ca.vertcat(x, ca.vec(A)), uu, dU, P], [ca.vertcat(x1, ca.vec(A1))])
        zm = ca.MX.sym("z", n_plant * (n + 1))
        um, dUm, Pm = ca.MX.sym("u", 2 * n_j), ca.MX.sym("dU", 2 * n_j, n), ca.MX.sym("P", P.shape[0])
        zN = one.fold(substeps)(zm, *(ca.repmat(v, 1, substeps) for v in (um, dUm, Pm)))
        pj = ca.Function(
            f"{name}_period_sensitivity_{substeps}",
            [zm, um, dUm, Pm],
            [ca.reshape(zN[n_plant:], n_plant, n)],
        )
        # evaluated through SampleMap: one period's call moves about 3,000 numbers, which CasADi's Python
        # call would convert one by one
        _JAC[key] = (SampleMap(compile_function(sj).function, 1), SampleMap(compile_function(pj).function, 1))
    return _JAC[key]


def period_jacobian(
    controller: Controller,
    substeps: int,
    X: Array,
    P: Array,
    robot: Robot,
    *,
    engine: ExperimentEngine | None = None,
) -> Array:
    """d X_next / d X of one control period at state X (plant, then controller state), by the chain rule, on
    ``robot``.

    ``engine`` is the compiled loop of this controller and robot where the caller has it already (a search over
    many states builds it once: building it resolves the robot's joint reference).
    """
    eng = experiment_engine(controller, substeps, robot) if engine is None else engine
    if eng.substeps != substeps:
        raise OptionError(
            "engine", eng.substeps, f"was compiled for {eng.substeps} RK4 steps per period, not {substeps}"
        )
    sj, pj = _jacobians(eng)
    n_plant = eng.n_plant
    n_c = X.size - n_plant
    u, D = (o[0] for o in sj(X[:n_plant], X[n_plant:], P))
    dXc, du = D[:n_c], D[n_c:]
    A = np.zeros((n_plant, X.size))
    A[:, :n_plant] = np.eye(n_plant)
    (A,) = (o[0] for o in pj(np.concatenate([X[:n_plant], A.ravel(order="F")]), u, du, P))
    return np.vstack([A, dXc])


def _feedback_states(n: int, nw: int, effects: Effects) -> np.ndarray:
    """Indices of the states of an n-joint loop that feed back within a period: phi, dphi, current, q_prev, v,
    pending commands.

    The currents are left out where they are not states (an ideal torque source, or no inductance:
    then they stay at zero and would add eigenvalues of exactly 1).
    """
    plant = list(range(2 * n if effects.ideal or not effects.inductance else 3 * n))
    ctrl = [6 * n + nw + i for i in range(4 * n)]
    return np.array(plant + ctrl)


def spectral_radius(
    controller: Controller,
    *,
    hardware: Hardware | None = None,
    loop: DigitalLoop | None = None,
    effects: Effects | None = None,
    W: Array | None = None,
    points: int = 8,
    robot: Robot,
) -> float:
    """Largest |eigenvalue| of one control period's Jacobian over ``points`` instants of one period of the
    reference (the robot's own task; on the paper's robot eq. (19)'s circle).

    Args:
        W: the weights held during the period (default the warm-start weights).
        points: instants spread over one period of the reference.
        robot: the robot on the rig.
    """
    rb = require_robot(robot)
    n = rb.n
    hw = hardware or Hardware()
    lp = loop or DigitalLoop()
    eff = (effects or Effects()).without(*LINEAR_EFFECTS)
    nw = controller.weight_count(n)
    Wop = warm_start_weights(controller, 0, robot=robot) if W is None else np.asarray(W, dtype=float)
    path = default_path(rb)
    source = reference_source(rb, path)
    a = hardware_vector(hw, lp, eff)
    P = loop_parameters(controller, lp, a, rb, source)
    ref, r = source.function(), source.vector()
    idx = _feedback_states(n, nw, eff)
    eng = experiment_engine(controller, lp.substeps, rb, path)
    Tinv = rb.angle_map.T_inv
    # the tracking error of the points: OFFSET on every joint, alternating in sign
    offset = OFFSET * (-1.0) ** np.arange(n)
    rho = 0.0
    for t in np.linspace(0.0, path.period, points, endpoint=False):
        k = round(t / lp.period)
        tk = k * lp.period
        phid, dphid, _ = (np.asarray(v).ravel() for v in ref(tk, r))
        phi = phid - offset
        dq = Tinv @ dphid
        Xp = np.concatenate([phi, dphid, np.zeros(4 * n)])
        Xc = np.concatenate([Wop, Tinv @ phi - lp.period * dq, dq, np.zeros(2 * n), [float(k)]])
        Jm = period_jacobian(controller, lp.substeps, np.concatenate([Xp, Xc]), P, robot, engine=eng)[np.ix_(idx, idx)]
        if not np.all(np.isfinite(Jm)):  # pragma: no cover - guarded by OFFSET
            return float("nan")
        rho = max(rho, float(np.abs(np.linalg.eigvals(Jm)).max()))
    return rho


def stable_by_simulation(
    controller: Controller,
    *,
    hardware: Hardware | None = None,
    loop: DigitalLoop | None = None,
    effects: Effects | None = None,
    duration: float = 5.0,
    W: Array | None = None,
    robot: Robot,
) -> tuple[bool, float]:
    """Run the unsaturated, unquantised loop on ``robot``: (stable, max |e| over its last
    second [rad]).

    Stable: no divergence, and the error over the last second is below the error over the first.
    """
    lp = loop or DigitalLoop()
    eff = (effects or Effects()).without(*LINEAR_EFFECTS)
    Wop = warm_start_weights(controller, 0, robot=robot) if W is None else W
    run = experiment_engine(controller, lp.substeps, robot).run(
        controller,
        experiment_scenario(duration, lp),
        hardware=hardware or Hardware(),
        loop=lp,
        effects=eff,
        W0=Wop,
        robot=robot,
    )
    if run.diverged:
        return False, float("inf")
    e = np.abs(run.e)
    last = e[run.t >= run.t[-1] - 1.0].max()
    first = e[run.t <= 1.0].max()
    return bool(last < max(first, 1e-3)), float(last)


def largest_stable_period(
    controller: Controller,
    *,
    hardware: Hardware | None = None,
    loop: DigitalLoop | None = None,
    effects: Effects | None = None,
    W: Array | None = None,
    low: float = 1e-4,
    high: float = 0.05,
    rtol: float = 0.02,
    points: int = 8,
    robot: Robot,
) -> float:
    """The largest period below which the linearised loop is stable (first crossing of radius 1, bisected).

    Returns ``low`` if the loop is unstable even there, ``high`` if it is stable up to there.
    """
    lp = loop or DigitalLoop()

    def stable(T: float) -> bool:
        return (
            spectral_radius(
                controller,
                hardware=hardware,
                loop=dataclasses.replace(lp, period=T),
                effects=effects,
                W=W,
                points=points,
                robot=robot,
            )
            < 1.0
        )

    grid = np.geomspace(low, high, 9)
    ok = [stable(float(T)) for T in grid]
    if not ok[0]:
        return low
    if all(ok):
        return high
    j = ok.index(False)
    a, b = float(grid[j - 1]), float(grid[j])
    while b / a - 1 > rtol:
        m = math.sqrt(a * b)
        a, b = (m, b) if stable(m) else (a, m)
    return a


def substeps_for(period: float, max_step: float = 2e-4) -> int:
    """The fewest RK4 steps per period, of 10, 25, 50 or 100, that keep the plant's step at most ``max_step``.

    A few fixed counts, because each count is a separately compiled loop.
    """
    for n in (10, 25, 50, 100):
        if period / n <= max_step * (1 + 1e-9):
            return n
    return 100


def with_gain(controller: Controller, K: float) -> Controller:
    """The controller with its gain K replaced (ASSC, ASC, SMC)."""
    return dataclasses.replace(controller, gains=dataclasses.replace(controller.gains, K=float(K)))


@dataclass(frozen=True)
class StabilityMap:
    """The (period, K) plane: linearised stability and the emulated experiment's error bounds.

    Attributes:
        periods [s], gains [N m s/rad]: the grid.
        radius: (len(gains), len(periods)) spectral radius.
        meets_bounds: (len(gains), len(periods)) the full emulation (all effects) keeps ASSC's error
            after convergence within the paper's bounds (False everywhere on an arm whose joints are not the
            paper's three: the bounds are per joint).
        max_error: (len(gains), len(periods), 3) that error per joint [rad].
    """

    periods: Array
    gains: Array
    radius: Array
    meets_bounds: Array
    max_error: Array

    def to_dict(self) -> dict[str, Any]:
        return {
            "periods_s": self.periods.tolist(),
            "gains": self.gains.tolist(),
            "radius": self.radius.tolist(),
            "meets_bounds": self.meets_bounds.tolist(),
            "max_error": self.max_error.tolist(),
        }


def stability_map(
    controller: Controller,
    periods: Sequence[float],
    gains: Sequence[float],
    *,
    hardware: Hardware | None = None,
    duration: float = 20.0,
    progress: Progress | None = None,
    robot: Robot,
) -> StabilityMap:
    """Radius and error bounds over a (period, K) grid (each cell one linearisation and one emulated run)."""
    P, G = np.asarray(periods, dtype=float), np.asarray(gains, dtype=float)
    rad = np.full((G.size, P.size), np.nan)
    meets = np.zeros((G.size, P.size), dtype=bool)
    err = np.full((G.size, P.size, robot.n), np.nan)
    bounds = np.asarray(PAPER_BOUNDS) if robot.n == len(PAPER_BOUNDS) else None  # the paper's arm's three joints
    setup = ExperimentSetup(duration=duration)
    for i, K in enumerate(G):
        c = with_gain(controller, K)
        for j, T in enumerate(P):
            lp = DigitalLoop(period=float(T), substeps=substeps_for(float(T)))
            rad[i, j] = spectral_radius(c, hardware=hardware, loop=DigitalLoop(period=float(T)), robot=robot)
            ex = run_experiment(c, setup=setup, hardware=hardware, loop=lp, robot=robot)
            if ex.max_error_after_convergence is not None:
                err[i, j] = ex.max_error_after_convergence
                meets[i, j] = bounds is not None and bool(np.all(err[i, j] <= bounds))
        if progress:
            progress(f"stability map: K = {K:g} done ({i + 1}/{G.size})")
    return StabilityMap(P, G, rad, meets, err)


PERIOD_EFFECTS = ("back_emf", "rotor_inertia", "inductance", "gear_losses")
"""The actuator effects the linearised loop keeps (the others only bound an instability): those the largest stable
period's change from an ideal torque source is attributed to."""


@dataclass(frozen=True)
class PeriodAttribution:
    """The largest stable period with every subset of :data:`PERIOD_EFFECTS` switched on, and its change from no
    effect (``none``) to every effect (``full``) attributed to each effect.

    Attributes:
        periods: (the effects switched on, the largest stable period [s]) for each of the 16 subsets.
        rtol: each period's bracket: the true crossing lies in [p, p (1 + rtol)).
        ideal: with an ideal torque source (the whole actuator replaced) [s], beside ``none``.
        alone: each effect switched on alone, from none: p({i}) - p({}) [s].
        removed: each effect switched off alone, from all: p(all) - p(all - {i}) [s].
        shapley: each effect's Shapley share of p(all) - p({}) [s]: its change averaged over the orders in which
            the effects can be switched on; the shares add up to the total.
        shapley_interval: the bounds of each share that the periods' brackets give [s].
    """

    periods: tuple[tuple[tuple[str, ...], float], ...]
    rtol: float
    ideal: float
    alone: dict[str, float]
    removed: dict[str, float]
    shapley: dict[str, float]
    shapley_interval: dict[str, tuple[float, float]]

    def period(self, on: Sequence[str]) -> float:
        """The largest stable period with exactly the effects ``on`` switched on [s]."""
        key = tuple(e for e in PERIOD_EFFECTS if e in on)
        return dict(self.periods)[key]

    @property
    def none(self) -> float:
        return self.period(())

    @property
    def full(self) -> float:
        return self.period(PERIOD_EFFECTS)

    def to_dict(self) -> dict[str, Any]:
        return {
            "periods_s": [{"on": list(k), "period_s": v} for k, v in self.periods],
            "rtol": self.rtol,
            "ideal_s": self.ideal,
            "none_s": self.none,
            "full_s": self.full,
            "alone_s": self.alone,
            "removed_s": self.removed,
            "shapley_s": self.shapley,
            "shapley_interval_s": {k: list(v) for k, v in self.shapley_interval.items()},
        }


def shapley_shares(
    values: dict[tuple[str, ...], float], players: Sequence[str], rtol: float = 0.0
) -> tuple[dict[str, float], dict[str, tuple[float, float]]]:
    """Each player's Shapley share of ``values[all] - values[()]``, and its bounds when each value v is known only
    to lie in [v, v (1 + rtol)) (a positive value bisected from below).

    Args:
        values: the value of every subset of ``players``, each subset a tuple in ``players``' order.
    """
    from itertools import combinations

    n = len(players)

    def v(on: Sequence[str]) -> float:
        return values[tuple(e for e in players if e in on)]

    shares: dict[str, float] = {}
    bounds: dict[str, tuple[float, float]] = {}
    for e in players:
        others = [x for x in players if x != e]
        value = low = high = 0.0
        for k in range(n):
            w = math.factorial(k) * math.factorial(n - k - 1) / math.factorial(n)
            for S in combinations(others, k):
                with_e, without = v((*S, e)), v(S)
                value += w * (with_e - without)
                low += w * (with_e - without * (1 + rtol))
                high += w * (with_e * (1 + rtol) - without)
        shares[e], bounds[e] = value, (low, high)
    return shares, bounds


def period_attribution(
    controller: Controller,
    *,
    hardware: Hardware | None = None,
    loop: DigitalLoop | None = None,
    rtol: float = 0.005,
    points: int = 8,
    robot: Robot,
) -> PeriodAttribution:
    """Attribute the change of the largest stable period, from no actuator effect to all of them, to each effect:
    the period with every subset of :data:`PERIOD_EFFECTS` on (16 bisections), and each effect's change switched
    on alone, switched off alone, and its Shapley share.

    With four effects every subset is enumerated and the Shapley formula is a sum over them: a library for
    sampled Shapley values would estimate what is here computed exactly.
    """
    from itertools import combinations

    n = len(PERIOD_EFFECTS)
    periods: dict[tuple[str, ...], float] = {}
    for k in range(n + 1):
        for on in combinations(PERIOD_EFFECTS, k):
            off = [e for e in PERIOD_EFFECTS if e not in on]
            periods[on] = largest_stable_period(
                controller,
                hardware=hardware,
                loop=loop,
                effects=Effects().without(*off),
                rtol=rtol,
                points=points,
                robot=robot,
            )

    def p(on: Sequence[str]) -> float:
        return periods[tuple(e for e in PERIOD_EFFECTS if e in on)]

    shapley, bounds = shapley_shares(periods, PERIOD_EFFECTS, rtol)
    ideal = largest_stable_period(
        controller, hardware=hardware, loop=loop, effects=Effects(ideal=True), rtol=rtol, robot=robot
    )
    return PeriodAttribution(
        tuple(periods.items()),
        rtol,
        ideal,
        {e: p((e,)) - p(()) for e in PERIOD_EFFECTS},
        {e: p(PERIOD_EFFECTS) - p([x for x in PERIOD_EFFECTS if x != e]) for e in PERIOD_EFFECTS},
        shapley,
        bounds,
    )


def effect_table(
    controller: Controller,
    *,
    hardware: Hardware | None = None,
    loop: DigitalLoop | None = None,
    setup: ExperimentSetup | None = None,
    robot: Robot,
) -> list[dict[str, Any]]:
    """At the loop's period: each actuator effect switched off in turn, and what the loop does then.

    Rows: ``effect`` (``"none"`` for all effects on, ``"motor"`` for an ideal torque source),
    ``radius``, ``max_error_after_convergence`` per joint, ``saturated_fraction`` per joint.
    """
    rows = []
    cases: list[tuple[str, Effects]] = [("none", Effects())]
    cases += [(n, Effects().without(n)) for n in ("back_emf", "rotor_inertia", "inductance", "gear_losses")]
    cases += [(n, Effects().without(n)) for n in ("saturation", "encoder", "pwm")]
    cases.append(("motor", Effects(ideal=True)))
    for name, eff in cases:
        ex = run_experiment(controller, setup=setup, hardware=hardware, loop=loop, effects=eff, robot=robot)
        rows.append(
            {
                "effect": name,
                "radius": spectral_radius(controller, hardware=hardware, loop=loop, effects=eff, robot=robot),
                "max_error_after_convergence": ex.max_error_after_convergence,
                "saturated_fraction": ex.saturated_fraction,
                "diverged": ex.run.diverged,
            }
        )
    return rows
