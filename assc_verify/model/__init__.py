"""Rigid-body models read from URDF files: Pinocchio's reading, the map between coordinates, the checks.

The paper's closed form (eq. 18) and its realisation live with the paper's robot, in
:mod:`assc_verify.robots.scorbot`.
"""

from assc_verify.model.angle_map import AngleMap
from assc_verify.model.pinocchio_model import RigidBodyModel, load_scorbot
from assc_verify.model.urdf_io import default_urdf_path, scorbot_urdf_xml

__all__ = [
    "AngleMap",
    "RigidBodyModel",
    "default_urdf_path",
    "load_scorbot",
    "scorbot_urdf_xml",
]
