"""The paper's robot is resolved once, at the edge, and the numerical modules use the one they are given.

* ``assc_verify.robots.scorbot.robot.scorbot()`` is built once per process and parameter table (identity checks);
* with a Robot passed in, simulate, both paper engines, the trajectory, the metrics and the parameter
  validation read no URDF (a file read raises inside the test);
* the Robot passed in is the plant that runs: a URDF with twice the joint damping gives another run on the
  reference engine (Pinocchio ABA with the URDF's damping), and the same run on the fast engine (eq. (18),
  which has no URDF) - two engines that agree to 1e-5 rad over 0.2 s on the library's robot (1e-6 measured:
  the reference's Newton IK and NumPy law against the compiled closed form) and differ by more than 1e-3 rad
  on the damped one (6e-3 measured);
* the numerical packages contain no call that reads a robot file (a source scan, which objects when a
  call is planted).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import assc_verify
from assc_verify.errors import ArgumentTypeError
from assc_verify.model.pinocchio_model import RigidBodyModel
from assc_verify.robot import require_robot
from assc_verify.robots.scorbot.params import PaperParameters
from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.robots.scorbot.urdf import default_urdf_path
from assc_verify.simulation.scenario import Scenario

SHORT = Scenario(duration=0.05)


def test_the_library_robot_is_built_once() -> None:
    a = scorbot()
    assert scorbot() is a and scorbot(params=PaperParameters()) is a and require_robot(a) is a
    other = PaperParameters(g=9.7)
    b = scorbot(params=other)
    assert b is not a and scorbot(params=other) is b and b.dynamics.params == other
    assert scorbot(default_urdf_path()) is not a  # a path is read again: the file may have changed
    with pytest.raises(ArgumentTypeError, match="robot"):
        require_robot("scorbot")  # a name is resolved at the edge (assc_verify.plugins.resolve), not here
    with pytest.raises(ArgumentTypeError, match="params"):
        scorbot(params={"g": 9.81})  # type: ignore[arg-type]


def test_given_a_robot_the_paper_pipeline_reads_no_urdf(monkeypatch) -> None:
    from assc_verify.robots.scorbot.validate import validate_params
    from assc_verify.simulation.metrics import compute_metrics, wrist_paths
    from assc_verify.simulation.run import simulate
    from assc_verify.trajectory import sample_trajectory

    robot = scorbot(default_urdf_path())

    def refuse(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        raise AssertionError(f"a URDF was read: {args}")

    monkeypatch.setattr(RigidBodyModel, "from_urdf", classmethod(refuse))
    with pytest.raises(AssertionError, match="a URDF was read"):
        scorbot(default_urdf_path())  # the trap works
    fast = simulate("assc", SHORT, robot=robot)
    ref = simulate("assc", Scenario(duration=0.01), robot=robot, engine="reference")
    assert not fast.result.diverged and not ref.result.diverged
    traj = sample_trajectory(duration=1.0, rate=10.0, robot=robot)
    assert traj.fk_residual.max() < 1e-9
    m = compute_metrics(fast.result, robot=robot)
    assert m.max_error == fast.metrics.max_error
    assert wrist_paths(fast.result, robot)[0].shape == (fast.result.t.size, 3)
    assert validate_params(samples=4, robot=robot)["rank"] > 0


def _damped_robot(tmp_path: Path, factor: float):  # noqa: ANN202
    text = default_urdf_path().read_text(encoding="utf-8")
    n = 0

    def scale(m: re.Match[str]) -> str:
        nonlocal n
        n += 1
        return f'damping="{float(m.group(1)) * factor!r}"'

    edited = re.sub(r'damping="([0-9.eE+-]+)"', scale, text)
    assert n == 3, "the library's URDF declares one damping per joint"
    path = tmp_path / "damped.urdf"
    path.write_text(edited, encoding="utf-8")
    return scorbot(path)


def test_the_robot_passed_in_is_the_plant_that_runs(tmp_path) -> None:
    from assc_verify.control.laws import make_controller
    from assc_verify.simulation.reference import run_reference
    from assc_verify.simulation.run import simulate

    damped = _damped_robot(tmp_path, 2.0)
    np.testing.assert_allclose(damped.rigid_body.damping, 2.0 * scorbot().rigid_body.damping, rtol=1e-15)
    sc = Scenario(duration=0.2)
    c = make_controller("assc")
    library = run_reference(c, sc, robot=scorbot())
    again = run_reference(c, sc, robot=scorbot())
    heavy = run_reference(c, sc, robot=damped)
    fast = simulate(c, sc, robot=scorbot()).result
    np.testing.assert_array_equal(library.phi, again.phi)
    # reference (Pinocchio ABA, URDF damping) against fast (eq. (18)): agree on the library's robot ...
    assert np.abs(library.phi - fast.phi).max() < 1e-5
    # ... and not on the damped one: the URDF the reference engine was given is the one it ran
    assert np.abs(heavy.phi - fast.phi).max() > 1e-3


def test_the_numerical_packages_read_no_robot_file(tmp_path) -> None:
    root = Path(assc_verify.__file__).parent
    numerical = ["simulation", "stability", "control", "kinematics", "dynamics", "experiment", "trajectory.py"]
    reads = re.compile(r"\b(load_scorbot|load_robot|from_urdf|default_urdf_path|library_urdf)\(")

    def offenders(base: Path) -> list[str]:
        found = []
        for entry in numerical:
            files = [base / entry] if entry.endswith(".py") else sorted((base / entry).rglob("*.py"))
            for f in files:
                for i, line in enumerate(f.read_text(encoding="utf-8").splitlines(), start=1):
                    if reads.search(line) and not line.lstrip().startswith(("def ", "#")):
                        found.append(f"{f.relative_to(base)}:{i}: {line.strip()}")
        return found

    assert offenders(root) == []
    # the scan objects to a planted read
    planted = tmp_path / "pkg"
    (planted / "simulation").mkdir(parents=True)
    for entry in numerical:
        if entry.endswith(".py"):
            (planted / entry).write_text("x = 1\n", encoding="utf-8")
        else:
            (planted / entry).mkdir(exist_ok=True)
    (planted / "simulation" / "bad.py").write_text("rb = model or load_scorbot()\n", encoding="utf-8")
    assert offenders(planted) == ["simulation/bad.py:1: rb = model or load_scorbot()"]


def test_the_paper_robot_starts_at_the_circle_and_reads_its_own_table() -> None:
    """The home pose is the start of eq. (19) on the elbow-up branch: the wrist there (Pinocchio FK) is
    the circle's first point (the closed-form IK against the URDF's kinematics, 1e-12 m); and the table
    the pipeline uses is the robot's own unless one is given."""
    from assc_verify.robot import load_robot
    from assc_verify.robots.scorbot.reference import paper_circle
    from assc_verify.robots.scorbot.robot import paper_params

    robot = scorbot()
    start = paper_circle().evaluate(np.zeros(1))[0][0]
    np.testing.assert_allclose(robot.tool_position(robot.home), start, atol=1e-12)
    assert robot.home[2] != 0.0  # the elbow is bent
    other = PaperParameters(g=9.7)
    assert paper_params(robot) is robot.dynamics.params
    assert paper_params(robot, other) is other
    assert paper_params(scorbot(params=other)) == other
    plain = load_robot(default_urdf_path())  # the Scorbot's URDF with its rigid-body model, not eq. (18)
    assert paper_params(plain) == PaperParameters()
