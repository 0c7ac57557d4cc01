"""The compiled engine on the paper's robot read back: every logged signal against the NumPy law at the logged state.

Two computations that must agree: the signals the compiled closed loop logs (torque, s, beta,
psi_hat, z, dz, the reference) and the same law evaluated by NumPy at the logged state and
weights. The reference is checked against the Newton IK, the parameters a run is given against a
run with the defaults, and the torque limit against the clipped law.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from assc_verify.control import BUILT_IN, make_controller
from assc_verify.control.ops import NUMPY
from assc_verify.robots.scorbot.dynamics import PaperDynamics
from assc_verify.robots.scorbot.params import PaperParameters
from assc_verify.robots.scorbot.reference import CircleIK, circle_reference_function, circle_vector, paper_circle
from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.simulation import Scenario
from assc_verify.simulation.compiled_engine import OBS, compiled_engine, run_compiled
from assc_verify.simulation.result import SimulationResult
from assc_verify.trajectory import CirclePath, sample_trajectory


def run_fast(controller, scenario=None, *, params=None, path=None) -> SimulationResult:  # noqa: ANN001
    """The compiled engine on the paper's robot (with the parameter table ``params``)."""
    return run_compiled(controller, scenario or Scenario(), scorbot(params=params), path)


SC = Scenario(duration=0.5)
SIGNALS = {"assc": ("s", "beta", "psi_hat", "z", "dz"), "asc": ("s", "beta", "psi_hat", "z", "dz"), "smc": ("s",)}


@pytest.mark.parametrize("name", BUILT_IN)
def test_logged_signals_are_the_law_at_the_logged_state(name: str) -> None:
    """At every logged sample: the NumPy law at (phi, dphi, reference, W) gives the logged tau and
    signals (1e-9 relative: the fuzzy table is the same on both sides)."""
    c = make_controller(name)
    r = run_fast(c, SC)
    p = PaperParameters()
    g = c.gain_values(c.gain_vector())
    assert set(r.signals) == set(SIGNALS.get(name, ()))
    for k in range(0, r.t.size, 7):
        ref = (r.phid[k], r.dphid[k], r.ddphid[k])
        tau, _, extra = c.law(NUMPY.with_model(PaperDynamics()), g, r.phi[k], r.dphi[k], ref, r.W[k], p.as_vector())
        np.testing.assert_allclose(r.tau[k], tau, rtol=1e-9, atol=1e-12)
        for key in SIGNALS.get(name, ()):
            np.testing.assert_allclose(r.signals[key][k], extra[key], rtol=1e-9, atol=1e-12, err_msg=key)


def test_the_signals_are_not_zero() -> None:
    r = run_fast(make_controller("assc"), SC)
    for key in ("s", "beta", "psi_hat", "z", "dz"):
        assert np.abs(r.signals[key][1:]).max() > 1e-6, key


def test_the_compiled_reference_is_the_newton_ik() -> None:
    """Closed-form IK differentiated by CasADi against the Newton IK with exact rates (1e-9)."""
    r = run_fast(make_controller("ctc"), SC)
    traj = sample_trajectory(paper_circle(), duration=SC.duration, rate=1 / SC.log_interval, robot=scorbot())
    np.testing.assert_allclose(r.phid, traj.phi, atol=1e-9)
    np.testing.assert_allclose(r.dphid, traj.dphi, atol=1e-9)
    np.testing.assert_allclose(r.ddphid, traj.ddphi, atol=1e-8)


def test_reference_function_on_another_circle() -> None:
    path = CirclePath(np.array([0.34, 0.05, 0.42]), 0.03, 20.0, phase=0.3)
    f = circle_reference_function()
    traj = sample_trajectory(path, duration=2.0, rate=10.0, robot=scorbot())
    p = PaperParameters().as_vector()
    for k, t in enumerate(traj.t):
        phi, dphi, ddphi = (np.asarray(v).ravel() for v in f(t, circle_vector(path), p, -1.0))
        np.testing.assert_allclose(phi, traj.phi[k], atol=1e-9)
        np.testing.assert_allclose(dphi, traj.dphi[k], atol=1e-9)
        np.testing.assert_allclose(ddphi, traj.ddphi[k], atol=1e-8)


def test_a_path_passed_in_is_followed() -> None:
    path = CirclePath(np.array([0.34, 0.05, 0.42]), 0.03, 20.0)
    r = run_fast(make_controller("ctc"), SC, path=path)
    traj = sample_trajectory(path, duration=SC.duration, rate=1 / SC.log_interval, robot=scorbot())
    np.testing.assert_allclose(r.phid, traj.phi, atol=1e-9)


def test_parameters_passed_in_are_used() -> None:
    """The run's parameters are the plant's and PD+G's gravity model: a 20 % heavier arm moves differently."""
    c = make_controller("pdg")
    heavy = dataclasses.replace(PaperParameters(), kappa1=0.0072, kappa2=0.0024)
    a = run_fast(c, Scenario(duration=0.5, disturbance="none"))
    b = run_fast(c, Scenario(duration=0.5, disturbance="none"), params=heavy)
    assert np.abs(a.phi - b.phi).max() > 1e-4


def test_the_torque_limit_clips_the_law() -> None:
    c = make_controller("assc")
    r = run_fast(c, dataclasses.replace(SC, torque_limit=0.2))
    assert np.abs(r.tau).max() <= 0.2 + 1e-15
    p = PaperParameters()
    g = c.gain_values(c.gain_vector())
    k = 3
    ref = (r.phid[k], r.dphid[k], r.ddphid[k])
    tau, _, _ = c.law(NUMPY.with_model(PaperDynamics()), g, r.phi[k], r.dphi[k], ref, r.W[k], p.as_vector())
    np.testing.assert_allclose(r.tau[k], np.clip(tau, -0.2, 0.2), rtol=1e-9)


def test_disturbance_enters_the_plant_with_its_sign() -> None:
    """A constant +0.3 N m disturbance on every joint acts as tau - tau_d (eq. 1): under PD+G the
    steady error is -K^-1 tau_d-ish, i.e. phi ends below the reference (e > 0) on the shoulder."""
    c = make_controller("pdg")
    sc = Scenario(duration=3.0, disturbance="sine", sine_frequency=1e-9, disturbance_amplitude=0.3, load_time=1e6)
    r = run_fast(c, sc)
    assert np.all(r.tau_d[:, 1] > 0.2)
    assert r.e[-1, 1] > 0.0


def test_obs_layout_is_what_the_result_reads() -> None:
    assert OBS[0] == "tau" and {"phid", "dphid", "ddphid"} <= set(OBS)


def test_elbow_down_is_the_other_branch() -> None:
    """The elbow option picks the IK branch: up has phi3 < phi2 (the paper's), down phi3 > phi2,
    and both put the wrist on the same point (the closed-form IK's two solutions)."""
    from assc_verify.kinematics.fk import CasadiKinematics
    from assc_verify.robots.scorbot.angles import SCORBOT_ANGLE_MAP
    from assc_verify.robots.scorbot.urdf import load_scorbot

    up = run_fast(make_controller("ctc"), Scenario(duration=0.1, elbow="up"))
    down = run_fast(make_controller("ctc"), Scenario(duration=0.1, elbow="down"))
    assert np.all(up.phid[:, 2] < up.phid[:, 1]) and np.all(down.phid[:, 2] > down.phid[:, 1])
    built = run_fast(make_controller("ctc"), Scenario(duration=0.1, elbow="".join(["u", "p"])))  # not interned
    np.testing.assert_array_equal(built.phid, up.phid)
    np.testing.assert_array_equal(built.phi, up.phi)
    kin = CasadiKinematics(load_scorbot())
    p_up = kin.position(SCORBOT_ANGLE_MAP.q_from_phi(up.phid))
    p_down = kin.position(SCORBOT_ANGLE_MAP.q_from_phi(down.phid))
    np.testing.assert_allclose(p_up, p_down, atol=1e-12)


@pytest.mark.parametrize("duration", [0.99, 1.0, 1.01, 2.0, 2.5])
def test_runs_across_block_boundaries_are_continuous(duration: float) -> None:
    """The engine integrates in compiled blocks of 100 logging intervals, the last one padded past the run's
    end, and a last sample alone (1.0 s, 2.0 s: 101 and 201 samples) is observed without a block: a run of
    any length equals the start of a longer run, sample by sample, bit for bit (the same intervals are the
    same computations; the observation of a last sample is the block's expression evaluated by CasADi)."""
    long = run_fast(make_controller("assc"), Scenario(duration=2.5))
    part = run_fast(make_controller("assc"), Scenario(duration=duration))
    n = part.t.size
    assert n == round(duration / 0.01) + 1
    for key in ("phi", "dphi", "tau", "W", "phid", "ddphid"):
        np.testing.assert_array_equal(getattr(part, key), getattr(long, key)[:n], err_msg=key)
    for key, value in part.signals.items():
        np.testing.assert_array_equal(value, long.signals[key][:n], err_msg=key)
    np.testing.assert_allclose(part.t, long.t[:n], rtol=0, atol=1e-12)


def test_divergence_is_dated_to_the_logging_interval() -> None:
    """The result ends at the last finite state before the reported time; the state past the rate is kept."""
    part = run_fast(make_controller("assc"), Scenario(duration=2.0, step=1e-3))
    assert part.diverged and part.diverged_at is not None and part.diverged_at < 2.0
    assert part.t[-1] == pytest.approx(part.diverged_at - 0.01, abs=1e-12)
    assert np.all(np.isfinite(part.phi)) and np.abs(part.dphi).max() <= 1e3
    bad = part.info["divergent_state"]
    assert bad.shape == (6 + 21,) and (not np.all(np.isfinite(bad)) or np.abs(bad[3:6]).max() > 1e3)


def test_compile_time_and_cache_info_are_reported() -> None:
    from assc_verify.simulation import tables

    c = make_controller("pdg")
    eng = compiled_engine(c, scorbot().dynamics, SC.steps_per_log)
    tables._TABLES.clear()
    r = run_fast(c, SC)
    assert r.info["reference_blocks_reused"] == 0
    assert r.compile_time_s == eng.block.compile_time_s
    info = {"compiled": eng.block.compiled, "cached": eng.block.cached, "library": eng.block.library}
    assert {k: r.info[k] for k in info} == info
    # the run's one block of reference (51 logging intervals) is kept, and the next run finds it
    assert run_fast(c, SC).info["reference_blocks_reused"] == 1
    assert r.engine == "fast" and r.controller == "pdg" and r.wall_time_s > 0


def test_a_run_that_ends_before_its_divergence_does_not_diverge() -> None:
    """The state after the last logged interval is outside the run: a run one interval shorter than
    the time a longer run diverges at ends normally."""
    sc = Scenario(duration=1.0, step=1e-3, log_interval=1e-3)  # RK4 unstable: diverges within a few ms
    t_div = run_fast(make_controller("assc"), sc).diverged_at
    assert t_div is not None and t_div >= 0.002
    short = dataclasses.replace(sc, duration=round(t_div - 1e-3, 3))
    r = run_fast(make_controller("assc"), short)
    assert not r.diverged and r.t[-1] == pytest.approx(t_div - 1e-3, abs=1e-9)


def test_the_divergence_rate_is_the_threshold_on_the_rates() -> None:
    """A well-behaved run with a divergence rate below its own largest |dphi| is stopped at the first
    logging time whose state exceeds the rate; every state before it is below the rate."""
    import time

    free = run_fast(make_controller("pdg"), Scenario(duration=3.0, disturbance="none"))
    top = float(np.abs(free.dphi).max())
    rate = 0.99 * top  # crossed a few logging intervals into the run, not at its first
    t0 = time.perf_counter()
    part = run_fast(make_controller("pdg"), Scenario(duration=3.0, disturbance="none", divergence_rate=rate))
    elapsed = time.perf_counter() - t0
    assert part.diverged
    assert 0 < part.wall_time_s <= elapsed  # the stopped run's own time
    first = int(np.argmax(np.abs(free.dphi).max(axis=1) > rate))  # the first logged state past the rate
    assert first >= 3
    assert part.diverged_at == pytest.approx(free.t[first], abs=1e-12)
    assert np.abs(part.dphi).max() <= rate and part.t.size == first


def test_wall_time_is_the_runs_own_and_the_engine_takes_keywords() -> None:
    import time

    c = make_controller("pdg")
    robot = scorbot()
    eng = compiled_engine(c, robot.dynamics, SC.steps_per_log)
    t0 = time.perf_counter()
    source = CircleIK(paper_circle(), PaperParameters())
    r = eng.run(scenario=SC, controller=c, robot=robot, reference=source, phi0=np.asarray(SC.phi0))
    assert 0 < r.wall_time_s <= time.perf_counter() - t0
    with pytest.raises(dataclasses.FrozenInstanceError):
        eng.steps_per_log = 2  # type: ignore[misc]


@pytest.mark.parametrize("joint, offset", [(0, -2.0), (1, -0.8), (2, 0.8)])
def test_every_joints_rate_is_watched(joint: int, offset: float) -> None:
    """With a large initial error on one joint, that joint is the fastest; a divergence rate between
    its largest |dphi| and the other joints' stops the run, so the check reads that joint's rate."""
    phi0 = [0.01, 0.01, 0.01]
    phi0[joint] += offset
    sc = Scenario(duration=2.0, disturbance="none", phi0=tuple(phi0))
    free = run_fast(make_controller("pdg"), sc)
    peaks = np.abs(free.dphi).max(axis=0)
    others = max(peaks[k] for k in range(3) if k != joint)
    assert peaks[joint] > 1.1 * others  # the precondition: this joint alone is the fastest
    stopped = run_fast(make_controller("pdg"), dataclasses.replace(sc, divergence_rate=0.5 * (peaks[joint] + others)))
    assert stopped.diverged
    assert stopped.info["divergent_state"].shape == (6,)  # phi and dphi of the plant (PD+G has no weights)


def test_the_fuzzy_gain_is_one_column_and_the_sliding_variable_three() -> None:
    r = run_fast(make_controller("assc"), SC)
    n = r.t.size
    assert r.signals["beta"].shape == (n,) and r.signals["s"].shape == (n, 3) and r.signals["psi_hat"].shape == (n, 3)


def test_the_divergence_check_reads_rates_not_angles() -> None:
    """Started on the reference, the arm moves at a few hundredths of a rad/s while its angles are
    about a radian: a divergence rate of 0.5 rad/s stops nothing."""
    ref = sample_trajectory(duration=0.1, rate=100.0, robot=scorbot())
    sc = Scenario(duration=5.0, disturbance="none", phi0=tuple(ref.phi[0]), divergence_rate=0.5)
    for name in ("pdg", "ctc"):
        r = run_fast(make_controller(name), sc)
        assert not r.diverged and np.abs(r.dphi).max() < 0.5 < np.abs(r.phi).max()
    assert run_compiled(controller=make_controller("pdg"), scenario=SC, robot=scorbot()).t.size == SC.n_logs


def test_the_rk4_step_takes_the_reference_from_its_table() -> None:
    """The step computes no inverse kinematics (no acos): the reference at t comes with the state, the
    one at t + h/2 and t + h from the table; the step hands on the table's t + h entry, and the table is
    the closed-form reference at the step's own stage times (two computations: the table's
    accumulated times against the step's, and its values against the reference function; exactly)."""
    import casadi as ca

    from assc_verify.simulation.compiled_engine import step_functions
    from assc_verify.simulation.tables import reference_step_function

    c = make_controller("assc")
    robot = scorbot()
    step, _, _, _ = step_functions(c, robot.dynamics)
    acos = sum(step.instruction_id(k) == ca.OP_ACOS for k in range(step.n_instructions()))
    assert acos == 0
    source = CircleIK(paper_circle(), PaperParameters(), "up")
    eng = compiled_engine(c, robot.dynamics, SC.steps_per_log)
    X0, P = eng.inputs(c, SC, robot.dynamics, source, np.asarray(SC.phi0))
    h, r, p = SC.step, circle_vector(paper_circle()), PaperParameters().as_vector()
    t1, R = (np.asarray(v).ravel() for v in reference_step_function(source.function())(0.0, h, source.vector()))
    X1 = np.asarray(step(X0, np.zeros(3), P, R)).ravel()
    assert X1[6 + c.weight_count(3)] == t1[0] == h
    np.testing.assert_array_equal(X1[-9:], R[9:])
    ref = circle_reference_function()
    for t, part in ((0.5 * h, R[:9]), (h, R[9:])):
        np.testing.assert_array_equal(part, np.concatenate([np.asarray(v).ravel() for v in ref(t, r, p, -1.0)]))


def test_reference_tables_follow_the_loops_clock_block_after_block() -> None:
    """A run's tables against the reference function at the stage times of the loop, whose clock adds h
    once per step (t_k + h/2 and t_k + h from t_k), across a block boundary and after the block the run
    ends in: the same numbers exactly; a second run reuses them."""
    from assc_verify.simulation import tables as fast

    h, r, p = SC.step, circle_vector(paper_circle()), PaperParameters().as_vector()
    down, up = CircleIK(paper_circle(), PaperParameters(), "down"), CircleIK(paper_circle(), PaperParameters(), "up")
    steps = SC.steps_per_log * 100
    fast._TABLES.clear()
    tab = fast.ReferenceTables(down, h, SC.steps_per_log, 2)
    assert tab.reused == 0
    both = np.hstack([tab.block(0), tab.block(1)])  # (18, 2 steps)
    tab.close()
    t = np.concatenate([[0.0], np.add.accumulate(np.full(2 * steps, h))])  # one addition of h per step
    k = np.array([0, 1, steps - 1, steps, steps + 1, 2 * steps - 1])
    ref = circle_reference_function().map(k.size)
    for row, times in ((slice(0, 9), t[k] + 0.5 * h), (slice(9, 18), t[k] + h)):
        want = np.vstack([np.asarray(v) for v in ref(times.reshape(1, -1), r, p, 1.0)])
        np.testing.assert_array_equal(both[row, k], want)
    fresh = fast.ReferenceTables(down, 2 * h, SC.steps_per_log, 2)  # asked for block 1 first
    assert fresh.block(1).shape == (18, steps) and fresh.block(0).shape == (18, steps)
    fresh.close()
    again = fast.ReferenceTables(down, h, SC.steps_per_log, 2)
    assert again.reused == 2 and again.block(1) is tab.block(1)
    again.close()
    other = fast.ReferenceTables(up, h, SC.steps_per_log, 1)  # the other elbow branch: its own table
    assert other.reused == 0 and not np.array_equal(other.block(0), both[:, :steps])
    other.close()


def test_reference_tables_keep_to_their_budget(monkeypatch: pytest.MonkeyPatch) -> None:
    """Over the budget, the least recently used scenario's tables are dropped, and a run whose own tables
    exceed it keeps none."""
    from assc_verify.simulation import tables as fast

    h = SC.step
    branch = {e: CircleIK(paper_circle(), PaperParameters(), e) for e in ("down", "up")}
    fast._TABLES.clear()
    one_block = 18 * SC.steps_per_log * 100 * 8
    monkeypatch.setattr(fast, "TABLE_BUDGET_BYTES", 2 * one_block)
    for elbow in ("down", "up"):
        t = fast.ReferenceTables(branch[elbow], h, SC.steps_per_log, 1)
        t.block(0)
        t.close()
    assert len(fast._TABLES) == 2
    t = fast.ReferenceTables(branch["down"], 2 * h, SC.steps_per_log, 1)  # a third scenario: the oldest goes
    t.block(0)
    t.close()
    elbows = [np.frombuffer(key[3])[-1] for key in fast._TABLES]  # the elbow sign ends the source's vector
    assert elbows == [-1.0, 1.0] and fast._TABLES[next(reversed(fast._TABLES))]
    big = fast.ReferenceTables(branch["down"], h, SC.steps_per_log, 3)  # three blocks: more than the budget
    for b in range(3):
        big.block(b)
    big.close()
    assert sum(tab.nbytes for blocks in fast._TABLES.values() for tab, _ in blocks) <= 2 * one_block


@pytest.mark.parametrize("name", ["assc", "asc"])
def test_a_load_change_at_t0_is_a_run_with_the_loaded_plant_from_the_start(name: str) -> None:
    """Two computations: a load change at t = 0 (kappa1..7 doubled from the first RK4 stage on) and a run
    whose plant has the doubled kappas from the start and no load change.  ASSC and ASC do not read the
    nominal model in their law, so the plants are the same at every stage and the arrays equal bit for bit;
    a plant that switched one stage late would move the run by about 1e-4 rad."""
    p = PaperParameters()
    doubled = dataclasses.replace(p, **{f"kappa{i}": 2.0 * getattr(p, f"kappa{i}") for i in range(1, 8)})
    at0 = run_fast(make_controller(name), Scenario(duration=1.0, load_time=0.0, load_factor=2.0), params=p)
    loaded = run_fast(make_controller(name), Scenario(duration=1.0, load_time=1e12), params=doubled)
    np.testing.assert_array_equal(at0.phi, loaded.phi)
    np.testing.assert_array_equal(at0.tau, loaded.tau)
