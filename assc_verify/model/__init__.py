"""Rigid-body models of any URDF and the checks of any of them.

======================  ===========================================================================
module                  what it holds
======================  ===========================================================================
``angle_map``           constant maps phi = T q between a model's coordinates and a URDF's joints
``urdf_io``             the URDFs the library ships and example-robot-data's; checking a URDF file
``pinocchio_model``     a URDF through Pinocchio (:class:`RigidBodyModel`)
``crosscheck``          the cross-check of any closed form against a URDF, and the regressor fit
``checkers``            its checkers: term agreement, skew-symmetry, Christoffel, gravity potential, M
``property1``           Property 1's constants as a result, and their extremes over samples
``inertial``            one link's mass, centre of mass and inertia, its moments and pseudo-inertia
``audit``               per link: is it a physically possible rigid body?
``mujoco_check``        MuJoCo's M and bias forces against Pinocchio's (a third engine)
======================  ===========================================================================

The paper's closed form (eq. 18), its realisation and URDF, and the paper's parameter studies (Property 1 by
grid and IPOPT, the regressor fit of eq. (18), the realisability of its kappas, the envelope) live with the
paper's robot, in :mod:`assc_verify.robots.scorbot`.
"""

from assc_verify.model.angle_map import AngleMap
from assc_verify.model.pinocchio_model import RigidBodyModel

__all__ = ["AngleMap", "RigidBodyModel"]
