"""The UUB argument of Sec. 2.4 on another robot: the constants and a search for a counterexample, n joints.

The same quantities as for the Scorbot (:mod:`assc_verify.stability.constants`), from the one closed loop
(:class:`~assc_verify.stability.lyapunov.ClosedLoop`: L = s^T M s / 2 + ||W~||_F^2 / (2F) and its exact
derivative, built from the robot's own dynamics model and the n-joint ASSC law along the robot's reference):

* the constants by :func:`~assc_verify.stability.constants.uub_constants`, the paper's own computation
  for n joints: the ideal weights W by least squares of psi (eq. 4) on h(x) over the operating domain
  (:class:`~assc_verify.stability.constants.Domain`, its time span the reference's period), Wm = ||W||_F,
  eps_m the largest residual on the sample and after a bounded local search, b_d = a sqrt(n),
  beta = eps_m + b_d, eta1 = k Wm^2 / (4K), eta2 = Wm;
* the claim "dL/dt < 0 outside the bounds" tried at random states outside
  them (||s|| > eta1 or ||W~|| > eta2), with the proof's constant beta and with
  the fuzzy beta the controller runs.

The counterexample search of the paper's robot (:func:`~assc_verify.stability.search.find_counterexample`)
takes the same closed loop and constants on any robot.
"""

from __future__ import annotations

import dataclasses
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from assc_verify._check import integer
from assc_verify.control.laws import ASSC
from assc_verify.kinematics.references import FourierReference
from assc_verify.simulation.scenario import Scenario
from assc_verify.stability.constants import Domain, uub_constants
from assc_verify.stability.lyapunov import ClosedLoop

if TYPE_CHECKING:
    from assc_verify.robot import Robot

Array = NDArray[np.float64]


@dataclass(frozen=True)
class RobotStability:
    """The UUB constants on a robot and what the counterexample search found.

    Attributes:
        robot, n: the robot.
        Wm, eps_m, b_d, beta_proof, beta_range, eta1, eta2: as in Sec. 2.4 (N m, units of W, s in rad/s).
        beta_condition: the fuzzy beta's largest value reaches beta = eps_m + b_d.
        samples, seed: the search's states.
        outside: states drawn outside the bounds.
        increasing_proof: of those, how many have dL/dt > 0 with the proof's constant beta.
        increasing_fuzzy: the same with the fuzzy beta.
        worst_dLdt_proof, worst_dLdt_fuzzy: the largest dL/dt outside the bounds [W, i.e. J/s].
        worst_state: where the proof's worst case is (t, ||s||, ||W~||).
        domain: the operating domain.
    """

    robot: str
    n: int
    Wm: float
    eps_m: float
    b_d: float
    beta_proof: float
    beta_range: tuple[float, float]
    eta1: float
    eta2: float
    beta_condition: bool
    samples: int
    seed: int
    outside: int
    increasing_proof: int
    increasing_fuzzy: int
    worst_dLdt_proof: float
    worst_dLdt_fuzzy: float
    worst_state: dict[str, float]
    domain: dict[str, float]
    refined_dLdt_proof: float = float("nan")
    refined_dLdt_fuzzy: float = float("nan")

    @property
    def decrease_holds(self) -> bool:
        """No state outside the bounds, sampled or locally maximised, has dL/dt > 0 with the proof's beta."""
        return self.increasing_proof == 0 and not self.refined_dLdt_proof > 0

    @property
    def decrease_holds_fuzzy(self) -> bool:
        """The same with the fuzzy beta the controller runs."""
        return self.increasing_fuzzy == 0 and not self.refined_dLdt_fuzzy > 0

    def to_dict(self) -> dict[str, Any]:
        return {
            **asdict(self),
            "decrease_holds": self.decrease_holds,
            "decrease_holds_fuzzy": self.decrease_holds_fuzzy,
        }


def robot_stability(
    robot: Robot,
    reference: FourierReference,
    controller: ASSC | None = None,
    *,
    domain: Domain | None = None,
    scenario: Scenario | None = None,
    samples: int = 4000,
    seed: int = 0,
    starts: int = 6,
) -> RobotStability:
    """Constants and counterexample search (module docstring) for n-joint ASSC on ``robot``."""
    integer("samples", samples, 10, 10_000_000)
    integer("seed", seed, 0)
    cl = ClosedLoop(controller or ASSC(), robot=robot, reference=reference)
    c, g, n, nw = cl.controller, cl.controller.gains, cl.n, cl.nw
    dom, sc = dataclasses.replace(domain or Domain(), t_max=reference.period), scenario or Scenario()
    consts = uub_constants(cl, dom, sc, seed=seed)
    W, eps_m, b_d, Wm = consts.W_array, consts.eps_m, consts.b_d, consts.Wm
    beta_proof, eta1, eta2 = consts.beta_proof, consts.eta1, consts.eta2
    assert W is not None  # set by uub_constants
    rng = np.random.default_rng([seed, 1])  # the search's own draws, apart from the fit's
    beta_range = c.fuzzy.beta_range(g.K2)
    # the search: states in the domain, weight errors up to 3 eta2 in random directions, disturbances in the box
    ts = rng.uniform(0.0, reference.period, samples)
    es = rng.uniform(-dom.e_max, dom.e_max, (samples, n))
    des = rng.uniform(-dom.de_max, dom.de_max, (samples, n))
    # half of the weight errors lean towards W itself, where the sigma-modification term k ||s|| <W~, W - W~>
    # vanishes at ||W~|| = Wm and cannot outweigh the residual (a random direction almost never finds that)
    d = rng.standard_normal((samples, nw))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    lean = rng.uniform(0.0, 1.0, samples) * (np.arange(samples) % 2 == 0)
    d = lean[:, None] * (W / max(Wm, 1e-300))[None, :] + (1.0 - lean[:, None]) * d
    d *= (rng.uniform(0.0, 3.0, samples) * eta2 / np.linalg.norm(d, axis=1))[:, None]
    What = W[None, :] - d
    a = sc.disturbance_amplitude if sc.disturbance != "none" else 0.0
    taud = rng.uniform(-a, a, (samples, n))
    rp = cl.evaluate(ts, es, des, What, taud, W, beta=beta_proof)
    rf = cl.evaluate(ts, es, des, What, taud, W, beta=None)
    out = (rp["s_norm"] > eta1) | (rp["Wt_norm"] > eta2)
    inc_p = out & (rp["dLdt"] > 0)
    inc_f = out & (rf["dLdt"] > 0)
    k = int(np.argmax(np.where(out, rp["dLdt"], -np.inf))) if out.any() else 0
    box = (dom.e_max, dom.de_max, a)
    refined = {
        name: _refine(cl, W, d, ts, es, des, taud, r["dLdt"], out, beta, box, eta1, eta2, starts)
        for name, r, beta in (("proof", rp, beta_proof), ("fuzzy", rf, None))
    }
    return RobotStability(
        robot=robot.name,
        n=n,
        Wm=Wm,
        eps_m=eps_m,
        b_d=b_d,
        beta_proof=beta_proof,
        beta_range=(float(beta_range[0]), float(beta_range[1])),
        eta1=float(eta1),
        eta2=float(eta2),
        beta_condition=bool(beta_range[1] >= beta_proof),
        samples=int(samples),
        seed=int(seed),
        outside=int(out.sum()),
        increasing_proof=int(inc_p.sum()),
        increasing_fuzzy=int(inc_f.sum()),
        worst_dLdt_proof=float(rp["dLdt"][out].max()) if out.any() else float("nan"),
        worst_dLdt_fuzzy=float(rf["dLdt"][out].max()) if out.any() else float("nan"),
        worst_state={"t": float(ts[k]), "s_norm": float(rp["s_norm"][k]), "Wt_norm": float(rp["Wt_norm"][k])},
        refined_dLdt_proof=refined["proof"],
        refined_dLdt_fuzzy=refined["fuzzy"],
        domain={k2: float(getattr(dom, k2)) for k2 in ("e_max", "de_max", "samples", "fit_rcond")},
    )


def _refine(
    cl: ClosedLoop,
    W: Array,
    d: Array,
    ts: Array,
    es: Array,
    des: Array,
    taud: Array,
    dLdt: Array,
    outside: NDArray[np.bool_],
    beta: float | None,
    box: tuple[float, float, float],
    eta1: float,
    eta2: float,
    starts: int,
) -> float:
    """Largest dL/dt outside the bounds found by Powell's method from the ``starts`` best sampled states.

    The variables are e, de and tau_d (clipped into the domain) and the length of the weight error
    (in [eta2, 3 eta2], so every point searched is outside the bounds); its direction is the start's.
    """
    from scipy.optimize import minimize

    n = cl.n
    e_max, de_max, a = box
    order = np.argsort(np.where(outside, dLdt, -np.inf))[::-1][:starts]
    best = float("-inf")
    for i in order:
        if not outside[i]:
            continue
        direction = d[i] / max(np.linalg.norm(d[i]), 1e-300)

        def unpack(y: Array) -> tuple[Array, Array, Array, float]:
            e = np.clip(y[:n], -e_max, e_max)
            de = np.clip(y[n : 2 * n], -de_max, de_max)
            td = np.clip(y[2 * n : 3 * n], -a, a)
            r = float(np.clip(y[-1], eta2 * (1 + 1e-9), 3 * eta2))
            return e, de, td, r

        def f(y: Array, t: float = float(ts[i]), u: Array = direction) -> float:
            e, de, td, r = unpack(y)
            out = cl.evaluate(np.array([t]), e[None], de[None], (W - r * u)[None], td[None], W, beta=beta)
            return -float(out["dLdt"][0])

        y0 = np.concatenate([es[i], des[i], taud[i], [max(np.linalg.norm(d[i]), eta2 * 1.001)]])
        res = minimize(f, y0, method="Powell", options={"maxfev": 1500, "xtol": 1e-6, "ftol": 1e-9})
        best = max(best, -float(res.fun), float(dLdt[i]))
    return best
