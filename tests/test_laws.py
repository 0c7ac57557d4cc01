"""Each comparison law evaluated by hand, and each controller's closed loop converging.

The NumPy/CasADi comparison in test_control.py evaluates the same code twice, so a wrong sign is
the same in both. Here every law is written out again from its formula with plain NumPy and the
paper's closed form (eq. 18), at a random state with distinct joint values, and compared with the
library's law; and every controller is run on the plant to show that it tracks.
"""

from __future__ import annotations

import numpy as np
import pytest

from assc_verify.control import BUILT_IN, make_controller
from assc_verify.control.ops import NUMPY
from assc_verify.robots.scorbot.closed_form import coriolis_matrix, friction, gravity, mass_matrix
from assc_verify.robots.scorbot.dynamics import PaperDynamics
from assc_verify.robots.scorbot.params import PaperParameters
from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.simulation import Scenario
from assc_verify.simulation.run import simulate

PAPER_CENTRES = (-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5)  # Sec. 3.1, broadcast over the input

P = PaperParameters()
NP = NUMPY.with_model(PaperDynamics(P))
RNG = np.random.default_rng(11)
PHI, DPHI, PHID, DPHID, DDPHID = (RNG.normal(scale=0.6, size=3) for _ in range(5))
W = 0.05 * RNG.normal(size=(7, 3))


def _law(name: str, W_flat=None):
    c = make_controller(name)
    Wf = c.initial_weights(3) if W_flat is None else W_flat
    return c, c.law(NP, c.gain_values(c.gain_vector()), PHI, DPHI, (PHID, DPHID, DDPHID), Wf, P.as_vector())


def _model():
    return (
        mass_matrix(PHI, P),
        coriolis_matrix(PHI, DPHI, P),
        gravity(PHI, P),
        friction(DPHI, P),
    )


def test_asc_by_hand() -> None:
    """Liu 2017: s = de + L2 e, one network per joint on [e_i, de_i, qd_i, dqd_i, ddqd_i],
    tau = f_hat + K s + beta0 sgn(s), dW_i = F h_i s_i - k F ||s|| W_i."""
    c, (tau, dW, extra) = _law("asc", W.reshape(-1, order="F"))
    g = c.gains
    e, de = PHID - PHI, DPHID - DPHI
    s = de + g.L2 * e
    f_hat, cols = np.zeros(3), []
    for i in range(3):
        x = np.array([e[i], de[i], PHID[i], DPHID[i], DDPHID[i]])
        h = np.exp(-np.array([np.sum((x - cj) ** 2) for cj in PAPER_CENTRES]) / g.b**2)
        f_hat[i] = W[:, i] @ h
        cols.append(g.F * h * s[i] - g.k * g.F * np.linalg.norm(s) * W[:, i])
    expected = f_hat + g.K * s + g.beta0 * np.sign(s)
    np.testing.assert_allclose(tau, expected, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(dW, np.concatenate(cols), rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(extra["s"], s, rtol=1e-15)
    np.testing.assert_allclose(extra["psi_hat"], f_hat, rtol=1e-13, atol=1e-15)


def test_ctc_by_hand() -> None:
    """tau = M (ddphid + Kd de + Kp e) + C dphi + G + F with the nominal eq. (18)."""
    c, (tau, _, _) = _law("ctc")
    g = c.gains
    M, C, G, F = _model()
    e, de = PHID - PHI, DPHID - DPHI
    np.testing.assert_allclose(tau, M @ (DDPHID + g.Kd * de + g.Kp * e) + C @ DPHI + G + F, rtol=1e-13)


def test_pdg_by_hand() -> None:
    """tau = Kp e + Kd de + G(phi)."""
    c, (tau, _, _) = _law("pdg")
    g = c.gains
    _, _, G, _ = _model()
    np.testing.assert_allclose(tau, g.Kp * (PHID - PHI) + g.Kd * (DPHID - DPHI) + G, rtol=1e-13)


def test_smc_by_hand() -> None:
    """Slotine-Li: tau = M (ddphid + L2 de) + C (dphid + L2 e) + G + F + K s + eta sat(s / phi_b)."""
    c, (tau, _, extra) = _law("smc")
    g = c.gains
    M, C, G, F = _model()
    e, de = PHID - PHI, DPHID - DPHI
    s = de + g.L2 * e
    expected = M @ (DDPHID + g.L2 * de) + C @ (DPHID + g.L2 * e) + G + F + g.K * s + g.eta * np.clip(s / g.phi_b, -1, 1)
    np.testing.assert_allclose(tau, expected, rtol=1e-13)
    np.testing.assert_allclose(extra["s"], s, rtol=1e-15)


def test_smc_saturation_is_linear_inside_the_boundary_layer() -> None:
    """Inside |s| < phi_b the switching term is eta s / phi_b: checked at a state with small s."""
    c = make_controller("smc")
    g = c.gains
    phid = PHI + 1e-4 * np.array([1.0, -2.0, 0.5])
    tau, _, extra = c.law(
        NP, c.gain_values(c.gain_vector()), PHI, DPHI, (phid, DPHI, DDPHID), np.zeros(0), P.as_vector()
    )
    s = extra["s"]
    assert np.all(np.abs(s) < g.phi_b)
    M, C, G, F = _model()
    e = phid - PHI
    expected = M @ (DDPHID + 0.0) + C @ (DPHI + g.L2 * e) + G + F + g.K * s + g.eta * s / g.phi_b
    np.testing.assert_allclose(tau, expected, rtol=1e-12)


@pytest.mark.parametrize("name", ["assc", "asc"])
def test_on_the_sliding_surface_the_switching_term_vanishes(name: str) -> None:
    """At e = de = 0 (s = 0 exactly) the law is the network's estimate alone: sgn(0) = 0, nothing infinite."""
    c = make_controller(name)
    Wf = W.reshape(-1, order="F")
    tau, _, extra = c.law(NP, c.gain_values(c.gain_vector()), PHID, DPHID, (PHID, DPHID, DDPHID), Wf, P.as_vector())
    assert np.all(extra["s"] == 0.0)
    np.testing.assert_array_equal(tau, extra["psi_hat"])


# Closed loop: every controller, no disturbance, the nominal plant; the error starts ~1 rad off
# (the paper's phi(0)) and must end inside the stated bound after 8 s. Measured: CTC and SMC with
# the exact model reach rounding (1e-14 rad), ASSC and ASC 5e-6 and 7e-6 rad, PD+G 9e-3 rad; the
# bounds leave a factor of 3 to 10000, so that a sign error or a dropped term, which makes the loop
# drift, settle elsewhere or diverge, fails.
BOUNDS = {"ctc": 1e-10, "smc": 1e-10, "pdg": 0.03, "assc": 5e-5, "asc": 5e-5}


@pytest.mark.parametrize("name", BUILT_IN)
def test_each_controller_tracks(name: str) -> None:
    run = simulate(name, Scenario(duration=10.0, disturbance="none", load_time=1e6), robot=scorbot())
    en = np.linalg.norm(run.result.e, axis=1)
    assert not run.result.diverged
    assert en[0] > 0.5  # starts far from the reference
    tail = en[run.result.t >= 8.0]
    assert tail.max() < BOUNDS[name], (name, tail.max())
    assert tail.max() < 0.1 * en[0]


def test_every_controller_has_a_bound() -> None:
    assert set(BOUNDS) == set(BUILT_IN)


def test_psi_of_eq4_closes_the_sliding_dynamics() -> None:
    """Two computations of M ds/dt: from the plant (ddphi = M^-1 (tau - tau_d - C dphi - G - F), then
    ds/dt = ddphi_d - ddphi + L2 dz) and from eq. (4), -C s - tau + psi + tau_d, with the library's psi.
    They agree to rounding (1e-12 relative) at a random state for any z, because s = de + L2 z; a psi with
    another sign on L2 z or L2 dz does not."""
    from assc_verify.control.laws import psi

    L2 = 5.0
    M, C = mass_matrix(PHI, P), coriolis_matrix(PHI, DPHI, P)
    G, F = gravity(PHI, P), friction(DPHI, P)
    z, dz = RNG.normal(size=3), RNG.normal(size=3)
    tau, tau_d = RNG.normal(size=3), RNG.normal(scale=0.1, size=3)
    de = DPHID - DPHI
    s = de + L2 * z
    ddphi = np.linalg.solve(M, tau - tau_d - C @ DPHI - G - F)
    lhs = M @ (DDPHID - ddphi + L2 * dz)
    rhs = -C @ s - tau + psi(np.dot, M, C, G, F, DPHID, DDPHID, z, dz, L2) + tau_d
    np.testing.assert_allclose(lhs, rhs, rtol=1e-12, atol=1e-12 * np.abs(lhs).max())


@pytest.mark.parametrize(("kwargs", "named"), [({"gains": "fast"}, "gains="), ({"fuzzy": 3}, "fuzzy=")])
def test_a_controller_built_with_a_wrong_part_names_it(kwargs: dict, named: str) -> None:
    from assc_verify.control.laws import ASSC
    from assc_verify.errors import ArgumentTypeError

    with pytest.raises(ArgumentTypeError) as info:
        ASSC(**kwargs)
    assert str(info.value).startswith(named) and info.value.name == named[:-1]
