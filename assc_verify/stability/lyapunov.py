"""The Lyapunov function (12) and its exact derivative along the true closed loop.

At a state (t, e, de, W_hat, tau_d) the library computes, with the robot's
dynamics model (eq. 18 on the paper's robot; any robot's CasADi model), the
real ASSC law for its n joints (the same code the simulations run) and the
ideal weights W:

    phi = phi_d(t) - e,   dphi = dphi_d(t) - de
    tau = W_hat^T h(x) + K s + beta sgn(s)                       (9)
    M ddphi = tau - tau_d - C dphi - G - F                        (1)
    ds/dt = ddphi_d - ddphi + L2 dz
    dW_hat/dt = F h s^T - k F ||s|| W_hat                         (11)
    L = s^T M s / 2 + tr(W~^T W~) / (2 F),   W~ = W - W_hat       (12)
    dL/dt = s^T M ds/dt + s^T (dM/dt) s / 2 - tr(W~^T dW_hat/dt) / F

(the loop built by :func:`assc_verify.control.closed_loop.closed_loop`, the one the compiled engine steps)
and, for checking the displayed steps, the two sides of eqs. (4), (10),
(14) and (15) as printed and as corrected.  ``beta`` is either the fuzzy
gain (the controller the paper runs) or a constant (the proof's
beta = eps_m + b_d).  One CasADi function holds all of it; mapped over N
states and compiled (:mod:`assc_verify.compiled`), it evaluates many states
per call.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from assc_verify.compiled import SampleMap, compile_function
from assc_verify.control.closed_loop import closed_loop
from assc_verify.control.laws import ASSC, CENTRES, rbf
from assc_verify.control.laws import psi as eq4_psi
from assc_verify.control.ops import CASADI, CasadiOps
from assc_verify.kinematics.references import reference_source
from assc_verify.robot import Robot, require_robot

Array = NDArray[np.float64]
OUTPUTS = (
    "L", "dLdt", "s", "s_norm", "Wt_norm", "eps", "psi", "h", "Msdot",
    "eq4_rhs", "eq10_printed", "eq10_corrected", "eq14_corrected", "eq14_last_term", "eq15_bound", "eq15_equality",
    "beta",
)  # fmt: skip


def mass_rate(model: Any, phi: Any, dphi: Any, theta: Any) -> Any:
    """dM/dt = sum_k dM/dphi_k dphi_k of a dynamics model along (phi, dphi) (SX), by CasADi's jtimes on M of
    fresh symbols, so that it is exact whatever expressions phi and dphi are."""
    n = model.n
    xs, vs = ca.SX.sym("x", n), ca.SX.sym("v", n)
    Ms = model.casadi_terms(xs, vs, theta).M
    return ca.Function("Mdot", [xs, vs], [ca.horzcat(*[ca.jtimes(Ms[:, j], xs, vs) for j in range(n)])])(phi, dphi)


class _GainInput(CasadiOps):
    """The CasADi backend with the fuzzy gain replaced by a given expression
    (:meth:`ClosedLoop.gain_input_function`)."""

    def __init__(self, dynamics: Any, beta: Any) -> None:
        self.dynamics = dynamics
        self.beta = beta

    def fuzzy(self, gain: Any, s_norm: Any, K1: Any, K2: Any) -> Any:  # type: ignore[override]
        return self.beta


@dataclass
class ClosedLoop:
    """The exact closed-loop quantities of n-joint ASSC on a robot, at batches of states.

    Args:
        controller: the ASSC controller (gains, fuzzy shapes).
        robot: the plant and the nominal model: its dynamics model with its nominal parameters (keyword only; eq.
            (18) on the paper's robot).
        reference: the joint reference (default the robot's own path through
            :func:`~assc_verify.kinematics.references.reference_source`: eq. (19) by the closed-form IK on the
            paper's robot).
    """

    controller: ASSC = field(default_factory=ASSC)
    robot: Robot = field(kw_only=True)
    reference: Any = None

    def __post_init__(self) -> None:
        self.robot = robot = require_robot(self.robot)
        if self.reference is None:
            self.reference = reference_source(robot, None)
        c = self.controller
        self.n = robot.n
        self.nw = c.weight_count(self.n)
        inputs, out = self._expressions(fuzzy=True)
        name = "assc_closed_loop" if self.n == 3 else f"assc_{self.n}dof_closed_loop"
        self._fn = ca.Function(name, inputs, [out[k] for k in OUTPUTS])
        self._compiled = compile_function(self._fn)
        L, dLdt, sn, wn = (out[k] for k in ("L", "dLdt", "s_norm", "Wt_norm"))
        lean = ca.Function(name.replace("closed_loop", "lyapunov"), inputs, [L, dLdt, sn, wn])
        self._lean = compile_function(lean)
        self._maps: dict[tuple[str, int], SampleMap] = {}
        self._gain_input: ca.Function | None = None

    def gain_input_function(self) -> ca.Function:
        """L, dL/dt, ||s|| and ||W~||_F as an SX function of the stacked state x = (t, e, de, W_hat, tau_d), the
        ideal weights W and the switching gain beta, which is an input here (the law's fuzzy gain replaced by
        it, so that the expression has no lookup table: the certified bounds evaluate it on intervals, with the
        fuzzy gain's range as beta's)."""
        if self._gain_input is None:
            inputs, out = self._expressions(fuzzy=False)
            t, e, de, What, tau_d, Wid, beta_c, _ = inputs
            x = ca.vertcat(t, e, de, What, tau_d)
            outs = [out[k] for k in ("L", "dLdt", "s_norm", "Wt_norm")]
            f = ca.Function(
                "assc_lyapunov_gain", [x, Wid, beta_c], outs, ["x", "W", "beta"], ["L", "dLdt", "s_norm", "Wt_norm"]
            )
            self._gain_input = f
        return self._gain_input

    def _expressions(self, fuzzy: bool) -> tuple[list[Any], dict[str, Any]]:
        """The symbolic inputs and outputs; ``fuzzy=False`` builds the law with beta_c as its gain."""
        robot, c = self.robot, self.controller
        g = c.gains
        n, nw = self.n, self.nw
        m = len(CENTRES)
        model = robot.dynamics
        theta = ca.DM(model.nominal)
        t = ca.SX.sym("t")
        e, de, tau_d = ca.SX.sym("e", n), ca.SX.sym("de", n), ca.SX.sym("tau_d", n)
        What, Wid = ca.SX.sym("W_hat", nw), ca.SX.sym("W", nw)
        beta_c = ca.SX.sym("beta_c")  # < 0: use the fuzzy gain
        Wm = ca.SX.sym("Wm")
        phid, dphid, ddphid = self.reference.function()(t, ca.DM(self.reference.vector()))
        phi, dphi = phid - e, dphid - de
        gm = c.gain_values(ca.DM(c.gain_vector()))
        ops = CASADI.with_model(model) if fuzzy else _GainInput(model, beta_c)

        def gain(out: Any) -> Any:
            """The fuzzy gain, or beta_c where it is >= 0 (the proof's constant gain)."""
            return ca.if_else(beta_c >= 0, beta_c, out.signals["beta"]) if fuzzy else beta_c

        def command(out: Any) -> Any:
            sig = out.signals
            return out.command + (gain(out) - sig["beta"]) * ca.sign(sig["s"]) if fuzzy else out.command

        closed = closed_loop(
            c, ops, gm, phi, dphi, (phid, dphid, ddphid), What, theta, disturbance=tau_d, command=command
        )
        law, tau, (M, C, G, F), ddphi = closed.law, closed.command, closed.terms, closed.ddphi
        ex = law.signals
        s, z, dz, beta = ex["s"], ex["z"], ex["dz"], gain(law)
        sdot = ddphid - ddphi + g.L2 * dz
        Mdot = mass_rate(model, phi, dphi, theta)
        x = ca.vertcat(z, dz, phid, dphid, ddphid)
        h = rbf(CASADI, x, CENTRES, g.b)
        psi = eq4_psi(ca.mtimes, M, C, G, F, dphid, ddphid, z, dz, g.L2)
        Wm_hat, Wm_id = ca.reshape(What, m, n), ca.reshape(Wid, m, n)
        Wt = Wm_id - Wm_hat
        eps = psi - ca.mtimes(Wm_id.T, h)
        dWm = ca.reshape(law.weight_rate, m, n)
        L = 0.5 * ca.mtimes([s.T, M, s]) + 0.5 * ca.sumsqr(Wt) / g.F
        dLdt = ca.mtimes([s.T, M, sdot]) + 0.5 * ca.mtimes([s.T, Mdot, s]) - ca.dot(Wt, dWm) / g.F
        sn = ca.norm_2(s)
        wn = ca.norm_fro(Wt)
        K = g.K
        last = eps + tau_d - beta * ca.sign(s)  # the printed (14) adds this vector; the factor s^T is missing
        out = {
            "L": L,
            "dLdt": dLdt,
            "s": s,
            "s_norm": sn,
            "Wt_norm": wn,
            "eps": eps,
            "psi": psi,
            "h": h,
            "Msdot": ca.mtimes(M, sdot),
            "eq4_rhs": -ca.mtimes(C, s) - tau + psi + tau_d,
            "eq10_printed": ca.mtimes(-K * ca.DM.eye(n) + C, s) + ca.mtimes(Wt.T, h) + last,
            "eq10_corrected": -ca.mtimes(K * ca.DM.eye(n) + C, s) + ca.mtimes(Wt.T, h) + last,
            "eq14_corrected": -K * ca.dot(s, s) + g.k * sn * ca.dot(Wt, Wm_id - Wt) + ca.dot(s, last),
            "eq14_last_term": last,
            "eq15_bound": -K * sn**2 + g.k * sn * wn * (Wm - wn),
            "eq15_equality": -sn * (K * sn + g.k * (wn - Wm / 2) ** 2 - g.k * Wm**2 / 4),
            "beta": beta,
        }
        return [t, e, de, What, tau_d, Wid, beta_c, Wm], out

    @property
    def compiled(self) -> bool:
        """Whether the loop's functions run as compiled C (else CasADi's virtual machine)."""
        return self._compiled.compiled

    def evaluate(
        self,
        t: Any,
        e: Any,
        de: Any,
        W_hat: Any,
        tau_d: Any,
        W: Any,
        beta: float | None = None,
        Wm: float | None = None,
    ) -> dict[str, Array]:
        """Every output at N states.

        Args:
            t: (N,) [s].
            e: (N, n) [rad].
            de: (N, n) [rad/s].
            W_hat: (N, nw) or (nw,) (column-major, one column of the centres' weights per joint).
            tau_d: (N, n) [N m].
            W: as W_hat, the ideal weights.
            beta: constant switching gain [N m], None for the fuzzy gain.
            Wm: the bound ||W||_F used by eq. (15) (default ||W||_F).

        Returns:
            name -> array, (N,) for scalars, (N, k) for vectors.
        """
        return self._call("full", OUTPUTS, t, e, de, W_hat, tau_d, W, beta, Wm)

    def lyapunov(
        self, t: Any, e: Any, de: Any, W_hat: Any, tau_d: Any, W: Any, beta: float | None = None
    ) -> dict[str, Array]:
        """Only L, dL/dt, ||s|| and ||W~||_F at N states (the fast path; same arguments as :meth:`evaluate`)."""
        return self._call("lean", ("L", "dLdt", "s_norm", "Wt_norm"), t, e, de, W_hat, tau_d, W, beta, 0.0)

    def _call(
        self, which: str, names: tuple[str, ...], t: Any, e: Any, de: Any, W_hat: Any, tau_d: Any, W: Any,
        beta: float | None, Wm: float | None,
    ) -> dict[str, Array]:  # fmt: skip
        T = np.atleast_1d(np.asarray(t, dtype=float))
        n = T.size
        wm = float(np.linalg.norm(np.asarray(W, dtype=float).reshape(-1, self.nw)[0])) if Wm is None else Wm
        key = (which, n)
        if key not in self._maps:
            self._maps[key] = SampleMap((self._compiled if which == "full" else self._lean).function, n)
        res = self._maps[key](T, e, de, W_hat, tau_d, W, -1.0 if beta is None else float(beta), wm)
        return dict(zip(names, res, strict=True))
