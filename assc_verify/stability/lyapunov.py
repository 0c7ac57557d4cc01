"""The Lyapunov function (12) and its exact derivative along the true closed loop.

At a state (t, e, de, W_hat, tau_d) the library computes, with the real model
(eq. 18), the real ASSC law (the same code the simulations run) and the ideal
weights W:

    phi = phi_d(t) - e,   dphi = dphi_d(t) - de
    tau = W_hat^T h(x) + K s + beta sgn(s)                       (9)
    M ddphi = tau - tau_d - C dphi - G - F                        (1)
    ds/dt = ddphi_d - ddphi + L2 dz
    dW_hat/dt = F h s^T - k F ||s|| W_hat                         (11)
    L = s^T M s / 2 + tr(W~^T W~) / (2 F),   W~ = W - W_hat       (12)
    dL/dt = s^T M ds/dt + s^T (dM/dt) s / 2 - tr(W~^T dW_hat/dt) / F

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
from assc_verify.control.laws import ASSC, CENTRES, rbf
from assc_verify.control.laws import psi as eq4_psi
from assc_verify.control.ops import CASADI
from assc_verify.kinematics.references import circle_reference_function, circle_vector
from assc_verify.model.closed_form import SymbolicPaperModel
from assc_verify.params import PaperParameters
from assc_verify.trajectory import paper_circle

Array = NDArray[np.float64]
OUTPUTS = (
    "L", "dLdt", "s", "s_norm", "Wt_norm", "eps", "psi", "h", "Msdot",
    "eq4_rhs", "eq10_printed", "eq10_corrected", "eq14_corrected", "eq14_last_term", "eq15_bound", "eq15_equality",
    "beta",
)  # fmt: skip


@dataclass
class ClosedLoop:
    """The exact closed-loop quantities of ASSC at batches of states.

    Args:
        controller: the ASSC controller (gains, fuzzy shapes).
        params: the plant's eq. (18) parameters (and the nominal ones).
    """

    controller: ASSC = field(default_factory=ASSC)
    params: PaperParameters = field(default_factory=PaperParameters)

    def __post_init__(self) -> None:
        c = self.controller
        g = c.gains
        t = ca.SX.sym("t")
        e, de, tau_d = ca.SX.sym("e", 3), ca.SX.sym("de", 3), ca.SX.sym("tau_d", 3)
        What, Wid = ca.SX.sym("W_hat", 21), ca.SX.sym("W", 21)
        beta_c = ca.SX.sym("beta_c")  # < 0: use the fuzzy gain
        Wm = ca.SX.sym("Wm")
        p = ca.DM(self.params.as_vector())
        ref = circle_reference_function()(t, ca.DM(circle_vector(paper_circle())), p, -1.0)
        phid, dphid, ddphid = ref
        phi, dphi = phid - e, dphid - de
        gm = c.gain_values(ca.DM(c.gain_vector()))
        tau_f, dW, ex = c.law(CASADI, gm, phi, dphi, (phid, dphid, ddphid), What, p)
        s, z, dz, beta_f = ex["s"], ex["z"], ex["dz"], ex["beta"]
        beta = ca.if_else(beta_c >= 0, beta_c, beta_f)
        tau = tau_f + (beta - beta_f) * ca.sign(s)
        M, C, G, F = CASADI.model(phi, dphi, p)
        ddphi = ca.solve(M, tau - tau_d - ca.mtimes(C, dphi) - G - F)
        sdot = ddphid - ddphi + g.L2 * dz
        Mdot = SymbolicPaperModel().function("dMdt")(phi, dphi, p)
        x = ca.vertcat(z, dz, phid, dphid, ddphid)
        h = rbf(CASADI, x, CENTRES, g.b)
        psi = eq4_psi(ca.mtimes, M, C, G, F, dphid, ddphid, z, dz, g.L2)
        Wm_hat, Wm_id = ca.reshape(What, 7, 3), ca.reshape(Wid, 7, 3)
        Wt = Wm_id - Wm_hat
        eps = psi - ca.mtimes(Wm_id.T, h)
        dWm = ca.reshape(dW, 7, 3)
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
            "eq10_printed": ca.mtimes(-K * ca.DM.eye(3) + C, s) + ca.mtimes(Wt.T, h) + last,
            "eq10_corrected": -ca.mtimes(K * ca.DM.eye(3) + C, s) + ca.mtimes(Wt.T, h) + last,
            "eq14_corrected": -K * ca.dot(s, s) + g.k * sn * ca.dot(Wt, Wm_id - Wt) + ca.dot(s, last),
            "eq14_last_term": last,
            "eq15_bound": -K * sn**2 + g.k * sn * wn * (Wm - wn),
            "eq15_equality": -sn * (K * sn + g.k * (wn - Wm / 2) ** 2 - g.k * Wm**2 / 4),
            "beta": beta,
        }
        inputs = [t, e, de, What, tau_d, Wid, beta_c, Wm]
        self._fn = ca.Function("assc_closed_loop", inputs, [out[k] for k in OUTPUTS])
        self._compiled = compile_function(self._fn)
        lean = ca.Function("assc_lyapunov", inputs, [L, dLdt, sn, wn])
        self._lean = compile_function(lean)
        self._maps: dict[tuple[str, int], SampleMap] = {}

    @property
    def compiled(self) -> bool:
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
            t: (N,) [s]; e, de: (N, 3) [rad, rad/s]; W_hat, W: (N, 21) or (21,) (column-major 7 x 3);
            tau_d: (N, 3) [N m]; beta: constant switching gain [N m], None for the fuzzy gain;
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
        wm = float(np.linalg.norm(np.asarray(W, dtype=float).reshape(-1, 21)[0])) if Wm is None else Wm
        key = (which, n)
        if key not in self._maps:
            self._maps[key] = SampleMap((self._compiled if which == "full" else self._lean).function, n)
        res = self._maps[key](T, e, de, W_hat, tau_d, W, -1.0 if beta is None else float(beta), wm)
        return dict(zip(names, res, strict=True))
