"""The emulated experiment (Sec. 3.2): motor, encoder, digital loop, stability, claims, command line.

Pairs of independent computations that must agree, with their tolerances:

* the armature in the emulation (RK4 at 1e-5 s) against the closed-form step response of a locked
  rotor (exponential, to 1e-8 A) and of a free one (the second-order solution by eigenvalues, to
  1e-6 relative);
* the compiled loop's encoder reading against floor() in NumPy: exact to the count (1e-9 of a count);
* the loop with an ideal actuator, no encoder and a short period against the continuous-time fast
  engine: within 2e-3 rad at T = 1e-4 s, the gap halving with T (first order, ratio 1.6 to 2.4);
* the energies integrated with the state: electrical input = resistive loss + shaft output +
  inductance energy, to 1e-4 of the input;
* one period's Jacobian by the chain rule over the RK4 steps against central finite differences of
  the compiled period (1e-5 relative), and linearised stability against the unclipped simulation on
  both sides of the largest stable period.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from assc_verify.claims import experiment
from assc_verify.claims.core import CONFIRMED, NOT_CHECKABLE, REFUTED
from assc_verify.claims.experiment import ExperimentEvidence, RunStats
from assc_verify.cli import main
from assc_verify.control import make_controller
from assc_verify.errors import OptionError, ParameterError, ResourceError
from assc_verify.experiment.analysis import (
    PERIOD_EFFECTS,
    largest_stable_period,
    period_attribution,
    period_jacobian,
    shapley_shares,
    spectral_radius,
    stable_by_simulation,
    with_gain,
)
from assc_verify.experiment.emulate import run_experiment, warm_start_weights
from assc_verify.experiment.hardware import DigitalLoop, Effects, ExperimentSetup, Hardware
from assc_verify.experiment.loop import (
    energy_residual,
    experiment_engine,
    experiment_scenario,
    hardware_vector,
    loop_parameters,
    measured_angles,
    motor_step_response,
    plant_size,
)
from assc_verify.kinematics.references import reference_source
from assc_verify.report.sentences import render
from assc_verify.robots.scorbot.angles import SCORBOT_ANGLE_MAP
from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.simulation.result import SimulationResult
from assc_verify.simulation.run import simulate
from assc_verify.simulation.scenario import Scenario

HW = Hardware()
N_PLANT = plant_size(3)


def _paper_P(ctrl, loop: DigitalLoop, a: np.ndarray) -> np.ndarray:
    """The compiled loop's parameter vector on the paper's robot along eq. (19) (elbow up)."""
    return loop_parameters(ctrl, loop, a, scorbot(), reference_source(scorbot(), None))


@pytest.fixture(scope="module")
def default_run():
    return run_experiment("assc", robot=scorbot())


# ----------------------------------------------------------------------------- the motor
def test_locked_rotor_current_is_the_rl_step_response() -> None:
    t, i, w = motor_step_response(HW, 10.0, 0.01, locked=True)
    exact = 10.0 / HW.resistance * (1.0 - np.exp(-HW.resistance / HW.inductance * t))
    assert np.abs(i - exact).max() < 1e-8
    assert np.all(w == 0.0)
    assert i[-1] == pytest.approx(10.0 / HW.resistance, rel=1e-3)  # settled after 13 time constants


def test_free_rotor_follows_the_second_order_solution() -> None:
    R, L, k, J, b, V = HW.resistance, HW.inductance, HW.torque_constant, HW.rotor_inertia, HW.rotor_friction, 10.0
    A = np.array([[-R / L, -k / L], [k / J, -b / J]])
    B = np.array([V / L, 0.0])
    x_inf = -np.linalg.solve(A, B)
    lam, vec = np.linalg.eig(A)
    c = np.linalg.solve(vec, -x_inf)  # x(0) = 0
    t, i, w = motor_step_response(HW, V, 0.3, locked=False)
    exact = (x_inf[:, None] + (vec * c) @ np.exp(np.outer(lam, t))).real
    assert np.abs(i - exact[0]).max() < 1e-6 * np.abs(exact[0]).max()
    assert np.abs(w - exact[1]).max() < 1e-6 * np.abs(exact[1]).max()
    assert w[-1] == pytest.approx(V * k / (k * k + R * b), rel=1e-3)  # no-load speed


def test_a_wrong_step_response_is_told_apart() -> None:
    """The comparison can fail: the same check against a motor with twice the resistance misses."""
    t, i, _ = motor_step_response(dataclasses_replace(HW, resistance=2 * HW.resistance), 10.0, 0.01, locked=True)
    exact = 10.0 / HW.resistance * (1.0 - np.exp(-HW.resistance / HW.inductance * t))
    assert np.abs(i - exact).max() > 0.1


def dataclasses_replace(obj, **kw):
    import dataclasses

    return dataclasses.replace(obj, **kw)


def test_derived_motor_figures() -> None:
    assert HW.back_emf_constant == HW.torque_constant
    assert HW.joint_resolution == pytest.approx(2 * math.pi / (80 * 127.7))
    assert HW.reflected_inertia == pytest.approx(127.7**2 * 2.5e-6)
    assert HW.back_emf_damping == pytest.approx(127.7**2 * 0.025**2 / 8.33)
    assert HW.stall_torque == pytest.approx(0.7 * 127.7 * 0.025 * 10.0 / 8.33)


# ----------------------------------------------------------------------------- the loop
def test_encoder_reading_is_exact_to_the_count(default_run) -> None:
    r = default_run.run
    res = HW.joint_resolution
    q_true = r.phi @ SCORBOT_ANGLE_MAP.T_inv.T
    q_meas = r.signals["phi_meas"] @ SCORBOT_ANGLE_MAP.T_inv.T
    counts = q_meas / res
    assert np.abs(counts - np.round(counts)).max() < 1e-6
    assert np.array_equal(np.round(counts), np.floor(q_true / res + 1e-9))
    assert np.allclose(measured_angles(q_true, res), q_meas, atol=1e-12)
    assert np.array_equal(measured_angles(q_true, 0.0), q_true)
    # the counts channel: the encoder's reading in counts, the same integers as the floor of the true angle
    assert np.array_equal(r.signals["counts"], np.floor(q_true / res + 1e-9))


def test_the_experiment_returns_the_simulations_result_type(default_run) -> None:
    """One result type: the experiment's run is a SimulationResult of engine "experiment", logged once per
    period, whose scenario says what ran (no disturbance, no load change); its hardware's channels are
    named signals; an encoder switched off logs no counts."""
    r = default_run.run
    assert isinstance(r, SimulationResult) and r.engine == "experiment"
    sc = r.scenario
    assert sc.log_interval == 0.01 and sc.disturbance == "none" and sc.load_factor == 1.0
    assert sc.step == pytest.approx(0.01 / DigitalLoop().substeps) and sc.n_logs == r.t.size == 5001
    assert np.array_equal(r.t, np.arange(5001) * 0.01) and np.all(r.tau_d == 0)
    for k, cols in (("duty", 3), ("duty_raw", 3), ("counts", 3), ("current", 3), ("energy", 9), ("phi_meas", 3)):
        assert r.signals[k].shape == (5001, cols), k
    off = run_experiment(
        "asc", setup=ExperimentSetup(duration=0.5), effects=Effects().without("encoder"), robot=scorbot()
    ).run
    assert "counts" not in off.signals and off.signals["duty"].shape == (51, 3)


def test_the_experiment_refuses_a_run_shorter_than_a_period_and_a_loop_built_for_another_law() -> None:
    with pytest.raises(OptionError, match="duration.*shorter than one control period"):
        experiment_scenario(0.004, DigitalLoop())
    lp = DigitalLoop(substeps=4)
    eng = experiment_engine(make_controller("pdg"), 4, robot=scorbot())
    with pytest.raises(OptionError, match="compiled for pdg"):
        eng.run(make_controller("asc"), experiment_scenario(0.1, lp), hardware=HW, loop=lp, effects=Effects(),
                robot=scorbot())  # fmt: skip
    with pytest.raises(OptionError, match="4 RK4 steps"):
        eng.run(make_controller("pdg"), experiment_scenario(0.1, DigitalLoop()), hardware=HW,
                loop=DigitalLoop(), effects=Effects(), robot=scorbot())  # fmt: skip


def test_velocity_is_the_difference_of_readings(default_run) -> None:
    r = default_run.run
    q = r.signals["phi_meas"] @ SCORBOT_ANGLE_MAP.T_inv.T
    dq = r.signals["dphi_meas"] @ SCORBOT_ANGLE_MAP.T_inv.T
    assert np.allclose(dq[1:], np.diff(q, axis=0) / 0.01, atol=1e-9)
    assert np.all(dq[0] == 0)


def test_duty_is_clipped_and_rounded_to_the_pwm_resolution(default_run) -> None:
    d = default_run.run.signals["duty"]
    assert np.abs(d).max() <= 1.0
    steps = d * 2.0**HW.pwm_bits
    assert np.abs(steps - np.round(steps)).max() < 1e-6
    raw = default_run.run.signals["duty_raw"]
    assert np.allclose(np.clip(raw, -1, 1), d, atol=2.0**-HW.pwm_bits)


def test_one_period_delay_applies_the_previous_command() -> None:
    ex = run_experiment("assc", setup=ExperimentSetup(duration=2.0), loop=DigitalLoop(delay=True), robot=scorbot())
    d, raw = ex.run.signals["duty"], ex.run.signals["duty_raw"]
    levels = 2.0**HW.pwm_bits
    expected = np.floor(np.clip(raw[:-1], -1, 1) * levels + 0.5) / levels
    assert np.allclose(d[1:], expected, atol=1e-12)
    assert np.all(d[0] == 0)


def test_the_velocity_filter_smooths_with_its_stated_factor() -> None:
    lp = DigitalLoop(velocity_filter_hz=5.0)
    alpha = 1 - math.exp(-2 * math.pi * 5.0 * 0.01)
    assert lp.filter_alpha == pytest.approx(alpha)
    ex = run_experiment("assc", setup=ExperimentSetup(duration=1.0), loop=lp, robot=scorbot())
    q = ex.run.signals["phi_meas"] @ SCORBOT_ANGLE_MAP.T_inv.T
    v = ex.run.signals["dphi_meas"] @ SCORBOT_ANGLE_MAP.T_inv.T
    raw = np.diff(q, axis=0) / 0.01
    assert np.allclose(v[1:], v[:-1] + alpha * (raw - v[:-1]), atol=1e-9)


def test_linear_torque_map_leaves_out_the_back_emf_term() -> None:
    """Same state, two maps: the duties differ by exactly k_e N dq / (V_s - V_drop)."""
    ctrl = make_controller("pdg")
    eng = experiment_engine(ctrl, 50, robot=scorbot())
    outs = []
    for m in ("model", "linear"):
        lp = DigitalLoop(torque_map=m)
        a = hardware_vector(HW, lp, Effects().without("saturation", "pwm", "encoder"))
        P = _paper_P(ctrl, DigitalLoop(period=0.01), a)
        dq = np.array([0.1, -0.2, 0.3])
        X = np.concatenate([[0.1, 0.2, 0.3], SCORBOT_ANGLE_MAP.T @ dq, np.zeros(12), np.zeros(13)])
        X[N_PLANT : N_PLANT + 3] = SCORBOT_ANGLE_MAP.T_inv @ X[0:3] - 0.01 * dq  # previous reading
        _, V, _ = eng.sample(X[:N_PLANT], X[N_PLANT:], P)
        outs.append(np.asarray(V).ravel())
    assert np.allclose(outs[0] - outs[1], HW.back_emf_constant * HW.gear_ratio * dq, rtol=1e-9)


@pytest.mark.parametrize("name", ["assc", "asc", "pdg"])
def test_ideal_actuator_converges_to_the_continuous_simulation(name: str) -> None:
    ctrl = make_controller(name)
    sim = simulate(ctrl, Scenario(duration=3.0, disturbance="none"), robot=scorbot()).result
    gaps = []
    for T in (2e-4, 1e-4):
        lp = DigitalLoop(period=T, substeps=4)
        r = experiment_engine(ctrl, lp.substeps, robot=scorbot()).run(
            ctrl,
            experiment_scenario(3.0, lp),
            hardware=HW,
            loop=lp,
            effects=Effects(ideal=True, encoder=False),
            robot=scorbot(),
        )
        idx = np.searchsorted(r.t, sim.t - 1e-12)
        gaps.append(np.abs(r.phi[idx] - sim.phi).max())
    assert gaps[1] < 2e-3
    assert 1.6 < gaps[0] / gaps[1] < 2.4  # first order in the period


def test_energy_balances_along_a_run(default_run) -> None:
    ex = default_run
    assert energy_residual(ex.run, ex.hardware, ex.effects) < 1e-4
    assert ex.run.signals["energy"][-1, 0:3].min() > 0  # the motors drew energy


def test_energy_check_objects_to_a_motor_without_back_emf() -> None:
    """A motor that makes torque but has no back-EMF creates energy; the balance must say so."""
    ex = run_experiment(
        "assc", setup=ExperimentSetup(duration=5.0), effects=Effects().without("back_emf"), robot=scorbot()
    )
    assert energy_residual(ex.run, ex.hardware, ex.effects) > 1e-3


def test_warm_start_uses_the_simulations_last_weights() -> None:
    ctrl = make_controller("assc")
    W = warm_start_weights(ctrl, 0, robot=scorbot())
    sim = simulate(ctrl, Scenario(seed=0), robot=scorbot()).result
    assert np.array_equal(W, sim.W[-1]) and np.linalg.norm(W) > 0.01
    warm = run_experiment(ctrl, setup=ExperimentSetup(duration=0.1), robot=scorbot())
    zero = run_experiment(ctrl, setup=ExperimentSetup(duration=0.1, warm_start="zero"), robot=scorbot())
    assert np.array_equal(warm.run.W[0], W) and np.all(zero.run.W[0] == 0)
    assert warm_start_weights(make_controller("ctc"), robot=scorbot()).size == 0


def test_summary_has_the_documented_keys(default_run) -> None:
    s = default_run.summary()
    for k in ("controller", "period_s", "diverged", "max_error_after_convergence", "rms_error", "peak_duty",
              "saturated_fraction", "quantisation_step_rad", "warm_start", "wall_time_s"):  # fmt: skip
        assert k in s
    assert len(s["max_error_after_convergence"]) == 3 and s["quantisation_step_rad"] == HW.joint_resolution
    short = run_experiment("assc", setup=ExperimentSetup(duration=2.0), robot=scorbot()).summary()
    assert short["max_error_after_convergence"] is None


# ----------------------------------------------------------------------------- stability
def test_period_jacobian_matches_finite_differences() -> None:
    ctrl = make_controller("assc")
    eng = experiment_engine(ctrl, 50, robot=scorbot())
    a = hardware_vector(HW, DigitalLoop(), Effects().without("saturation", "pwm", "encoder"))
    P = _paper_P(ctrl, DigitalLoop(period=0.002, substeps=50), a)
    rng = np.random.default_rng(0)
    X = np.concatenate([[0.3, 0.4, -0.2], [0.1, -0.1, 0.2], [0.1, -0.1, 0.05], np.zeros(9)])
    Xc = np.concatenate([0.1 * rng.standard_normal(21), [0.29, 0.39, -0.6], [0.1, -0.1, 0.3], np.zeros(6), [3.0]])
    X = np.concatenate([X, Xc])
    J = period_jacobian(ctrl, 50, X, P, robot=scorbot())
    step = 1e-6
    cols = [0, 4, 7, N_PLANT + 21, N_PLANT + 25]
    for j in cols:
        e = np.zeros(X.size)
        e[j] = step
        fd = (np.asarray(eng.period(X + e, P)[0]).ravel() - np.asarray(eng.period(X - e, P)[0]).ravel()) / (2 * step)
        keep = np.r_[0:9, N_PLANT : X.size - 1]
        assert np.allclose(J[keep, j], fd[keep], rtol=1e-5, atol=1e-6 * np.abs(fd).max())


def test_linearised_and_simulated_stability_agree_around_the_largest_stable_period() -> None:
    ctrl = make_controller("assc")
    Ts = largest_stable_period(ctrl, robot=scorbot())
    assert 5e-4 < Ts < 5e-3
    for T, expected in ((0.7 * Ts, True), (1.5 * Ts, False)):
        lp = DigitalLoop(period=T)
        assert (spectral_radius(ctrl, loop=lp, robot=scorbot()) < 1.0) is expected
        assert stable_by_simulation(ctrl, loop=lp, robot=scorbot())[0] is expected


def test_motors_lengthen_the_stable_period_and_a_smaller_gain_more() -> None:
    ctrl = make_controller("assc")
    ideal = largest_stable_period(ctrl, effects=Effects(ideal=True), robot=scorbot())
    motors = largest_stable_period(ctrl, robot=scorbot())
    small_K = largest_stable_period(with_gain(ctrl, 5.0), robot=scorbot())
    assert 3e-4 < ideal < motors < small_K
    assert small_K / motors > 4.0  # at least about in proportion to 1/K


def test_shapley_shares_split_a_known_game_and_add_up_to_the_change() -> None:
    """Two computations: the shares of games whose Shapley values are known by hand (an additive game: each its own
    contribution; a pure interaction of a and b: half each; c a dummy), to 1e-15; a bracket of rtol widens each
    share's bounds to contain the share."""
    from itertools import combinations

    players = ("a", "b", "c")
    subsets = [S for k in range(4) for S in combinations(players, k)]
    additive = {S: 1.0 + 2.0 * ("a" in S) + 5.0 * ("b" in S) for S in subsets}
    shares, _ = shapley_shares(additive, players)
    assert shares == pytest.approx({"a": 2.0, "b": 5.0, "c": 0.0}, abs=1e-15)
    both = {S: 1.0 + 3.0 * ("a" in S and "b" in S) for S in subsets}
    shares, bounds = shapley_shares(both, players, rtol=0.01)
    assert shares == pytest.approx({"a": 1.5, "b": 1.5, "c": 0.0}, abs=1e-15)
    assert all(bounds[p][0] <= shares[p] <= bounds[p][1] and bounds[p][1] - bounds[p][0] > 0 for p in players)
    wrong = dict(both)
    wrong[("a",)] = 4.0  # a alone now does everything a and b did together: b's share falls
    assert shapley_shares(wrong, players)[0]["b"] < 1.5


def test_the_stable_periods_change_is_attributed_to_the_effects_that_make_it() -> None:
    """Two computations that must agree: the largest stable period with every effect of the linearised loop
    switched off and with an ideal torque source (two plant formulations of the same thing), to the bisections'
    two brackets (1 %).  The shares add up to the change from none to all (1e-12 s); the gear losses, which change
    no period at all with nothing else on, get a share near zero."""
    att = period_attribution(make_controller("assc"), robot=scorbot())
    assert len(att.periods) == 2 ** len(PERIOD_EFFECTS)
    assert att.none == pytest.approx(att.ideal, rel=2 * att.rtol)
    assert sum(att.shapley.values()) == pytest.approx(att.full - att.none, abs=1e-12)
    assert all(lo <= att.shapley[e] <= hi for e, (lo, hi) in att.shapley_interval.items())
    assert att.alone["gear_losses"] == 0.0 and abs(att.shapley["gear_losses"]) < 0.05 * (att.full - att.none)
    assert att.full == pytest.approx(largest_stable_period(make_controller("assc"), robot=scorbot()), rel=0.03)


# ----------------------------------------------------------------------------- claims
def _evidence(**kw):
    ev = {
        "period": 0.01,
        "bounds": [5e-3, 5e-3, 0.02],
        "max_after": [1e-3, 2e-3, 1e-2],
        "asc_max_after": [2e-3, 3e-3, 2e-2],
        "saturated": [0.0, 0.0, 0.0],
        "diverged": False,
        "assc": {"rms": 0.05, "max_after": 0.01, "rms_before": 0.1},
        "asc": {"rms": 0.06, "max_after": 0.02, "rms_before": 0.1},
        "zero": {"rms": 0.07, "max_after": 0.01, "rms_before": 0.2},
        "convergence_time": 10.0,
        "radius": 0.9,
        "sim_stable": True,
        "sim_last_error": 1e-3,
        "largest_stable_period": 0.02,
        "largest_stable_period_ideal": 0.01,
        "reflected_inertia": 0.04,
        "back_emf_damping": 1.2,
        "stall_torque": 2.7,
        "resolution": 6e-4,
    }
    ev.update(kw)
    stats = {k: RunStats(**ev[k]) for k in ("assc", "asc", "zero")}
    seqs = {k: None if ev[k] is None else tuple(ev[k]) for k in ("bounds", "max_after", "asc_max_after", "saturated")}
    return ExperimentEvidence(**{**ev, **stats, **seqs})


def experiment_claims(ev):
    """The rows of the experiment's claims: their rules (claims.experiment) and sentences (report.sentences)."""
    return render(experiment.PART, ev)


def test_claim_rules_confirm_and_refute() -> None:
    good = {c.id: c for c in experiment_claims(_evidence())}
    assert all(c.verdict == CONFIRMED for c in good.values()), [c.evidence for c in good.values()]
    bad = {
        c.id: c
        for c in experiment_claims(
            _evidence(
                max_after=[6e-3, 2e-3, 1e-2],
                asc={"rms": 0.04, "max_after": 0.02, "rms_before": 0.1},
                zero={"rms": 0.07, "max_after": 0.01, "rms_before": 0.05},
                radius=1.5,
                sim_stable=False,
                largest_stable_period=0.001,
            )
        )
    }
    assert all(c.verdict == REFUTED for c in bad.values())
    assert bad["exp.error_bounds"].margin == pytest.approx(math.log(5e-3 / 6e-3))
    mixed = {c.id: c for c in experiment_claims(_evidence(radius=1.2))}
    assert mixed["exp.period_stable"].verdict == NOT_CHECKABLE
    short = {c.id: c for c in experiment_claims(_evidence(max_after=None))}
    assert short["exp.error_bounds"].verdict == NOT_CHECKABLE


def _seeded(rms_before: list[float], zero: float, max_after: list[list[float]]) -> ExperimentEvidence:
    """Evidence over len(rms_before) warm-start seeds: ASSC's early RMS error and its per-joint max error after
    convergence per seed, the zero-weights run's early error (one run, no seed changes it)."""
    a = tuple((0.05, 0.01, r) for r in rms_before)
    return dataclasses.replace(
        _evidence(),
        assc=RunStats(0.05, 0.01, float(np.mean(rms_before)), a),
        zero=RunStats(0.07, 0.01, zero, ((0.07, 0.01, zero),)),
        max_after=tuple(np.mean(max_after, axis=0)),
        max_after_per_seed=tuple(tuple(m) for m in max_after),
        n_seeds=len(rms_before),
    )


def test_the_experiments_comparisons_are_judged_against_the_warm_start_seeds_spread() -> None:
    """The warm start 0.2 % better on average but +/-5 % from seed to seed is not significant ("not checkable",
    and the sentence says so); 20 % better at every seed stays confirmed, with its interval; the error bounds' margin
    over the seeds likewise.  Two computations: the margin and the mean of the seeds' rows (1e-12)."""
    noisy = _seeded([0.1, 0.105, 0.095, 0.0992], 0.1, [[1e-3, 2e-3, 1e-2]] * 4)
    rows = {c.id: c for c in experiment_claims(noisy)}
    assert rows["exp.warm_start"].verdict == NOT_CHECKABLE and "not significant" in rows["exp.warm_start"].evidence
    assert rows["exp.warm_start"].margin == pytest.approx(math.log(0.1 / np.mean([0.1, 0.105, 0.095, 0.0992])), 1e-12)
    clear = {c.id: c for c in experiment_claims(_seeded([0.08, 0.081, 0.079, 0.08], 0.1, [[1e-3, 2e-3, 1e-2]] * 4))}
    assert clear["exp.warm_start"].verdict == CONFIRMED and "95 % interval" in clear["exp.warm_start"].evidence
    edge = [[4.5e-3, 2e-3, 1e-2], [5.5e-3, 2e-3, 1e-2], [4.6e-3, 2e-3, 1e-2], [5.4e-3, 2e-3, 1e-2]]
    bounds = {c.id: c for c in experiment_claims(_seeded([0.08] * 4, 0.1, edge))}["exp.error_bounds"]
    assert bounds.verdict == NOT_CHECKABLE  # joint 1 at the bound on average, inside it or not by the seed
    one = {c.id: c for c in experiment_claims(_seeded([0.1], 0.1001, [[1e-3, 2e-3, 1e-2]]))}
    assert one["exp.warm_start"].verdict == CONFIRMED  # one seed: no interval, the verdict of the means


def test_default_experiment_verdicts_come_from_the_emulation() -> None:
    ev = experiment.evidence()
    claims = {c.id: c for c in experiment_claims(ev)}
    # at the paper's period and gains the loop is unstable by both computations
    assert ev.radius > 1 and not ev.sim_stable
    assert claims["exp.period_stable"].verdict == REFUTED
    after = np.asarray(ev.max_after)
    assert claims["exp.error_bounds"].verdict == (CONFIRMED if np.all(after <= [5e-3, 5e-3, 0.02]) else REFUTED)


# ----------------------------------------------------------------------------- options and CLI
@pytest.mark.parametrize(
    "make",
    [
        lambda: DigitalLoop(period=0.0),
        lambda: DigitalLoop(period=1.0),
        lambda: DigitalLoop(torque_map="table"),
        lambda: DigitalLoop(velocity_filter_hz=-1.0),
        lambda: DigitalLoop(substeps=2),
        lambda: ExperimentSetup(warm_start="cold"),
        lambda: ExperimentSetup(duration=float("nan")),
        lambda: Effects().without("friction"),
    ],
)
def test_bad_options_are_refused(make) -> None:
    with pytest.raises(OptionError):
        make()


def test_bad_hardware_is_refused() -> None:
    with pytest.raises(ParameterError, match="bridge_drop"):
        Hardware(bridge_drop=13.0)
    with pytest.raises(ParameterError, match="gear_efficiency"):
        Hardware(gear_efficiency=1.5)
    with pytest.raises(ResourceError, match="duration"):
        run_experiment(
            "assc", setup=ExperimentSetup(duration=3000.0), loop=DigitalLoop(period=1e-5, substeps=4), robot=scorbot()
        )


def test_cli_experiment_json(capsys) -> None:
    code = main(["experiment", "--duration", "12", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["controller"] == "assc" and out["period_s"] == 0.01
    assert len(out["max_error_after_convergence"]) == 3


def test_cli_experiment_text_and_plots(tmp_path, capsys) -> None:
    code = main(["experiment", "--duration", "12", "--plot", str(tmp_path / "figs")])
    out = capsys.readouterr().out
    assert code == 0 and "max |e_i| after 10 s:" in out and " rad" in out
    assert (tmp_path / "figs" / "errors.png").stat().st_size > 1000
    assert main(["experiment", "--duration", "2"]) == 0
    assert "n/a" in capsys.readouterr().out


def test_cli_experiment_divergence_exits_1(capsys) -> None:
    code = main(["experiment", "--duration", "2", "--without", "saturation", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 1 and out["diverged"] is True


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["experiment", "--without", "magic"], "--without"),
        (["experiment", "--period", "5"], "--period"),
        (["experiment", "--controller", "pid"], "--controller"),
        (["experiment", "--counts", "-3"], "--counts"),
    ],
)
def test_cli_experiment_bad_input_exits_2(argv, needle, capsys) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1


# ----------------------------------------------------------------------------- any robot on the rig
@pytest.fixture(scope="module")
def ur5():
    from assc_verify.robot import load_robot

    return load_robot("ur5")


def test_the_experiment_runs_another_robot_and_converges_to_its_continuous_simulation(ur5) -> None:
    """Two computations that must agree: the experiment's compiled loop on the UR5 with an ideal torque source
    (sampled every T, no encoder) and the compiled engine's continuous run of the same law on the same robot and
    reference.  Their gap must shrink in proportion to T (ratio 2 for T halved, within 1.6 to 2.4) and be below
    1e-4 rad at T = 0.1 ms."""
    ctrl = make_controller("pdg")
    sim = simulate(ctrl, Scenario(duration=1.0, disturbance="none"), robot=ur5).result
    gaps = []
    for T in (2e-4, 1e-4):
        lp = DigitalLoop(period=T, substeps=4)
        r = experiment_engine(ctrl, lp.substeps, ur5).run(
            ctrl,
            experiment_scenario(1.0, lp),
            hardware=HW,
            loop=lp,
            effects=Effects(ideal=True, encoder=False),
            robot=ur5,
        )
        assert r.info["robot"] == "ur5" and r.phi.shape[1] == 6
        idx = np.searchsorted(r.t, sim.t - 1e-12)
        gaps.append(np.abs(r.phi[idx] - sim.phi).max())
    assert gaps[1] < 1e-4
    assert 1.6 < gaps[0] / gaps[1] < 2.4  # first order in the period


def test_the_motor_driven_experiment_on_another_robot_logs_every_joint(ur5) -> None:
    """The rig's motors on the UR5's six joints: every channel has six columns, the encoder's counts are the floor
    of the true joint angle over the resolution, and the motors' energy balances."""
    ex = run_experiment("pdg", setup=ExperimentSetup(duration=0.5), robot=ur5)
    r = ex.run
    for k in ("phi_meas", "dphi_meas", "duty", "duty_raw", "counts", "current", "tau", "phid"):
        arr = r.signals[k] if k in r.signals else getattr(r, k)
        assert arr.shape == (r.t.size, 6), k
    assert r.signals["energy"].shape == (r.t.size, 18)
    q_true = r.phi @ ur5.angle_map.T_inv.T
    assert np.array_equal(r.signals["counts"], np.floor(q_true / HW.joint_resolution))
    assert energy_residual(r, ex.hardware, ex.effects) < 1e-4
    assert len(ex.rms_error) == 6 and ex.robot is ur5


def test_one_claims_evidence_gives_the_same_judgement_as_the_whole() -> None:
    """Two computations that must agree: each experiment claim judged on the whole Evidence and on the Evidence of
    that claim alone (``Part.judge(..., only=...)``, which leaves out the runs its rule does not read), the
    verdicts exactly and the margins to 1e-12 relative; a claim that is not the experiment's is refused."""
    from assc_verify.claims import Inputs

    inputs = Inputs({"hardware.resistance": 10.0})
    whole = experiment.PART.judge(inputs, seeds=(0, 1, 2))
    for cid in experiment.NEEDS:
        alone = experiment.PART.judge(inputs, seeds=(0, 1, 2), only=(cid,))
        assert list(alone) == [cid] and alone[cid].verdict == whole[cid].verdict
        assert alone[cid].margin == pytest.approx(whole[cid].margin, rel=1e-12)
    with pytest.raises(OptionError, match="sim.chattering"):
        experiment.evidence(claims=("sim.chattering",))
