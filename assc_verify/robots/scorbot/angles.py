"""The one place where the paper's absolute angles phi meet the Scorbot URDF's joint angles q.

The paper measures phi2 (upper arm) and phi3 (forearm) from the horizontal;
the URDF's elbow joint q3 is the forearm's angle relative to the upper arm.
With the URDF's zero pose (arm straight and horizontal) the map is linear:

    phi = T q,   T = [[1, 0, 0],
                      [0, 1, 0],
                      [0, 1, 1]]         (phi1 = q1, phi2 = q2, phi3 = q2 + q3)

Rates, torques and the matrices of the dynamics transform as
:class:`assc_verify.model.angle_map.AngleMap` says.
"""

from __future__ import annotations

import numpy as np

from assc_verify.model.angle_map import AngleMap

SCORBOT_ANGLE_MAP = AngleMap(np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 1.0]]))
"""The Scorbot-ER map (docs/assumptions.md, "Angles"): phi3 = q2 + q3."""
