"""Rigid-body models read from URDF files: Pinocchio's reading, the map between coordinates, the checks.

The paper's closed form (eq. 18), its realisation and its URDF live with the paper's robot, in
:mod:`assc_verify.robots.scorbot`.
"""

from assc_verify.model.angle_map import AngleMap
from assc_verify.model.pinocchio_model import RigidBodyModel

__all__ = ["AngleMap", "RigidBodyModel"]
