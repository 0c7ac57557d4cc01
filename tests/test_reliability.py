"""No silent wrong answer, no traceback, no half-written output: one test per class of defect.

Each test names the class it covers.  Most feed the library something wrong (a URDF with a NaN
mass, a run too short for its metrics, an option past a resource limit) and check that it objects
with a typed error that names the bad value, or says "not available" instead of printing a number.
"""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from assc_verify import interrupt
from assc_verify.cli import main
from assc_verify.control import CONTROLLERS, make_controller
from assc_verify.errors import (
    ArgumentTypeError,
    AsscError,
    OptionError,
    ResourceError,
    ShapeError,
    StructureError,
    UrdfError,
)
from assc_verify.model.audit import audit_link, audit_urdf, robot_names, robot_urdf, skew_residual
from assc_verify.model.urdf_io import example_robot_data_dir
from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.simulation import Scenario
from assc_verify.simulation import compiled_engine as fast_mod
from assc_verify.simulation.run import simulate

REPO = Path(__file__).resolve().parents[1]


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def one_line_error(code: int, err: str) -> None:
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err


# ---------------------------------------------------------------- 1. silent wrong results: the gain cache

SHORT = Scenario(duration=0.2)
CASES = [
    (name, f.name)
    for name, cls in CONTROLLERS.items()
    for f in dataclasses.fields(cls().gains)  # every gain field of every controller
]


def _changed(name: str, field: str):
    ctrl = make_controller(name)
    value = getattr(ctrl.gains, field)
    return make_controller(name, gains=dataclasses.replace(ctrl.gains, **{field: value * 1.5}))


@pytest.mark.parametrize(("name", "field"), CASES, ids=[f"{n}-{f}" for n, f in CASES])
def test_a_changed_gain_is_used_in_the_same_process(name: str, field: str) -> None:
    """Two computations that must agree exactly: the changed controller run on the engine that an
    earlier run of the default gains compiled, and on an engine built afresh from the changed
    controller (what a new process does).  Both must differ from the default gains' run."""
    default = simulate(name, SHORT, robot=scorbot()).result
    changed = _changed(name, field)
    shared = simulate(changed, SHORT, robot=scorbot()).result  # engine shared with the default run above
    saved = dict(fast_mod._ENGINES)
    fast_mod._ENGINES.clear()
    try:
        fresh = simulate(changed, SHORT, robot=scorbot()).result
    finally:
        fast_mod._ENGINES.clear()
        fast_mod._ENGINES.update(saved)
    np.testing.assert_array_equal(shared.phi, fresh.phi)
    np.testing.assert_array_equal(shared.tau, fresh.tau)
    assert np.abs(shared.tau - default.tau).max() > 0, f"changing {field} changed nothing"


def test_gain_change_matches_a_fresh_process() -> None:
    """The issue's example in two real processes: F = 1 then F = 50 here, F = 50 alone in a new interpreter."""
    from assc_verify.control.laws import ASSC, ASSCGains

    sc = Scenario(duration=0.5)
    simulate(ASSC(gains=ASSCGains(F=1.0)), sc, robot=scorbot())
    here = simulate(ASSC(gains=ASSCGains(F=50.0)), sc, robot=scorbot()).result.W[-1]
    code = textwrap.dedent(
        """
        import json
        from assc_verify.control.laws import ASSC, ASSCGains
        from assc_verify.simulation import Scenario
        from assc_verify.plugins import resolve
        from assc_verify.simulation.run import simulate
        W = simulate(ASSC(gains=ASSCGains(F=50.0)), Scenario(duration=0.5), robot=resolve("scorbot")).result.W[-1]
        print(json.dumps([float(x).hex() for x in W]))
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    there = np.array([float.fromhex(x) for x in json.loads(out)])
    np.testing.assert_array_equal(here, there)


def test_an_engine_refuses_a_controller_of_another_structure() -> None:
    from assc_verify.robots.scorbot.robot import scorbot

    robot = scorbot()
    eng = fast_mod.compiled_engine(make_controller("assc"), robot.dynamics, SHORT.steps_per_log)
    from assc_verify.kinematics.references import reference_source

    source = reference_source(robot, None)
    phi0 = np.asarray(SHORT.phi0)
    with pytest.raises(OptionError, match="compiled for assc"):
        eng.run(make_controller("asc"), SHORT, robot, source, phi0)
    from assc_verify.model.urdf_io import library_urdf
    from assc_verify.robot import load_robot

    two_link = load_robot(library_urdf("two_link_planar.urdf"))
    with pytest.raises(OptionError, match="compiled for assc on a 3-joint eq18 model"):
        eng.run(make_controller("assc"), SHORT, two_link, source, phi0)


# ---------------------------------------------------------------- 1. the audit's verdicts


def test_zero_mass_with_rotational_inertia_is_inconsistent() -> None:
    """A non-negative density with zero integral has zero second moments (Drake's parser refuses such links)."""
    link = audit_link("foot", 0.0, np.zeros(3), np.diag([1e-5, 1e-5, 1e-5]))
    assert not link.physically_consistent and "zero mass" in link.verdict
    assert audit_link("frame", 0.0, np.zeros(3), np.zeros((3, 3))).physically_consistent  # a frame is fine
    assert audit_link("point", 0.1, np.zeros(3), np.zeros((3, 3))).physically_consistent  # a point mass too


def test_bolt_feet_are_flagged() -> None:
    res = audit_urdf(robot_urdf("bolt"))
    bad = sorted(link.name for link in res.links if not link.physically_consistent)
    assert bad == ["FL_FOOT", "FR_FOOT"]


_ROBOT = (
    '<robot name="r"><link name="a"/>'
    '<link name="b"><inertial><origin xyz="{xyz}" rpy="0 0 0"/><mass value="{mass}"/>'
    '<inertia ixx="{ixx}" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>{visual}</link>'
    '<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="{axis}"/>'
    '<limit lower="{lower}" upper="{upper}" effort="1" velocity="1"/>{mimic}</joint>'
    '<link name="tip"/><joint name="fixed_tip" type="fixed"><parent link="b"/><child link="tip"/></joint>'
    "</robot>"
)
_OK = dict(xyz="0 0 0", mass="1", ixx="1", axis="0 0 1", lower="-1", upper="1", visual="", mimic="")


@pytest.mark.parametrize(
    ("change", "named"),
    [
        ({"mass": "nan"}, "link 'b' <mass>: value='nan'"),
        ({"mass": "inf"}, "link 'b' <mass>: value='inf'"),
        ({"mass": "abc"}, "link 'b' <mass>: value='abc'"),
        ({"ixx": "NaN"}, "<inertia>: ixx='NaN'"),
        ({"ixx": "1e999"}, "<inertia>: ixx='1e999'"),
        ({"xyz": "0 nan 0"}, "<origin>: xyz='0 nan 0'"),
        ({"xyz": "0 0"}, "must have 3 numbers"),
        ({"axis": "0 0 0"}, "joint 'j' <axis> xyz='0 0 0' has zero length"),
        ({"lower": "1", "upper": "-1"}, "joint 'j' <limit> lower=1 is above upper=-1"),
        ({"lower": "nan"}, "<limit>: lower='nan'"),
        ({"mass": "1e308"}, "value='1e308' is beyond 1e+06"),
        ({"lower": "-1e308"}, "lower='-1e308' is beyond 1e+16"),
    ],
    ids=["mass nan", "mass inf", "mass text", "inertia nan", "inertia overflow", "origin nan", "origin short",
         "zero axis", "inverted limits", "limit nan", "mass overflows", "limit overflows"],
)  # fmt: skip
def test_a_urdf_number_that_is_not_finite_is_bad_input(capsys, write_urdf, change: dict, named: str) -> None:
    path = write_urdf(_ROBOT.format(**{**_OK, **change}))
    with pytest.raises(UrdfError) as err:
        audit_urdf(path)
    assert named in str(err.value)
    for argv in (["audit", "--urdf", str(path)], ["crosscheck", "--urdf", str(path)]):
        code, out, err_text = run(capsys, *argv)
        one_line_error(code, err_text)
        assert named in err_text and out == ""


def test_each_declared_link_is_listed_once_under_its_own_name(write_urdf) -> None:
    """yourdfpy rejects a <visual> without geometry, Pinocchio accepts it and merges the fixed link:
    the audit lists the file's own three links all the same, read from its XML."""
    res = audit_urdf(write_urdf(_ROBOT.format(**{**_OK, "visual": "<visual></visual>"})))
    assert res.parsers["yourdfpy"].startswith("rejected") and res.parsers["pinocchio"] == "ok"
    assert [link.name for link in res.links] == ["a", "b", "tip"]
    a, b, tip = res.links
    assert a.mass == 0.0 and a.verdict.startswith("frame") and tip.verdict.startswith("frame")
    assert b.mass == 1.0 and b.principal_inertias == [1.0, 1.0, 1.0] and b.verdict == "consistent"


@pytest.mark.parametrize("robot", ["talos_full_v2", "tiago_dual", "romeo", "bolt"])
def test_audit_lists_the_files_links(robot: str) -> None:
    import xml.etree.ElementTree as ET

    path = robot_urdf(robot)
    declared = sorted(str(link.get("name")) for link in ET.parse(path).getroot().iter("link"))
    assert sorted(link.name for link in audit_urdf(path).links) == declared


def test_skew_tolerance_has_a_floor_at_the_models_own_scale(rng) -> None:
    """Near-zero dM/dt: a model whose N is skew passes on rounding; a wrong one of the same tiny size fails."""
    n, dq = 50, rng.uniform(-1, 1, (50, 3))
    M = np.tile(np.diag([0.3, 0.2, 0.1]), (n, 1, 1))
    Mdot = np.full((n, 3, 3), 1e-19)  # rounding-level dM/dt at the sampled states
    A = rng.normal(size=(n, 3, 3)) * 1e-19
    C_ok = 0.5 * (Mdot + (A - np.swapaxes(A, 1, 2)))  # dM/dt - 2C = -(A - A^T), skew
    assert skew_residual(Mdot, C_ok, M, dq)[1]
    C_bad = 0.5 * Mdot + 1e-5 * np.eye(3)  # not skew: N + N^T = -4e-5 I, far above the floor 1e-9 * 0.3
    assert not skew_residual(Mdot, C_bad, M, dq)[1]


@pytest.mark.parametrize("robot", ["iris", "quadruped"])
def test_robots_with_tiny_dMdt_pass_skew_symmetry(robot: str) -> None:
    assert audit_urdf(robot_urdf(robot)).skew_holds is True


def test_crosscheck_prints_each_models_own_eigenvalue(capsys, urdf_text: str, write_urdf) -> None:
    text = urdf_text.replace('<mass value="0.018018018018018018"/>', '<mass value="-5.0"/>')  # arm links
    code, out, _ = run(capsys, "crosscheck", "--urdf", str(write_urdf(text)), "--samples", "50")
    line = next(x for x in out.splitlines() if "positive definite" in x)
    paper = float(line.split("smallest eigenvalue: paper ")[1].split(",")[0])
    urdf = float(line.split("URDF ")[-1].split()[0])
    assert code == 1 and "URDF False" in line
    assert paper > 0 > urdf, line


def test_mimic_joint_is_refused_by_the_papers_model_and_noted_by_the_audit(urdf_text: str, write_urdf) -> None:
    text = urdf_text.replace(
        '<joint name="elbow" type="revolute">', '<joint name="elbow" type="revolute">\n    <mimic joint="shoulder"/>'
    )
    path = write_urdf(text)
    from assc_verify.robots.scorbot.urdf import load_scorbot

    with pytest.raises(StructureError, match="mimic"):
        load_scorbot(path)
    assert any("<mimic> on 1 joint (elbow)" in note for note in audit_urdf(path).notes)


# ---------------------------------------------------------------- 2. resource limits and degenerate runs


@pytest.mark.parametrize(
    ("kwargs", "option"),
    [
        (dict(duration=1e9), "duration"),
        (dict(step=1e-9), "step"),
        (dict(duration=1e6, step=1e-5, log_interval=1.0), "duration"),
    ],
    ids=["logs", "steps per log", "total steps"],
)
def test_scenarios_past_the_resource_limits_are_refused_before_allocating(kwargs: dict, option: str) -> None:
    t0 = time.perf_counter()
    with pytest.raises(ResourceError) as err:
        Scenario(**kwargs)
    assert err.value.option == option and "at most" in str(err.value)
    assert time.perf_counter() - t0 < 1.0  # refused up front, nothing allocated


@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "--controller", "assc", "--duration", "1e9"],
        ["simulate", "--controller", "assc", "--step", "1e-9"],
        ["crosscheck", "--samples", "99999999999"],
        ["validate-params", "--samples", "99999999999"],
        ["report", "--samples", "99999999999"],
        ["trajectory", "--rate", "1e9"],
    ],
)
def test_cli_refuses_what_would_exhaust_the_machine(capsys, argv: list[str], tmp_path: Path) -> None:
    if argv[0] == "report":
        argv = [*argv, "--out", str(tmp_path / "r"), "--quiet"]
    code, _, err = run(capsys, *argv)
    one_line_error(code, err)
    assert "at most" in err and "--" in err


def test_a_run_shorter_than_the_convergence_time_reports_no_window_metrics(capsys) -> None:
    m = simulate("assc", Scenario(duration=0.05), robot=scorbot()).metrics
    assert m.max_error_after_convergence is None and m.chattering_hf_energy is None
    assert "before the convergence time" in m.unavailable["max_error_after_convergence"]
    assert m.chattering_tv is not None and m.rms_error > 0  # what the run does have is still there
    code, out, _ = run(capsys, "simulate", "--controller", "assc", "--duration", "0.05", "--json")
    d = json.loads(out)
    assert code == 0 and d["max_error_after_convergence"] is None and d["hf"] is None
    assert "max_error_after_convergence" in d["unavailable"]
    code, out, _ = run(capsys, "simulate", "--controller", "assc", "--duration", "0.05")
    assert "n/a" in out and "not available (the run ends at 0.05 s" in out


def test_a_single_sample_run_has_no_chattering() -> None:
    """A run that diverges in its first interval keeps one logged sample: no differences, no chattering."""
    from assc_verify.simulation.metrics import compute_metrics

    r = simulate("ctc", Scenario(duration=0.01), robot=scorbot()).result
    one = dataclasses.replace(
        r,
        **{k: getattr(r, k)[:1] for k in ("t", "phi", "dphi", "phid", "dphid", "ddphid", "tau", "tau_d", "W")},
        signals={},
    )
    m = compute_metrics(one, robot=scorbot())
    assert m.chattering_tv is None and "single logged sample" in m.unavailable["chattering_tv"]
    assert m.max_error_after_convergence is None


@pytest.mark.parametrize(
    ("kwargs", "option"),
    [
        (dict(duration=0.015), "duration"),
        (dict(duration=1e-9), "log_interval"),
        (dict(duration=50.0, log_interval=100.0), "log_interval"),
        (dict(log_interval=0.0003), "log_interval"),
        (dict(step=3e-4), "step"),
    ],
)
def test_durations_and_intervals_that_do_not_fit_are_refused(kwargs: dict, option: str) -> None:
    with pytest.raises(OptionError) as err:
        Scenario(**kwargs)
    assert err.value.option == option


def test_cli_names_the_option_the_user_gave(capsys, tmp_path: Path) -> None:
    code, _, err = run(capsys, "simulate", "--controller", "assc", "--log-interval", "0.0003")
    one_line_error(code, err)
    assert "--log-interval=" in err
    blocked = tmp_path / "file"
    blocked.write_text("")
    code, _, err = run(capsys, "simulate", "--controller", "ctc", "--duration", "0.1", "--plot", str(blocked / "x"))
    one_line_error(code, err)
    assert "--plot=" in err and "--out" not in err


def test_trajectory_never_passes_its_duration() -> None:
    from assc_verify.trajectory import sample_times

    t = sample_times(0.5, 3.0)
    assert t[-1] <= 0.5 and np.allclose(t, [0.0, 1 / 3])
    assert sample_times(50.0, 100.0).size == 5001  # exact multiples keep their last sample
    with pytest.raises(OptionError, match="fewer than two samples"):
        sample_times(50.0, 1e-9)


def test_trajectory_cli_short_rate(capsys) -> None:
    code, out, _ = run(capsys, "trajectory", "--rate", "3", "--duration", "0.5", "--json")
    assert code == 0 and json.loads(out)["duration_s"] <= 0.5
    code, _, err = run(capsys, "trajectory", "--rate", "1e-9")
    one_line_error(code, err)
    assert "--rate=" in err


@pytest.mark.parametrize(("flag", "value"), [("--e-max", "1e6"), ("--de-max", "1e6")])
def test_stability_domain_outside_its_meaning_is_refused(capsys, flag: str, value: str) -> None:
    code, _, err = run(capsys, "stability", flag, value, "--skip-sampled", "--examples", "1")
    one_line_error(code, err)
    assert f"{flag}=" in err and "must be in (0," in err


def test_load_change_after_the_run_is_refused(capsys) -> None:
    code, _, err = run(capsys, "simulate", "--controller", "ctc", "--duration", "1", "--load-change", "100:2")
    one_line_error(code, err)
    assert "after the end of the run" in err
    code, _, _ = run(capsys, "simulate", "--controller", "ctc", "--duration", "1")  # the default 30:2 is fine
    assert code == 0


def test_ambiguous_robot_names_list_the_candidates_and_every_file_has_a_name(capsys) -> None:
    code, _, err = run(capsys, "audit", "--robot", "anymal")
    one_line_error(code, err)
    assert "anymal_b_simple_description/anymal" in err and "anymal_c_simple_description/anymal" in err
    files = sorted(example_robot_data_dir().rglob("*.urdf"))
    reached = sorted(robot_urdf(n) for n in robot_names())
    assert reached == files  # one name per shipped file, each reaching its own file


# ---------------------------------------------------------------- 3. the command line as a Unix tool


def _shell(cmd: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, env=env, timeout=120)


EXE = f"{sys.executable} -m assc_verify.cli"


def test_closed_pipe_is_quiet() -> None:
    """The reader (``true``) is gone long before the interpreter has imported the library and writes."""
    res = _shell(f"set -o pipefail; {EXE} audit --robot talos_full_v2 | true")
    assert "Traceback" not in res.stderr and res.stderr.strip() == ""
    assert res.returncode == 141  # like a tool killed by SIGPIPE


def test_full_disk_and_closed_stdout_are_one_line_and_non_zero() -> None:
    for redirect in (">/dev/full", ">&-"):
        res = _shell(f"{EXE} audit --robot talos_full_v2 {redirect}")
        assert res.returncode == 74, (redirect, res.stderr)
        assert len(res.stderr.strip().splitlines()) == 1 and "Traceback" not in res.stderr


class _FakeSolver:
    """Stands in for a CasADi nlpsol: interrupts itself mid-call, or reports a stop on request."""

    def __init__(self, send_signal: bool, status: str) -> None:
        self.send_signal, self.status = send_signal, status

    def __call__(self, **_kw):
        if self.send_signal:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
        return {"x": 0.0}

    def stats(self) -> dict:
        return {"return_status": self.status}


@pytest.mark.parametrize(("send", "status"), [(True, "Solve_Succeeded"), (False, "User_Requested_Stop")])
def test_an_interrupted_solve_raises(send: bool, status: str) -> None:
    with pytest.raises(KeyboardInterrupt):
        interrupt.solve(_FakeSolver(send, status))
    assert interrupt.solve(_FakeSolver(False, "Solve_Succeeded"))[1]["return_status"] == "Solve_Succeeded"


def test_ctrl_c_stops_validate_params_with_130() -> None:
    """SIGINT while validate-params runs (its regressor fit or its IPOPT fits, whichever runs then):
    exit 130, one line, no result. A first run measures how long the command takes on this machine;
    the signal is sent halfway through the second."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    cmd = [sys.executable, "-m", "assc_verify.cli", "validate-params", "--json"]
    t0 = time.perf_counter()
    subprocess.run(cmd, capture_output=True, env=env, check=True)  # how long a whole run takes here
    whole = time.perf_counter() - t0
    assert whole > 1.0, f"validate-params took {whole:.2f} s: too fast to interrupt"
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        # a shell that started this suite in the background may have left SIGINT ignored
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    time.sleep(0.5 * whole)  # mid-run, well before its end however fast the machine
    assert proc.poll() is None, "the run ended before the signal"
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert out == "" and "interrupted" in err and "Traceback" not in err


def test_a_report_that_fails_halfway_leaves_the_old_one_intact(tmp_path: Path, monkeypatch) -> None:
    from assc_verify.report import common, document, sections

    out = tmp_path / "report"
    out.mkdir()
    (out / "report.md").write_text("old report")

    def failing(ctx, measured):
        (ctx.out / "fig_new.png").write_bytes(b"new figure")
        raise KeyboardInterrupt

    monkeypatch.setattr(sections, "SECTIONS", {"model": failing})
    with pytest.raises(KeyboardInterrupt):
        document.write_report(out, common.ReportOptions(), None)
    assert sorted(p.name for p in out.iterdir()) == ["report.md"]
    assert (out / "report.md").read_text() == "old report"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]  # no staging folder left behind


def test_a_complete_report_replaces_the_old_one(tmp_path: Path, monkeypatch) -> None:
    from assc_verify.report import common, document, sections

    out = tmp_path / "report"
    out.mkdir()
    (out / "stale.png").write_bytes(b"old")

    def section(ctx, measured):
        (ctx.out / "fig.png").write_bytes(b"new")
        return common.Section("model", "Model", [], "text", {}, ["fig.png"])

    monkeypatch.setattr(sections, "SECTIONS", {"model": section})
    summary = document.write_report(out, common.ReportOptions(), None)
    assert sorted(p.name for p in out.iterdir()) == [
        "fig.png",
        "findings.json",
        "findings.md",
        "index.html",
        "report.md",
        "results.json",
    ]
    assert summary.figures == [out / "fig.png"] and summary.report_md == out / "report.md"
    assert summary.index_html == out / "index.html"
    assert f"--out {out}" in (out / "report.md").read_text()


@pytest.mark.parametrize("command", ["report", "crosscheck", "audit"])
def test_empty_urdf_path_is_bad_input_everywhere(capsys, tmp_path: Path, command: str) -> None:
    out = tmp_path / "never"
    extra = ["--out", str(out)] if command == "report" else []
    code, _, err = run(capsys, command, "--urdf", "", *extra)
    one_line_error(code, err)
    assert not out.exists()


def test_a_bad_urdf_creates_no_report_folder(capsys, tmp_path: Path, write_urdf) -> None:
    out = tmp_path / "never"
    code, _, err = run(capsys, "report", "--urdf", str(write_urdf("<robot name='x'><link></robot>")), "--out", str(out))
    one_line_error(code, err)
    assert not out.exists()


def test_make_urdf_check_on_a_binary_file(capsys, tmp_path: Path) -> None:
    binary = tmp_path / "x.urdf"
    binary.write_bytes(bytes(range(256)))
    code, _, err = run(capsys, "make-urdf", "--check", "--out", str(binary))
    one_line_error(code, err)
    assert "not a text file" in err


def test_help_says_outputs_are_overwritten() -> None:
    res = _shell(f"{EXE} trajectory --help; {EXE} make-urdf --help")
    assert res.stdout.count("overwritten") == 2


# ---------------------------------------------------------------- 4. the Python API


def _api_cases():
    from assc_verify.model.crosscheck import crosscheck
    from assc_verify.robots.scorbot.angles import SCORBOT_ANGLE_MAP
    from assc_verify.robots.scorbot.closed_form import mass_matrix
    from assc_verify.robots.scorbot.eq18_check import Eq18Model
    from assc_verify.robots.scorbot.urdf import load_scorbot
    from assc_verify.simulation.run import batch, compare_engines
    from assc_verify.stability import analyse
    from assc_verify.trajectory import CirclePath, sample_trajectory

    urdf = str(REPO / "urdf" / "scorbot_er.urdf")
    c = np.array([0.36, 0.0, 0.4])
    return {
        "crosscheck(path)": (lambda: crosscheck(urdf, Eq18Model()), ArgumentTypeError, "urdf="),
        "crosscheck(None)": (lambda: crosscheck(None, Eq18Model()), ArgumentTypeError, "urdf="),
        "crosscheck(model=42)": (lambda: crosscheck(load_scorbot(), 42), ArgumentTypeError, "model="),
        "crosscheck(fit_samples=-1)": (
            lambda: crosscheck(load_scorbot(), Eq18Model(), fit_samples=-1),
            OptionError,
            "fit_samples=",
        ),
        "simulate(42)": (lambda: simulate(42, Scenario(), robot=scorbot()), ArgumentTypeError, "controller="),
        "simulate(dict)": (
            lambda: simulate("assc", {"duration": 0.1}, robot=scorbot()),
            ArgumentTypeError,
            "scenario=",
        ),
        "simulate(engine)": (
            lambda: simulate("assc", Scenario(), engine="gpu", robot=scorbot()),
            OptionError,
            "engine=",
        ),
        "simulate(robot=name)": (  # a name is resolved at the edge (assc_verify.plugins.resolve), never here
            lambda: simulate("assc", Scenario(), robot="two_link"),  # type: ignore[arg-type]
            ArgumentTypeError,
            "robot=",
        ),
        "simulate(robot=None)": (
            lambda: simulate("assc", Scenario(), robot=None),  # type: ignore[arg-type]
            ArgumentTypeError,
            "robot=",
        ),
        "compare_engines(1.0)": (lambda: compare_engines("asc", 1.0, robot=scorbot()), ArgumentTypeError, "scenario="),
        "sample_trajectory(str)": (lambda: sample_trajectory("circle", robot=scorbot()), ArgumentTypeError, "path="),
        "CirclePath(str radius)": (lambda: CirclePath(c, "0.05", 50.0), ArgumentTypeError, "radius="),
        "CirclePath(str centre)": (lambda: CirclePath("c", 0.05, 50.0), ArgumentTypeError, "centre="),
        "phi_from_q(short)": (lambda: SCORBOT_ANGLE_MAP.phi_from_q([1, 2]), ShapeError, "q has shape"),
        "phi_from_q(nan)": (lambda: SCORBOT_ANGLE_MAP.phi_from_q([np.nan] * 3), OptionError, "q="),
        "tau_phi_from_q(str)": (lambda: SCORBOT_ANGLE_MAP.tau_phi_from_q("abc"), ArgumentTypeError, "tau_q="),
        "audit_urdf(samples=0)": (lambda: audit_urdf(urdf, samples=0), OptionError, "samples="),
        "audit_urdf(None)": (lambda: audit_urdf(None), ArgumentTypeError, "path="),
        "make_controller(1)": (lambda: make_controller(1), OptionError, "controller="),
        "robot_urdf(None)": (lambda: robot_urdf(None), ArgumentTypeError, "name="),
        # found by the library's own sweep beyond the list
        "Scenario(phi0 nan)": (lambda: Scenario(phi0=(np.nan, 0.0, 0.0)), OptionError, "phi0="),
        "Scenario(torque_limit str)": (lambda: Scenario(torque_limit="5"), OptionError, "torque_limit="),
        "ASSC(gains=5)": (lambda: make_controller("assc", gains=5), ArgumentTypeError, "gains="),
        "mass_matrix(str)": (lambda: mass_matrix("abc"), ArgumentTypeError, "phi="),
        "batch(seeds str)": (
            lambda: batch("ctc", Scenario(duration=0.1), seeds=["a"], robot=scorbot()),
            ArgumentTypeError,
            "seeds[]=",
        ),
        "analyse(examples huge)": (
            lambda: analyse(examples=10**9, sampled=False, robot=scorbot()),
            ResourceError,
            "examples=",
        ),
        "analyse(domain)": (
            lambda: analyse(examples=1, domain={"e_max": 1}, robot=scorbot()),
            ArgumentTypeError,
            "domain=",
        ),
    }


API = _api_cases()


@pytest.mark.parametrize("case", list(API))
def test_public_functions_check_their_arguments(case: str) -> None:
    fn, kind, named = API[case]
    with pytest.raises(kind) as err:
        fn()
    assert isinstance(err.value, AsscError) and isinstance(err.value, (TypeError, ValueError))
    assert named in str(err.value) and "--" not in str(err.value)  # the library's own names, not the CLI's


def test_tau_phi_from_q_inverts_tau_q_from_phi(rng) -> None:
    """Two routes that must agree to rounding (1e-15): tau_q = T^T tau_phi and back with T^-T."""
    from assc_verify.robots.scorbot.angles import SCORBOT_ANGLE_MAP as amap

    tau = rng.normal(size=(20, 3))
    np.testing.assert_allclose(amap.tau_phi_from_q(amap.tau_q_from_phi(tau)), tau, atol=1e-15)
