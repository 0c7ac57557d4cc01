"""The committed URDF, the generator, and bad URDF input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from assc_verify.errors import StructureError, UrdfError
from assc_verify.model.pinocchio_model import RigidBodyModel
from assc_verify.model.urdf_io import example_robot_data_dir
from assc_verify.robots.scorbot.params import JointLimits, PaperParameters
from assc_verify.robots.scorbot.urdf import load_scorbot, scorbot_urdf_xml

from conftest import REPO


def test_committed_urdf_is_what_the_generator_writes(urdf_text: str) -> None:
    assert (REPO / "urdf" / "scorbot_er.urdf").read_text() == scorbot_urdf_xml()
    assert urdf_text == scorbot_urdf_xml()


def test_geometry_of_the_wrist_point(scorbot: RigidBodyModel, params: PaperParameters) -> None:
    """Pinocchio FK of the wrist frame at two poses against the paper's geometry (1e-15 m)."""
    m = scorbot.model
    d = m.createData()
    fid = m.getFrameId("wrist")
    pin.framesForwardKinematics(m, d, np.zeros(3))
    assert np.abs(d.oMf[fid].translation - [params.ae + params.a2 + params.a3, 0, params.a1]).max() < 1e-15
    q = np.array([np.pi / 2, np.pi / 2, -np.pi / 2])  # yaw 90 deg, upper arm up, forearm horizontal
    pin.framesForwardKinematics(m, d, q)
    assert np.abs(d.oMf[fid].translation - [0, params.ae + params.a3, params.a1 + params.a2]).max() < 1e-15


def test_limits_and_friction_are_read(scorbot: RigidBodyModel, params: PaperParameters) -> None:
    lim = JointLimits()
    assert np.allclose(scorbot.lower, lim.lower) and np.allclose(scorbot.upper, lim.upper)
    assert np.allclose(scorbot.damping, params.kappa()[7:10])
    assert np.allclose(scorbot.friction, params.kappa()[10:13])


def test_yourdfpy_reads_the_same_tree(urdf_path: Path) -> None:
    robot = yourdfpy.URDF.load(str(urdf_path), build_scene_graph=False, load_meshes=False)
    assert robot.actuated_joint_names == ["base_yaw", "shoulder", "elbow"]


VALID_HEAD = '<?xml version="1.0"?>\n'


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("this is not xml", "malformed XML"),
        ('<robot name="x"><link name="a"></robot>', "malformed XML"),
        ('<model name="x"/>', "root element is <model>"),
        ("<robot><link name='a'/></robot>", "no name"),
        (
            '<robot name="x"><link name="a"/><joint name="j" type="revolute"><parent link="a"/>'
            '<child link="missing"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'
            "</joint></robot>",
            "Pinocchio cannot build",
        ),
    ],
)
def test_malformed_files_raise_urdf_error(write_urdf, text: str, message: str) -> None:
    path = write_urdf(VALID_HEAD + text if text.startswith("<") else text)
    with pytest.raises(UrdfError, match=message) as info:
        RigidBodyModel.from_urdf(path)
    assert str(path) in str(info.value)


def test_missing_file_and_directory(tmp_path: Path) -> None:
    with pytest.raises(UrdfError, match="no such file"):
        RigidBodyModel.from_urdf(tmp_path / "nope.urdf")
    with pytest.raises(UrdfError, match="not a regular file"):
        RigidBodyModel.from_urdf(tmp_path)


def _replace_once(text: str, old: str, new: str) -> str:
    assert old in text
    return text.replace(old, new, 1)


def test_structure_six_joint_robot(write_urdf) -> None:
    ur5 = example_robot_data_dir() / "ur_description" / "urdf" / "ur5_robot.urdf"
    with pytest.raises(StructureError, match="6 joints"):
        load_scorbot(ur5)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('<joint name="elbow" type="revolute">', '<joint name="elbow" type="prismatic">', "elbow"),
        ('<joint name="elbow" type="revolute">', '<joint name="elbow" type="floating">', "nq="),
        ('<joint name="elbow" type="revolute">', '<joint name="elbow" type="fixed">', "2 joints"),
        (
            '<parent link="upper_arm"/>\n    <child link="forearm"/>',
            '<parent link="body"/>\n    <child link="forearm"/>',
            "serial chain",
        ),
    ],
)
def test_structure_mismatch(write_urdf, urdf_text: str, old: str, new: str, message: str) -> None:
    path = write_urdf(_replace_once(urdf_text, old, new))
    with pytest.raises(StructureError, match=message):
        load_scorbot(path)


def test_a_continuous_elbow_is_the_same_revolute_joint_without_limits(write_urdf, urdf_text: str) -> None:
    """A continuous joint is a revolute joint whose angle is unbounded: the Scorbot with a continuous elbow has
    the paper's structure and the same mass matrix (two computations: the file as given and with the elbow
    continuous; equal to the last bit at a random configuration), and no limits on the elbow."""
    path = write_urdf(
        _replace_once(urdf_text, '<joint name="elbow" type="revolute">', '<joint name="elbow" type="continuous">')
    )
    cont, rev = load_scorbot(path), load_scorbot()
    q = np.array([0.3, -0.7, 1.1])
    np.testing.assert_array_equal(cont.mass_matrix(q), rev.mass_matrix(q))
    assert cont.upper[2] >= 1e15 and cont.lower[2] <= -1e15 and any("elbow is continuous" in n for n in cont.notes)
