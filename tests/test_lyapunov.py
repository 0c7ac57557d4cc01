"""Every output of the compiled closed loop against the same quantity computed by NumPy.

ClosedLoop builds L, dL/dt and the two sides of the proof's equations in one CasADi function.
Here each output is recomputed at random states from its definition with the NumPy law, the
closed form (eq. 18) and the Newton IK's reference, and must agree to rounding (1e-10 relative;
the fuzzy beta goes through the same lookup table on both sides).
"""

from __future__ import annotations

import numpy as np
import pytest

from assc_verify.control import make_controller
from assc_verify.control.ops import NUMPY
from assc_verify.robots.scorbot.closed_form import SymbolicPaperModel, coriolis_matrix, friction, gravity, mass_matrix
from assc_verify.robots.scorbot.dynamics import PaperDynamics
from assc_verify.robots.scorbot.params import PaperParameters
from assc_verify.robots.scorbot.reference import paper_circle
from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.stability import ClosedLoop
from assc_verify.trajectory import sample_trajectory

PAPER_CENTRES = (-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5)  # Sec. 3.1, broadcast over the input

P = PaperParameters()
C = make_controller("assc")
G = C.gains
RNG = np.random.default_rng(21)
N = 6
TIMES = np.array([0.0, 3.7, 12.5, 21.0, 33.3, 47.9])
E = RNG.uniform(-0.02, 0.02, (N, 3))
DE = RNG.uniform(-0.2, 0.2, (N, 3))
W_HAT = 0.5 * RNG.normal(size=(N, 21))
W_ID = RNG.normal(size=21)
TAU_D = RNG.uniform(-0.5, 0.5, (N, 3))


@pytest.fixture(scope="module")
def loop() -> ClosedLoop:
    return ClosedLoop(robot=scorbot())


@pytest.fixture(scope="module")
def ref():
    """phi_d and its rates at TIMES from the Newton IK (independent of the closed-form IK in the loop)."""
    out = []
    for t in TIMES:
        tr = sample_trajectory(paper_circle(), duration=max(t, 0.01), rate=100.0 if t == 0 else 1 / t, robot=scorbot())
        k = 0 if t == 0 else -1
        out.append((tr.phi[k], tr.dphi[k], tr.ddphi[k]))
    return out


def _by_hand(k: int, ref, beta_const: float | None):
    phid, dphid, ddphid = ref[k]
    phi, dphi = phid - E[k], dphid - DE[k]
    g = C.gain_values(C.gain_vector())
    tau, dW, ex = C.law(NUMPY.with_model(PaperDynamics()), g, phi, dphi, (phid, dphid, ddphid), W_HAT[k], P.as_vector())
    s, z, dz = ex["s"], ex["z"], ex["dz"]
    beta = ex["beta"] if beta_const is None else beta_const
    tau = tau + (beta - ex["beta"]) * np.sign(s)
    M, Cm, Gv, F = mass_matrix(phi, P), coriolis_matrix(phi, dphi, P), gravity(phi, P), friction(dphi, P)
    ddphi = np.linalg.solve(M, tau - TAU_D[k] - Cm @ dphi - Gv - F)
    sdot = ddphid - ddphi + G.L2 * dz
    Mdot = np.asarray(SymbolicPaperModel().function("dMdt")(phi, dphi, P.as_vector()))
    x = np.concatenate([z, dz, phid, dphid, ddphid])
    h = np.exp(-np.array([np.sum((x - c) ** 2) for c in PAPER_CENTRES]) / G.b**2)
    psi = M @ (ddphid + G.L2 * dz) + Cm @ (dphid + G.L2 * z) + Gv + F
    Wt = (W_ID - W_HAT[k]).reshape(7, 3, order="F")
    L = 0.5 * s @ M @ s + 0.5 * np.sum(Wt**2) / G.F
    dLdt = s @ M @ sdot + 0.5 * s @ Mdot @ s - np.sum(Wt * dW.reshape(7, 3, order="F")) / G.F
    eps = psi - W_ID.reshape(7, 3, order="F").T @ h
    return {"L": L, "dLdt": dLdt, "s": s, "h": h, "psi": psi, "eps": eps, "beta": beta, "Msdot": M @ sdot,
            "s_norm": np.linalg.norm(s), "Wt_norm": np.linalg.norm(Wt), "Cs": Cm @ s, "tau": tau}  # fmt: skip


@pytest.mark.parametrize("beta_const", [None, 0.8])
def test_every_output_against_numpy(loop: ClosedLoop, ref, beta_const) -> None:
    out = loop.evaluate(TIMES, E, DE, W_HAT, TAU_D, W_ID, beta=beta_const)
    for k in range(N):
        hand = _by_hand(k, ref, beta_const)
        for key in ("L", "dLdt", "s", "h", "psi", "eps", "beta", "Msdot", "s_norm", "Wt_norm"):
            got = out[key][k]
            np.testing.assert_allclose(got, hand[key], rtol=1e-8, atol=1e-10, err_msg=f"{key} at t={TIMES[k]}")


def test_the_lean_path_gives_the_same_lyapunov_values(loop: ClosedLoop) -> None:
    full = loop.evaluate(TIMES, E, DE, W_HAT, TAU_D, W_ID)
    lean = loop.lyapunov(TIMES, E, DE, W_HAT, TAU_D, W_ID)
    for key in ("L", "dLdt", "s_norm", "Wt_norm"):
        np.testing.assert_allclose(lean[key], full[key], rtol=1e-14, atol=1e-16)


def test_the_proofs_algebra(loop: ClosedLoop, ref) -> None:
    """Eq. (4) holds exactly (M ds/dt = -C s - tau + psi + tau_d); the printed (10) differs from the
    corrected one by exactly 2 C s; the corrected (14) is dL/dt; the two forms of (15) are one
    expression (completing the square)."""
    Wm = 1.7
    out = loop.evaluate(TIMES, E, DE, W_HAT, TAU_D, W_ID, beta=0.8, Wm=Wm)
    for k in range(N):
        hand = _by_hand(k, ref, 0.8)
        np.testing.assert_allclose(out["eq4_rhs"][k], out["Msdot"][k], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(out["eq10_printed"][k] - out["eq10_corrected"][k], 2 * hand["Cs"], atol=1e-9)
        np.testing.assert_allclose(out["eq14_corrected"][k], out["dLdt"][k], rtol=1e-8, atol=1e-9)
        sn, wn = hand["s_norm"], hand["Wt_norm"]
        bound = -G.K * sn**2 + G.k * sn * wn * (Wm - wn)
        np.testing.assert_allclose(out["eq15_bound"][k], bound, rtol=1e-12)
        np.testing.assert_allclose(out["eq15_equality"][k], bound, rtol=1e-9, atol=1e-12)
        last = hand["eps"] + TAU_D[k] - 0.8 * np.sign(hand["s"])
        np.testing.assert_allclose(out["eq14_last_term"][k], last, rtol=1e-9, atol=1e-12)


def test_a_closed_loop_for_other_gains_uses_them() -> None:
    """The gains are built into the loop: a loop with K = 50 gives a different dL/dt at the same state."""
    from assc_verify.control.laws import ASSC, ASSCGains

    other = ClosedLoop(controller=ASSC(gains=ASSCGains(K=50.0)), robot=scorbot())
    a = ClosedLoop(robot=scorbot()).lyapunov(TIMES, E, DE, W_HAT, TAU_D, W_ID)["dLdt"]
    b = other.lyapunov(TIMES, E, DE, W_HAT, TAU_D, W_ID)["dLdt"]
    assert np.abs(a - b).max() > 1e-3 * np.abs(a).max()


def test_a_zero_switching_gain_is_used_as_zero_not_as_the_fuzzy_one(loop: ClosedLoop) -> None:
    """beta = 0 is a constant gain like any other (the UUB constants evaluate psi with it)."""
    out = loop.evaluate(TIMES[:2], E[:2], DE[:2], W_HAT[:2], TAU_D[:2], W_ID, beta=0.0)
    assert np.all(out["beta"] == 0.0)
    fuzzy = loop.evaluate(TIMES[:2], E[:2], DE[:2], W_HAT[:2], TAU_D[:2], W_ID)
    assert np.all(fuzzy["beta"] > 0.0)


def test_on_the_sliding_surface_the_last_term_is_eps_plus_the_disturbance(loop: ClosedLoop) -> None:
    """At e = de = 0, s = 0 exactly and sgn(s) = 0: the switching term vanishes (no 0 * inf, no 0 / 0)."""
    z = np.zeros((1, 3))
    out = loop.evaluate(TIMES[1:2], z, z, W_HAT[1], TAU_D[1:2], W_ID, beta=0.8)
    assert np.all(out["s"] == 0.0)
    assert np.allclose(out["eq14_last_term"], out["eps"] + TAU_D[1:2], rtol=1e-14, atol=1e-15)


def test_outputs_are_state_major_for_one_state_too(loop: ClosedLoop) -> None:
    out = loop.evaluate(TIMES[:1], E[:1], DE[:1], W_HAT[0], TAU_D[:1], W_ID)
    assert out["L"].shape == (1,) and out["eps"].shape == (1, 3) and out["h"].shape == (1, 7)
    many = loop.evaluate(TIMES, E, DE, W_HAT, TAU_D, W_ID)
    assert many["L"].shape == (N,) and many["eps"].shape == (N, 3)


def test_the_default_Wm_is_the_norm_of_the_first_ideal_weights(loop: ClosedLoop) -> None:
    """With one W per state and no Wm, eq. (15) is evaluated with ||W|| of the first state's W."""
    Ws = np.vstack([W_ID, 2.0 * W_ID])
    out = loop.evaluate(TIMES[:2], E[:2], DE[:2], W_HAT[:2], TAU_D[:2], Ws)
    given = loop.evaluate(TIMES[:2], E[:2], DE[:2], W_HAT[:2], TAU_D[:2], Ws, Wm=float(np.linalg.norm(W_ID)))
    assert np.array_equal(out["eq15_bound"], given["eq15_bound"])


def test_the_closed_loop_says_whether_it_runs_compiled(loop: ClosedLoop) -> None:
    assert loop.compiled is True  # a C compiler is on every machine the tests run on
