"""The one closed-loop builder (assc_verify.control.closed_loop) and the one search for dL/dt >= 0.

Two independent computations must agree in each test:

* the builder on CasADi (its SX expressions, CasADi's symbolic solve) against the builder on NumPy (the model's
  NumPy terms, LAPACK's solve), at random states of the paper's robot: to 1e-9 relative;
* the builder's acceleration against Pinocchio's ABA on a URDF robot (the reference engine's plant): to 1e-8
  relative;
* the compiled engine's step against RK4 on the builder's rate at the same state, to 1e-12 relative (the same
  expressions, compiled or not); the Lyapunov derivative against the chain rule on the builder's NumPy
  acceleration with dM/dt by central differences, to 1e-6 relative (the differences' error).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import strategies as st

from assc_verify.control import make_controller
from assc_verify.control.closed_loop import acceleration, closed_loop
from assc_verify.control.ops import CASADI, NUMPY
from assc_verify.plugins import resolve
from assc_verify.stability.search import search_states


@pytest.fixture(scope="module")
def scorbot():
    return resolve("scorbot")


def _state(rng, robot, controller):
    n = robot.n
    phi = robot.angle_map.phi_from_q(rng.uniform(-1.0, 1.0, n))
    dphi, ref = rng.normal(size=n), tuple(rng.normal(size=n) * 0.3 for _ in range(3))
    W = rng.normal(size=controller.weight_count(n)) * 0.5
    return phi, dphi, ref, W, rng.uniform(-0.5, 0.5, n)


def _casadi_loop(controller, robot, **kw):
    n, nw = robot.n, controller.weight_count(robot.n)
    phi, dphi, W, d = ca.SX.sym("phi", n), ca.SX.sym("dphi", n), ca.SX.sym("W", nw), ca.SX.sym("d", n)
    ref = tuple(ca.SX.sym(f"r{k}", n) for k in range(3))
    g = controller.gain_values(ca.DM(controller.gain_vector()))
    p = ca.DM(np.asarray(robot.dynamics.nominal, dtype=float))
    loop = closed_loop(controller, CASADI.with_model(robot.dynamics), g, phi, dphi, ref, W, p, disturbance=d, **kw)
    return ca.Function("loop", [phi, dphi, *ref, W, d], [loop.rate, loop.command])


@pytest.mark.parametrize("name", ["assc", "asc", "ctc", "pdg"])
def test_casadi_and_numpy_loops_agree(scorbot, name):
    """The same builder on the two backends: CasADi's expressions against NumPy's values, to 1e-9 relative."""
    ctrl = make_controller(name)
    f = _casadi_loop(ctrl, scorbot, limit=2.0)
    ops = NUMPY.with_model(scorbot.dynamics)
    g = ctrl.gain_values(ctrl.gain_vector())
    p = np.asarray(scorbot.dynamics.nominal, dtype=float)
    rng = np.random.default_rng(1)
    for _ in range(20):
        phi, dphi, ref, W, d = _state(rng, scorbot, ctrl)
        sym_rate, sym_tau = (np.asarray(v, dtype=float).ravel() for v in f(phi, dphi, *ref, W, d))
        num = closed_loop(ctrl, ops, g, phi, dphi, ref, W, p, disturbance=d, limit=2.0)
        assert np.abs(num.command).max() <= 2.0
        np.testing.assert_allclose(sym_tau, num.command, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(sym_rate, num.rate, rtol=1e-9, atol=1e-9 * np.abs(num.rate).max())


def test_acceleration_matches_pinocchio_aba():
    """The builder's plant against Pinocchio's ABA on the UR5's URDF model (no friction there): ddq of
    M ddq = tau - C dq - G - d, to 1e-8 relative; and the rotor term adds to M."""
    robot = resolve("ur5")
    n = robot.n
    model, data = robot.pinocchio_model, robot.pinocchio_model.createData()
    p = np.asarray(robot.dynamics.nominal, dtype=float)
    rng = np.random.default_rng(2)
    T = robot.angle_map.T
    for _ in range(10):
        q, dq, tau, d = rng.uniform(-2, 2, n), rng.normal(size=n), rng.normal(size=n) * 5, rng.normal(size=n)
        phi, dphi = T @ q, T @ dq
        terms = tuple(np.asarray(x, dtype=float) for x in robot.dynamics.numpy_terms(phi, dphi, p))
        ddphi = acceleration(NUMPY, terms, dphi, tau, d)
        ddq = pin.aba(model, data, q, dq, T.T @ (tau - d - terms[3]))
        np.testing.assert_allclose(ddphi, T @ ddq, rtol=1e-8, atol=1e-8 * np.abs(ddq).max())
        rotor = np.diag(rng.uniform(0.1, 1.0, n))
        with_rotor = acceleration(NUMPY, terms, dphi, tau, d, inertia=rotor)
        M, C, G, F = terms
        np.testing.assert_allclose((M + rotor) @ with_rotor, tau - d - C @ dphi - G - F, rtol=1e-9, atol=1e-9)


def test_compiled_step_reads_the_builder(scorbot):
    """The compiled engine's RK4 step against RK4 on the builder's rate (same plant, law and reference at the
    three stage times), at one state: to 1e-12 relative."""
    from assc_verify.integrate import rk4_step
    from assc_verify.simulation.compiled_engine import step_functions

    ctrl = make_controller("assc")
    n, nw = 3, ctrl.weight_count(3)
    step, _, _, _ = step_functions(ctrl, scorbot.dynamics)
    rng = np.random.default_rng(3)
    phi, dphi, ref, W, d = _state(rng, scorbot, ctrl)
    refs = [tuple(r + k * 0.01 for r in ref) for k in range(3)]  # the reference at t, t + h/2, t + h
    h, th = 2e-4, np.asarray(scorbot.dynamics.nominal, dtype=float)
    X = np.concatenate([phi, dphi, W, [0.0], *refs[0]])
    P = np.concatenate([[h], ctrl.gain_vector(), th, th, th, [1e9], [np.inf]])
    R = np.concatenate([*refs[1], *refs[2]])
    got = np.asarray(step(X, d, P, R), dtype=float).ravel()[: 2 * n + nw]
    f = _casadi_loop(ctrl, scorbot)

    def rate(x, t):
        r = refs[int(round(float(t) / (h / 2)))]
        return f(x[:n], x[n : 2 * n], *r, x[2 * n :], d)[0]

    want = np.asarray(rk4_step(rate, ca.DM(np.concatenate([phi, dphi, W])), h, t=0.0), dtype=float).ravel()
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14)


def test_lyapunov_derivative_reads_the_builder(scorbot):
    """ClosedLoop's dL/dt against the chain rule on the builder's ddphi (ds/dt = ddphi_d - ddphi + L2 dz along
    the ring, dM/dt by central differences): to 1e-6 relative, with the proof's constant gain 0.7 N m."""
    from assc_verify.stability.lyapunov import ClosedLoop

    ctrl = make_controller("assc")
    loop = ClosedLoop(ctrl, robot=scorbot)
    rng = np.random.default_rng(4)
    nw, n = loop.nw, 3
    t, e, de = rng.uniform(0, 50), rng.normal(size=n) * 0.1, rng.normal(size=n) * 0.1
    What, Wid, tau_d = rng.normal(size=nw), rng.normal(size=nw), rng.uniform(-0.5, 0.5, n)
    r = loop.evaluate(np.array([t]), e[None], de[None], What[None], tau_d[None], Wid, beta=0.7)
    src = loop.reference
    phid, dphid, ddphid = (np.asarray(v, dtype=float).ravel() for v in src.function()(t, ca.DM(src.vector())))
    phi, dphi = phid - e, dphid - de
    ops = NUMPY.with_model(scorbot.dynamics)
    g = ctrl.gain_values(ctrl.gain_vector())
    p = np.asarray(scorbot.dynamics.nominal, dtype=float)

    def command(out):
        return out.command + (0.7 - out.signals["beta"]) * np.sign(out.signals["s"])

    num = closed_loop(ctrl, ops, g, phi, dphi, (phid, dphid, ddphid), What, p, disturbance=tau_d, command=command)
    s, dz = num.law.signals["s"], num.law.signals["dz"]
    M = num.terms[0]
    sdot = ddphid - num.ddphi + ctrl.gains.L2 * dz
    h = 1e-6
    Mp = np.asarray(ops.model(phi + h * dphi, dphi, p)[0]) - np.asarray(ops.model(phi - h * dphi, dphi, p)[0])
    Mdot = Mp / (2 * h)
    Wt = Wid - What
    want = s @ M @ sdot + 0.5 * s @ Mdot @ s - Wt @ num.law.weight_rate / ctrl.gains.F
    assert float(r["dLdt"][0]) == pytest.approx(want, rel=1e-6, abs=1e-9)


def test_search_states_tries_first_then_searches_and_reports_none():
    """The one search: an explicit state that fails is returned as it is; a failing region is found and shrunk
    (the smallest x > 3 is 4); a predicate that never holds gives None."""
    assert search_states(st.integers(0, 10), lambda x: x == 7, examples=50, seed=0, first=(7,)) == 7
    assert search_states(st.integers(0, 100), lambda x: x > 3, examples=100, seed=0) == 4
    assert search_states(st.integers(0, 100), lambda x: x < 0, examples=50, seed=0) is None
