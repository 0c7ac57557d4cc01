"""The paper's robot: the Scorbot-ER, its closed form (eq. 18), its angle map and its URDF, in one place.

* the closed form: :mod:`assc_verify.model.closed_form` (behind the common
  interface as :class:`assc_verify.dynamics.paper.PaperDynamics`);
* the angle map phi = T q: :data:`assc_verify.model.angle_map.SCORBOT_ANGLE_MAP`;
* the URDF generated from the paper's table: :mod:`assc_verify.model.urdf_io`
  (``urdf/scorbot_er.urdf``);
* the parameter table: :class:`assc_verify.params.PaperParameters`.

:func:`scorbot` gathers them into a :class:`assc_verify.robot.Robot`.
"""

from __future__ import annotations

import os

import numpy as np

from assc_verify.dynamics.paper import PaperDynamics
from assc_verify.model.angle_map import SCORBOT_ANGLE_MAP
from assc_verify.params import PaperParameters
from assc_verify.robot import Robot, load_robot


def scorbot(path: str | os.PathLike[str] | None = None, params: PaperParameters | None = None) -> Robot:
    """The Scorbot-ER as a :class:`Robot`: the library's URDF (or ``path``), eq. (18) in the paper's angles."""
    import dataclasses

    from assc_verify.kinematics.ik import ScorbotClosedFormIK
    from assc_verify.model.urdf_io import default_urdf_path
    from assc_verify.trajectory import paper_circle

    p = params or PaperParameters()
    robot = load_robot(
        path if path is not None else default_urdf_path(),
        angle_map=SCORBOT_ANGLE_MAP,
        dynamics=PaperDynamics(p),
        gravity=p.g,
    )
    robot.rigid_body.require_paper_structure()
    # home: the start of eq. (19)'s circle on the elbow-up branch (docs/assumptions.md, "Trajectory")
    start = paper_circle().evaluate(np.zeros(1))[0][0]
    return dataclasses.replace(robot, home=ScorbotClosedFormIK(p).solve(start, "up"))


__all__ = ["scorbot", "PaperDynamics", "SCORBOT_ANGLE_MAP"]
