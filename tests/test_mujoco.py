"""MuJoCo as a third engine: its M and bias forces against Pinocchio's and each robot's own model.

The computations: MuJoCo's CRB/RNE from its own URDF importer, Pinocchio's
crba/rnea from urdfdom's reading, and the robot's dynamics model (eq. (18)
through T for the Scorbot, the CasADi recursion for the others); tolerance
1e-12 relative to each term's largest entry.  Skipped when the ``mujoco``
extra is not installed.
"""

from __future__ import annotations

import json

import pytest

pytest.importorskip(
    "mujoco", reason='MuJoCo is an optional extra (pip install -e ".[mujoco]"); the test extra installs it'
)

from assc_verify.cli import main  # noqa: E402
from assc_verify.model import mujoco_check  # noqa: E402
from assc_verify.model.urdf_io import library_urdf  # noqa: E402
from assc_verify.robot import load_robot  # noqa: E402
from assc_verify.robots.scorbot.robot import scorbot  # noqa: E402


@pytest.mark.parametrize("name", ["scorbot", "two_link", "ur5", "panda", "ur5_locked", "kinova"])
def test_mujoco_agrees(name: str) -> None:
    robot = {
        "scorbot": scorbot,
        "two_link": lambda: load_robot(library_urdf("two_link_planar.urdf")),
        "ur5": lambda: load_robot("ur5"),
        "panda": lambda: load_robot("panda"),
        # a joint locked at 1 rad: the lock is folded into the fixed joint's origin for MuJoCo
        "ur5_locked": lambda: load_robot("ur5", locked={"wrist_2_joint": 1.0}),
        # three continuous joints, which the library models as revolute joints without limits
        "kinova": lambda: load_robot("kinova"),
    }[name]()
    res = mujoco_check.mujoco_crosscheck(robot, samples=60, seed=2)
    assert res.agree, (res.max_rel, res.max_rel_model)
    assert max(*res.max_rel.values(), *res.max_rel_model.values()) < 1e-13


def test_the_mujoco_check_objects_to_a_heavier_link(monkeypatch) -> None:
    """MuJoCo given a file whose forearm is 1 % heavier than Pinocchio's: M and bias disagree."""
    robot = load_robot("ur5")
    original = mujoco_check.mujoco_urdf_text

    def heavier(r):
        text = original(r)
        assert '<mass value="2.275"' in text
        return text.replace('<mass value="2.275"', '<mass value="2.29775"', 1)

    monkeypatch.setattr(mujoco_check, "mujoco_urdf_text", heavier)
    res = mujoco_check.mujoco_crosscheck(robot, samples=30)
    assert not res.agree and res.max_rel["M"] > 1e-4


def test_a_wrong_lock_value_is_caught(monkeypatch) -> None:
    """Folding the lock with the wrong sign moves the wrist: the check objects."""
    robot = load_robot("ur5", locked={"wrist_2_joint": 1.0})
    wrong = load_robot("ur5", locked={"wrist_2_joint": -1.0})
    monkeypatch.setattr(mujoco_check, "mujoco_urdf_text", lambda r, f=mujoco_check.mujoco_urdf_text: f(wrong))
    assert not mujoco_check.mujoco_crosscheck(robot, samples=30).agree


def test_cli_mujoco(capsys) -> None:
    assert main(["crosscheck", "--engine", "mujoco", "--robot", "panda", "--samples", "20", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["agree"] and d["robot"] == "panda" and len(d["joints"]) == 7
    assert main(["crosscheck", "--engine", "mujoco", "--robot", "nope"]) == 2
    assert main(["crosscheck", "--engine", "mujoco", "--model", "x.py:f"]) == 2
    assert main(["crosscheck", "--robot", "ur5"]) == 2
