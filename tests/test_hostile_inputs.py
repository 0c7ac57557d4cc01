"""What a careless script or a hostile user gives the commands and the API, class by class: user code that
exits or interrupts, complex numbers, devices and FIFOs, robots the commands cannot follow, schedulers that
do not answer, empty paths and huge values.  Each case checks the exit code the README's table gives, one
line on stderr that names the cause, and (for the API) the typed error.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from assc_verify.cli import main
from assc_verify.errors import ArgumentTypeError, AsscError, OptionError, UserModelError
from assc_verify.model.urdf_io import library_urdf
from assc_verify.robots.scorbot.robot import scorbot

REPO = Path(__file__).resolve().parents[1]
TWO_LINK_MODEL = REPO / "docs" / "examples" / "two_link"


def _run(capsys, argv: list[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def _one_line(err: str) -> str:
    """The error line: the last line on stderr, the only one that says "error:" (progress lines may precede it)."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert lines and sum("error:" in ln for ln in lines) == 1 and "error:" in lines[-1], err
    assert "Traceback" not in err
    return lines[-1]


# ---------------------------------------------------------------- user code


def _user_module(tmp_path: Path, body: str, name: str = "m.py") -> Path:
    (tmp_path / "parameters.py").write_text((TWO_LINK_MODEL / "parameters.py").read_text())
    (tmp_path / "tl.py").write_text((TWO_LINK_MODEL / "two_link_planar.py").read_text())
    path = tmp_path / name
    path.write_text(body)
    return path


USER_CODE = {
    "exit 0 at import": ("import sys\nsys.exit(0)\n", "importing m.py called sys.exit(0)"),
    "exit 3 in the call": ("import sys\ndef f(q, dq):\n    sys.exit(3)\n", "called sys.exit(3)"),
    "Ctrl-C raised at import": ("raise KeyboardInterrupt\n", "importing m.py raised KeyboardInterrupt"),
    "Ctrl-C raised in the call": ("def f(q, dq):\n    raise KeyboardInterrupt\n", "raised KeyboardInterrupt"),
    "complex M": (
        "import numpy as np\nfrom tl import dynamics\ndef f(q, dq):\n    M, C, G = dynamics(q, dq)\n"
        "    return M + 1j * np.eye(2), C, G\n",
        "M is complex",
    ),
}


@pytest.mark.parametrize("case", list(USER_CODE))
def test_user_code_does_not_choose_the_exit_code(capsys, tmp_path: Path, case: str) -> None:
    """A user's module that exits, raises KeyboardInterrupt or returns complex matrices is bad input (exit 2)
    naming the module, never exit 0 (which a script would read as agreement), 3 or 130."""
    body, said = USER_CODE[case]
    path = _user_module(tmp_path, body)
    urdf = str(library_urdf("two_link_planar.urdf"))
    code, out, err = _run(capsys, ["crosscheck", "--urdf", urdf, "--model", f"{path}:f", "--samples", "5"])
    assert code == 2 and out == ""
    line = _one_line(err)
    assert said in line and "m.py:f" in line


def test_the_api_refuses_user_code_that_exits(tmp_path: Path) -> None:
    from assc_verify.dynamics.user import load_user_model

    path = _user_module(tmp_path, "import sys\nsys.exit(0)\n")
    with pytest.raises(UserModelError, match="sys.exit"):
        load_user_model(f"{path}:f", n=2)


@pytest.mark.parametrize(
    "value",
    [np.array([0.1, 0.2, 0.3]) + 1e-3j, [0.1, 0.2, 0.3j], np.zeros((2, 3), dtype=complex)],
    ids=["complex array", "list with a complex", "complex zeros"],
)
def test_complex_arrays_are_refused_not_truncated(value) -> None:
    from assc_verify.robots.scorbot.angles import SCORBOT_ANGLE_MAP
    from assc_verify.robots.scorbot.closed_form import mass_matrix

    with pytest.raises(ArgumentTypeError, match="complex"):
        mass_matrix(value)
    with pytest.raises(ArgumentTypeError, match="complex"):
        SCORBOT_ANGLE_MAP.phi_from_q(value)


# ---------------------------------------------------------------- files that are not files


def test_make_urdf_check_refuses_a_device(capsys) -> None:
    code, out, err = _run(capsys, ["make-urdf", "--check", "--out", "/dev/zero"])
    assert code == 2 and "not a regular file" in _one_line(err)


def test_make_urdf_check_and_audit_refuse_a_fifo_without_blocking(capsys, tmp_path: Path) -> None:
    fifo = tmp_path / "pipe.urdf"
    os.mkfifo(fifo)
    t0 = time.perf_counter()
    for argv in (["make-urdf", "--check", "--out", str(fifo)], ["audit", "--urdf", str(fifo)]):
        code, _, err = _run(capsys, argv)
        assert code == 2 and "not a regular file" in _one_line(err)
    assert time.perf_counter() - t0 < 5.0


def test_a_file_past_the_size_limit_is_refused_before_it_is_read(tmp_path: Path) -> None:
    from assc_verify.files import read_user_text

    big = tmp_path / "big.urdf"
    big.write_bytes(b" " * 2000)
    with pytest.raises(OptionError, match="at most 1,000 are read"):
        read_user_text(big, "urdf", max_bytes=1000)
    assert read_user_text(big, "urdf", max_bytes=2000) == " " * 2000


# ---------------------------------------------------------------- robots the commands cannot follow

ONE_JOINT = """<robot name="one">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="3"/></joint>
  <link name="tool"/>
  <joint name="jt" type="fixed"><parent link="l1"/><child link="tool"/><origin xyz="0.2 0 0"/></joint>
</robot>
"""


def _link(name: str, ixx: str = "0.01") -> str:
    return (
        f'<link name="{name}"><inertial><origin xyz="0 0 0.1"/><mass value="1"/>'
        f'<inertia ixx="{ixx}" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>'
    )


def _joint(name: str, parent: str, child: str, axis: str, extra: str = "", rpy: str = "0 0 0") -> str:
    z = "0" if parent == "base" else "0.2"
    return (
        f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0 0 {z}" rpy="{rpy}"/><axis xyz="{axis}"/>'
        f'<limit lower="-3" upper="3" effort="10" velocity="3"/>{extra}</joint>'
    )


def _arm(name: str, j3_extra: str = "", rpy: str = "0 0 0") -> str:
    """Three links straight up (singular at q = 0) unless ``rpy`` bends the shoulder."""
    return "\n".join(
        [
            f'<robot name="{name}">',
            '<link name="base"/>',
            _link("l1"),
            _link("l2"),
            _link("l3"),
            _joint("j1", "base", "l1", "0 0 1"),
            _joint("j2", "l1", "l2", "0 1 0", rpy=rpy),
            _joint("j3", "l2", "l3", "0 1 0", j3_extra),
            '<link name="tool"/>',
            '<joint name="jt" type="fixed"><parent link="l3"/><child link="tool"/><origin xyz="0 0 0.2"/></joint>',
            "</robot>",
        ]
    )


@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "--controller", "assc", "--duration", "0.2", "--urdf"],
        ["stability", "--examples", "20", "--skip-sampled", "--robot"],
    ],
    ids=["simulate", "stability"],
)
def test_a_one_joint_robot_is_bad_input(capsys, write_urdf, argv: list[str]) -> None:
    path = write_urdf(ONE_JOINT, "one.urdf")
    code, _, err = _run(capsys, [*argv, str(path)])
    assert code == 2 and "a circle needs at least 2" in _one_line(err)
    assert len(err.strip().splitlines()) == 1, "refused before any progress line"


def test_report_robot_on_a_one_joint_robot_writes_nothing(capsys, write_urdf, tmp_path: Path) -> None:
    path = write_urdf(ONE_JOINT, "one.urdf")
    out = tmp_path / "beyond"
    code, _, err = _run(capsys, ["report", "--robot", str(path), "--duration", "0.2", "--out", str(out)])
    assert code == 2 and "a circle needs at least 2" in err.splitlines()[-1]
    assert not out.exists() and not [p for p in tmp_path.iterdir() if ".partial-" in p.name]


def test_a_straight_arm_at_home_names_the_singularity(capsys, write_urdf) -> None:
    path = write_urdf(_arm("straight"), "straight.urdf")
    code, _, err = _run(capsys, ["simulate", "--controller", "assc", "--duration", "0.2", "--urdf", str(path)])
    line = _one_line(err)
    assert len(err.strip().splitlines()) == 1, "refused before any progress line"
    assert code == 2 and "singular at its home pose" in line and "point (0, 0, 0.6) m" in line


def test_a_mimic_joint_is_locked_and_said(write_urdf) -> None:
    from assc_verify.robot import load_robot

    path = write_urdf(_arm("mimic", '<mimic joint="j2" multiplier="1"/>', rpy="0 0.7 0"), "mimic.urdf")
    robot = load_robot(path)
    assert robot.joint_names == ("j1", "j2") and robot.locked == {"j3": 0.0}
    assert any("j3 mimics j2" in n for n in robot.notes)


def test_an_ik_that_fails_says_when_where_and_why() -> None:
    """A path the Newton IK cannot follow is a KinematicsError with the time, the point and the reason (a NaN
    included), not a NaN that a later shape check reports."""
    from assc_verify.errors import KinematicsError
    from assc_verify.kinematics.references import fourier_reference
    from assc_verify.robots.scorbot.robot import scorbot
    from assc_verify.trajectory import CirclePath

    path = CirclePath(np.array([1.0, 0.0, 0.4]), 0.05, 50.0, np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    with pytest.raises(KinematicsError, match="IK residual") as info:
        fourier_reference(scorbot(), path)
    assert info.value.t == 0.0 and len(info.value.point) == 3


def test_the_library_urdf_by_path_is_the_papers_robot(capsys) -> None:
    """The library's own URDF given as a path runs what the default runs: the same engine, the same numbers."""
    urdf = str(library_urdf("scorbot_er.urdf"))
    runs = []
    for extra in ([], ["--urdf", urdf], ["--robot", urdf]):
        code, out, _ = _run(capsys, ["simulate", "--controller", "assc", "--duration", "1", "--json", *extra])
        assert code == 0
        runs.append(json.loads(out))
    for key in ("engine", "rms_error", "peak_torque", "final_weight_norm"):
        assert runs[0][key] == runs[1][key] == runs[2][key], key


def _two_link_with(tmp_path: Path, old: str, new: str) -> Path:
    text = library_urdf("two_link_planar.urdf").read_text()
    assert old in text
    folder = tmp_path / "bad"
    folder.mkdir()
    path = folder / "two_link_planar.urdf"  # the stem keeps the two-link arm's home pose
    path.write_text(text.replace(old, new, 1))
    return path


NEGATIVE_IXX = (
    'ixx="1e-4" ixy="0" ixz="0" iyy="0.010666666666666668"',
    'ixx="-1e-4" ixy="0" ixz="0" iyy="0.010666666666666668"',
)


def test_an_inconsistent_link_runs_with_a_warning_and_a_flag(capsys, tmp_path: Path) -> None:
    path = _two_link_with(tmp_path, *NEGATIVE_IXX)
    argv = ["simulate", "--controller", "assc", "--duration", "0.3", "--json"]
    code, out, err = _run(capsys, [*argv, "--urdf", str(path)])
    assert code == 0
    d = json.loads(out)
    assert d["physically_consistent"] is False and [x["name"] for x in d["inconsistent_links"]] == ["link2"]
    assert "warning: 1 link(s)" in err and "link2" in err
    code, out, err = _run(capsys, argv)
    assert json.loads(out)["physically_consistent"] is True and "warning" not in err


def test_mujoco_refusing_a_model_is_bad_input_with_its_reason(capsys, tmp_path: Path) -> None:
    pytest.importorskip(
        "mujoco", reason='MuJoCo is an optional extra (pip install -e ".[mujoco]"); the test extra installs it'
    )
    path = _two_link_with(tmp_path, *NEGATIVE_IXX)
    code, _, err = _run(capsys, ["crosscheck", "--engine", "mujoco", "--urdf", str(path), "--samples", "5"])
    line = _one_line(err)
    assert code == 2 and "MuJoCo refuses" in line and "link2" in line and "positive principal" in line


# ---------------------------------------------------------------- schedulers that do not answer


class _Server:
    """A loopback server that accepts and then says nothing, or says garbage."""

    def __init__(self, garbage: bool) -> None:
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen()
        self.address = f"tcp://127.0.0.1:{self.sock.getsockname()[1]}"
        self.garbage = garbage
        self.conns: list[socket.socket] = []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while True:
            try:
                c, _ = self.sock.accept()
            except OSError:
                return
            self.conns.append(c)
            if self.garbage:
                c.sendall(b"\xff" * 64)

    def close(self) -> None:
        for c in self.conns:
            c.close()
        self.sock.close()


@pytest.mark.parametrize(("garbage", "said"), [(False, "did not answer within"), (True, "no Dask scheduler answers")])
def test_a_scheduler_that_does_not_answer_is_refused(monkeypatch, garbage: bool, said: str) -> None:
    from assc_verify import cluster
    from assc_verify.errors import ResourceError

    monkeypatch.setattr(cluster, "SCHEDULER_TIMEOUT_S", 1.0)
    server = _Server(garbage)
    try:
        t0 = time.perf_counter()
        with pytest.raises(ResourceError, match=said):
            cluster.check_scheduler(server.address)
        assert time.perf_counter() - t0 < 5.0
    finally:
        server.close()


def test_a_scheduler_of_an_unknown_scheme_is_bad_input(capsys, tmp_path, monkeypatch) -> None:
    """Refused in one line before any work (an unknown scheme, no host): no output folder is left where the sweep
    would have written."""
    monkeypatch.chdir(tmp_path)
    code, _, err = _run(
        capsys, ["robustness", "--claims", "model.*", "--samples", "2", "--scheduler", "bogus://127.0.0.1:1"]
    )
    assert code == 2 and "unknown scheme 'bogus'" in _one_line(err)
    assert list(tmp_path.iterdir()) == []
    code, _, err = _run(capsys, ["robustness", "--claims", "model.*", "--samples", "2", "--scheduler", "tcp://"])
    assert code == 2 and "has no host" in _one_line(err) and list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------- output conventions


@pytest.mark.parametrize(
    "argv",
    [["report", "--out", ""], ["codegen", "--out", " "], ["robustness", "--out", ""], ["simulate", "--plot", ""]],
    ids=["report", "codegen", "robustness", "simulate-plot"],
)
def test_an_empty_path_is_refused(capsys, argv: list[str], tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    code, _, err = _run(capsys, [*argv, *(["--controller", "assc"] if argv[0] == "simulate" else [])])
    assert code == 2 and "is empty" in _one_line(err)
    assert list(tmp_path.iterdir()) == []


def test_a_report_folder_that_cannot_be_replaced_is_refused_before_any_work(tmp_path: Path, monkeypatch) -> None:
    from assc_verify import files

    out = tmp_path / "rep"
    out.mkdir()
    real = Path.rename

    def refuse(self: Path, target: Path) -> Path:
        if self == out:
            raise OSError(16, "Device or resource busy")
        return real(self, target)

    monkeypatch.setattr(Path, "rename", refuse)
    with pytest.raises(OptionError, match="cannot be replaced"):
        with files.staged_dir(out):
            raise AssertionError("the block must not run")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


def test_the_working_folder_is_not_a_report_folder(tmp_path: Path, monkeypatch) -> None:
    from assc_verify import files

    monkeypatch.chdir(tmp_path)
    for out in (".", str(tmp_path)):
        with pytest.raises(OptionError, match="working folder"):
            with files.staged_dir(out):
                pass


def test_huge_values_are_cut_in_the_message(capsys) -> None:
    value = "x" * 100_000
    for argv in (["simulate", "--controller", value], ["audit", "--urdf", value], ["robustness", "--claims", value]):
        code, _, err = _run(capsys, argv)
        assert code == 2 and len(err) < 1000, (argv[0], len(err))


def test_messages_quote_long_values_cut() -> None:
    err = OptionError("samples", "9" * 10_000, "must be small")
    assert len(str(err)) < 300 and "10,002 characters" in str(err)  # the repr's two quotes count
    assert isinstance(err, AsscError)


# ---------------------------------------------------------------- numbers that need a word


def test_single_precision_mismatch_of_ctc_is_the_friction_sign_and_said(tmp_path: Path) -> None:
    """Two computations: the single-precision C and the library's double-precision law along the emulated
    experiment.  Their torque differs by 3 % of its scale only at the steps where a joint rate in the paper's
    angles has another sign in the two (most of them exactly 0 in double); over the other steps the torque
    agrees to the single-precision tolerance (1e-4 of its scale)."""
    from assc_verify.control import make_controller
    from assc_verify.embedded.check import SINGLE_RTOL, check_codegen

    res = check_codegen(make_controller("ctc"), "single", tmp_path / "c", target=False, robot=scorbot())
    flips = res.rate_sign_flips
    assert res.host_rel_error["tau"] > 100 * SINGLE_RTOL  # the mismatch this explains
    assert flips["steps"] > 0 and flips["double_rate_exactly_zero"] > flips["steps"] / 2
    assert flips["rel_error_without"]["tau"] < SINGLE_RTOL
    assert res.to_dict()["rate_sign_flips"] == flips


def _closed_stderr(argv: list[str]) -> subprocess.CompletedProcess[str]:
    """The command run with its standard error closed (``2>&-``)."""
    return subprocess.run(
        [sys.executable, "-m", "assc_verify.cli", *argv],
        stdout=subprocess.PIPE,
        text=True,
        env={**os.environ, "MPLBACKEND": "Agg"},
        preexec_fn=lambda: os.close(2),
    )


def test_with_stderr_closed_stdout_holds_only_the_result() -> None:
    """``2>&-``: the progress and error lines go nowhere, never into stdout."""
    ok = _closed_stderr(["simulate", "--controller", "assc", "--duration", "21", "--json"])  # 21 s: progress shown
    assert ok.returncode == 0 and json.loads(ok.stdout)["duration_s"] == 21.0
    bad = _closed_stderr(["robustness", "--claims", "no.such", "--json"])
    assert bad.returncode == 2 and bad.stdout == ""


def test_codegen_refuses_an_output_whose_file_name_is_a_folder(capsys, tmp_path: Path) -> None:
    (tmp_path / "assc_step_single.c").mkdir()
    code, _, err = _run(capsys, ["codegen", "--out", str(tmp_path), "--no-target"])
    assert code == 2 and "assc_step_single.c there is not a regular file" in _one_line(err)


def test_a_first_compilation_is_announced_with_its_estimate(tmp_path: Path, monkeypatch) -> None:
    import casadi as ca

    from assc_verify import compiled

    monkeypatch.setenv("ASSC_VERIFY_CACHE", str(tmp_path))
    heard: list[tuple[str, int, float]] = []
    stop = compiled.on_compile(lambda name, size, seconds, folder: heard.append((name, size, seconds)))
    try:
        x = ca.SX.sym("x")
        f = ca.Function("announced_once", [x], [ca.sin(x) * 3.0])
        compiled.compile_function(f)
        compiled._LOADED.clear()  # a new process: the library is on disk now
        compiled.compile_function(f)
    finally:
        stop()
    assert len(heard) == 1 and heard[0][0] == "announced_once"
    assert heard[0][2] == pytest.approx(heard[0][1] * compiled.COMPILE_SECONDS_PER_BYTE)


def _api_cases() -> dict[str, tuple[Callable[[], object], str]]:
    from assc_verify.claims import simulation
    from assc_verify.control import make_controller
    from assc_verify.dynamics.user import load_user_model
    from assc_verify.embedded.check import check_codegen
    from assc_verify.robot import load_robot
    from assc_verify.simulation.run import simulate

    model = f"{TWO_LINK_MODEL / 'two_link_planar.py'}:dynamics"
    return {
        "check_codegen of a name": (lambda: check_codegen("assc", robot=scorbot()), "controller"),  # type: ignore[arg-type]
        "target_steps=0": (
            lambda: check_codegen(make_controller("assc"), target_steps=0, robot=scorbot()),
            "target_steps",
        ),
        "load_user_model n='2'": (lambda: load_user_model(model, n="2"), "n="),  # type: ignore[arg-type]
        "simulate path=123": (lambda: simulate("assc", path=123, robot=scorbot()), "path"),
        "simulation evidence seeds=()": (lambda: simulation.evidence(seeds=()), "seeds"),
        "locked at NaN": (lambda: load_robot("ur5", locked={"shoulder_pan_joint": np.nan}), "locked"),
    }


API_CASES = (
    "check_codegen of a name",
    "target_steps=0",
    "load_user_model n='2'",
    "simulate path=123",
    "simulation evidence seeds=()",
    "locked at NaN",
)


@pytest.mark.parametrize("case", API_CASES)
def test_the_api_refuses_bad_arguments_with_typed_errors(case: str) -> None:
    call, named = _api_cases()[case]
    with pytest.raises(AsscError, match=named):
        call()


def test_angle_map_invertibility_is_relative_to_its_scale() -> None:
    from assc_verify.errors import ParameterError
    from assc_verify.model.angle_map import AngleMap

    small = AngleMap(1e-5 * np.eye(3))  # as invertible as the identity
    assert np.allclose(small.q_from_phi(small.phi_from_q([1.0, 2.0, 3.0])), [1.0, 2.0, 3.0])
    with pytest.raises(ParameterError, match="condition number"):
        AngleMap(np.array([[1.0, 1.0, 0.0], [1.0, 1.0 + 1e-14, 0.0], [0.0, 0.0, 1.0]]))


def test_a_line_through_the_base_axis_is_a_singularity_with_its_time_and_point() -> None:
    from assc_verify.errors import SingularityError
    from assc_verify.trajectory import LinePath, sample_trajectory

    line = LinePath(np.array([0.3, 0.0, 0.45]), np.array([0.0, 0.0, 0.45]), 10.0)
    with pytest.raises(SingularityError) as info:
        sample_trajectory(line, robot=scorbot())
    assert info.value.t is not None and np.allclose(info.value.point, [0.0, 0.0, 0.45], atol=1e-6)


def test_report_into_a_folder_it_cannot_write_is_bad_input_not_an_interrupt(capsys, tmp_path: Path, monkeypatch):
    """A read-only place (simulated: root ignores permission bits) is exit 2, "cannot be written", before any
    job starts, and leaves nothing behind."""
    real = Path.write_text

    def read_only(self: Path, *args, **kwargs):  # type: ignore[no-untyped-def]
        if self.name == ".write_probe":
            raise PermissionError(13, "Permission denied", str(self))
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", read_only)
    code, _, err = _run(capsys, ["report", "--out", str(tmp_path / "ro" / "rep"), "--quiet"])
    line = _one_line(err)
    assert code == 2 and "cannot be written" in line and "interrupted" not in line
    assert not (tmp_path / "ro" / "rep").exists()


def test_a_user_object_that_exits_while_it_is_converted_is_bad_input(capsys, tmp_path: Path) -> None:
    """The user's code also runs when the library converts what it returned (its ``__array__``) or reads its
    ANGLE_MAP: there too it does not choose the exit code, and a complex ANGLE_MAP is refused."""
    body = (
        "import sys\nimport numpy as np\nfrom tl import dynamics\n"
        "class Exits:\n    def __array__(self, *a, **k):\n        sys.exit(0)\n"
        "def f(q, dq):\n    M, C, G = dynamics(q, dq)\n    return Exits(), C, G\n"
    )
    path = _user_module(tmp_path, body)
    urdf = str(library_urdf("two_link_planar.urdf"))
    code, out, err = _run(capsys, ["crosscheck", "--urdf", urdf, "--model", f"{path}:f", "--samples", "5"])
    assert code == 2 and out == "" and "converting its M called sys.exit(0)" in _one_line(err)
    cplx = _user_module(
        tmp_path, "import numpy as np\nfrom tl import dynamics as f\nANGLE_MAP = np.eye(2) + 0j\n", "c.py"
    )
    code, _, err = _run(capsys, ["crosscheck", "--urdf", urdf, "--model", f"{cplx}:f", "--samples", "5"])
    assert code == 2 and "ANGLE_MAP" in _one_line(err) and "complex" in _one_line(err)


@pytest.mark.parametrize(
    "argv", [["make-urdf", "--out"], ["trajectory", "--duration", "1", "--out"]], ids=["make-urdf", "trajectory"]
)
def test_an_output_that_is_a_fifo_is_refused_without_blocking(capsys, tmp_path: Path, argv: list[str]) -> None:
    fifo = tmp_path / "out"
    os.mkfifo(fifo)
    t0 = time.perf_counter()
    code, _, err = _run(capsys, [*argv, str(fifo)])
    assert code == 2 and "is a FIFO or socket, not a file" in _one_line(err) and time.perf_counter() - t0 < 30


def test_an_output_may_be_a_character_device(capsys) -> None:
    code, out, _ = _run(capsys, ["make-urdf", "--out", os.devnull])
    assert code == 0 and out.strip() == f"wrote {os.devnull}"


def test_inconsistent_links_are_said_by_stability_and_report_robot(capsys, tmp_path: Path) -> None:
    path = _two_link_with(tmp_path, *NEGATIVE_IXX)
    code, _, err = _run(capsys, ["stability", "--robot", str(path), "--examples", "20", "--skip-sampled", "--json"])
    assert code == 0 and "warning: 1 link(s)" in err and "link2" in err
    out = tmp_path / "beyond"
    argv = ["report", "--robot", str(path), "--duration", "1", "--skip", "experiment,embedded", "--out", str(out)]
    code, _, err = _run(capsys, [*argv, "--quiet"])
    assert code == 0
    folder = out / path.stem  # one report per robot
    assert (
        "Links that no rigid body can have" in (folder / "report.md").read_text()
        and "link2" in err + (folder / "report.md").read_text()
    )
    results = json.loads((folder / "results.json").read_text())
    assert "link2" in json.dumps(results)


def test_a_sweep_folder_that_is_a_file_is_bad_input(capsys, tmp_path: Path) -> None:
    (tmp_path / "afile").write_text("x")
    argv = ["robustness", "--claims", "model.*", "--samples", "2", "--serial", "--out", str(tmp_path / "afile")]
    code, _, err = _run(capsys, argv)
    assert code == 2 and "--out=" in _one_line(err) and "not a directory" in _one_line(err)


def test_a_stored_result_that_cannot_be_written_is_used_and_said(tmp_path: Path) -> None:
    """A folder squatting a task's file: the sweep still gives the result (the same as a sweep without a
    folder), warns that it could not keep it, and does not crash."""
    from assc_verify.robustness import sweep
    from assc_verify.robustness.tasks import StoredResultWarning

    kw = dict(samples=2, seed=0, serial=True, progress=False, figures=False, settings={"model": {"samples": 100}})
    first = sweep("model.M_spd", out=tmp_path, **kw)
    (victim,) = sorted((tmp_path / "points").glob("*.json"))[:1]
    victim.unlink()
    victim.mkdir()
    with pytest.warns(StoredResultWarning) as said:
        again = sweep("model.M_spd", out=tmp_path, **kw)
    messages = [str(w.message) for w in said]
    assert any("failed their check" in m for m in messages)  # the folder is not a stored result
    assert any("cannot be stored" in m for m in messages)  # and the new one cannot take its place
    assert again.verdict_table() == first.verdict_table() == sweep("model.M_spd", **kw).verdict_table()


@pytest.mark.parametrize("kind", ["folder", "missing", "fifo"])
def test_a_model_path_that_is_not_a_python_file_says_what_it_is(capsys, tmp_path: Path, kind: str) -> None:
    target = tmp_path / "m.py"
    if kind == "folder":
        target.mkdir()
    elif kind == "fifo":
        os.mkfifo(target)
    said = {"folder": "is a folder", "missing": "does not exist", "fifo": "is not a regular file"}[kind]
    urdf = str(library_urdf("two_link_planar.urdf"))
    code, _, err = _run(capsys, ["crosscheck", "--urdf", urdf, "--model", f"{target}:f"])
    assert code == 2 and said in _one_line(err)


@pytest.mark.parametrize(
    "argv, option",
    [
        (["stability", "--angles", "0:1,0:1,0:1"], "--angles"),
        (["stability", "--setpoint", "0,0,0"], "--setpoint"),
        (["stability", "--outside-rate", "0.1"], "--outside-rate"),
        (["stability", "--outside-error", "0.1"], "--outside-error"),
        (["stability", "--rate", "1"], "--rate"),
        (["stability", "--boxes", "10"], "--boxes"),
        (["stability", "--certify", "--boxes", "1000000000000"], "--boxes"),
        (["claims", "--claims", ""], "--claims"),
    ],
)
def test_an_option_that_would_be_ignored_or_has_no_limit_is_refused(capsys, argv, option) -> None:
    """An option given without the one it applies with (--angles without --lyapunov, --boxes without --certify,
    ...), a box budget past the library's limit and an empty claim pattern: exit 2 in one line naming it, before
    any work."""
    code, out, err = _run(capsys, argv)
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1, err
    assert err.split(": error: ")[1].startswith(option), err


def test_two_part_files_declaring_one_part_are_refused(tmp_path, capsys) -> None:
    """Two --part files that declare the same part: the second would replace the first without a word; exit 2
    naming the second file and the part."""
    src = (Path(__file__).resolve().parents[1] / "docs" / "examples" / "your_own_claim.py").read_text()
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text(src)
    b.write_text(src)
    name = next(line.split("=")[0].strip() for line in src.splitlines() if "= Part(" in line)
    code, _, err = _run(capsys, ["claims", "--part", f"{a}:{name}", "--part", f"{b}:{name}"])
    assert code == 2 and "b.py" in err and "as " in err and len(err.strip().splitlines()) == 1, err


USERS_CONTROL_FLOW = {
    "raises KeyboardInterrupt": ("def law(ops, phi, dphi, ref, model):\n    raise KeyboardInterrupt\n",
                                 "KeyboardInterrupt"),
    "calls sys.exit(0) at once": ("import sys\ndef law(ops, phi, dphi, ref, model):\n    sys.exit(0)\n",
                                  "sys.exit(0)"),
    "calls sys.exit(0) mid-run": (
        "import sys\nimport numpy as np\nCALLS = [0]\n"
        "def law(ops, phi, dphi, ref, model):\n"
        "    CALLS[0] += 1\n"
        "    if CALLS[0] > 20:\n"
        "        sys.exit(0)\n"
        "    return np.tanh(ref[0] - phi) * 5.0\n",
        "sys.exit(0)",
    ),
    "returns numeric strings": ("def law(ops, phi, dphi, ref, model):\n    return ['1.0', '2.0', '3.0']\n", "text"),
    "returns complex torques": ("def law(ops, phi, dphi, ref, model):\n    return phi * 0 + 1j\n", "complex"),
    "changes ref in place": (
        "def law(ops, phi, dphi, ref, model):\n    ref[0][:] = 0.5\n    return 10.0 * (ref[0] - phi)\n",
        "read-only",
    ),
}  # fmt: skip


@pytest.mark.parametrize("what", list(USERS_CONTROL_FLOW))
def test_a_laws_own_control_flow_is_its_bug_not_the_commands_exit(tmp_path, capsys, what: str) -> None:
    """A law that raises KeyboardInterrupt (no signal arrived), calls sys.exit(0) at once or mid-run, returns
    numeric text or complex torques, or writes into its reference: exit 2 in one line naming the problem, never
    exit 0, 130 or a result."""
    body, needle = USERS_CONTROL_FLOW[what]
    f = tmp_path / "flow_law.py"
    f.write_text(body)
    code, out, err = _run(capsys, ["simulate", "--controller", f"{f}:law", "--duration", "0.05", "--json"])
    errors = [line for line in err.splitlines() if ": error: " in line]
    assert code == 2 and out == "" and len(errors) == 1 and "Traceback" not in err, (code, out, err)
    assert needle in errors[0] and "law" in errors[0], err
    assert not errors[0].rstrip().endswith((": 0", ":")), err  # sys.exit(0)'s "0" and an empty message not quoted


def test_a_users_print_does_not_spoil_the_json(tmp_path, capsys) -> None:
    """A law that prints: its text goes to stderr, stdout is the JSON alone."""
    f = tmp_path / "chatty.py"
    f.write_text(
        "KP = 20.0\ndef chatty(ops, phi, dphi, ref, model):\n    print('hello from the law')\n"
        "    return KP * (ref[0] - phi) + 2.0 * (ref[1] - dphi) + model(phi, dphi)[2]\n"
    )
    code, out, err = _run(capsys, ["simulate", "--controller", f"{f}:chatty", "--duration", "0.05", "--json"])
    assert code == 0 and json.loads(out)["controller"] == "chatty" and "hello from the law" in err


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_real_signal_while_a_users_module_imports_is_the_users_wish_to_stop(tmp_path, sig, code) -> None:
    """Ctrl-C or SIGTERM while the user's module is imported (it sleeps there): exit 130 or 143, not exit 2 with
    'raised KeyboardInterrupt' (which is for a module that raises it itself)."""
    f = tmp_path / "slow.py"
    f.write_text("import time\ntime.sleep(30)\ndef law(ops, phi, dphi, ref, model):\n    return phi\n")
    p = subprocess.Popen(
        [sys.executable, "-m", "assc_verify.cli", "simulate", "--controller", f"{f}:law", "--duration", "0.05"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    time.sleep(6.0)  # the library imported, the user's module sleeping
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert p.returncode == code, err


@pytest.mark.parametrize(
    "where",
    ["a missing folder", "a path under /proc", "its FILE.json a folder", "a .json name", "a read-only mount"],
)
def test_report_findings_that_cannot_be_written_are_refused_before_the_report(tmp_path, capsys, where) -> None:
    """--findings is checked before any job runs: a missing folder, /proc, FILE.json (the data beside the
    prose) a folder, a name ending in .json (the data would overwrite the prose), a folder that takes no file:
    exit 2 in one line naming --findings, within seconds, and no report folder made."""
    target = {
        "a missing folder": tmp_path / "nowhere" / "f.md",
        "a path under /proc": Path("/proc/self/findings.md"),
        "its FILE.json a folder": tmp_path / "f.md",
        "a .json name": tmp_path / "f.json",
        "a read-only mount": Path("/sys/findings.md"),
    }[where]
    if where == "its FILE.json a folder":
        (tmp_path / "f.json").mkdir()
    t0 = time.perf_counter()
    code, _, err = _run(capsys, ["report", "--findings", str(target), "--out", str(tmp_path / "rep"), "--quiet"])
    assert code == 2 and "--findings" in err and len(err.strip().splitlines()) == 1, err
    assert time.perf_counter() - t0 < 10.0 and not (tmp_path / "rep").exists()


@pytest.mark.parametrize("continuous", [False, True])
def test_a_deeply_nested_urdf_is_audited_or_refused_in_one_line(tmp_path, capsys, continuous: bool) -> None:
    """5,000 levels of nested unknown elements: without a continuous joint nothing copies the tree, and the
    audit runs (exit 0); with one, the copy that turns it into a revolute joint would recurse 5,000 times, so the
    Pinocchio side refuses the file saying why (the audit reports a parser's refusal as a finding, and reads the
    links with yourdfpy), never a RecursionError."""
    src = (Path(__file__).resolve().parents[1] / "urdf" / "two_link_planar.urdf").read_text()
    if continuous:
        src = src.replace('type="revolute"', 'type="continuous"', 1)
    f = tmp_path / "nested.urdf"
    f.write_text(src.replace("</robot>", "<extra>" * 5000 + "</extra>" * 5000 + "</robot>"))
    code, out, err = _run(capsys, ["audit", "--urdf", str(f)])
    assert code == 0 and "link2" in out and "RecursionError" not in out + err, err
    if continuous:
        assert "levels deep" in out
        code, out, _ = _run(capsys, ["audit", "--urdf", str(f), "--json"])
        assert code == 0 and "levels deep" in json.loads(out)["parsers"]["pinocchio"]


def test_simulate_blames_the_logging_interval_it_was_given(capsys) -> None:
    """--log-interval 1e-9 is shorter than the step: that option is named, not --duration; a log interval that
    gives too many samples is named too, and a duration that does with the default interval."""
    code, _, err = _run(capsys, ["simulate", "--controller", "pdg", "--log-interval", "1e-9", "--duration", "1"])
    assert code == 2 and "--log-interval=1e-09" in err and "step" in err, err
    code, _, err = _run(capsys, ["simulate", "--controller", "pdg", "--log-interval", "0.0002", "--duration", "5000"])
    assert code == 2 and "--log-interval" in err and "logged samples" in err, err
    code, _, err = _run(capsys, ["simulate", "--controller", "pdg", "--duration", "1e6"])
    assert code == 2 and "--duration" in err, err


def test_a_robot_with_a_joint_that_moves_no_mass_is_refused_naming_the_joint(tmp_path, capsys) -> None:
    """The two-link arm with a massless, inertia-free last link: M is singular at home, so no gain K keeps the
    loop stable; report --robot says which joint moves no mass (it said 'parameter K=0.0: must be > 0')."""
    import re

    src = (Path(__file__).resolve().parents[1] / "urdf" / "two_link_planar.urdf").read_text()
    i = src.index('<link name="link2"')
    j = src.index("</link>", i)
    seg = re.sub(r'<mass value="[^"]*"', '<mass value="0"', src[i:j])
    seg = re.sub(r'(i(?:xx|yy|zz|xy|xz|yz))="[^"]*"', r'\1="0"', seg)
    folder = tmp_path / "arm"
    folder.mkdir()
    (folder / "two_link_planar.urdf").write_text(src[:i] + seg + src[j:])  # the arm's own home pose
    argv = ["report", "--robot", str(folder / "two_link_planar.urdf"), "--out", str(tmp_path / "rep"), "--quiet"]
    code, _, err = _run(capsys, argv)
    assert code == 2 and "joint2 moves no mass" in err and len(err.strip().splitlines()) == 1, err


PART_FAULTS = {  # an edit of docs/examples/your_own_claim.py, and what the one line must say
    "evidence that raises": (
        ("    p = inputs.paper()", "    raise RuntimeError('boom')"),
        "its evidence raised RuntimeError",
    ),
    "evidence without seed": (
        ("def evidence(inputs, robot=None, *, seed=0):", "def evidence(inputs, robot=None):"),
        "seed=0",
    ),
    "a judge returning None": (
        ("    return Judgement(CONFIRMED if ev.torque < 0.1 else REFUTED, 0.1 - ev.torque)", "    return None"),
        "gave no verdict",
    ),
    "an unknown assumption": (('("model.g",), below_a_tenth', '("model.nothing",), below_a_tenth'), "model.nothing"),
}


@pytest.mark.parametrize("flips", [False, True])
@pytest.mark.parametrize("fault", list(PART_FAULTS))
def test_a_users_part_that_fails_inside_exits_2_naming_it(tmp_path, capsys, fault: str, flips: bool) -> None:
    """robustness --part with evidence that raises, evidence without the seed keyword, a judge returning None,
    or a claim that reads an unknown assumption: exit 2 in one line naming the part, the claim or the assumption
    (it was exit 70, or a message about --claims='')."""
    (old, new), said = PART_FAULTS[fault]
    src = (Path(__file__).resolve().parents[1] / "docs" / "examples" / "your_own_claim.py").read_text()
    assert old in src
    f = tmp_path / "part.py"
    f.write_text(src.replace(old, new))
    argv = ["robustness", "--part", f"{f}:PART", "--claims", "toy.*", "--samples", "2", "--serial",
            "--out", str(tmp_path / "out")] + (["--flips"] if flips else [])  # fmt: skip
    code, _, err = _run(capsys, argv)
    errors = [line for line in err.splitlines() if ": error: " in line]
    assert code == 2 and len(errors) == 1 and said in errors[0] and "toy" in errors[0], err


def test_a_part_given_to_one_command_is_not_left_registered(tmp_path, capsys) -> None:
    """main() called twice in one process (a notebook, a test session): a --part registered for the first command
    is gone after it, whether the command succeeded or failed, so the next report has no section of it."""
    from assc_verify.claims.registry import user_parts

    src = Path(__file__).resolve().parents[1] / "docs" / "examples" / "your_own_claim.py"
    before = set(user_parts())
    assert _run(capsys, ["claims", "--part", f"{src}:PART", "--json"])[0] == 0
    assert set(user_parts()) == before
    bad = tmp_path / "bad.py"
    bad.write_text(src.read_text().replace("    p = inputs.paper()", "    raise RuntimeError('boom')"))
    argv = ["robustness", "--part", f"{bad}:PART", "--claims", "toy.*", "--samples", "2", "--serial",
            "--out", str(tmp_path / "out")]  # fmt: skip
    assert _run(capsys, argv)[0] == 2
    assert set(user_parts()) == before


def test_the_reference_engine_loads_an_inconsistent_link_as_given(tmp_path: Path) -> None:
    """The load change of the reference engine on a link no rigid body can have (negative ixx): Pinocchio's
    Inertia constructor refuses it, so the dynamic parameters are scaled instead. The two scalings agree where
    both exist (the consistent link1: constructor against dynamic parameters, to 1e-15 relative), and the
    inconsistent link2's parameters are exactly twice its own."""
    from assc_verify.robot import load_robot
    from assc_verify.simulation.reference import loaded_model

    model = load_robot(str(_two_link_with(tmp_path, *NEGATIVE_IXX))).pinocchio_model
    out = loaded_model(model, 2.0)
    for i in range(1, model.njoints):
        np.testing.assert_allclose(
            out.inertias[i].toDynamicParameters(), 2.0 * model.inertias[i].toDynamicParameters(), rtol=1e-15, atol=0
        )
    assert model.inertias[2].inertia[0, 0] < 0 < model.inertias[1].inertia[0, 0]
