"""The sampled-data limit: the largest zero-order-hold control period that keeps the loop stable.

Two independent routes:

* **simulation** — bisection on the control period of the reference engine's
  sampled-data mode (law evaluated at the sampling instants, torque held,
  weights updated there) on the paper's scenario over a short horizon.  A
  period is stable when the run neither diverges nor ends with
  max |e| above ``e_tol`` over its last quarter.  Periods are multiples of
  the integration step, so the result is resolved to that step.
* **linearisation** — the loop with an exact estimate (psi_hat = psi, the
  ideal the proof aims at), no switching term and no disturbance, frozen at
  a point of the reference (dphi_d = ddphi_d = 0 there): u_k = psi(x_k) + K s(x_k)
  held over the period, M ddphi = u_k - C dphi - G - F_viscous.  The map over one
  period is integrated by RK4 in CasADi, differentiated exactly at the
  equilibrium, and the period where its spectral radius reaches 1 is found by
  bisection.
"""

from __future__ import annotations

import dataclasses
from dataclasses import asdict, dataclass
from typing import Any

import casadi as ca
import numpy as np

from assc_verify.control.laws import Controller, make_controller
from assc_verify.control.ops import CASADI
from assc_verify.integrate import rk4_step
from assc_verify.robots.scorbot.params import PaperParameters
from assc_verify.simulation.reference import run_reference
from assc_verify.simulation.result import DivergenceError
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

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _stable_run(controller: Controller, period: float, base: Scenario, e_tol: float) -> bool:
    sc = dataclasses.replace(base, control_period=period)
    try:
        r = run_reference(controller, sc)
    except DivergenceError:
        return False
    tail = r.t >= 0.75 * sc.duration
    return bool(np.all(np.isfinite(r.e)) and np.abs(r.e[tail]).max() < e_tol)


def simulated_limit(
    controller: Controller, *, horizon: float = 1.0, step: float = 5e-5, max_period: float = 0.02, e_tol: float = 0.1
) -> tuple[float, float]:
    """(largest stable period, smallest unstable period) by bisection on multiples of ``step`` [s]."""
    base = Scenario(duration=horizon, step=step, log_interval=0.01)
    lo, hi = 1, int(round(max_period / step))
    if not _stable_run(controller, lo * step, base, e_tol):
        return 0.0, lo * step
    if _stable_run(controller, hi * step, base, e_tol):
        return hi * step, float("inf")
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if _stable_run(controller, mid * step, base, e_tol):
            lo = mid
        else:
            hi = mid
    return lo * step, hi * step


_MAPS: dict[tuple[Any, ...], ca.Function] = {}


def _sampled_map(controller: Controller, params: PaperParameters, substeps: int = 8) -> ca.Function:
    """(x, Tc, phid) -> d x(Tc) / d x for one held period, x = (phi, dphi), reference frozen at phid (rates zero).

    Built once per controller (its gains included) and parameter set: the frozen reference point is
    an input, so the bisection and the figure's curve reuse one function instead of rebuilding it.
    """
    key = (type(controller), repr(controller), tuple(params.as_vector()), substeps)
    if key in _MAPS:
        return _MAPS[key]
    x = ca.SX.sym("x", 6)
    Tc = ca.SX.sym("Tc")
    ph_d = ca.SX.sym("phid", 3)
    p = ca.DM(params.as_vector())
    zero = ca.DM.zeros(3)
    ref = (ph_d, zero, zero)
    g = controller.gain_values(ca.DM(controller.gain_vector()))
    phi, dphi = x[0:3], x[3:6]
    _, _, extra = controller.law(CASADI, g, phi, dphi, ref, controller.initial_weights(phi.shape[0]), p)
    M, C, G, F = CASADI.model(phi, dphi, p)
    L2 = controller.surface_gain
    if L2 is None:
        from assc_verify.errors import OptionError

        raise OptionError("controller", controller.name, "has no sliding surface; the linearised limit is for its laws")
    z = extra.get("z", ref[0] - phi)
    dz = extra.get("dz", -dphi)
    s = extra.get("s", -dphi + L2 * (ref[0] - phi))
    viscous = ca.DM(params.kappa()[7:10]) * dphi
    psi = ca.mtimes(M, L2 * dz) + ca.mtimes(C, L2 * z) + G + viscous
    u = psi + g.K * s

    def f(xx: Any) -> Any:
        ph, dph = xx[0:3], xx[3:6]
        Mx, Cx, Gx, _ = CASADI.model(ph, dph, p)
        vis = ca.DM(params.kappa()[7:10]) * dph
        return ca.vertcat(dph, ca.solve(Mx, u - ca.mtimes(Cx, dph) - Gx - vis))

    h = Tc / substeps
    xx = x
    for _ in range(substeps):
        xx = rk4_step(f, xx, h)
    _MAPS[key] = ca.Function("sampled_map_jac", [x, Tc, ph_d], [ca.jacobian(xx, x)])
    return _MAPS[key]


def spectral_radius(controller: Controller, period: float, params: PaperParameters, points: np.ndarray) -> float:
    """Largest spectral radius of the linearised sampled loop over the reference points (N, 3)."""
    worst = 0.0
    f = _sampled_map(controller, params)
    for phid in points:
        J = np.asarray(f(np.concatenate([phid, np.zeros(3)]), period, phid))
        worst = max(worst, float(np.abs(np.linalg.eigvals(J)).max()))
    return worst


def linearised_limit(
    controller: Controller, params: PaperParameters | None = None, *, points: int = 4, max_period: float = 0.02
) -> float:
    """Largest period with spectral radius < 1 at every frozen reference point (bisection, 1e-7 s)."""
    p = params or PaperParameters()
    tr = sample_trajectory(duration=50.0, rate=points / 50.0)
    pts = tr.phi[:points]
    lo, hi = 1e-6, max_period
    if spectral_radius(controller, hi, p, pts) < 1.0:
        return hi
    while hi - lo > 1e-7:
        mid = 0.5 * (lo + hi)
        if spectral_radius(controller, mid, p, pts) < 1.0:
            lo = mid
        else:
            hi = mid
    return lo


def sampled_limit(name: str, *, horizon: float = 1.0, step: float = 5e-5, paper_period: float = 0.01) -> SampledLimit:
    """Both routes for one controller (``assc`` or ``asc``)."""
    c = make_controller(name)
    sim, unstable = simulated_limit(c, horizon=horizon, step=step)
    lin = linearised_limit(c)
    tr = sample_trajectory(duration=50.0, rate=4 / 50.0)
    pts = tr.phi[:4]
    rho = spectral_radius(c, paper_period, PaperParameters(), pts)
    curve = tuple(spectral_radius(c, float(T), PaperParameters(), pts) for T in RADIUS_PERIODS)
    return SampledLimit(name, sim, unstable, lin, horizon, step, rho, tuple(map(float, RADIUS_PERIODS)), curve)


RADIUS_PERIODS = np.geomspace(5e-5, 2e-2, 25)
"""Control periods of the spectral-radius curve [s]."""
