"""Your own controller (:mod:`assc_verify.control.user`): the one registry, loading a law from a file, its
checks, and the engine it runs on.

Two independent computations must agree: a user's function law against the built-in PD plus gravity with the
same gains, on each engine (to 1e-12 rad); a NumPy-only law runs on the reference engine, and its run equals
the same law written with ``ops`` on that engine (to 1e-12 rad).
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from assc_verify.control import CONTROLLERS, PDG, make_controller
from assc_verify.control.laws import ASC, ASSC, CTC, SMC, register_controller
from assc_verify.control.user import casadi_problem, load_controller
from assc_verify.errors import OptionError, UserModelError
from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.simulation import Scenario
from assc_verify.simulation.run import simulate

EXAMPLES = Path(__file__).resolve().parents[1] / "docs" / "examples" / "controllers"
SHORT = Scenario(duration=0.5, load_time=1e12)


def _law_file(tmp_path: Path, body: str, name: str = "law.py") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(body), encoding="utf-8")
    return path


def test_the_built_in_laws_are_registered_through_the_public_interface() -> None:
    """Every built-in law is in the one registry under its name, as register_controller put it there, and the
    registry refuses a second law under a taken name and a class that is not a law."""
    assert [CONTROLLERS[k] for k in ("assc", "asc", "ctc", "pdg", "smc")] == [ASSC, ASC, CTC, PDG, SMC]
    assert register_controller(PDG) is PDG  # the same class again: nothing changes

    class Other(PDG):
        name = "pdg"

    with pytest.raises(OptionError) as info:
        register_controller(Other)
    assert info.value.option == "controller"
    with pytest.raises(OptionError):
        register_controller(int)  # type: ignore[arg-type]


def test_a_users_law_in_the_registry_is_not_run_by_the_report(monkeypatch) -> None:
    """Once a user's law is loaded (and so registered), the report's simulation job still runs the library's five
    laws only (it ran every registered law, and a user's, without gain bundle, made the report fail)."""
    from assc_verify.claims import plan, simulation
    from assc_verify.control import BUILT_IN, CONTROLLERS

    load_controller(f"{EXAMPLES / 'pd_gravity.py'}:pd_gravity", _robot())
    assert "pd_gravity" in CONTROLLERS and BUILT_IN == ("assc", "asc", "ctc", "pdg", "smc")
    seen = {}
    monkeypatch.setattr(simulation, "measure", lambda *a, **kw: seen.update(kw))
    opts = type("Opts", (), {"seed": 0, "batch_seeds": (0,)})()
    plan._simulation(opts, None, {}, lambda msg: None, 1, Path("."))
    assert seen["controllers"] == BUILT_IN


def test_a_function_law_equals_the_built_in_law_it_copies() -> None:
    """docs/examples/controllers/pd_gravity.py (tau = Kp e + Kd de + G, Kp = 20, Kd = 2) against the built-in
    PD plus gravity with the same gains: the same joint angles to 1e-12 rad on the compiled engine and on the
    reference engine."""
    from assc_verify.control.laws import PDGGains

    law = load_controller(f"{EXAMPLES / 'pd_gravity.py'}:pd_gravity", _robot())
    assert CONTROLLERS["pd_gravity"] is type(law) and casadi_problem(law, _robot()) is None
    mine = simulate(law, SHORT, robot=scorbot())
    ref = simulate(PDG(gains=PDGGains(Kp=20.0, Kd=2.0)), SHORT, robot=scorbot())
    assert mine.result.phi.shape == ref.result.phi.shape
    assert np.abs(mine.result.phi - ref.result.phi).max() <= 1e-12
    slow = simulate(law, SHORT, engine="reference", robot=scorbot())
    slow_ref = simulate(PDG(gains=PDGGains(Kp=20.0, Kd=2.0)), SHORT, engine="reference", robot=scorbot())
    assert slow.result.engine == "reference" and np.abs(slow.result.phi - slow_ref.result.phi).max() <= 1e-12


def test_a_users_law_runs_on_another_robot_as_the_built_in_one_does() -> None:
    """The function law on the two-link arm (its own circle, n = 2) against the built-in PD plus gravity with the
    same gains: the same joint angles to 1e-12 rad."""
    from assc_verify.control.laws import PDGGains

    arm = _two_link()
    law = load_controller(f"{EXAMPLES / 'pd_gravity.py'}:pd_gravity", arm)
    mine = simulate(law, SHORT, robot=arm)
    ref = simulate(PDG(gains=PDGGains(Kp=20.0, Kd=2.0)), SHORT, robot=arm)
    assert mine.result.phi.shape[1] == 2 and np.abs(mine.result.phi - ref.result.phi).max() <= 1e-12


def test_a_users_copy_of_assc_gives_the_built_in_assc_on_the_papers_scenario() -> None:
    """docs/examples/controllers/my_assc.py (a Controller subclass written through the public interface) on the
    paper's 50 s scenario (disturbance seed 0, load change at 30 s), compiled engine, against the built-in ASSC:
    joint angles, weights and torques to 1e-12."""
    mine = simulate(load_controller(f"{EXAMPLES / 'my_assc.py'}:MyASSC", _robot()), Scenario(), robot=scorbot())
    ref = simulate(ASSC(), Scenario(), robot=scorbot())
    for key in ("phi", "W", "tau"):
        a, b = getattr(mine.result, key), getattr(ref.result, key)
        assert a.shape == b.shape and np.abs(a - b).max() <= 1e-12, key
    assert mine.metrics.rms_error == pytest.approx(ref.metrics.rms_error, rel=1e-12)


def _robot():
    from assc_verify.robots.scorbot.robot import scorbot

    return scorbot()


def test_a_numpy_only_law_runs_on_the_reference_engine_and_the_compiled_one_is_refused_by_name(tmp_path) -> None:
    """np.tanh on CasADi symbols fails: the law is NumPy-only, the default engine becomes the reference one, and
    asking for the compiled engine is refused with the reason; its run equals the same law written with ops
    (ops.tanh is not needed: a tanh of ops.exp) on the reference engine to 1e-12 rad."""
    from assc_verify.simulation.run import plan

    law = load_controller(f"{EXAMPLES / 'numpy_only.py'}:saturated_pd", _robot())
    reason = casadi_problem(law, _robot())
    assert reason is not None
    assert plan(law, SHORT, robot=scorbot()).engine.name == "reference"
    with pytest.raises(OptionError) as info:
        plan(law, SHORT, engine="fast", robot=scorbot())
    assert info.value.option == "engine" and "saturated_pd" in str(info.value)
    path = _law_file(
        tmp_path,
        """
        def with_ops(ops, phi, dphi, ref, model):
            phid, dphid, _ = ref
            _, _, G, _ = model(phi, dphi)
            x = 10.0 * (phid - phi)
            t = (1 - ops.exp(-2 * x)) / (1 + ops.exp(-2 * x))
            return 2.0 * t + 2.0 * (dphid - dphi) + G
        """,
    )
    same = load_controller(f"{path}:with_ops", _robot())
    a = simulate(law, SHORT, robot=scorbot())
    b = simulate(same, SHORT, engine="reference", robot=scorbot())
    assert np.abs(a.result.phi - b.result.phi).max() <= 1e-12


BAD = {
    "no such file": ("missing.py:law", None, "does not exist"),
    "does not import": ("broken.py:law", "def law(:\n", "raised SyntaxError"),
    "missing name": (
        "ok.py:nothing",
        "def law(ops, phi, dphi, ref, model):\n    return phi\n",
        "defines no controller",
    ),
    "wrong shape": ("shape.py:law", "def law(ops, phi, dphi, ref, model):\n    return phi[:2]\n", "must be 3 torques"),
    "NaN": ("nan.py:law", "def law(ops, phi, dphi, ref, model):\n    return phi * float('nan')\n", "not finite"),
    "raises": ("boom.py:law", "def law(ops, phi, dphi, ref, model):\n    raise RuntimeError('boom')\n", "boom"),
    "a built-in name": ("pdg.py:pdg", "def pdg(ops, phi, dphi, ref, model):\n    return phi\n", "built-in"),
    "six arguments": ("six.py:law", "def law(ops, phi, dphi, ref, model, extra):\n    return phi\n", "defines no"),
    "four arguments": ("four.py:law", "def law(ops, phi, dphi, ref):\n    return phi\n", "defines no"),
}


@pytest.mark.parametrize("what", list(BAD))
def test_bad_laws_are_refused_naming_the_module_the_name_and_the_problem(tmp_path, what: str) -> None:
    spec, body, problem = BAD[what]
    file, _, name = spec.partition(":")
    if body is not None:
        _law_file(tmp_path, body, file)
    with pytest.raises(UserModelError) as info:
        load_controller(f"{tmp_path / file}:{name}", _robot())
    message = str(info.value)
    assert file in message and problem in message, message


def test_the_command_line_runs_a_law_from_a_file_and_refuses_a_bad_one_in_one_line(tmp_path) -> None:
    """``assc-verify simulate --controller FILE.py:NAME`` runs the user's law (exit 0, its name in the JSON); a
    NumPy-only law says in one line that it takes the reference engine; a law that returns the wrong shape
    exits 2 with one line that names the file and the problem, and no traceback."""
    exe = [sys.executable, "-m", "assc_verify.cli"]
    ok = subprocess.run(
        [*exe, "simulate", "--controller", f"{EXAMPLES / 'pd_gravity.py'}:pd_gravity", "--duration", "0.2", "--json"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert ok.returncode == 0, ok.stderr
    assert '"controller": "pd_gravity"' in ok.stdout
    slow = subprocess.run(
        [*exe, "simulate", "--controller", f"{EXAMPLES / 'numpy_only.py'}:saturated_pd", "--duration", "0.05"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert slow.returncode == 0, slow.stderr
    assert "reference engine" in slow.stderr and "NumPy" in slow.stderr
    bad = _law_file(tmp_path, "def law(ops, phi, dphi, ref, model):\n    return phi[:1]\n")
    out = subprocess.run(
        [*exe, "simulate", "--controller", f"{bad}:law", "--duration", "0.1"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1 and "Traceback" not in out.stderr
    assert "law.py" in out.stderr and "torques" in out.stderr
    assert make_controller("assc").name == "assc"


def _two_link():
    from assc_verify.plugins import resolve

    root = Path(__file__).resolve().parents[1]
    return resolve(str(root / "urdf" / "two_link_planar.urdf"))


SETPOINT = [0.5, 0.3]


def test_the_energy_candidate_decreases_and_the_potential_alone_is_refused() -> None:
    """PD plus gravity on the two-link arm regulating to a set point (docs/examples/controllers): with V = kinetic
    energy + Kp |e|^2 / 2 the search finds no state with dV/dt > 0 (300 examples); with Kp |e|^2 / 2 alone it finds
    one, where the exact derivative equals the closed form -Kp e^T dq to 1e-12."""
    from assc_verify.stability.candidate import Region, load_candidate, search_decrease

    robot = _two_link()
    law = load_controller(f"{EXAMPLES / 'pd_gravity.py'}:pd_gravity", robot)
    region = Region(tuple(robot.lower), tuple(robot.upper), rate=2.0, t_max=0.0)
    good = search_decrease(law, load_candidate(f"{EXAMPLES / 'lyapunov.py'}:energy"), robot, region, setpoint=SETPOINT)
    assert good.decreases and good.counterexample is None and good.derivative == "exact"
    V = load_candidate(f"{EXAMPLES / 'lyapunov.py'}:potential_only")
    bad = search_decrease(law, V, robot, region, setpoint=SETPOINT)
    ce = bad.counterexample
    assert not bad.decreases and ce is not None and ce["dVdt"] > 0
    e = np.array(SETPOINT) - np.array(ce["phi"])
    assert ce["dVdt"] == pytest.approx(-20.0 * float(e @ np.array(ce["dphi"])), rel=1e-12, abs=1e-12)


def test_the_exact_derivative_of_the_energy_is_minus_kd_dq_squared() -> None:
    """CasADi's dV/dt of the energy candidate along PD plus gravity at 2,000 random states of the two-link arm
    equals the closed form -Kd |dq|^2 (Kd = 2; C is the Christoffel matrix, so dM/dt - 2C is skew) to 1e-9 of
    the sum of its terms' magnitudes; a candidate whose V is not a scalar is refused by name."""
    from assc_verify.stability.candidate import derivative_function, load_candidate

    robot = _two_link()
    law = load_controller(f"{EXAMPLES / 'pd_gravity.py'}:pd_gravity", robot)
    fn = derivative_function(law, load_candidate(f"{EXAMPLES / 'lyapunov.py'}:energy"), robot, SETPOINT)
    rng = np.random.default_rng(4)
    for _ in range(2000):
        phi, dq = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-2, 2, 2)
        _, dV, tol, *_ = (float(v) for v in fn(0.0, phi, dq, np.zeros(0)))
        assert abs(dV - (-2.0 * float(dq @ dq))) <= max(tol, 1e-12)

    def vector(ops, t, phi, dphi, W, ref, model):
        return phi

    with pytest.raises(UserModelError) as info:
        derivative_function(law, vector, robot, SETPOINT, "vector")
    assert "vector" in str(info.value) and "scalar" in str(info.value)


def test_the_candidate_command_exits_0_1_and_2() -> None:
    """``assc-verify stability --controller ... --lyapunov ...``: 0 when no state with dV/dt > 0 is found (with
    --certify, only when dV/dt < 0 is certified), 1 with the counterexample or a certificate still undecided, 2
    with one line for a missing candidate, a set point of the wrong size or an angle range with LO > HI."""
    exe = [
        sys.executable,
        "-m",
        "assc_verify.cli",
        "stability",
        "--controller",
        f"{EXAMPLES / 'pd_gravity.py'}:pd_gravity",
    ]
    urdf = str(Path(__file__).resolve().parents[1] / "urdf" / "two_link_planar.urdf")
    tail = ["--robot", urdf, "--setpoint", "0.5,0.3", "--examples", "100"]

    def run(*extra: str) -> subprocess.CompletedProcess:
        return subprocess.run([*exe, *extra], capture_output=True, text=True, timeout=300)

    good = run("--lyapunov", f"{EXAMPLES / 'lyapunov.py'}:energy", *tail)
    assert good.returncode == 0 and "no state with dV/dt > 0" in good.stdout, good.stderr
    proof = run("--lyapunov", f"{EXAMPLES / 'lyapunov.py'}:energy", *tail, "--certify", "--angles", "0.5,0.3",
                "--outside-rate", "0.1")  # fmt: skip
    assert proof.returncode == 0 and "certified: dV/dt < 0 on the whole region" in proof.stdout, proof.stderr
    wide = run("--lyapunov", f"{EXAMPLES / 'lyapunov.py'}:energy", *tail, "--certify", "--boxes", "500", "--json")
    assert wide.returncode == 1 and '"verdict": "undecided"' in wide.stdout, wide.stderr
    bad = run("--lyapunov", f"{EXAMPLES / 'lyapunov.py'}:potential_only", *tail, "--json")
    assert bad.returncode == 1 and '"decreases": false' in bad.stdout
    refuted = run("--lyapunov", f"{EXAMPLES / 'lyapunov.py'}:potential_only", *tail, "--certify", "--boxes", "500")
    assert refuted.returncode == 1 and "> 0 on the whole box phi1 in [" in refuted.stdout, refuted.stderr
    for extra in (
        ["--lyapunov", f"{EXAMPLES / 'lyapunov.py'}:nope", *tail],
        ["--lyapunov", f"{EXAMPLES / 'lyapunov.py'}:energy", "--robot", urdf, "--setpoint", "1,2,3"],
        ["--lyapunov", f"{EXAMPLES / 'lyapunov.py'}:energy", *tail, "--angles", "1:0,0"],
    ):
        out = run(*extra)
        assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1 and "Traceback" not in out.stderr


def test_a_positive_dv_dt_that_is_only_rounding_is_not_reported() -> None:
    """At the set point with dq = -1e-20 rad/s the damping torque Kd dq is lost against G in doubles, and the
    double-precision dV/dt of the energy is +4.7e-62 (exact: -Kd |dq|^2 = -4e-40).  Two computations of its sign,
    doubles and arb balls at the same state: the balls say it is not positive, and the search over the set
    point's rates (where hypothesis tries such rates) reports nothing."""
    from assc_verify.stability.candidate import derivative_function, load_candidate, search_decrease
    from assc_verify.stability.candidate.search import _certified_sign

    arm = _two_link()
    law = load_controller(f"{EXAMPLES / 'pd_gravity.py'}:pd_gravity", arm)
    V = load_candidate(f"{EXAMPLES / 'lyapunov.py'}:energy")
    fn = derivative_function(law, V, arm, SETPOINT)
    state = (0.0, tuple(SETPOINT), (-1e-20, -1e-20), ())
    _, dV, tol, *_ = (float(v) for v in fn(0.0, SETPOINT, [-1e-20, -1e-20], np.zeros(0)))
    assert dV > tol > 0  # the doubles' artefact the balls must catch
    positive = _certified_sign(fn)
    assert positive is not None and not positive(state) and positive((0.0, (0.0, 0.0), (0.0, -1.0), ())) is False
    res = search_decrease(law, V, arm, _energy_region((0.5, 0.3), 0.0), setpoint=SETPOINT, examples=300)
    assert res.decreases, res.counterexample
    pot = load_candidate(f"{EXAMPLES / 'lyapunov.py'}:potential_only")
    assert _certified_sign(derivative_function(law, pot, arm, SETPOINT))((0.0, (0.0, 0.0), (0.0, -1.0), ()))


def _energy_region(phi: tuple[float, float], outside_rate: float):
    from assc_verify.stability.candidate import Region

    return Region(phi, phi, rate=2.0, t_max=0.0, outside_rate=outside_rate)


@pytest.mark.parametrize("phi", [(0.5, 0.3), (1.2, -0.7)])
def test_the_certificate_proves_the_energy_decreases_outside_a_ball_of_rates(phi: tuple[float, float]) -> None:
    """Two computations of sup dV/dt over |dq_i| <= 2 rad/s, ||dq|| >= 0.1 rad/s at a fixed configuration of the
    two-link arm (PD plus gravity, the energy candidate): the closed form -Kd 0.1^2 = -0.02 (Kd = 2) and the
    interval branch and bound on CasADi's exact dV/dt.  The bound is below 0 (certified decrease), no lower than
    -0.02 (it is sound), and its found point lies in the region with dV/dt <= -0.02; at 20,000 random states of
    the region CasADi's dV/dt in doubles never exceeds the bound."""
    from assc_verify.stability.candidate import certify_decrease, derivative_function, load_candidate

    arm = _two_link()
    law = load_controller(f"{EXAMPLES / 'pd_gravity.py'}:pd_gravity", arm)
    V = load_candidate(f"{EXAMPLES / 'lyapunov.py'}:energy")
    cert = certify_decrease(law, V, arm, _energy_region(phi, 0.1), setpoint=SETPOINT, max_boxes=8000)
    b = cert.bound
    assert cert.verdict == "decreases" and cert.state is None
    assert cert.coordinates == ("dphi1", "dphi2") and cert.fixed["phi1"] == phi[0]
    assert -0.02 - 1e-12 <= b.bound < 0 and b.found <= -0.02 + 1e-12
    assert np.linalg.norm(b.argbest) >= 0.1 and np.all(np.abs(b.argbest) <= 2.0)
    best = cert.best
    assert best is not None and best["dVdt"] == b.found and best["phi"] == list(phi) and best["dphi"] == list(b.argbest)
    fn = derivative_function(law, V, arm, SETPOINT)
    rng = np.random.default_rng(11)
    dq = rng.uniform(-2.0, 2.0, (20_000, 2))
    dq = dq[np.linalg.norm(dq, axis=1) >= 0.1]
    dV = np.asarray(fn.map(dq.shape[0])(0.0, np.tile(phi, (dq.shape[0], 1)).T, dq.T, np.zeros((0, dq.shape[0])))[1])
    assert dV.max() <= b.bound
    assert cert.to_dict()["sup_dVdt"]["bound"] == b.bound


def test_a_refuting_box_is_found_only_where_the_function_is_certainly_positive() -> None:
    """refuting_box fed points where no box can refute objects: f(x, y) = x at x = 0 (every box around it holds
    x < 0), and at x = 0.5 under a condition y >= 0.9 that a box around y = 0 cannot meet; at x = 0.5 alone it
    returns a box inside the domain whose certified lower bound is its own lower x to 1e-8 (f is exact there)."""
    import casadi as ca

    from assc_verify.certify.interval import IntervalFunction
    from assc_verify.stability.candidate.certify import refuting_box

    z = ca.SX.sym("z", 2)
    F = IntervalFunction(ca.Function("f", [z], [ca.vertcat(z[0], z[1])]))
    lo, hi = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    assert refuting_box(F, [0.0, 0.0], lo, hi, []) is None
    assert refuting_box(F, [0.5, 0.0], lo, hi, [(1, 0.9)]) is None
    found = refuting_box(F, [0.5, 0.0], lo, hi, [])
    assert found is not None
    b_lo, b_hi, low = found
    assert np.all(lo <= b_lo) and np.all(b_hi <= hi) and b_lo[0] > 0 and b_lo[0] < 0.5 < b_hi[0]
    # a ball's radius has a 30-bit mantissa in Arb: the bound sits below the exact lower x by about 1e-9 of it
    assert low <= b_lo[0] and low == pytest.approx(b_lo[0], rel=1e-8)


def test_the_certificate_refutes_the_potential_alone_and_does_not_prove_what_it_cannot() -> None:
    """The checker fed wrong candidates objects.  (1) Kp |e|^2 / 2 alone over the joint box: a state where dV/dt
    > 0 on arb balls, and there the closed form -Kp e^T dq agrees with the certified value to 1e-9.  (2) The energy
    over a region holding dq = 0, where dV/dt = 0: never "decreases" (the bound stays >= 0).  (3) A law written in
    NumPy only is refused by name, and so is ASSC, whose fuzzy gain is a table lookup without an interval form."""
    from assc_verify.stability.candidate import Region, certify_decrease, load_candidate
    from assc_verify.stability.candidate.certify import box_text
    from assc_verify.stability.candidate.search import derivative_function

    arm = _two_link()
    law = load_controller(f"{EXAMPLES / 'pd_gravity.py'}:pd_gravity", arm)
    region = Region.of_robot(arm, rate=2.0, t_max=0.0)
    cert = certify_decrease(law, load_candidate(f"{EXAMPLES / 'lyapunov.py'}:potential_only"), arm, region,
                            setpoint=SETPOINT, max_boxes=2000)  # fmt: skip
    assert cert.verdict == "increases" and cert.state is not None
    st = cert.state
    e = np.array(SETPOINT) - np.array(st["phi"])
    assert st["dVdt"] > 0 and st["dVdt"] == pytest.approx(-20.0 * float(e @ np.array(st["dphi"])), rel=1e-9)
    assert np.all(np.abs(st["dphi"]) <= 2.0) and np.all(np.abs(st["phi"]) <= np.pi)
    # the refutation is a box too: dV/dt certified > 0 on all of it (arb balls), against CasADi's dV/dt at 2,000
    # random states of the box (double precision): every one at least the certified lower bound, to 1e-12
    box = cert.box
    assert box is not None and box["dVdt_lower"] > 0 and cert.to_dict()["box"] == box
    assert box_text(box).startswith("phi1 in [") and "dphi2 in [" in box_text(box)
    lo, hi = (np.array(box[k]["phi"] + box[k]["dphi"]) for k in ("lower", "upper"))
    assert np.all(lo <= np.array(st["phi"] + st["dphi"])) and np.all(np.array(st["phi"] + st["dphi"]) <= hi)
    assert np.all(hi - lo > 0) and np.all(np.abs(lo[2:]) <= 2.0) and np.all(np.abs(hi[2:]) <= 2.0)
    fn = derivative_function(law, load_candidate(f"{EXAMPLES / 'lyapunov.py'}:potential_only"), arm, SETPOINT)
    x = np.random.default_rng(5).uniform(lo, hi, (2000, 4))
    dV = np.asarray(fn.map(2000)(0.0, x[:, :2].T, x[:, 2:].T, np.zeros((0, 2000)))[1]).ravel()
    assert dV.min() >= box["dVdt_lower"] * (1 - 1e-12)
    energy = load_candidate(f"{EXAMPLES / 'lyapunov.py'}:energy")
    held = certify_decrease(law, energy, arm, _energy_region((0.5, 0.3), 0.0), setpoint=SETPOINT, max_boxes=3000)
    assert held.verdict == "undecided" and held.bound.bound >= 0 and not held.bound.converged
    numpy_law = load_controller(f"{EXAMPLES / 'numpy_only.py'}:saturated_pd", arm)
    with pytest.raises(UserModelError) as info:
        certify_decrease(numpy_law, energy, arm, region, setpoint=SETPOINT)
    assert "written with ops" in str(info.value) and "energy" in str(info.value)
    from assc_verify.robots.scorbot.robot import scorbot

    with pytest.raises(OptionError) as table:  # the fuzzy gain's table lookup has no interval form
        certify_decrease(make_controller("assc"), energy, scorbot(), Region.of_robot(scorbot(), outside_rate=0.1))
    assert table.value.option == "certify" and "OP_CALL" in str(table.value)


def test_the_rate_plane_is_the_closed_form_and_the_command_draws_it(tmp_path) -> None:
    """Two computations of dV/dt over a plane of rates: CasADi's exact derivative on an 81 x 81 grid (and central
    differences of the NumPy-only energy on an 11 x 11 grid) and the closed form -Kd (dq1^2 + dq2^2), to 1e-9 of
    the grid's largest |dV/dt| (differences: 1e-6).  --plot writes candidate_dVdt.png and names it in the JSON;
    bad joints, a grid too fine for differences and an empty --plot are refused by name."""
    from assc_verify.stability.candidate import load_candidate, rate_plane

    arm = _two_link()
    law = load_controller(f"{EXAMPLES / 'pd_gravity.py'}:pd_gravity", arm)
    energy = load_candidate(f"{EXAMPLES / 'lyapunov.py'}:energy")
    state = {"t": 0.0, "phi": [1.2, -0.7], "dphi": [0.3, -0.2], "W": []}
    plane = rate_plane(law, energy, arm, state, setpoint=SETPOINT)
    A, B = np.meshgrid(plane["axis"], plane["axis"], indexing="ij")
    closed = -2.0 * (A**2 + B**2)
    assert plane["joints"] == (0, 1) and plane["dVdt"].shape == (81, 81) and plane["derivative"] == "exact"
    assert np.abs(plane["dVdt"] - closed).max() <= 1e-9 * np.abs(closed).max()
    diff = rate_plane(law, _np_energy, arm, state, setpoint=SETPOINT, points=11)
    A, B = np.meshgrid(diff["axis"], diff["axis"], indexing="ij")
    assert diff["derivative"] == "central differences"
    assert np.abs(diff["dVdt"] + 2.0 * (A**2 + B**2)).max() <= 1e-6 * 16
    for kw, option in (({"joints": (1, 1)}, "joints"), ({"points": 101}, "points")):
        with pytest.raises(OptionError) as info:
            rate_plane(law, _np_energy, arm, state, setpoint=SETPOINT, **kw)
        assert info.value.option == option
    urdf = str(Path(__file__).resolve().parents[1] / "urdf" / "two_link_planar.urdf")
    base = [sys.executable, "-m", "assc_verify.cli", "stability", "--controller",
            f"{EXAMPLES / 'pd_gravity.py'}:pd_gravity", "--lyapunov", f"{EXAMPLES / 'lyapunov.py'}:potential_only",
            "--robot", urdf, "--setpoint", "0.5,0.3", "--examples", "50"]  # fmt: skip
    out = subprocess.run([*base, "--plot", str(tmp_path / "fig"), "--json"], capture_output=True, text=True,
                         timeout=300)  # fmt: skip
    png = tmp_path / "fig" / "candidate_dVdt.png"
    assert out.returncode == 1 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", out.stderr
    assert json.loads(out.stdout)["figure"] == str(png)
    empty = subprocess.run([*base, "--plot", ""], capture_output=True, text=True, timeout=300)
    assert empty.returncode == 2 and len(empty.stderr.strip().splitlines()) == 1 and "plot" in empty.stderr


def _np_energy(ops, t, phi, dphi, W, ref, model):
    M = np.asarray(model(phi, dphi)[0], dtype=float)
    e = np.asarray(ref[0]) - np.asarray(phi)
    return float(0.5 * dphi @ M @ dphi + 0.5 * 20.0 * e @ e)  # float() of a CasADi symbol fails: NumPy-only


def _np_potential(ops, t, phi, dphi, W, ref, model):
    e = np.asarray(ref[0]) - np.asarray(phi)
    return float(0.5 * 20.0 * e @ e)


def test_a_numpy_only_candidate_gets_differences_whose_stated_error_holds() -> None:
    """A candidate written with NumPy (float() of its value) cannot run on symbols: its dV/dt comes from central
    differences along the flow, and at 500 random states of the two-link arm their distance from the closed
    form -Kd |dq|^2 is within the stated error bound; the search still refutes the potential alone (dV/dt = 6
    at dq = (0, -1) to the bound) and not the energy."""
    from assc_verify.stability.candidate import Region, candidate_function, search_decrease

    arm = _two_link()
    law = load_controller(f"{EXAMPLES / 'pd_gravity.py'}:pd_gravity", arm)
    fn = candidate_function(law, _np_energy, arm, SETPOINT)
    rng = np.random.default_rng(5)
    for _ in range(500):
        phi, dq = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-2, 2, 2)
        _, dV, tol, *_ = fn(0.0, phi, dq, np.zeros(0))
        assert abs(dV - (-2.0 * float(dq @ dq))) <= tol
    region = Region(tuple(arm.lower), tuple(arm.upper), rate=2.0, t_max=0.0)
    res = search_decrease(law, _np_energy, arm, region, setpoint=SETPOINT, examples=200)
    assert res.decreases and res.derivative == "central differences"
    ce = search_decrease(law, _np_potential, arm, region, setpoint=SETPOINT, examples=200).counterexample
    assert ce is not None
    e = np.array(SETPOINT) - np.array(ce["phi"])
    assert ce["dVdt"] == pytest.approx(-20.0 * float(e @ np.array(ce["dphi"])), abs=1e-6)


def test_a_region_outside_a_ball_of_a_named_signal() -> None:
    """The sliding-mode law's s: a counterexample found outside ||s|| >= 0.5 has ||s|| >= 0.5 (the law's own s at
    that state, by NumPy); a ball that covers the whole box leaves no state, which is refused naming
    outside_signal (no verdict from nothing); a signal the law does not have is refused with the ones it has."""
    from assc_verify.control.ops import NUMPY
    from assc_verify.robots.scorbot.robot import scorbot
    from assc_verify.stability.candidate import Region, load_candidate, search_decrease

    robot = scorbot()
    V = load_candidate(f"{EXAMPLES / 'lyapunov.py'}:potential_only")
    smc = make_controller("smc")
    box = (tuple(robot.lower), tuple(robot.upper))
    r = search_decrease(smc, V, robot, Region(*box, t_max=0.0, signal="s", outside_signal=0.5), setpoint=[0.1] * 3,
                        examples=100)  # fmt: skip
    ce = r.counterexample
    assert ce is not None
    p = np.asarray(robot.dynamics.nominal, dtype=float)
    out = smc.law(NUMPY.with_model(robot.dynamics), smc.gains, np.array(ce["phi"]), np.array(ce["dphi"]),
                  (np.full(3, 0.1), np.zeros(3), np.zeros(3)), np.zeros(0), p)  # fmt: skip
    assert np.linalg.norm(out.signals["s"]) >= 0.5
    with pytest.raises(OptionError) as empty:  # no state to search is no proof of a decrease
        search_decrease(smc, V, robot, Region(*box, t_max=0.0, signal="s", outside_signal=1e9), setpoint=[0.1] * 3,
                        examples=50)  # fmt: skip
    assert empty.value.option == "outside_signal" and "no state" in empty.value.reason
    with pytest.raises(OptionError) as info:
        search_decrease(
            make_controller("pdg"), V, robot, Region(*box, signal="s", outside_signal=0.1), setpoint=[0.1] * 3
        )
    assert info.value.option == "signal" and "its signals: none" in str(info.value)


def test_the_region_of_a_robot_is_its_joint_box_in_the_models_angles() -> None:
    """Region.of_robot on the paper's robot (phi3 = q2 + q3): its bounds equal the extremes of T q over the 8
    corners of the joint box, exactly; on the two-link arm (T = I) they are the joint limits."""
    import itertools

    from assc_verify.robots.scorbot.robot import scorbot
    from assc_verify.stability.candidate import Region

    robot = scorbot()
    corners = np.array([[(lo, hi)[k] for k, lo, hi in zip(c, robot.lower, robot.upper, strict=True)]
                        for c in itertools.product((0, 1), repeat=3)])  # fmt: skip
    phi = corners @ robot.angle_map.T.T
    region = Region.of_robot(robot, rate=1.0)
    assert np.array_equal(region.phi_lower, phi.min(axis=0)) and np.array_equal(region.phi_upper, phi.max(axis=0))
    assert region.phi_upper[2] > robot.upper[2]  # phi3 reaches past q3's own limit
    arm = _two_link()
    assert np.array_equal(Region.of_robot(arm).phi_lower, arm.lower)


# A law and a candidate that only work on two joints: their gains are two-vectors, so on the paper's three
# joints the law raises (NumPy cannot broadcast (2,) against (3,)).
TWO_JOINT_LAW = """
KP, KD = (20.0, 10.0), (2.0, 1.0)


def pd2(ops, phi, dphi, ref, model):
    phid, dphid, _ = ref
    _, _, G, _ = model(phi, dphi)
    return ops.const(KP) * (phid - phi) + ops.const(KD) * (dphid - dphi) + G
"""
TWO_JOINT_CANDIDATE = """
KP = (20.0, 10.0)


def energy2(ops, t, phi, dphi, W, ref, model):
    M = model(phi, dphi)[0]
    e = ref[0] - phi
    return 0.5 * ops.dot(dphi, ops.mv(M, dphi)) + 0.5 * ops.dot(ops.const(KP) * e, e)
"""


def _two_joint_files(tmp_path) -> tuple[str, str, str, str]:
    law = _law_file(tmp_path, TWO_JOINT_LAW, "pd2.py")
    cand = _law_file(tmp_path, TWO_JOINT_CANDIDATE, "energy2.py")
    urdf = str(Path(__file__).resolve().parents[1] / "urdf" / "two_link_planar.urdf")
    model = f"{Path(__file__).resolve().parents[1] / 'docs' / 'examples' / 'two_link' / 'two_link_planar.py'}:dynamics"
    return f"{law}:pd2", f"{cand}:energy2", urdf, model


def test_a_two_joint_law_is_refused_on_the_papers_three_joints_through_the_api(tmp_path) -> None:
    """The law is checked on the robot it is given: on the two-link arm it loads, on the paper's robot it is
    refused naming the law and NumPy's broadcast error; without a robot the call is refused by type."""
    from assc_verify.errors import ArgumentTypeError

    law, _, _, _ = _two_joint_files(tmp_path)
    assert load_controller(law, _two_link()).name == "pd2"
    with pytest.raises(UserModelError) as info:
        load_controller(law, _robot())
    assert "pd2" in str(info.value) and "broadcast" in str(info.value)
    with pytest.raises(ArgumentTypeError) as no_robot:
        load_controller(law, None)  # type: ignore[arg-type]
    assert no_robot.value.name == "robot"


COMMANDS_ON_THE_TWO_LINK_ARM = {
    "simulate --controller": lambda law, cand, urdf, model: [
        "simulate", "--controller", law, "--robot", urdf, "--duration", "0.2", "--json",
    ],
    "simulate --controller --urdf": lambda law, cand, urdf, model: [
        "simulate", "--controller", law, "--urdf", urdf, "--duration", "0.2", "--json",
    ],
    "stability --controller --lyapunov": lambda law, cand, urdf, model: [
        "stability", "--controller", law, "--lyapunov", cand, "--robot", urdf, "--setpoint", "0.5,0.3",
        "--examples", "30", "--json",
    ],
    "crosscheck --model": lambda law, cand, urdf, model: [
        "crosscheck", "--model", model, "--urdf", urdf, "--samples", "5", "--json",
    ],
}  # fmt: skip


@pytest.mark.parametrize("command", list(COMMANDS_ON_THE_TWO_LINK_ARM))
def test_every_command_that_takes_a_users_file_checks_it_on_the_robot_it_runs_on(tmp_path, capsys, command) -> None:
    """Each command that takes a user's law, candidate or model, given files that only work on two joints and the
    two-link arm: exit 0 (the law and candidate were checked on the arm, not on the paper's robot first)."""
    from assc_verify.cli import main

    argv = COMMANDS_ON_THE_TWO_LINK_ARM[command](*_two_joint_files(tmp_path))
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 0, err
    assert json.loads(out)


@pytest.mark.parametrize("command", ["simulate", "stability"])
def test_the_same_two_joint_law_on_the_papers_robot_exits_2_naming_it(tmp_path, capsys, command) -> None:
    """The same law without --robot runs on the paper's robot, where it cannot: exit 2, one line naming it."""
    from assc_verify.cli import main

    law, cand, _, _ = _two_joint_files(tmp_path)
    extra = ["--duration", "0.1"] if command == "simulate" else ["--lyapunov", cand, "--examples", "5"]
    code = main([command, "--controller", law, *extra])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and "pd2" in err, err


NAN_CANDIDATES = {
    "a NaN constant": "def V(ops, t, phi, dphi, W, ref, model):\n    return float('nan') + 0 * ops.dot(phi, phi)\n",
    # the energy (which decreases) within 0.05 rad of the set point, NaN outside (the root of sign(...) = -1)
    "NaN on most of the region": (
        "def V(ops, t, phi, dphi, W, ref, model):\n"
        "    M = model(phi, dphi)[0]\n"
        "    e = ref[0] - phi\n"
        "    energy = 0.5 * ops.dot(dphi, ops.mv(M, dphi)) + 10.0 * ops.dot(e, e)\n"
        "    return energy * ops.sqrt(ops.sign(0.0025 - ops.dot(e, e)))\n"
    ),
}


@pytest.mark.parametrize("what", list(NAN_CANDIDATES))
@pytest.mark.parametrize("certify", [False, True])
def test_a_candidate_that_is_not_a_number_gives_no_verdict(tmp_path, capsys, what: str, certify: bool) -> None:
    """A V that is NaN everywhere, or on most of the region (sqrt of a negative number), is bad input: exit 2 in
    one line naming V, never 'decreases' (hypothesis found no state with dV/dt > 0 because no comparison with
    NaN is true)."""
    from assc_verify.cli import main

    cand = _law_file(tmp_path, NAN_CANDIDATES[what], "nan_v.py")
    urdf = str(Path(__file__).resolve().parents[1] / "urdf" / "two_link_planar.urdf")
    argv = ["stability", "--controller", f"{EXAMPLES / 'pd_gravity.py'}:pd_gravity", "--lyapunov", f"{cand}:V",
            "--robot", urdf, "--setpoint", "0.5,0.3", "--examples", "60", "--json"]  # fmt: skip
    code = main([*argv, "--certify", "--boxes", "50"] if certify else argv)
    out, err = capsys.readouterr()
    assert code == 2 and "decreases" not in out, out
    assert len(err.strip().splitlines()) == 1 and "lyapunov candidate V: V is nan" in err, err


def test_a_law_that_is_not_a_number_gives_no_verdict(tmp_path, capsys) -> None:
    """A law whose torque is NaN farther than 0.1 rad from the home state (where it is checked, and finite): dV/dt
    is NaN there, exit 2 naming the law."""
    from assc_verify.cli import main

    law = _law_file(
        tmp_path,
        "def nan_law(ops, phi, dphi, ref, model):\n"
        "    phid, dphid, _ = ref\n"
        "    G = model(phi, dphi)[2]\n"
        "    tau = 20.0 * (phid - phi) + 2.0 * (dphid - dphi) + G\n"
        "    return tau * ops.sqrt(ops.sign(0.01 - ops.dot(phi, phi)))\n",
        "nan_law.py",
    )
    urdf = str(Path(__file__).resolve().parents[1] / "urdf" / "two_link_planar.urdf")
    code = main(["stability", "--controller", f"{law}:nan_law", "--lyapunov", f"{EXAMPLES / 'lyapunov.py'}:energy",
                 "--robot", urdf, "--setpoint", "0.5,0.3", "--examples", "60", "--json"])  # fmt: skip
    out, err = capsys.readouterr()
    assert code == 2 and "nan_law" in err and "dV/dt along nan_law" in err, err


@pytest.mark.parametrize(
    "extra, option",
    [
        (["--outside-rate", "10", "--rate", "0.1"], "--outside-rate"),
        (["--outside-error", "100"], "--outside-error"),
    ],
)
@pytest.mark.parametrize("certify", [False, True])
def test_an_empty_region_is_refused_naming_the_option(capsys, extra, option, certify: bool) -> None:
    """A region with no state in it (a rate ball larger than the rate box, an error ball larger than any error
    in the joint box) proves nothing: exit 2 in one line that names the option, with and without --certify."""
    from assc_verify.cli import main

    urdf = str(Path(__file__).resolve().parents[1] / "urdf" / "two_link_planar.urdf")
    argv = ["stability", "--controller", f"{EXAMPLES / 'pd_gravity.py'}:pd_gravity", "--lyapunov",
            f"{EXAMPLES / 'lyapunov.py'}:energy", "--robot", urdf, "--setpoint", "0.5,0.3", "--examples", "60",
            "--json", *extra]  # fmt: skip
    code = main([*argv, "--certify", "--boxes", "200"] if certify else argv)
    out, err = capsys.readouterr()
    assert code == 2 and "decreases" not in out, out
    assert len(err.strip().splitlines()) == 1 and err.split(": error: ")[1].startswith(option), err


def test_a_controller_that_returns_no_law_output_is_refused(tmp_path) -> None:
    """A Controller subclass whose law returns a pair instead of LawOutput's three fields is refused by name; one
    whose command is a column (n, 1) of torques is accepted, as the engines accept it."""
    body = """
    from dataclasses import dataclass, field

    import numpy as np

    from assc_verify.control.laws import Controller, LawOutput
    from assc_verify.control.user import NoGains


    @dataclass(frozen=True)
    class Pair(Controller):
        name = "pair"
        gains: NoGains = field(default_factory=NoGains)

        def law(self, ops, g, phi, dphi, ref, W, p):
            return (10.0 * (ref[0] - phi), W)


    @dataclass(frozen=True)
    class Column(Controller):
        name = "column"
        gains: NoGains = field(default_factory=NoGains)

        def law(self, ops, g, phi, dphi, ref, W, p):
            return LawOutput(np.reshape(10.0 * (ref[0] - phi), (-1, 1)), W, {})
    """
    path = _law_file(tmp_path, body, "shapes.py")
    with pytest.raises(UserModelError) as info:
        load_controller(f"{path}:Pair", _robot())
    assert "LawOutput" in str(info.value)
    assert load_controller(f"{path}:Column", _robot()).name == "column"


def test_why_a_law_fails_on_casadi_symbols_is_its_first_line(tmp_path) -> None:
    """A law that raises a two-line message on CasADi symbols (it runs in NumPy): casadi_problem gives the
    exception's name and its first line."""
    path = _law_file(
        tmp_path,
        """
        import numpy as np


        def two_lines(ops, phi, dphi, ref, model):
            if not isinstance(phi, np.ndarray):
                raise ValueError("the first line\\nthe second line")
            return 10.0 * (ref[0] - phi)
        """,
        "two_lines.py",
    )
    law = load_controller(f"{path}:two_lines", _robot())
    assert casadi_problem(law, _robot()) == "ValueError: the first line"


def test_a_law_with_more_torques_on_casadi_symbols_is_said_why() -> None:
    """casadi_problem traces the law on symbols: n + 1 torques there (and n in NumPy) is the reason it cannot be
    compiled, said with the count it should have."""
    import casadi as ca

    from assc_verify.control.user import FunctionLaw

    def extra(ops, phi, dphi, ref, model):
        tau = 10.0 * (ref[0] - phi)
        return tau if isinstance(phi, np.ndarray) else ca.vertcat(tau, 0)

    cls = type("extra", (FunctionLaw,), {"name": "extra_torque", "function": staticmethod(extra)})
    law = dataclasses.dataclass(frozen=True)(cls)()
    why = casadi_problem(law, _robot())
    assert why is not None and "not 3 CasADi expressions" in why


BAD_OUTPUTS = """
from dataclasses import dataclass, field

from assc_verify.control.laws import Controller, LawOutput
from assc_verify.control.user import NoGains


class Unarrayable:
    def __array__(self, *args, **kwargs):
        raise ValueError("no array of me")


@dataclass(frozen=True)
class Quad(Controller):
    name = "quad"
    gains: NoGains = field(default_factory=NoGains)

    def law(self, ops, g, phi, dphi, ref, W, p):
        return (10.0 * (ref[0] - phi), W, {}, None)


@dataclass(frozen=True)
class AsList(Controller):
    name = "as_list"
    gains: NoGains = field(default_factory=NoGains)

    def law(self, ops, g, phi, dphi, ref, W, p):
        return [10.0 * (ref[0] - phi), W, {}]


@dataclass(frozen=True)
class Opaque(Controller):
    name = "opaque"
    gains: NoGains = field(default_factory=NoGains)

    def law(self, ops, g, phi, dphi, ref, W, p):
        return LawOutput(Unarrayable(), W, {})


@dataclass(frozen=True)
class ShortRate(Controller):
    name = "short_rate"
    weights_per_joint = 2
    gains: NoGains = field(default_factory=NoGains)

    def law(self, ops, g, phi, dphi, ref, W, p):
        return LawOutput(10.0 * (ref[0] - phi), W[:1], {})


@dataclass(frozen=True)
class NotNamed(Controller):
    name = 42
    gains: NoGains = field(default_factory=NoGains)

    def law(self, ops, g, phi, dphi, ref, W, p):
        return LawOutput(10.0 * (ref[0] - phi), W, {})
"""


@pytest.mark.parametrize(
    "name, said",
    [
        ("Quad", "LawOutput"),
        ("AsList", "LawOutput"),
        ("Opaque", "not numbers"),
        ("NotNamed", "identifier"),
        ("ShortRate", "weight rate must have 6 entries"),
    ],
)
def test_a_controllers_bad_output_or_name_is_refused_by_name(tmp_path, name: str, said: str) -> None:
    """A law returning four fields or a list, a command NumPy cannot read (its __array__ raises), a law whose
    name is no identifier: each refused naming the problem, never a raw ValueError or AttributeError."""
    path = _law_file(tmp_path, BAD_OUTPUTS, "bad_outputs.py")
    with pytest.raises(UserModelError) as info:
        load_controller(f"{path}:{name}", _robot())
    assert said in str(info.value)


def test_a_function_law_is_hashable_and_its_gains_frozen() -> None:
    """A function law is a frozen dataclass whose gain bundle (NoGains) is frozen too: it can be hashed (the
    engines key their caches by law) and not changed."""
    from assc_verify.control.user import NoGains

    law = load_controller(f"{EXAMPLES / 'pd_gravity.py'}:pd_gravity", _robot())
    assert hash(law) == hash(law)
    with pytest.raises(dataclasses.FrozenInstanceError):
        NoGains().x = 1  # type: ignore[attr-defined]


def test_a_law_that_returns_a_list_on_casadi_symbols_is_said_why() -> None:
    """Traced on symbols, a law that returns a Python list is no CasADi command: the reason names the type."""
    from assc_verify.control.user import FunctionLaw

    def listed(ops, phi, dphi, ref, model):
        tau = 10.0 * (ref[0] - phi)
        return tau if isinstance(phi, np.ndarray) else [tau[0], tau[1], tau[2]]

    cls = type("listed", (FunctionLaw,), {"name": "listed_torque", "function": staticmethod(listed)})
    why = casadi_problem(dataclasses.dataclass(frozen=True)(cls)(), _robot())
    assert why is not None and "the command is list" in why


def test_the_check_is_at_rest_one_hundredth_of_a_radian_from_the_reference(tmp_path) -> None:
    """The load-time check runs the law at the home state with the reference 0.01 rad away on each joint: a law
    defined for errors below 0.5 rad only (NaN beyond) passes it, as the engines that start near the reference
    run it."""
    path = _law_file(
        tmp_path,
        """
        def local(ops, phi, dphi, ref, model):
            e = ref[0] - phi
            return 10.0 * e * ops.sqrt(0.25 - ops.dot(e, e))
        """,
        "local.py",
    )
    assert load_controller(f"{path}:local", _robot()).name == "local"
