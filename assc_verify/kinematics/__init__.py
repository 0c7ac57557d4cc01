"""Forward and inverse kinematics of a tool point in CasADi, and the joint references a compiled loop tabulates.

The Scorbot-ER's closed-form IK, the independent check of the Newton IK, lives with the paper's robot
(:mod:`assc_verify.robots.scorbot.ik`).
"""

from assc_verify.kinematics.fk import CasadiKinematics
from assc_verify.kinematics.ik import ELBOWS, IKOptions, IKSolution, PathIK

__all__ = ["ELBOWS", "CasadiKinematics", "IKOptions", "IKSolution", "PathIK"]
