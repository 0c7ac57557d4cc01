"""The sampled-data limit: the largest zero-order-hold control period that keeps the loop stable, on any robot.

The robot is any :class:`~assc_verify.robot.Robot` (the caller's; the paper's Scorbot-ER in the paper's report): its
dynamics model is the plant of both routes, its own joint reference gives the frozen points.

Two independent routes:

* **simulation** — bisection on the control period of the sampled-data mode
  (law evaluated at the sampling instants, torque held, weights updated there)
  on the paper's scenario over a short horizon.  A period is stable when the
  run neither diverges nor ends with max |e| above ``e_tol`` over its last
  quarter.  Periods are multiples of the integration step, so the result is
  resolved to that step.  The bisection runs on the compiled engine; its two
  ends (the largest stable period and the next, unstable one) are then run on
  the reference engine (Pinocchio's ABA and the NumPy law), and the result
  stands only where the reference engine gives the same two verdicts; where it
  does not, or the law does not compile, the bisection runs on the reference
  engine throughout.  Every limit reported is so a boundary of the reference
  engine's runs.
* **linearisation** — the loop with an exact estimate (psi_hat = psi, the
  ideal the proof aims at), no switching term and no disturbance, frozen at
  a point of the reference (dphi_d = ddphi_d = 0 there): u_k = psi(x_k) + K s(x_k)
  held over the period, M ddphi = u_k - C dphi - G - F_viscous (F_viscous = dF/ddphi dphi, the friction's
  linear part: the Coulomb term's derivative is zero away from dphi = 0).  The map over one
  period is integrated by RK4 in CasADi, differentiated exactly at the
  equilibrium, and the period where its spectral radius reaches 1 is found by
  bisection.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import casadi as ca
import numpy as np

from assc_verify.control.closed_loop import acceleration
from assc_verify.control.laws import Controller, make_controller
from assc_verify.control.ops import CASADI
from assc_verify.integrate import rk4_step
from assc_verify.robot import Robot, require_robot
from assc_verify.simulation.compiled_engine import run_compiled
from assc_verify.simulation.engines import partial_on_divergence
from assc_verify.simulation.reference import run_reference
from assc_verify.simulation.scenario import Scenario
from assc_verify.trajectory import sample_trajectory


@dataclass(frozen=True)
class SampledLimit:
    """Largest stable ZOH period by both routes [s], and the linearised loop's spectral radius against the
    period (``radius_curve`` at ``radius_periods``, the data of the report's figure)."""

    controller: str
    simulation: float
    simulation_unstable_at: float
    linearised: float
    horizon: float
    resolution: float
    spectral_radius_at_paper_period: float
    radius_periods: tuple[float, ...] = ()
    radius_curve: tuple[float, ...] = ()
    search: str = "reference"
    """Where the bisection ran: ``compiled`` (its two ends confirmed on the reference engine) or ``reference``
    (the compiled engine was not used, or its ends were not confirmed)."""

    def to_dict(self) -> dict[str, Any]:
        """The sampled-data limit as results.json writes it (every field)."""
        return asdict(self)


def stable_run(
    controller: Controller, period: float, base: Scenario, e_tol: float, robot: Robot, engine: str = "reference"
) -> bool:
    """Whether the sampled loop at ``period`` [s] neither diverges nor ends with max |e| >= ``e_tol`` [rad] over
    the last quarter of ``base``'s run, on the ``reference`` or the ``compiled`` engine."""
    sc = dataclasses.replace(base, control_period=period)
    if engine == "compiled":
        r = run_compiled(controller, sc, robot)
    else:  # divergence as the result's status, as the compiled engine reports it
        r = partial_on_divergence(lambda: run_reference(controller, sc, robot=robot))
    if r.diverged:
        return False
    tail = r.t >= 0.75 * sc.duration
    return bool(np.all(np.isfinite(r.e)) and np.abs(r.e[tail]).max() < e_tol)


def _bisect(stable: Callable[[int], bool], lo: int, hi: int) -> tuple[int, int | None]:
    """(largest stable multiple, smallest unstable one; None where ``hi`` is stable) by bisection on [lo, hi];
    (0, lo) where ``lo`` is unstable."""
    if not stable(lo):
        return 0, lo
    if stable(hi):
        return hi, None
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if stable(mid):
            lo = mid
        else:
            hi = mid
    return lo, hi


def simulated_limit(
    controller: Controller,
    *,
    horizon: float = 1.0,
    step: float = 5e-5,
    max_period: float = 0.02,
    e_tol: float = 0.1,
    robot: Robot,
    search: str = "compiled",
) -> tuple[float, float, str]:
    """(largest stable period, smallest unstable period, where the bisection ran) by bisection on multiples of
    ``step`` [s] with ``robot``: on the compiled engine (``search="compiled"``) with both ends confirmed on the
    reference engine, else (or where they are not confirmed, or the law does not compile) on the reference
    engine (module docstring)."""
    from assc_verify.control.user import casadi_problem
    from assc_verify.errors import OptionError

    if search not in ("compiled", "reference"):
        raise OptionError("search", search, "must be 'compiled' or 'reference'")
    base = Scenario(duration=horizon, step=step, log_interval=0.01)
    top = int(round(max_period / step))

    def verdict(engine: str) -> Callable[[int], bool]:
        return lambda k: stable_run(controller, k * step, base, e_tol, robot, engine)

    if search == "compiled" and casadi_problem(controller, robot) is None:
        lo, hi = _bisect(verdict("compiled"), 1, top)
        on_reference = verdict("reference")
        if (lo == 0 or on_reference(lo)) and (hi is None or not on_reference(hi)):
            return lo * step, (float("inf") if hi is None else hi * step), "compiled"
    lo, hi = _bisect(verdict("reference"), 1, top)
    return lo * step, (float("inf") if hi is None else hi * step), "reference"


_MAPS: dict[tuple[Any, ...], ca.Function] = {}


def _sampled_map(controller: Controller, robot: Robot, substeps: int = 8) -> ca.Function:
    """(x, Tc, phid) -> d x(Tc) / d x for one held period, x = (phi, dphi), reference frozen at phid (rates zero).

    Built once per controller (its gains included) and dynamics model: the frozen reference point is an input,
    so the bisection and the figure's curve reuse one function instead of rebuilding it.
    """
    model = robot.dynamics
    theta = np.asarray(model.nominal, dtype=float)
    key = (type(controller), repr(controller), model.structure, tuple(theta), substeps)
    if key in _MAPS:
        return _MAPS[key]
    n = model.n
    x = ca.SX.sym("x", 2 * n)
    Tc = ca.SX.sym("Tc")
    ph_d = ca.SX.sym("phid", n)
    p = ca.DM(theta)
    zero = ca.DM.zeros(n)
    ref = (ph_d, zero, zero)
    g = controller.gain_values(ca.DM(controller.gain_vector()))
    phi, dphi = x[0:n], x[n : 2 * n]
    _, _, extra = controller.law(CASADI.with_model(model), g, phi, dphi, ref, controller.initial_weights(n), p)
    L2 = controller.surface_gain
    if L2 is None:
        from assc_verify.errors import OptionError

        raise OptionError("controller", controller.name, "has no sliding surface; the linearised limit is for its laws")

    # the friction's linear part dF/ddphi dphi (the Coulomb term's derivative is zero), as a function of the state
    F_sym = model.casadi_terms(phi, dphi, p)[3]
    viscous_of = ca.Function("viscous", [phi, dphi], [ca.mtimes(ca.jacobian(F_sym, dphi), dphi)])

    def terms(ph: Any, dph: Any) -> tuple[Any, Any, Any, Any]:
        """M, C, G and the friction's linear part at (ph, dph)."""
        M, C, G, _ = model.casadi_terms(ph, dph, p)
        return M, C, G, viscous_of(ph, dph)

    M, C, G, viscous = terms(phi, dphi)
    z = extra.get("z", ref[0] - phi)
    dz = extra.get("dz", -dphi)
    s = extra.get("s", -dphi + L2 * (ref[0] - phi))
    psi = ca.mtimes(M, L2 * dz) + ca.mtimes(C, L2 * z) + G + viscous
    u = psi + g.K * s

    def f(xx: Any) -> Any:
        ph, dph = xx[0:n], xx[n : 2 * n]
        Mx, Cx, Gx, vis = terms(ph, dph)
        return ca.vertcat(dph, acceleration(CASADI, (Mx, Cx, Gx, vis), dph, u))

    h = Tc / substeps
    xx = x
    for _ in range(substeps):
        xx = rk4_step(f, xx, h)
    _MAPS[key] = ca.Function("sampled_map_jac", [x, Tc, ph_d], [ca.jacobian(xx, x)])
    return _MAPS[key]


def reference_points(points: int, robot: Robot, duration: float = 50.0) -> np.ndarray:
    """``points`` frozen reference points phi_d (points, n) [rad], evenly spaced in time over ``duration`` [s] of
    the robot's own reference: the Newton IK of its task where it has a closed form (the paper's circle on the
    paper's robot), else the Fourier series of its Newton IK."""
    robot = require_robot(robot)
    if robot.reference is not None:
        return sample_trajectory(duration=duration, rate=points / duration, robot=robot).phi[:points]
    from assc_verify.kinematics.references import default_path, fourier_reference

    q, _, _ = fourier_reference(robot, default_path(robot)).numpy(np.arange(points, dtype=float) * (duration / points))
    return robot.angle_map.phi_from_q(q)


def spectral_radius(controller: Controller, period: float, robot: Robot, points: np.ndarray) -> float:
    """Largest spectral radius of the linearised sampled loop on ``robot`` over the reference points (N, n)."""
    robot = require_robot(robot)
    worst = 0.0
    f = _sampled_map(controller, robot)
    for phid in points:
        J = np.asarray(f(np.concatenate([phid, np.zeros(robot.n)]), period, phid))
        worst = max(worst, float(np.abs(np.linalg.eigvals(J)).max()))
    return worst


def linearised_limit(controller: Controller, robot: Robot, *, points: int = 4, max_period: float = 0.02) -> float:
    """Largest period with spectral radius < 1 at every frozen reference point (bisection, 1e-7 s)."""
    robot = require_robot(robot)
    pts = reference_points(points, robot)
    lo, hi = 1e-6, max_period
    if spectral_radius(controller, hi, robot, pts) < 1.0:
        return hi
    while hi - lo > 1e-7:
        mid = 0.5 * (lo + hi)
        if spectral_radius(controller, mid, robot, pts) < 1.0:
            lo = mid
        else:
            hi = mid
    return lo


def sampled_limit(
    name: str, *, horizon: float = 1.0, step: float = 5e-5, paper_period: float = 0.01, robot: Robot
) -> SampledLimit:
    """Both routes for one controller (``assc`` or ``asc``) on ``robot``."""
    robot = require_robot(robot)
    c = make_controller(name)
    sim, unstable, search = simulated_limit(c, horizon=horizon, step=step, robot=robot)
    lin = linearised_limit(c, robot)
    pts = reference_points(4, robot)
    rho = spectral_radius(c, paper_period, robot, pts)
    curve = tuple(spectral_radius(c, float(T), robot, pts) for T in RADIUS_PERIODS)
    periods = tuple(map(float, RADIUS_PERIODS))
    return SampledLimit(name, sim, unstable, lin, horizon, step, rho, periods, curve, search)


RADIUS_PERIODS = np.geomspace(5e-5, 2e-2, 25)
"""Control periods of the spectral-radius curve [s]."""
