"""A "user model" of the UR5 for benchmarks/bench_robots.py: M, C, G from the library's CasADi recursion.

A user's closed form of a six-joint arm would be pages of trigonometry; the
benchmark times the cross-check's machinery, so any correct NumPy function of
(q, dq) serves.  This one evaluates the CasADi rigid-body recursion of the
UR5 (an implementation independent of Pinocchio's algorithms, which the
cross-check compares it with).
"""

import numpy as np

from assc_verify.robot import load_robot

_MODEL = load_robot("ur5").dynamics


def ur5(q, dq):
    M, C, G, _ = _MODEL.numpy_terms(np.asarray(q), np.asarray(dq))
    return M, C, G
