"""A two-link planar arm as a robot plug-in of assc_verify.

The robot is its URDF (shipped in this package) loaded by :func:`assc_verify.robot.load_robot`: links of 0.5 m
and 0.4 m to the tool, 1 kg and 0.8 kg with their centres at 0.25 m and 0.2 m along them, gravity along -z in the
arm's plane.  Its dynamics model is the URDF's rigid-body model in CasADi; its task is the library's default for
a robot without one (a 0.05 m, 50 s circle about its tool at its home pose).

It brings one claim of its own (``parts``), which ``assc-verify report --robot two_link`` judges beside the
library's: the shoulder's motor (rated 10 N m, this example's figure) holds the arm stretched out horizontally.
"""

from dataclasses import dataclass
from importlib.resources import files

import numpy as np

from assc_verify.claims import CONFIRMED, REFUTED, ClaimSpec, Judgement, Part
from assc_verify.robot import Robot, RobotPlugin, load_robot

RATED_TORQUE = 10.0
"""The shoulder motor's rated torque [N m] (this example's figure, not a datasheet's)."""


def two_link() -> Robot:
    """The arm, named as its plug-in."""
    return load_robot(str(files(__name__) / "two_link_planar.urdf"), name="two_link")


@dataclass(frozen=True)
class HoldingTorque:
    """What the claim reads: the shoulder's gravity torque with the arm stretched out, |G_1(0)| [N m]."""

    torque: float


def holding_evidence(inputs, robot=None, *, seed=0):
    """|G_1| at q = 0 from the robot's own rigid-body model (Pinocchio's RNEA at rest)."""
    arm = robot if robot is not None else two_link()
    return HoldingTorque(float(abs(arm.rigid_body.gravity(np.zeros(arm.n))[0])))


def holds(ev, rules):
    """Confirmed when |G_1(0)| < the rated torque; the margin is how far below, in N m."""
    return Judgement(CONFIRMED if ev.torque < RATED_TORQUE else REFUTED, RATED_TORQUE - ev.torque)


PART = Part(
    "two_link",
    "the two-link arm's own claim: its shoulder motor holds it stretched out",
    (ClaimSpec("two_link.holds_stretched", "|G_1(0)| < 10 N m", "the arm's motor sizing", (), holds),),
    holding_evidence,
)

plugin = RobotPlugin(
    "two_link",
    two_link,
    "a two-link planar arm (0.5 m and 0.4 m links) from its URDF",
    parts=lambda: (PART,),
)
