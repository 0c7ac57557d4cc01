"""Other robots in action: n-joint laws, the robot engine, the engine registry, the n-joint UUB argument.

Two computations that must agree, per test:

* the n-joint laws in NumPy and in CasADi (1e-12);
* the compiled robot engine (CasADi recursion, CasADi reference, CasADi law)
  against a NumPy loop written here (Pinocchio's ABA, the Fourier
  reference in NumPy, the NumPy law, the library's RK4 on arrays) on the
  two-link arm, 1e-8 rad after 2 s;
* the exact dL/dt of the n-joint Lyapunov function against the central
  difference of L along a logged run (1 % in the median).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from assc_verify.cli import main
from assc_verify.control.laws import LawOutput, make_controller
from assc_verify.control.ops import CASADI, NUMPY
from assc_verify.errors import OptionError
from assc_verify.integrate import rk4_step
from assc_verify.kinematics.references import fourier_reference, workspace_circle
from assc_verify.model.urdf_io import library_urdf
from assc_verify.robot import load_robot
from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.simulation.engines import ENGINES, EngineSupportError, get_engine
from assc_verify.simulation.run import plan, simulate
from assc_verify.simulation.scenario import Scenario


@pytest.fixture(scope="module")
def two_link():
    return load_robot(library_urdf("two_link_planar.urdf"))


@pytest.fixture(scope="module")
def ur5():
    return load_robot("ur5")


@pytest.mark.parametrize("name", ["assc", "asc", "ctc", "pdg", "smc"])
@pytest.mark.parametrize("n", [2, 6])
def test_n_joint_laws_agree_numpy_casadi(name: str, n: int, two_link, ur5) -> None:
    """Each law for n joints: NumPy and CasADi give the same command and weight rate (1e-12)."""
    robot = two_link if n == 2 else ur5
    c = make_controller(name)
    rng = np.random.default_rng(n)
    phi, dphi = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
    ref = tuple(rng.uniform(-1, 1, n) for _ in range(3))
    W = rng.uniform(-1, 1, c.weight_count(n))
    theta = robot.dynamics.nominal
    g = c.gain_values(c.gain_vector())
    out_np = c.law(NUMPY.with_model(robot.dynamics), g, phi, dphi, ref, W, theta)
    assert isinstance(out_np, LawOutput) and np.shape(out_np.command) == (n,)
    out_ca = c.law(
        CASADI.with_model(robot.dynamics),
        g,
        ca.DM(phi),
        ca.DM(dphi),
        tuple(ca.DM(r) for r in ref),
        ca.DM(W),
        ca.DM(theta),
    )
    np.testing.assert_allclose(np.array(ca.evalf(out_ca.command)).ravel(), out_np.command, rtol=1e-12, atol=1e-12)
    if c.weight_count(n):
        assert c.weight_count(n) == 7 * n
        np.testing.assert_allclose(
            np.array(ca.evalf(out_ca.weight_rate)).ravel(), out_np.weight_rate, rtol=1e-12, atol=1e-12
        )


def test_assc_synchronises_around_the_ring_of_n_joints() -> None:
    """z = e + L1 (e - roll(e)) for six joints: e6 - e1 closes the ring."""
    c = make_controller("assc")
    e = np.arange(1.0, 7.0)
    ref = (e, np.zeros(6), np.zeros(6))
    out = c.law(NUMPY, c.gain_values(c.gain_vector()), np.zeros(6), np.zeros(6), ref, c.initial_weights(6), None)
    np.testing.assert_allclose(out.signals["z"], e + c.gains.L1 * (e - np.roll(e, -1)))


def test_robot_engine_against_a_numpy_loop(two_link) -> None:
    """The compiled loop against Pinocchio's ABA, the NumPy reference and law, and RK4 on arrays (1e-8 rad, 2 s)."""
    sc = Scenario(duration=2.0, disturbance="none", load_time=1.0)
    run = simulate("assc", sc, robot=two_link)
    c = make_controller("assc")
    ref = fourier_reference(two_link, workspace_circle(two_link))
    m = two_link.pinocchio_model
    d = m.createData()
    theta = two_link.dynamics.nominal
    ops = NUMPY.with_model(two_link.dynamics)
    g = c.gain_values(c.gain_vector())
    model_loaded = pin.Model(m)
    for i in range(1, model_loaded.njoints):
        model_loaded.inertias[i] = pin.Inertia.FromDynamicParameters(2.0 * m.inertias[i].toDynamicParameters())
    d_loaded = model_loaded.createData()

    def rhs(x: np.ndarray, t: float) -> np.ndarray:
        q, dq, W = x[:2], x[2:4], x[4:]
        qd, dqd, ddqd = (a[0] for a in ref.numpy(np.array([t])))
        out = c.law(ops, g, q, dq, (qd, dqd, ddqd), W, theta)
        mm, dd = (model_loaded, d_loaded) if t >= sc.load_time else (m, d)
        ddq = pin.aba(mm, dd, q, dq, out.command)
        return np.concatenate([dq, ddq, out.weight_rate])

    x = np.concatenate([ref.numpy(np.zeros(1))[0][0] + 0.05, np.zeros(2), np.zeros(14)])
    t = 0.0
    for _ in range(int(round(sc.duration / sc.step))):
        x = rk4_step(rhs, x, sc.step, t=t)
        t += sc.step
    assert np.abs(x[:2] - run.result.phi[-1]).max() < 1e-8
    assert np.abs(x[4:] - run.result.W[-1]).max() < 1e-8


def test_assc_runs_on_six_joints(ur5) -> None:
    """n-joint ASSC on the UR5 stays bounded and converges before the load change."""
    run = simulate("assc", Scenario(duration=10.0, load_time=20.0), robot=ur5)
    r = run.result
    assert not r.diverged and r.phi.shape[1] == 6 and r.W.shape[1] == 42
    assert np.linalg.norm(r.e[-1]) < 1e-2 < np.linalg.norm(r.e[0])
    assert run.summary()["engine"] == "fast"


def test_divergence_is_a_status_not_an_exception(two_link) -> None:
    """An absurd gain (K = 1e7 at the paper's step) blows up: the result says where, nothing is raised."""
    c = make_controller("assc")
    wild = dataclasses.replace(c, gains=dataclasses.replace(c.gains, K=1e7))
    run = simulate(wild, Scenario(duration=1.0), robot=two_link)
    assert run.result.diverged and 0 < run.result.diverged_at <= 1.0
    assert run.summary()["diverged"] is True


def test_engine_registry_refuses(two_link, tmp_path) -> None:
    assert set(ENGINES) == {"fast", "reference", "robot"}
    with pytest.raises(OptionError, match="unknown; choose one of fast, reference, robot"):
        get_engine("warp")
    from assc_verify.dynamics.user import load_user_model

    user = load_user_model(
        f"{library_urdf('two_link_planar.urdf').parents[1] / 'docs/examples/two_link/two_link_planar.py'}:dynamics", 2
    )
    robot = dataclasses.replace(two_link, dynamics=user)
    for name in ("fast", "robot"):
        with pytest.raises(EngineSupportError, match="CasADi"):
            get_engine(name).run(plan("assc", Scenario(duration=0.1), robot=robot))


def test_lyapunov_derivative_matches_the_logged_run(two_link) -> None:
    """dL/dt (exact, CasADi) against the central difference of L along a disturbance-free run (1 % median)."""
    from assc_verify.control.laws import ASSC
    from assc_verify.stability.lyapunov import ClosedLoop

    sc = Scenario(duration=4.0, disturbance="none", load_time=100.0, log_interval=0.001, step=2e-4)
    run = simulate("assc", sc, robot=two_link).result
    ref = fourier_reference(two_link, workspace_circle(two_link))
    cl = ClosedLoop(ASSC(), robot=two_link, reference=ref)
    Wid = np.full(14, 0.3)
    k = slice(500, None)
    out = cl.evaluate(run.t[k], run.e[k], run.dphid[k] - run.dphi[k], run.W[k], np.zeros((run.t[k].size, 2)), Wid)
    fd = np.gradient(out["L"], run.t[k])
    inner = slice(2, -2)
    rel = np.abs(fd[inner] - out["dLdt"][inner]) / np.maximum(np.abs(out["dLdt"][inner]), 1e-6)
    assert np.median(rel) < 1e-2


def test_the_papers_stability_analysis_on_another_robot(two_link) -> None:
    """One analysis for every robot (stability.analyse): on the two-link arm eta1 = k Wm^2 / (4 K), eta2 = Wm,
    b_d = a sqrt(n) as on the paper's robot, the result names the arm, and the paper's claims are judged on it."""
    from assc_verify.claims.rules import ClaimRules
    from assc_verify.claims.stability import PART
    from assc_verify.stability import analyse
    from assc_verify.stability.constants import Domain

    st = analyse(robot=two_link, domain=Domain(samples=2000), sampled=False, examples=60)
    c, g = st.constants, make_controller("assc").gains
    assert c.eta1 == pytest.approx(g.k * c.Wm**2 / (4 * g.K)) and c.eta2 == c.Wm
    assert c.b_d == pytest.approx(0.5 * np.sqrt(2))
    assert st.robot == (two_link.name, two_link.digest, 2)
    judged = PART.judge_all(st, ClaimRules())
    # the sampled-data limit, the long horizon and the certificate are the paper's report's: not judged here
    assert {"stab.eq4", "stab.eq15", "stab.beta", "stab.uub_proof", "stab.uub_fuzzy"} <= set(judged)
    assert not {"stab.sampled", "stab.uub_practice", "stab.uub_certified"} & set(judged)
    assert judged["stab.eq4"].verdict == "confirmed"  # M ds/dt of the arm's own loop, as the paper derives it


def test_cli_robot_commands(tmp_path, capsys) -> None:
    urdf = str(library_urdf("two_link_planar.urdf"))
    assert main(["simulate", "--controller", "asc", "--duration", "2", "--json"]) == 0
    paper_keys = set(json.loads(capsys.readouterr().out))
    assert main(["simulate", "--urdf", urdf, "--controller", "asc", "--duration", "2", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d) == paper_keys and d["engine"] == "fast"
    assert main(["simulate", "--robot", "no_such_robot", "--controller", "assc"]) == 2
    assert main(["simulate", "--robot", "ur5", "--controller", "assc", "--engine", "warp"]) == 2
    assert main(["stability", "--robot", urdf, "--examples", "30", "--skip-sampled", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["robot"]["joints"] == 2 and "fuzzy_beta_claim_holds" in s and s["sampled"] is None
    out = tmp_path / "beyond"
    argv = ["report", "--robot", urdf, "--duration", "4", "--skip", "experiment,embedded", "--out", str(out)]
    assert main([*argv, "--quiet"]) == 0
    folder = out / Path(urdf).stem  # one report per robot, the paper's document
    res = json.loads((folder / "results.json").read_text())
    assert res["sections"]["trajectory"]["n"] == 2 and res["options"]["skip"] == ["experiment", "embedded"]
    # the paper's sections, each asked of the arm: its own model, its URDF's audit (no printed table), its task,
    # the paper's scenario on it, the paper's stability claims on its own closed loop (no sampled-data limit,
    # horizon, certificate); the experiment and the generated C left out here
    from assc_verify.claims.model import PART as MODEL
    from assc_verify.claims.simulation import PART as SIM
    from assc_verify.claims.trajectory import PART as TRAJ

    ids = [c["id"] for c in res["claims"]]
    assert ids[:8] == list(MODEL.claim_ids)
    assert ids[8:10] == list(TRAJ.claim_ids)
    assert ids[10:16] == list(SIM.claim_ids)  # the paper's simulation claims on its scenario, on the arm
    stab = ["stab.eq4", "stab.eq10", "stab.eq14", "stab.eq15", "stab.beta", "stab.uub_proof", "stab.uub_fuzzy"]
    assert ids[16:] == stab
    model = {c["id"]: c["verdict"] for c in res["claims"][:8]}
    # a two-link arm's own rigid-body model: every property of the paper holds, except Property 1's one b_C
    assert model.pop("model.property1_C") == "refuted" and set(model.values()) == {"confirmed"}
    verdicts = {c["id"]: c["verdict"] for c in res["claims"]}
    assert verdicts["trajectory.ik"] == "confirmed"  # the circle at its tool, by its IK nearest the home pose
    assert list(res["sections"]) == ["model", "parameters", "trajectory", "simulation", "stability"]
    assert res["sections"]["parameters"]["validate_params"] is None  # the paper's table is the Scorbot's
    assert res["sections"]["simulation"]["gain_scale"]["rho"] > 0
    assert (folder / "report.md").read_text().count("two_link_planar") >= 3
    # Property 1 certified on the arm, against the cross-check's extremes over its 2,000 samples (the two
    # computations: interval branch and bound, and CasADi's model in doubles at the samples): every bracket holds
    # its sampled extreme (a bound is never inside what a sample reached), and M's and G's close within the budget
    cert, p1 = res["sections"]["model"]["property1_certified"], res["sections"]["model"]["crosscheck"]["property1"]
    assert cert["m_min"]["bound"] <= p1["m_min"] and cert["m_max"]["bound"] >= p1["m_max"]
    assert cert["b_G"]["bound"] >= p1["b_G"] and cert["c_C"]["bound"] >= p1["c_C"]
    assert cert["m_min"]["converged"] and cert["m_max"]["converged"] and cert["m_min"]["bound"] > 0
    text = (folder / "report.md").read_text()
    assert "**Certified from the other side.**" in text and "not certified here | kg m^2/s" in text
    assert main(["report", "--robot", "nope", "--out", str(tmp_path / "x")]) == 2


@pytest.mark.parametrize("name", ["assc", "asc", "ctc"])
def test_robot_engine_reproduces_the_fast_engine_on_the_scorbot(name: str) -> None:
    """The generic engine on the paper's robot (eq. (18) through the model interface, the Fourier series of the
    redundancy-resolving IK) against the fast engine (eq. (18) direct, closed-form IK): 1e-12 rad over 5 s."""
    sc = Scenario(duration=5.0)
    a = simulate(name, sc, engine="robot", robot=scorbot()).result
    b = simulate(name, sc, engine="fast", robot=scorbot()).result
    assert a.engine == "robot" and b.engine == "fast"
    assert np.abs(a.phid - b.phid).max() < 1e-12
    assert np.abs(a.phi - b.phi).max() < 1e-12
    assert np.abs(a.tau - b.tau).max() < 1e-9 * np.abs(b.tau).max()


def test_psi_of_a_robot_run_uses_the_loaded_parameters_after_the_load_change(two_link) -> None:
    """psi (eq. 4) along a run: the nominal theta before the load time, the loaded one after (computed here)."""
    from assc_verify.control.laws import psi
    from assc_verify.simulation.metrics import psi_true

    sc = Scenario(duration=2.0, load_time=1.0)
    res = simulate("assc", sc, robot=two_link).result
    out = psi_true(res, L2=5.0, robot=two_link)
    model = two_link.dynamics
    for k, theta in ((50, model.nominal), (150, model.loaded(model.nominal, 2.0))):
        M, C, G, F = model.numpy_terms(res.phi[k], res.dphi[k], theta)
        z, dz = res.signals["z"][k], res.signals["dz"][k]
        np.testing.assert_allclose(out[k], psi(np.dot, M, C, G, F, res.dphid[k], res.ddphid[k], z, dz, 5.0), rtol=1e-12)


def test_a_block_run_is_a_value() -> None:
    """The logged part of a run cannot be changed after the fact."""
    from assc_verify.simulation.blocks import BlockRun

    r = BlockRun(np.zeros((1, 2)), np.zeros((1, 1)), None, None)
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.diverged_at = 1.0  # type: ignore[misc]


def test_simulate_refuses_a_robot_that_is_not_a_robot() -> None:
    """A robot is a Robot: anything else is refused naming the argument (a name is resolved at the edge,
    assc_verify.plugins.resolve: the UR5's six joints)."""
    from assc_verify.errors import ArgumentTypeError
    from assc_verify.plugins import resolve

    with pytest.raises(ArgumentTypeError, match="a Robot"):
        simulate("assc", Scenario(duration=0.1), robot={"name": "ur5"})  # type: ignore[arg-type]
    with pytest.raises(ArgumentTypeError, match="'ur5'"):
        plan("assc", Scenario(duration=0.1), robot="ur5")  # type: ignore[arg-type]
    assert plan("assc", Scenario(duration=0.1), robot=resolve("ur5")).robot.n == 6


def test_the_engine_cache_tells_robots_with_the_same_urdf_apart() -> None:
    """The Scorbot's URDF with eq. (18) in phi and with its rigid-body model in q are two loops, not one."""
    from assc_verify.robots.scorbot.robot import scorbot
    from assc_verify.simulation.compiled_engine import compiled_engine

    c = make_controller("assc")
    paper, urdf = scorbot(), load_robot(library_urdf("scorbot_er.urdf"))
    assert paper.source == urdf.source and paper.joint_names == urdf.joint_names
    assert compiled_engine(c, paper.dynamics, 50) is not compiled_engine(c, urdf.dynamics, 50)
    assert compiled_engine(c, paper.dynamics, 50) is compiled_engine(c, scorbot().dynamics, 50)


def test_a_continuous_joint_is_a_revolute_joint_without_limits() -> None:
    """Two computations of the Kinova Jaco 2's dynamics (three continuous joints): Pinocchio on the URDF as
    written (a continuous joint as the cosine and sine of its angle, nq = 9 for nv = 6) and the library's
    revolute copy (one angle per joint).  M, the bias forces and G agree to 1e-12 relative at random states;
    the copy has no position limits, and the robot simulates and cross-checks against MuJoCo."""
    import pinocchio as pin

    robot = load_robot("kinova")
    assert robot.n == 6 and sum("is continuous" in n for n in robot.notes) == 3
    original = pin.buildModelFromUrdf(robot.source)
    assert (original.nq, original.nv) == (9, 6)
    copy = robot.pinocchio_model
    d0, d1 = original.createData(), copy.createData()
    rng = np.random.default_rng(5)
    for _ in range(20):
        th, dq, ddq = rng.uniform(-np.pi, np.pi, 6), rng.uniform(-2, 2, 6), rng.uniform(-5, 5, 6)
        q0 = []
        for i in range(1, original.njoints):
            a = th[original.joints[i].idx_v]
            q0 += [np.cos(a), np.sin(a)] if original.joints[i].nq == 2 else [a]
        q0 = np.array(q0)
        for f in (pin.crba, pin.computeGeneralizedGravity):
            a, b = f(original, d0, q0), f(copy, d1, th)
            assert np.abs(a - b).max() <= 1e-12 * np.abs(a).max()
        a, b = pin.rnea(original, d0, q0, dq, ddq), pin.rnea(copy, d1, th, dq, ddq)
        assert np.abs(a - b).max() <= 1e-12 * np.abs(a).max()
    continuous = [i for i, n in enumerate(robot.joint_names) if f"joint {n} is continuous" in " ".join(robot.notes)]
    assert continuous and np.all(robot.lower[continuous] <= -1e15) and np.all(robot.upper[continuous] >= 1e15)
    run = simulate("ctc", Scenario(duration=0.5, load_time=0.25, convergence_time=0.25), robot=robot)
    assert run.result.phi.shape[1] == 6 and not run.result.diverged


def test_the_engine_is_decided_in_one_place() -> None:
    """engine_for: the compiled engine by default and for any robot, sampled-data control included; quantisation
    takes the reference engine (the compiled one refuses it itself); an unknown name is refused with the known
    ones."""
    from assc_verify.robots.scorbot.robot import scorbot
    from assc_verify.simulation.compiled_engine import run_compiled
    from assc_verify.simulation.engines import engine_for

    plain, sampled = Scenario(duration=0.1), Scenario(duration=0.1, control_period=1e-3)
    assert engine_for(None, plain).name == "fast" and engine_for("robot", plain).name == "robot"
    assert engine_for(None, sampled).name == "fast" and engine_for("reference", sampled).name == "reference"
    quantised = Scenario(duration=0.1, quantization=1e-3)
    assert engine_for(None, quantised).name == "reference" and engine_for("fast", quantised).name == "reference"
    with pytest.raises(OptionError, match="choose one of fast, reference, robot"):
        engine_for("warp", plain)
    with pytest.raises(OptionError, match="reference engine"):
        run_compiled(make_controller("pdg"), quantised, scorbot())
    assert simulate("pdg", sampled, robot=scorbot()).result.engine == "fast"


@pytest.mark.parametrize(
    ("name", "disturbance", "tol"), [("ctc", "none", 1e-12), ("pdg", "none", 1e-12), ("assc", "sine", 1e-5)]
)
def test_the_reference_engine_runs_another_robot_as_the_compiled_one_does(
    two_link, name: str, disturbance: str, tol: float
) -> None:
    """Two engines on the two-link arm, 1 s with a load change: the compiled loop (CasADi recursion, generated C)
    against the reference engine (Pinocchio's ABA, the NumPy law, RK4 in Python).  Smooth laws agree to rounding
    (1e-12 rad); ASSC's switching term to the integration error of its discontinuity (1e-5 rad).  The load time
    0.50005 s is off the grid of RK4 stages: the compiled clock adds h once per step and drifts from k h by
    ~1e-14 s, so a load change on the grid may fall one stage apart in the two engines (about 3e-5 rad)."""
    sc = Scenario(duration=1.0, disturbance=disturbance, load_time=0.50005)
    a = simulate(name, sc, robot=two_link).result
    b = simulate(name, sc, robot=two_link, engine="reference").result
    assert (a.engine, b.engine) == ("fast", "reference") and a.phi.shape == b.phi.shape == (101, 2)
    assert np.abs(a.phid - b.phid).max() < 1e-12  # one Fourier series, evaluated by CasADi and by NumPy
    assert np.abs(a.phi - b.phi).max() < tol
    assert not a.diverged and not b.diverged


def test_the_reference_engine_follows_a_path_given_to_it(two_link) -> None:
    """The path passed in is the one followed: the compiled and the reference engines agree on its reference."""
    from assc_verify.kinematics.references import workspace_circle

    path = workspace_circle(two_link, radius=0.03, period=20.0)
    sc = Scenario(duration=0.2, disturbance="none")
    a = simulate("pdg", sc, robot=two_link, path=path).result
    b = simulate("pdg", sc, robot=two_link, path=path, engine="reference").result
    default = simulate("pdg", sc, robot=two_link, engine="reference").result
    assert np.abs(a.phid - b.phid).max() < 1e-12 and np.abs(b.phid - default.phid).max() > 1e-4


def test_a_run_plan_resolves_every_input_once() -> None:
    """plan(): a controller name, a robot (a name or URDF path resolved at the edge: the library's own Scorbot URDF
    is the paper's robot, the same value as the default), the engine and the scenario, resolved before any engine
    runs; a wrong type is refused naming the argument; executing a plan gives the run simulate() gives."""
    from assc_verify.errors import ArgumentTypeError
    from assc_verify.plugins import resolve
    from assc_verify.robots.scorbot.robot import scorbot
    from assc_verify.simulation.run import execute

    default = plan("pdg", robot=scorbot())
    assert default.robot is scorbot() and default.engine.name == "fast" and default.scenario == Scenario()
    assert default.controller.name == "pdg" and default.path is None
    assert plan("pdg", robot=resolve(library_urdf("scorbot_er.urdf"))).robot is scorbot()
    two = resolve(str(library_urdf("two_link_planar.urdf")))
    other = plan("assc", Scenario(duration=0.1, control_period=1e-3), robot=two)
    assert other.robot.n == 2 and other.robot.task is None and other.engine.name == "fast"
    with pytest.raises(ArgumentTypeError, match="robot"):
        plan("pdg", robot=3.0)  # type: ignore[arg-type]
    with pytest.raises(OptionError, match="no_such_robot"):
        resolve("no_such_robot")
    sc = Scenario(duration=0.2)
    assert execute(plan("pdg", sc, robot=scorbot())) is simulate("pdg", sc, robot=scorbot())  # the same run, kept once


def test_a_report_on_another_robot_refuses_the_papers_options_and_a_bad_duration() -> None:
    from assc_verify.errors import OptionError
    from assc_verify.report.common import ReportOptions
    from assc_verify.report.sections import SECTIONS, sections_for

    # one report: the same sections on the paper's robot and on another
    assert sections_for(ReportOptions()) is SECTIONS and sections_for(ReportOptions(robot="ur5")) is SECTIONS
    with pytest.raises(OptionError, match="robot"):
        ReportOptions(robot="ur5", urdf=Path("scorbot.urdf"))
    with pytest.raises(OptionError, match="robot"):
        ReportOptions(robot="  ")
    with pytest.raises(OptionError, match="duration"):
        ReportOptions(robot="ur5", duration=0.0)


def test_a_joint_without_limits_says_so_and_a_box_routine_takes_one_turn_of_it() -> None:
    """The Kinova arm's three continuous joints are loaded with infinite bounds (not +/- 1e16 rad) and named by
    ``unbounded``; its joint box gives them one turn, [-pi, pi], as the plugin's joint states and a candidate's
    region do.  certify_property1 refuses the infinite box naming the joints; given the Pinocchio model's
    +/- 1e16 rad it cuts each such side to one turn (the URDF's terms are 2 pi-periodic) and says so; the paper's
    closed form with a side wider than one turn is refused (its terms need not be periodic)."""
    from hypothesis import given, settings

    from assc_verify.certify.property1 import certify_property1
    from assc_verify.robots.scorbot.robot import scorbot
    from assc_verify.stability.candidate import Region
    from assc_verify.testing import joint_states

    kinova = load_robot("kinova")
    free = [k for k in range(kinova.n) if not np.isfinite(kinova.lower[k])]
    assert len(free) == 3 and kinova.unbounded == tuple(kinova.joint_names[k] for k in free)
    assert np.all(np.isinf(kinova.upper[free]))
    lo, hi = kinova.joint_box()
    assert np.all(lo[free] == -np.pi) and np.all(hi[free] == np.pi)
    bounded = [k for k in range(kinova.n) if k not in free]
    assert np.array_equal(lo[bounded], kinova.lower[bounded]) and np.array_equal(hi[bounded], kinova.upper[bounded])
    region = Region.of_robot(kinova)
    assert max(b - a for a, b in zip(region.phi_lower, region.phi_upper, strict=True)) <= 2 * np.pi + 1e-12

    @settings(max_examples=30, deadline=None)
    @given(joint_states(kinova))
    def inside(state) -> None:
        q, _ = state
        assert np.all(q >= lo) and np.all(q <= hi)

    inside()
    with pytest.raises(OptionError) as info:
        certify_property1(kinova, kinova.lower, kinova.upper, max_boxes=5, coriolis_boxes=0)
    assert all(kinova.joint_names[k] in str(info.value) for k in free)
    rb = kinova.rigid_body
    cert = certify_property1(kinova, rb.lower, rb.upper, max_boxes=5, coriolis_boxes=0)
    assert max(b - a for a, b in zip(cert.q_lower, cert.q_upper, strict=True)) <= 2 * np.pi + 1e-9
    assert len(cert.assumed) == 3 and all("one turn" in a for a in cert.assumed)
    paper = scorbot()
    with pytest.raises(OptionError) as wide:
        certify_property1(paper, paper.lower - 3.0, paper.upper + 3.0, max_boxes=5, coriolis_boxes=0)
    assert "one turn" in str(wide.value)


def test_the_gain_scale_is_the_lightest_mode_at_home() -> None:
    """claims.simulation.gain_scale against Pinocchio's CRBA at the home pose (rho = lambda_min(M) / (K h)), on the
    UR5 and the paper's robot, to 1e-12 relative (the same matrix, two routes: the robot's rigid-body model and a
    fresh crba call); the scaled law carries K, K2 and beta0 times rho and every other gain unchanged."""
    import pinocchio as pin

    from assc_verify.claims.simulation import gain_scale, scaled
    from assc_verify.control import make_controller
    from assc_verify.plugins import resolve

    for name in ("ur5", "scorbot"):
        robot = resolve(name)
        model = robot.pinocchio_model
        M = pin.crba(model, model.createData(), np.asarray(robot.home, dtype=float))
        M = np.triu(M) + np.triu(M, 1).T
        want = np.linalg.eigvalsh(M)[0] / (25.0 * 2e-4)
        assert gain_scale(robot, 25.0, 2e-4) == pytest.approx(want, rel=1e-12)
    asc = make_controller("asc")
    s = scaled(asc, 0.5)
    assert s.gains.K == asc.gains.K * 0.5 and s.gains.beta0 == asc.gains.beta0 * 0.5
    import dataclasses

    rest = [f.name for f in dataclasses.fields(asc.gains) if f.name not in ("K", "K2", "beta0")]
    assert rest and all(getattr(s.gains, k) == getattr(asc.gains, k) for k in rest)


def test_a_circles_fourier_reference_is_solved_once_per_robot_and_path(two_link) -> None:
    """fourier_reference keeps a circle's reference per robot and path: the second call hands back the same
    object, read-only; a circle moved by 1 mm is solved anew and its series differs (two solves, two answers)."""
    import dataclasses

    from assc_verify.kinematics.references import default_path, fourier_reference

    path = default_path(two_link)
    a, b = fourier_reference(two_link, path), fourier_reference(two_link, path)
    assert a is b and not a.a0.flags.writeable
    moved = dataclasses.replace(path, centre=path.centre + np.array([1e-3, 0.0, 0.0]))
    c = fourier_reference(two_link, moved)
    assert c is not a and not np.allclose(c.a0, a.a0)


def test_a_model_the_certificate_cannot_enclose_is_said_not_certified(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """Another robot's model with an operation that has no interval form (here the refusal of
    certify_property1, as a model with fmod gives it): the cross-check still runs, Property 1 is not certified,
    and the model section says why instead of raising; with it, the brackets are printed outward."""
    from assc_verify.certify import property1
    from assc_verify.claims import model
    from assc_verify.errors import OptionError
    from assc_verify.model.urdf_io import library_urdf
    from assc_verify.report.sections.model import _certified_paragraph
    from assc_verify.robot import load_robot

    arm = load_robot(library_urdf("two_link_planar.urdf"))
    ok = model.evidence(None, arm, samples=50, certify=True)
    assert ok.certified is not None and ok.uncertified == ""
    text = _certified_paragraph(ok.certified, "")
    m = ok.certified.m_min
    printed = float(text.split("m_min in [")[1].split(",")[0])
    assert printed <= m.bound and "closed" in text  # the certified side rounded down, still a lower bound
    assert "Expressions enclosed: M by the composite-rigid-body algorithm" in text  # a URDF's rigid body
    c = ok.certified.c_C_unfolded  # c_C's two searches said apart, as on the paper's robot
    assert c is not None and f"in {c.boxes} boxes" in text and "over the joints alone" in text

    def refuse(*_a, **_k):  # type: ignore[no-untyped-def]
        raise OptionError("function", "M", "uses fmod, which has no interval form")

    monkeypatch.setattr(property1, "certify_property1", refuse)
    ev = model.evidence(None, arm, samples=50, certify=True)
    assert ev.certified is None and "fmod" in ev.uncertified and ev.crosscheck.samples == 50
    assert _certified_paragraph(None, ev.uncertified).startswith("Property 1 is not certified here: uses fmod")
