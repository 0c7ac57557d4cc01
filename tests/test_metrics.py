"""Every metric of a run computed again by hand on a synthetic run whose answers are known.

A SimulationResult is built directly (no integration): the tracking error, the torque and the
weights are chosen so that each metric has a closed-form value. compute_metrics() must reproduce
each to rounding; and the approximation error psi - psi_hat is checked against eq. (4) written out.
"""

from __future__ import annotations

import numpy as np
import pytest

from assc_verify.robots.scorbot.closed_form import coriolis_matrix, friction, gravity, mass_matrix
from assc_verify.robots.scorbot.params import PaperParameters
from assc_verify.robots.scorbot.reference import paper_circle
from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.simulation import Scenario
from assc_verify.simulation.metrics import approximation_error, compute_metrics, psi_true, settling_time
from assc_verify.simulation.result import SimulationResult
from assc_verify.trajectory import sample_trajectory


def loaded(p: PaperParameters, factor: float) -> PaperParameters:
    """The table after the load change, written out here: kappa1..kappa7 (every moving link's mass and
    inertia) times the factor, the rest as it is."""
    import dataclasses

    return dataclasses.replace(p, **{f"kappa{i}": getattr(p, f"kappa{i}") * factor for i in range(1, 8)})


def _psi_by_hand(r: SimulationResult, k: int, p: PaperParameters, L2: float) -> np.ndarray:
    """psi of eq. (4) at sample k, written out with eq. (18)'s terms of the table p (an independent
    evaluation of what psi_true batches): M (ddphid + L2 dz) + C (dphid + L2 z) + G + F."""
    phi, dphi, z, dz = r.phi[k], r.dphi[k], r.signals["z"][k], r.signals["dz"][k]
    return (
        mass_matrix(phi, p) @ (r.ddphid[k] + L2 * dz)
        + coriolis_matrix(phi, dphi, p) @ (r.dphid[k] + L2 * z)
        + gravity(phi, p)
        + friction(dphi, p)
    )


SC = Scenario(duration=20.0, disturbance="none", load_time=12.0)
T = np.arange(SC.n_logs) * SC.log_interval
TRAJ = sample_trajectory(paper_circle(), duration=SC.duration, rate=1 / SC.log_interval, robot=scorbot())
E_AMP = np.array([0.02, -0.01, 0.005])
F_HF = 20.0  # Hz, above the 5 Hz cutoff


def _synthetic(with_signals: bool = True) -> SimulationResult:
    """phi = phid - e with e = E_AMP exp(-t) (+1e-3 after 10 s on joint 1), tau = 0.3 sin(2 pi 20 t) + 1."""
    e = E_AMP[None, :] * np.exp(-T)[:, None]
    e[T >= 10.0, 0] += 1e-3
    phid = TRAJ.phi
    tau = np.array([2.0, 1.0, -0.5]) + 0.3 * np.sin(2 * np.pi * F_HF * T)[:, None] * np.array([1.0, 0.0, 0.0])
    W = np.outer(np.linspace(0, 1, T.size), np.arange(21.0))
    signals = {}
    if with_signals:
        z = e.copy()
        signals = {"z": z, "dz": -z, "psi_hat": np.full((T.size, 3), 0.1), "s": z}
    return SimulationResult(
        controller="synthetic",
        engine="none",
        scenario=SC,
        t=T,
        phi=phid - e,
        dphi=TRAJ.dphi,
        phid=phid,
        dphid=TRAJ.dphi,
        ddphid=TRAJ.ddphi,
        tau=tau,
        tau_d=np.zeros((T.size, 3)),
        W=W,
        signals=signals,
    )


@pytest.fixture(scope="module")
def res() -> SimulationResult:
    return _synthetic()


@pytest.fixture(scope="module")
def m(res):
    return compute_metrics(res, L2=5.0, robot=scorbot())


def test_tracking_metrics_by_hand(res, m) -> None:
    e = res.e
    en = np.linalg.norm(e, axis=1)
    after = T >= SC.convergence_time
    assert m.rms_error == pytest.approx(np.sqrt(np.mean(en**2)), rel=1e-14)
    assert m.rms_error_joint == pytest.approx(np.sqrt(np.mean(e**2, axis=0)).tolist(), rel=1e-14)
    assert m.max_error == pytest.approx(np.linalg.norm(E_AMP), rel=1e-12)  # at t = 0
    assert m.max_error_after_convergence == pytest.approx(en[after].max(), rel=1e-14)
    assert m.max_error_after_convergence == pytest.approx(1e-3 + 0.02 * np.exp(-10.0), rel=1e-3)
    assert m.rms_error_after_convergence == pytest.approx(np.sqrt(np.mean(en[after] ** 2)), rel=1e-14)
    assert m.max_error_after_convergence_joint[1] == pytest.approx(0.01 * np.exp(-10.0), rel=1e-9)


def test_synchronisation_error_by_hand(res, m) -> None:
    e = res.e
    ebar = np.stack([e[:, 0] - e[:, 1], e[:, 1] - e[:, 2], e[:, 2] - e[:, 0]], axis=1)
    n = np.linalg.norm(ebar, axis=1)
    after = T >= SC.convergence_time
    assert m.max_sync_error == pytest.approx(n.max(), rel=1e-14)
    assert m.max_sync_error_after_convergence == pytest.approx(n[after].max(), rel=1e-14)
    assert m.rms_sync_error_after_convergence == pytest.approx(np.sqrt(np.mean(n[after] ** 2)), rel=1e-14)


def test_cartesian_error_is_the_wrist_distance(res, m) -> None:
    """Only joint 1 (the base) is off after 10 s: the wrist moves on a circle of radius r = its distance
    from the yaw axis, so the Cartesian error is 2 r sin(|e1| / 2) when the other joints are exact."""
    after = T >= SC.convergence_time
    r = np.hypot(TRAJ.p[after, 0], TRAJ.p[after, 1])
    e1 = np.abs(res.e[after, 0])
    chord = 2 * r * np.sin(e1 / 2)
    assert m.max_cartesian_error_after_convergence == pytest.approx(chord.max(), rel=1e-4)
    assert m.rms_cartesian_error_after_convergence == pytest.approx(np.sqrt(np.mean(chord**2)), rel=1e-4)


def test_chattering_metrics_by_hand(res, m) -> None:
    tv = np.abs(np.diff(res.tau, axis=0)).sum(axis=0) / (T[-1] - T[0])
    assert m.chattering_tv == pytest.approx(tv.sum(), rel=1e-14)
    assert m.chattering_tv_joint == pytest.approx(tv.tolist(), rel=1e-14, abs=1e-15)
    assert m.chattering_tv_joint[1] == 0.0 and m.chattering_tv_joint[2] == 0.0
    # a 0.3 N m sine at 20 Hz has mean power 0.3^2 / 2 above the 5 Hz cutoff (the constant part has none)
    assert m.chattering_hf_energy == pytest.approx(0.3**2 / 2, rel=1e-2)


def test_energy_peak_and_weights_by_hand(res, m) -> None:
    assert m.control_energy == pytest.approx(np.sum(res.tau**2) * SC.log_interval, rel=1e-14)
    assert m.peak_torque == pytest.approx(2 + 0.3 * np.sin(2 * np.pi * F_HF * T).max(), rel=1e-14)
    assert m.final_weight_norm == pytest.approx(np.linalg.norm(np.arange(21.0)), rel=1e-14)
    assert m.convergence_time == SC.convergence_time and m.chattering_cutoff == SC.chattering_cutoff


def test_a_cutoff_above_the_sine_sees_no_energy() -> None:
    import dataclasses

    r = _synthetic()
    r = dataclasses.replace(r, scenario=dataclasses.replace(SC, chattering_cutoff=30.0))
    assert compute_metrics(r, robot=scorbot()).chattering_hf_energy < 1e-3 * 0.3**2 / 2  # leakage only


def test_psi_is_eq4_with_the_plants_parameters_and_the_load_change(res) -> None:
    """psi = M (ddphid + L2 dz) + C (dphid + L2 z) + G + F, with the loaded kappas from t = 12 s."""
    p = PaperParameters()
    L2 = 5.0
    psi = psi_true(res, L2, robot=scorbot())  # the paper's robot: eq. (18) with its table
    for k in (100, 1500):  # before and after the load change
        pk = p if T[k] < SC.load_time else loaded(p, SC.load_factor)
        np.testing.assert_allclose(psi[k], _psi_by_hand(res, k, pk, L2), rtol=1e-12)
    err = approximation_error(res, L2, robot=scorbot())
    np.testing.assert_allclose(err, np.linalg.norm(psi - 0.1, axis=1), rtol=1e-14)
    m = compute_metrics(res, L2=L2, robot=scorbot())
    assert m.approximation_error_final == pytest.approx(err[-1], rel=1e-14)
    assert m.approximation_error_min == pytest.approx(err.min(), rel=1e-14)


def test_psi_uses_the_robots_own_table(res) -> None:
    """psi of the paper's robot built with another table is that table's eq. (18) (computed here)."""
    import dataclasses

    from assc_verify.robots.scorbot.robot import scorbot

    p = dataclasses.replace(PaperParameters(), kappa5=0.05)
    psi = psi_true(res, 5.0, robot=scorbot(params=p))
    k = 100
    np.testing.assert_allclose(psi[k], _psi_by_hand(res, k, p, 5.0), rtol=1e-12)
    assert np.abs(psi[k] - psi_true(res, 5.0, robot=scorbot())[k]).max() > 1e-6


def test_gain_L2_enters_psi(res) -> None:
    assert not np.allclose(psi_true(res, 5.0, robot=scorbot()), psi_true(res, 1.0, robot=scorbot()))


def test_laws_without_an_estimate_have_no_approximation_error() -> None:
    r = _synthetic(with_signals=False)
    assert psi_true(r, robot=scorbot()) is None and approximation_error(r, robot=scorbot()) is None
    m = compute_metrics(r, robot=scorbot())
    assert m.approximation_error_final is None and m.approximation_error_min is None


def test_settling_time() -> None:
    t = np.arange(6.0)
    assert settling_time(t, np.array([5.0, 3.0, 0.5, 2.0, 0.1, 0.1]), 1.0) == 4.0
    assert settling_time(t, np.zeros(6), 1.0) == 0.0
    assert settling_time(t, np.array([0, 0, 0, 0, 0, 2.0]), 1.0) == float("inf")


def test_psi_defaults_to_the_papers_L2(res) -> None:
    """Without L2, psi uses the paper's Lambda_2 = 5 (ASSC's gain)."""
    from assc_verify.control.laws import ASSCGains

    np.testing.assert_array_equal(psi_true(res, robot=scorbot()), psi_true(res, ASSCGains().L2, robot=scorbot()))
    np.testing.assert_array_equal(
        approximation_error(res, robot=scorbot()), approximation_error(res, ASSCGains().L2, robot=scorbot())
    )


def test_a_two_sample_run_has_chattering() -> None:
    """Two logged samples (a run one logging interval long) have one difference: chattering is defined."""
    import dataclasses

    r = _synthetic()
    two = dataclasses.replace(
        r,
        scenario=dataclasses.replace(SC, duration=0.01),
        **{k: getattr(r, k)[:2] for k in ("t", "phi", "dphi", "phid", "dphid", "ddphid", "tau", "tau_d", "W")},
        signals={},
    )
    m = compute_metrics(two, robot=scorbot())
    assert m.chattering_tv == pytest.approx(np.abs(np.diff(two.tau, axis=0)).sum() / 0.01, rel=1e-14)
    assert "chattering_tv" not in m.unavailable


def _with(res, **changes):
    import dataclasses

    return dataclasses.replace(res, **changes)


def _first(res, n: int, **changes):
    keys = ("t", "phi", "dphi", "phid", "dphid", "ddphid", "tau", "tau_d", "W")
    return _with(res, **{**{k: getattr(res, k)[:n] for k in keys}, **changes})


def test_energy_exactly_at_the_cutoff_is_not_counted(res) -> None:
    """'Energy above the cutoff': over a 10 s window of 1000 samples, 5 Hz is an exact FFT bin, and a
    sine at exactly 5 Hz adds nothing; at 5.1 Hz (the next bin) it adds its power 0.3^2 / 2."""
    import dataclasses

    sc = dataclasses.replace(SC, duration=19.99)
    for f, power in ((SC.chattering_cutoff, 0.0), (SC.chattering_cutoff + 0.1, 0.3**2 / 2)):
        tau = 0.3 * np.sin(2 * np.pi * f * T)[:, None] * np.array([0.0, 1.0, 0.0])
        m = compute_metrics(_first(res, 2000, tau=tau[:2000], scenario=sc, signals={}), robot=scorbot())
        assert m.chattering_hf_energy == pytest.approx(power, abs=1e-12 + 1e-6 * power)


def test_the_mean_torque_carries_no_chattering_energy(res) -> None:
    """A constant torque of any size adds nothing above the cutoff (the mean is removed first)."""
    base = compute_metrics(res, robot=scorbot()).chattering_hf_energy
    shifted = compute_metrics(_with(res, tau=res.tau + 50.0), robot=scorbot()).chattering_hf_energy
    assert shifted == pytest.approx(base, rel=1e-9)


def test_a_load_change_at_the_start_applies_to_every_sample(res) -> None:
    import dataclasses

    p = PaperParameters()
    r0 = _with(res, scenario=dataclasses.replace(SC, load_time=0.0))
    psi0 = psi_true(r0, 5.0, robot=scorbot())
    k = 100
    np.testing.assert_allclose(psi0[k], _psi_by_hand(r0, k, loaded(p, SC.load_factor), 5.0), rtol=1e-12)


@pytest.mark.parametrize("keys", [("z", "dz", "s"), ("z", "psi_hat"), ("dz", "psi_hat")])
def test_partial_signals_give_no_approximation_error(res, keys) -> None:
    """psi needs z and dz, the error also psi_hat: with any of them missing it is not available (None)."""
    r = _with(res, signals={k: res.signals[k] for k in keys})
    assert approximation_error(r, robot=scorbot()) is None
    m = compute_metrics(r, robot=scorbot())
    assert m.approximation_error_final is None


def test_compute_metrics_defaults(res) -> None:
    """Default L2 is the paper's 5; the model defaults to the library's Scorbot-ER URDF; options are keywords."""
    a = compute_metrics(res, robot=scorbot())
    b = compute_metrics(res, L2=5.0, robot=scorbot())
    assert a.approximation_error_final == b.approximation_error_final
    with pytest.raises(TypeError):
        compute_metrics(res, None, robot=scorbot())  # type: ignore[misc]
    import dataclasses

    with pytest.raises(dataclasses.FrozenInstanceError):
        a.rms_error = 0.0  # type: ignore[misc]


def test_wrist_paths_default_to_the_librarys_robot(res) -> None:
    from assc_verify.errors import ArgumentTypeError
    from assc_verify.robots.scorbot.robot import scorbot
    from assc_verify.robots.scorbot.urdf import default_urdf_path
    from assc_verify.simulation.metrics import wrist_paths

    plant, reference = wrist_paths(res, robot=scorbot())
    plant2, reference2 = wrist_paths(res, scorbot(default_urdf_path()))  # a second Robot read from the file
    np.testing.assert_array_equal(plant, plant2)
    np.testing.assert_array_equal(reference, reference2)
    with pytest.raises(ArgumentTypeError, match="robot"):
        wrist_paths(res, "scorbot")
    np.testing.assert_allclose(reference, TRAJ.p, atol=1e-12)  # the reference's wrist is the circle itself


def test_settling_time_edges() -> None:
    t = np.arange(4.0)
    assert settling_time(t, np.array([2.0, 1.0, 1.0, 1.0]), 1.0) == 1.0  # at the threshold counts as settled
    assert settling_time(t, np.array([5.0, 0.0, 0.0, 5.0]), 1.0) == float("inf")  # above again at the end


def test_fixed_laws_report_zero_weights(res) -> None:
    m = compute_metrics(_with(res, W=np.zeros((T.size, 0))), robot=scorbot())
    assert m.final_weight_norm == 0.0


def test_a_single_sample_has_no_chattering_and_says_when_it_ends(res) -> None:
    one = _first(res, 1, signals={})
    m = compute_metrics(one, robot=scorbot())
    assert m.chattering_tv is None and m.chattering_tv_joint is None
    late = _with(res, t=res.t + 0.5)  # a log that starts at 0.5 s: the time origin changes no rate
    assert compute_metrics(late, robot=scorbot()).unavailable == {}
    assert compute_metrics(late, robot=scorbot()).chattering_tv == pytest.approx(
        compute_metrics(res, robot=scorbot()).chattering_tv, rel=1e-14
    )
    short = _first(res, 301, signals={})
    assert "the run ends at 3 s" in compute_metrics(short, robot=scorbot()).unavailable["max_error_after_convergence"]
