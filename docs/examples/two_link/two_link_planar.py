"""The two-link planar arm's closed form, as a user of ``assc-verify crosscheck --model`` would write it.

Source: M. W. Spong, S. Hutchinson and M. Vidyasagar, *Robot Modeling and
Control* (Wiley, 2006), Chapter 7, the planar elbow manipulator: the inertia
entries d_ij, the Christoffel symbols c_ijk and the gravity terms phi_k,

    d11 = m1 lc1^2 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2) + I1 + I2
    d12 = d21 = m2 (lc2^2 + l1 lc2 cos q2) + I2
    d22 = m2 lc2^2 + I2
    h   = -m2 l1 lc2 sin q2
    C   = [[h dq2, h (dq1 + dq2)], [-h dq1, 0]]
    phi1 = (m1 lc1 + m2 l1) g cos q1 + m2 lc2 g cos(q1 + q2)
    phi2 = m2 lc2 g cos(q1 + q2)

with q1 measured from the horizontal and q2 relative to link 1, which are the
URDF's joint angles, so no ANGLE_MAP is needed (it would be the identity).
The numbers live in ``parameters.py`` beside this file; the module imports
it the way a user's model imports its own helpers.

Run:  assc-verify crosscheck --urdf urdf/two_link_planar.urdf --model docs/examples/two_link/two_link_planar.py:dynamics
"""

import numpy as np
from parameters import I1, I2, g, l1, lc1, lc2, m1, m2


def dynamics(q, dq):
    """(M, C, G) of the planar elbow manipulator at joint angles q [rad] and rates dq [rad/s]."""
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    d11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I1 + I2
    d12 = m2 * (lc2**2 + l1 * lc2 * c2) + I2
    d22 = m2 * lc2**2 + I2
    h = -m2 * l1 * lc2 * s2
    M = np.array([[d11, d12], [d12, d22]])
    C = np.array([[h * dq[1], h * (dq[0] + dq[1])], [-h * dq[0], 0.0]])
    G = np.array(
        [
            (m1 * lc1 + m2 * l1) * g * np.cos(q[0]) + m2 * lc2 * g * np.cos(q[0] + q[1]),
            m2 * lc2 * g * np.cos(q[0] + q[1]),
        ]
    )
    return M, C, G
