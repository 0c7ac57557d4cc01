"""Closed-loop simulation: integrator, engines against each other, convergence, seeds, divergence."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from assc_verify.cli import main
from assc_verify.control import make_controller
from assc_verify.control.laws import CTCGains
from assc_verify.errors import OptionError
from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.simulation import Scenario
from assc_verify.simulation.compiled_engine import run_compiled
from assc_verify.simulation.reference import run_reference
from assc_verify.simulation.run import compare_engines, simulate

QUIET = dict(disturbance="none", load_time=1e6)


def test_rk4_on_a_linear_system_with_a_known_solution() -> None:
    """With the exact model and no disturbance, computed torque makes the error dynamics the linear system
    e'' + Kd e' + Kp e = 0, whose solution is known. RK4 (h = 1 ms) against it: 1e-9 rad (RK4 error ~h^4)."""
    g = CTCGains(Kp=4.0, Kd=4.0)  # critically damped, omega = 2 rad/s: e(t) = (e0 + (de0 + 2 e0) t) exp(-2 t)
    c = make_controller("ctc", gains=g)
    sc = Scenario(duration=3.0, step=1e-3, **QUIET)
    r = run_compiled(c, sc, scorbot())
    e0, de0 = r.e[0], r.dphid[0] - r.dphi[0]
    t = r.t[:, None]
    analytic = (e0 + (de0 + 2 * e0) * t) * np.exp(-2 * t)
    assert np.abs(r.e - analytic).max() < 1e-9


def test_ctc_converges_with_the_exact_model() -> None:
    r = simulate("ctc", Scenario(duration=5.0, **QUIET), robot=scorbot())
    en = np.linalg.norm(r.result.e, axis=1)
    assert en[0] > 0.5 and en[-1] < 1e-6  # starts ~1 rad off, ends at rounding level


@pytest.mark.parametrize(
    ("name", "scenario", "tol"),
    [
        ("ctc", Scenario(duration=0.3, **QUIET), 1e-12),
        ("assc", Scenario(duration=0.3), 1e-5),
        ("asc", Scenario(duration=0.3), 1e-4),
        ("smc", Scenario(duration=0.3), 1e-5),
    ],
)
def test_fast_engine_against_reference_engine(name: str, scenario: Scenario, tol: float) -> None:
    """Compiled closed loop (eq. 18 plant, closed-form IK) vs NumPy + Pinocchio ABA + CasADi IK.

    Smooth computed torque must agree to rounding (1e-12 rad); switching laws to the integration
    error of their discontinuity (1e-5 .. 1e-4 rad over 0.3 s).
    """
    c = compare_engines(name, scenario, robot=scorbot())
    assert c.max_state_difference < tol
    assert max(c.metric_differences.values()) < 1e-3


def test_seeds_reproduce_and_differ() -> None:
    sc = Scenario(duration=0.5)
    a, b = simulate("assc", sc, robot=scorbot()).result, simulate("assc", sc, robot=scorbot()).result
    c = simulate("assc", dataclasses.replace(sc, seed=1), robot=scorbot()).result
    assert np.array_equal(a.phi, b.phi) and np.array_equal(a.tau_d, b.tau_d)
    assert not np.array_equal(a.tau_d, c.tau_d)


def test_disturbance_table() -> None:
    d = Scenario(duration=1.0).disturbance_table()
    assert d.shape == (101, 3) and np.abs(d).max() <= 0.5 and np.abs(d).max() > 0.4
    assert np.abs(Scenario(duration=1.0, disturbance="none").disturbance_table()).max() == 0.0


def test_load_change_switches_the_plant() -> None:
    """Doubling kappa1..kappa7 at 0.2 s: both engines see it and agree (1e-5 rad)."""
    sc = Scenario(duration=0.4, load_time=0.2)
    c = compare_engines("assc", sc, robot=scorbot())
    assert c.max_state_difference < 1e-5
    same = simulate("assc", dataclasses.replace(sc, load_time=1e6), robot=scorbot()).result
    changed = simulate("assc", sc, robot=scorbot()).result
    assert np.abs(same.phi[-1] - changed.phi[-1]).max() > 1e-6


def test_divergent_run_is_reported() -> None:
    """ASSC with K = 25 at a step beyond RK4's stability limit (~2.8e-4 s) diverges and says so."""
    res = simulate("assc", Scenario(duration=1.0, step=1e-3), robot=scorbot())
    assert res.result.diverged and res.result.diverged_at is not None and res.result.diverged_at < 1.0
    bad = res.result.info["divergent_state"]  # the first logged state past the divergence rate
    assert bad.shape == (6 + 21,) and (not np.all(np.isfinite(bad)) or np.abs(bad[3:6]).max() > 1e3)


@pytest.mark.parametrize(("name", "period"), [("pdg", 1e-3), ("assc", 4e-4), ("asc", 4e-4)])
def test_the_sampled_data_mode_on_both_engines(name: str, period: float) -> None:
    """Two independent computations of one sampled-data run (the law at the sampling instants, its torque
    held, the weights jumping there): the compiled engine against the reference engine (Pinocchio's ABA, the
    NumPy law), 0.3 s with the uniform disturbance. The angles agree to 2e-5 rad and the weights to 5e-4
    (measured 7e-6 and 1.5e-4 over 1.5 s at 0.45 ms); the torque is held: constant between two sampling
    instants on both. ASSC's and ASC's switching term (sgn s) makes their logged torques differ by more where
    s crosses zero, so only PD plus gravity's torque is compared (to 1e-2 N m)."""
    c = make_controller(name)
    sc = Scenario(duration=0.3, step=5e-5, log_interval=0.002, control_period=period)
    fast, ref = run_compiled(c, sc, scorbot()), run_reference(c, sc, robot=scorbot())
    assert not fast.diverged and fast.engine == "fast"
    assert np.abs(fast.phi - ref.phi).max() < 2e-5
    if fast.W.size:
        assert np.abs(fast.W - ref.W).max() < 5e-4
    if name == "pdg":
        assert np.abs(fast.tau - ref.tau).max() < 1e-2
    # the hold: logged every 2 ms, sampled every `period`; the torque between two instants is the first's
    held = Scenario(duration=0.05, step=5e-5, log_interval=1e-4, control_period=4e-4)
    tau = run_compiled(c, held, scorbot()).tau
    blocks = tau[: 4 * (tau.shape[0] // 4)].reshape(-1, 4, tau.shape[1])
    assert np.abs(blocks - blocks[:, :1]).max() == 0.0 and np.abs(np.diff(blocks[:, 0], axis=0)).max() > 0


def test_the_compiled_engine_refuses_a_scenario_it_was_not_compiled_for() -> None:
    from assc_verify.kinematics.references import reference_source
    from assc_verify.simulation.compiled_engine import compiled_engine
    from assc_verify.simulation.tables import initial_reference

    c, sc = make_controller("pdg"), Scenario(duration=0.1, control_period=1e-3)
    eng = compiled_engine(c, scorbot().dynamics, sc.steps_per_log)  # continuous
    src = reference_source(scorbot(), None, "up")
    with pytest.raises(OptionError, match="control_period"):
        eng.run(c, sc, scorbot(), src, initial_reference(src)[:3])
    with pytest.raises(OptionError, match="quantization"):
        run_compiled(c, Scenario(duration=0.1, quantization=1e-3), scorbot())


@pytest.mark.parametrize(
    "kwargs",
    [{"step": 3e-3}, {"duration": -1.0}, {"disturbance": "pink"}, {"seed": -1}, {"control_period": 1.5e-4}],
)
def test_bad_scenarios(kwargs: dict) -> None:
    with pytest.raises(OptionError):
        Scenario(**kwargs)


def test_simulate_cli_json(capsys) -> None:
    code = main(["simulate", "--controller", "assc", "--duration", "1", "--json"])
    import json

    d = json.loads(capsys.readouterr().out)
    assert code == 0
    for key in (
        "controller",
        "engine",
        "duration_s",
        "step_s",
        "wall_time_s",
        "diverged",
        "diverged_at_s",
        "rms_error",
        "max_error_after_convergence",
        "max_sync_error_after_convergence",
        "chattering_tv",
        "peak_torque",
        "final_weight_norm",
    ):
        assert key in d
    assert d["diverged"] is False and d["engine"] == "fast"


def test_simulate_cli_divergence_exit_1_and_bad_input_exit_2(capsys, tmp_path) -> None:
    assert main(["simulate", "--controller", "assc", "--duration", "1", "--step", "1e-3", "--json"]) == 1
    capsys.readouterr()
    assert main(["simulate", "--controller", "nope"]) == 2
    assert main(["simulate", "--controller", "assc", "--load-change", "x"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 2
    assert main(["simulate", "--controller", "pdg", "--duration", "0.5", "--plot", str(tmp_path / "p")]) == 0
    assert (tmp_path / "p" / "pdg_tracking_errors.png").is_file()


def test_simulate_plot_draws_the_approximation_error_with_the_runs_own_gain(tmp_path, monkeypatch) -> None:
    """Two computations of ||psi - psi_hat|| for an ASSC run with Lambda_2 = 3: the one the run's figure
    draws and approximation_error with L2 = 3 directly; equal to the last bit (and unequal to L2 = 5's)."""
    import dataclasses

    from assc_verify.control import make_controller
    from assc_verify.report import figures
    from assc_verify.simulation.metrics import approximation_error
    from assc_verify.simulation.run import simulate

    ctrl = make_controller("assc")
    ctrl = dataclasses.replace(ctrl, gains=dataclasses.replace(ctrl.gains, L2=3.0))
    run = simulate(ctrl, Scenario(duration=0.5, load_time=0.25, convergence_time=0.25), robot=scorbot())
    assert run.surface_gain == 3.0 and make_controller("ctc").surface_gain is None
    drawn = {}

    def approximation(run, err, path, title):  # type: ignore[no-untyped-def]
        drawn["err"] = err
        return path

    monkeypatch.setattr(figures.runs, "approximation", approximation)  # the module run_figures calls it from
    figures.run_figures(run, tmp_path)
    np.testing.assert_array_equal(drawn["err"], approximation_error(run.result, L2=3.0, robot=scorbot()))
    assert not np.array_equal(drawn["err"], approximation_error(run.result, L2=5.0, robot=scorbot()))


def test_a_start_state_of_absurd_size_or_the_wrong_length_is_refused() -> None:
    """phi0 = (1e308, 0, 0) is no start state (refused by Scenario), and two angles for the paper's three joints
    are refused by plan, naming phi0 and the robot's joint count."""
    from assc_verify.errors import OptionError
    from assc_verify.simulation.run import plan

    with pytest.raises(OptionError) as big:
        Scenario(phi0=(1e308, 0.0, 0.0))
    assert big.value.option == "phi0"
    with pytest.raises(OptionError) as short:
        plan("assc", Scenario(phi0=(0.0, 0.0)), robot=scorbot())
    assert short.value.option == "phi0" and "3 angles" in short.value.reason
